//! Helpers for paracord's cross-process tests: find and run the binaries, read what they
//! write back into the shared crate's types, and check it independently of the planner.

use std::path::{Path as FsPath, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use paracord_shared::footprint::Footprint;
use paracord_shared::geometry::vec2;
use paracord_shared::path::{Path, PathBuilder};
use serde::Deserialize;

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `paracord` binary of this build profile, rebuilt once per test process so that a
/// test never runs a stale binary (a no-op when `cargo test --workspace` built it).
pub fn paracord_bin() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("test executable path");
        // target/<profile>/deps/<test> -> target/<profile>/paracord
        let dir = exe
            .parent()
            .and_then(|d| d.parent())
            .expect("target dir")
            .to_path_buf();
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(workspace()).args([
            "build",
            "--quiet",
            "-p",
            "paracord-planner",
            "--bin",
            "paracord",
        ]);
        if dir.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(
            status.success(),
            "cargo build of the paracord binary failed"
        );
        dir.join("paracord")
    })
    .clone()
}

/// Runs `paracord` with `args` from the workspace root.
pub fn paracord(args: &[&str]) -> Output {
    Command::new(paracord_bin())
        .current_dir(workspace())
        .args(args)
        .output()
        .expect("run paracord")
}

/// The scenario files shipped in `config/`.
pub fn shipped_scenarios() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(workspace().join("config"))
        .expect("config dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

/// `schedule.json` as written by `paracord plan`.
#[derive(Debug, Deserialize)]
pub struct ScheduleFile {
    /// Scenario name.
    pub scenario: String,
    /// Trajectory period.
    pub dt: f64,
    /// Robots.
    pub robots: Vec<RobotOut>,
    /// Knots of the coordination path in time.
    pub knots: Vec<Knot>,
    /// Metrics.
    pub metrics: Metrics,
    /// Planner parameters.
    pub planner: PlannerOut,
}

/// A robot in `schedule.json`.
#[derive(Debug, Deserialize)]
pub struct RobotOut {
    /// Name.
    pub name: String,
    /// Top speed.
    pub max_speed: f64,
    /// Path length.
    pub path_length: f64,
    /// Body-frame polygon.
    pub footprint: Vec<[f64; 2]>,
    /// Segments.
    pub path: Vec<SegmentOut>,
}

/// A path segment in `schedule.json`.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SegmentOut {
    /// A line.
    Line {
        /// Start point.
        start: [f64; 2],
        /// Heading, rad.
        heading: f64,
        /// Length.
        length: f64,
    },
    /// An arc.
    Arc {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// Angle of the start point from the centre.
        start_angle: f64,
        /// Signed turn.
        turn: f64,
    },
}

/// A knot.
#[derive(Debug, Deserialize)]
pub struct Knot {
    /// Time.
    pub t: f64,
    /// One arc length per robot.
    pub s: Vec<f64>,
}

/// Metrics block.
#[derive(Debug, Deserialize)]
pub struct Metrics {
    /// Makespan.
    pub makespan: f64,
    /// Motion cost.
    pub motion_cost: f64,
    /// Safety cost.
    pub safety_cost: f64,
    /// Max potential.
    pub max_potential: f64,
    /// Min clearance.
    pub min_clearance: f64,
}

/// Planner block.
#[derive(Debug, Deserialize)]
pub struct PlannerOut {
    /// Step.
    pub step: f64,
    /// Margin.
    pub margin: f64,
    /// Whether reversing was allowed.
    pub allow_reverse: bool,
}

/// Reads a schedule file.
pub fn read_schedule(path: &FsPath) -> ScheduleFile {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parse {}: {e}", path.display()))
}

impl RobotOut {
    /// Rebuilds the path from its segments.
    pub fn rebuild_path(&self) -> Path {
        let start = match self.path[0] {
            SegmentOut::Line { start, heading, .. } => (vec2(start[0], start[1]), heading),
            SegmentOut::Arc {
                center,
                radius,
                start_angle,
                turn,
            } => {
                let p = vec2(
                    center[0] + radius * start_angle.cos(),
                    center[1] + radius * start_angle.sin(),
                );
                (p, start_angle + turn.signum() * std::f64::consts::FRAC_PI_2)
            }
        };
        let mut b = PathBuilder::new(start.0, start.1);
        for seg in &self.path {
            b = match *seg {
                SegmentOut::Line { length, .. } => b.line(length),
                SegmentOut::Arc { radius, turn, .. } => b.arc(radius, turn),
            }
            .expect("valid segment");
        }
        b.build().expect("valid path")
    }

    /// Rebuilds the footprint polygon.
    pub fn rebuild_footprint(&self) -> Footprint {
        let pts: Vec<_> = self.footprint.iter().map(|p| vec2(p[0], p[1])).collect();
        Footprint::polygon(&pts).expect("valid footprint")
    }
}
