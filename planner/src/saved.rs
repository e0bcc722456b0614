//! Reads saved outputs back: `schedule.json` into the planner's own types, so that figures
//! and reports are made from exactly what was written, and `roadmap.json`.

use std::fmt;
use std::path::{Path as FsPath, PathBuf};

use paracord_shared::footprint::Footprint;
use paracord_shared::geometry::vec2;
use paracord_shared::path::{Path, PathBuilder};
use paracord_shared::safety::SafetyParams;
use serde::{Deserialize, Serialize};

use crate::export::{SegmentOut, FORMAT, FORMAT_VERSION};
use crate::roadmap::Roadmap;
use crate::schedule::{Metrics, Plan};
use crate::space::Space;

/// Why a saved file could not be read.
#[derive(Debug)]
pub struct ReadError {
    /// The file.
    pub file: PathBuf,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.message)
    }
}

impl std::error::Error for ReadError {}

#[derive(Deserialize)]
struct File {
    scenario: String,
    dt: f64,
    robots: Vec<RobotIn>,
    knots: Vec<KnotIn>,
    metrics: Metrics,
    format: String,
    version: u32,
    objective: String,
    mu: f64,
    planner: PlannerIn,
}

#[derive(Deserialize)]
struct RobotIn {
    name: String,
    max_speed: f64,
    footprint: Vec<[f64; 2]>,
    path: Vec<SegmentOut>,
}

#[derive(Deserialize)]
struct KnotIn {
    t: f64,
    s: Vec<f64>,
}

#[derive(Deserialize)]
struct PlannerIn {
    step: f64,
    eta: f64,
    d_star: f64,
    u_max: f64,
    margin: f64,
}

/// A schedule read back from `schedule.json`.
#[derive(Clone, Debug)]
pub struct Saved {
    /// Scenario name.
    pub scenario: String,
    /// Trajectory period, s.
    pub dt: f64,
    /// Robot names in order.
    pub names: Vec<String>,
    /// The coordination space rebuilt from the file.
    pub space: Space,
    /// The plan.
    pub plan: Plan,
    /// The metrics as written.
    pub metrics: Metrics,
    /// `time+safety` or `time-only`.
    pub objective: String,
    /// Safety weight used.
    pub mu: f64,
}

fn rebuild_path(segs: &[SegmentOut]) -> Result<Path, String> {
    let (start, heading) = match segs.first() {
        Some(SegmentOut::Line { start, heading, .. }) => (vec2(start[0], start[1]), *heading),
        Some(SegmentOut::Arc {
            center,
            radius,
            start_angle,
            turn,
        }) => (
            vec2(
                center[0] + radius * start_angle.cos(),
                center[1] + radius * start_angle.sin(),
            ),
            start_angle + turn.signum() * std::f64::consts::FRAC_PI_2,
        ),
        None => return Err("a robot has an empty path".into()),
    };
    let mut b = PathBuilder::new(start, heading);
    for seg in segs {
        b = match *seg {
            SegmentOut::Line { length, .. } => b.line(length),
            SegmentOut::Arc { radius, turn, .. } => b.arc(radius, turn),
        }
        .map_err(|e| e.to_string())?;
    }
    b.build().map_err(|e| e.to_string())
}

/// Reads a `schedule.json` written by `paracord plan`.
pub fn read_schedule(file: &FsPath) -> Result<Saved, ReadError> {
    let err = |message: String| ReadError {
        file: file.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(file).map_err(|e| err(format!("cannot read: {e}")))?;
    let f: File =
        serde_json::from_str(&text).map_err(|e| err(format!("not a paracord schedule: {e}")))?;
    if f.format != FORMAT || f.version != FORMAT_VERSION {
        return Err(err(format!(
            "format {} version {} is not {FORMAT} version {FORMAT_VERSION}",
            f.format, f.version
        )));
    }
    let m = f.robots.len();
    let mut paths = Vec::with_capacity(m);
    let mut footprints = Vec::with_capacity(m);
    for r in &f.robots {
        paths.push(rebuild_path(&r.path).map_err(|e| err(format!("robot {}: {e}", r.name)))?);
        let pts: Vec<_> = r.footprint.iter().map(|p| vec2(p[0], p[1])).collect();
        footprints
            .push(Footprint::polygon(&pts).map_err(|e| err(format!("robot {}: {e}", r.name)))?);
    }
    let safety = SafetyParams::new(f.planner.eta, f.planner.d_star, f.planner.u_max)
        .map_err(|e| err(e.to_string()))?;
    let space = Space::from_parts(
        paths,
        footprints,
        f.robots.iter().map(|r| r.max_speed).collect(),
        f.planner.margin,
        safety,
        f.planner.step,
    );
    if f.knots.is_empty() || f.knots.iter().any(|k| k.s.len() != m) {
        return Err(err(format!("every knot must have {m} positions")));
    }
    let plan = Plan {
        dim: m,
        times: f.knots.iter().map(|k| k.t).collect(),
        states: f.knots.iter().flat_map(|k| k.s.iter().copied()).collect(),
    };
    Ok(Saved {
        scenario: f.scenario,
        dt: f.dt,
        names: f.robots.iter().map(|r| r.name.clone()).collect(),
        space,
        plan,
        metrics: f.metrics,
        objective: f.objective,
        mu: f.mu,
    })
}

/// The roadmap as saved in `roadmap.json`: vertex states and edges (vertex pairs).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SavedRoadmap {
    /// Number of robots.
    pub dim: usize,
    /// One state per vertex.
    pub vertices: Vec<Vec<f64>>,
    /// Edges as vertex index pairs.
    pub edges: Vec<[u32; 2]>,
}

