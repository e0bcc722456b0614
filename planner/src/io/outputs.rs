//! The files of `paracord plan`: both plans' `schedule.json` and `trajectory.csv`, and the
//! roadmap with `--roadmap`, after checking that the plans fit what a schedule and the
//! trajectory files may hold.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use paracord_shared::limits;

use crate::io::export::{schedule_json, trajectory_csv, write_atomic, RoadmapSize};
use crate::io::saved::SavedRoadmap;
use crate::io::scenario::Scenario;
use crate::methods::outcome::Outcome;
use crate::resources::need;

/// Why a plan's files are not written.
#[derive(Debug)]
pub enum OutputError {
    /// The plan lasts longer than a schedule may.
    TooLong {
        /// The plan's makespan, s.
        makespan: f64,
    },
    /// `trajectory.csv` would be larger than paracord writes.
    TooManyRows {
        /// Rows it would have.
        rows: f64,
        /// Its size, bytes.
        bytes: f64,
        /// The plan's makespan, s.
        makespan: f64,
        /// The row period, s.
        dt: f64,
    },
    /// The output directory could not be made.
    Directory {
        /// Which.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A file could not be written.
    Io {
        /// Which.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::TooLong { makespan } => write!(
                f,
                "the plan lasts {makespan:.4e} s; a schedule lasts at most {} s",
                limits::MAKESPAN.max
            ),
            OutputError::TooManyRows {
                rows,
                bytes,
                makespan,
                dt,
            } => write!(
                f,
                "trajectory.csv would have {rows:.3e} rows ({:.3} GB) for a plan of {makespan:.3} s \
                 at dt = {dt} s; paracord writes at most {:.3} GB: use a larger dt (--dt)",
                bytes / 1e9,
                need::MAX_BYTES / 1e9
            ),
            OutputError::Directory { path, source } => write!(
                f,
                "cannot create the output directory {}: {source}",
                path.display()
            ),
            OutputError::Io { path, source } => write!(f, "cannot write {}: {source}", path.display()),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::Directory { source, .. } | OutputError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Checks that both plans fit: each lasts at most a schedule's longest makespan, and its
/// `trajectory.csv` stays within [`need::MAX_BYTES`].
pub fn check(sc: &Scenario, o: &Outcome) -> Result<(), OutputError> {
    for sol in [&o.time_only, &o.time_safety] {
        let makespan = sol.metrics.makespan;
        if !limits::MAKESPAN.contains(makespan) {
            return Err(OutputError::TooLong { makespan });
        }
        let rows = need::rows(sc.robots.len(), sc.dt, makespan);
        let bytes = need::row_bytes(rows);
        if !bytes.is_finite() || bytes > need::MAX_BYTES {
            return Err(OutputError::TooManyRows {
                rows,
                bytes,
                makespan,
                dt: sc.dt,
            });
        }
    }
    Ok(())
}

fn write(path: PathBuf, text: &str) -> Result<(), OutputError> {
    write_atomic(&path, text).map_err(|source| OutputError::Io { path, source })
}

/// Writes both plans into `dir` (created if missing): `schedule.json` and `trajectory.csv`
/// of the time + safety plan, `schedule-time-only.json` and `trajectory-time-only.csv`, and
/// with `roadmap` also `roadmap.json` (every candidate edge checked first, so that the
/// figure shows them all); without it an older `roadmap.json`, which would not match, is
/// removed.
pub fn write_all(
    dir: &Path,
    sc: &Scenario,
    o: &mut Outcome,
    roadmap: bool,
) -> Result<(), OutputError> {
    check(sc, o)?;
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Directory {
        path: dir.to_path_buf(),
        source,
    })?;
    let size = RoadmapSize {
        vertices: o.roadmap.len(),
        edges: o.roadmap.edges.len(),
    };
    let files = [
        (
            "schedule.json",
            "trajectory.csv",
            "time+safety",
            &o.time_safety,
        ),
        (
            "schedule-time-only.json",
            "trajectory-time-only.csv",
            "time-only",
            &o.time_only,
        ),
    ];
    for (json, csv, objective, sol) in files {
        let text = schedule_json(sc, &sol.profile, &sol.metrics, objective, sol.mu, size);
        write(dir.join(json), &text)?;
        write(
            dir.join(csv),
            &trajectory_csv(sc, &o.space, &sol.profile, sc.dt),
        )?;
    }
    let path = dir.join("roadmap.json");
    if roadmap {
        if o.roadmap.stats.checked < o.roadmap.stats.candidates {
            o.roadmap.check_all(&o.space);
        }
        // Serialising plain numbers cannot fail.
        write(
            path,
            &serde_json::to_string(&SavedRoadmap::of(&o.roadmap)).unwrap_or_default(),
        )?;
    } else {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}