impl SavedRoadmap {
    /// The saved form of a roadmap.
    pub fn of(rm: &Roadmap) -> SavedRoadmap {
        SavedRoadmap {
            dim: rm.dim,
            vertices: (0..rm.len()).map(|v| rm.state(v).to_vec()).collect(),
            edges: rm.edges.iter().map(|e| [e.a, e.b]).collect(),
        }
    }

    /// Reads `roadmap.json`.
    pub fn read(file: &FsPath) -> Result<SavedRoadmap, ReadError> {
        let err = |message: String| ReadError {
            file: file.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(file).map_err(|e| err(format!("cannot read: {e}")))?;
        let rm: SavedRoadmap =
            serde_json::from_str(&text).map_err(|e| err(format!("not a paracord roadmap: {e}")))?;
        let n = rm.vertices.len() as u32;
        if rm.vertices.iter().any(|v| v.len() != rm.dim)
            || rm.edges.iter().any(|e| e[0] >= n || e[1] >= n)
        {
            return Err(err("inconsistent vertices or edges".into()));
        }
        Ok(rm)
    }
}

/// An executor trace (`trace.csv` written by `paracord-exec --trace`): per cycle, the time
/// since the start, plan time, mode, and each robot's reported position and speed.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedTrace {
    /// Robot names in order.
    pub names: Vec<String>,
    /// Time since the start of the run, s.
    pub t: Vec<f64>,
    /// Plan time, s.
    pub plan_time: Vec<f64>,
    /// Mode names.
    pub mode: Vec<String>,
    /// `s[i][k]`: robot i's position at cycle k, m.
    pub s: Vec<Vec<f64>>,
    /// `v[i][k]`: robot i's speed at cycle k, m/s.
    pub v: Vec<Vec<f64>>,
}

impl SavedTrace {
    /// Reads `trace.csv`.
    pub fn read(file: &FsPath) -> Result<SavedTrace, ReadError> {
        let err = |message: String| ReadError {
            file: file.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(file).map_err(|e| err(format!("cannot read: {e}")))?;
        let mut lines = text.lines();
        if lines.next() != Some("t,plan_time,mode,robot,s,v") {
            return Err(err(
                "not a paracord trace (header t,plan_time,mode,robot,s,v)".into(),
            ));
        }
        let mut tr = SavedTrace {
            names: Vec::new(),
            t: Vec::new(),
            plan_time: Vec::new(),
            mode: Vec::new(),
            s: Vec::new(),
            v: Vec::new(),
        };
        for (n, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || {
                err(format!(
                    "line {}: expected t,plan_time,mode,robot,s,v",
                    n + 2
                ))
            };
            if f.len() != 6 {
                return Err(bad());
            }
            let num = |x: &str| x.parse::<f64>().map_err(|_| bad());
            let (t, tau, s, v) = (num(f[0])?, num(f[1])?, num(f[4])?, num(f[5])?);
            let i = match tr.names.iter().position(|r| r == f[3]) {
                Some(i) => i,
                None => {
                    // New names appear only in the first cycle.
                    if tr.s.first().is_some_and(|col| col.len() > 1) {
                        return Err(bad());
                    }
                    tr.names.push(f[3].to_string());
                    tr.s.push(Vec::new());
                    tr.v.push(Vec::new());
                    tr.names.len() - 1
                }
            };
            if i == 0 {
                tr.t.push(t);
                tr.plan_time.push(tau);
                tr.mode.push(f[2].to_string());
            }
            tr.s[i].push(s);
            tr.v[i].push(v);
        }
        let k = tr.t.len();
        if tr.s.iter().chain(&tr.v).any(|col| col.len() != k) {
            return Err(err("every cycle needs a row for every robot".into()));
        }
        Ok(tr)
    }
}
