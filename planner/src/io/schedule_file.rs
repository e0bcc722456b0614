//! The one definition of `schedule.json`: [`export`](crate::io::export) writes it and
//! [`saved`](crate::io::saved) reads it back, so the two cannot drift apart. Unknown keys
//! are errors when reading: a misspelt or injected key is never silently ignored. (The
//! cross-process tests keep an independent reader of their own, on purpose, as an oracle.)

use serde::{Deserialize, Serialize};

use crate::timing::schedule::Metrics;

/// Name of the format in `schedule.json`.
pub const FORMAT: &str = "paracord-schedule";
/// Version of the format in `schedule.json`. Version 2 added each knot's velocities `v`
/// and accelerations `a` (the schedule is piecewise quadratic in time) and each robot's
/// `max_accel` and `max_decel` (`null` without limits); version 3 turns on the spot (a
/// segment of type `pivot`). Versions 1 and 2 are still read (version 1 as schedules that
/// jump between their knots).
pub const FORMAT_VERSION: u32 = 3;
/// The oldest version still read.
pub const OLDEST_VERSION: u32 = 1;

/// A whole `schedule.json`, in the order its keys are written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScheduleFile {
    pub scenario: String,
    pub dt: f64,
    pub robots: Vec<RobotEntry>,
    pub knots: Vec<KnotEntry>,
    pub metrics: Metrics,
    pub format: String,
    pub version: u32,
    pub objective: String,
    pub mu: f64,
    pub planner: PlannerEntry,
}

/// One robot: footprint polygon in the body frame (counter-clockwise) and the path.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotEntry {
    pub name: String,
    pub max_speed: f64,
    /// Absent in version 1; `null` without a limit.
    #[serde(default)]
    pub max_accel: Option<f64>,
    /// Absent in version 1; `null` without a limit.
    #[serde(default)]
    pub max_decel: Option<f64>,
    pub path_length: f64,
    pub footprint: Vec<[f64; 2]>,
    pub path: Vec<SegmentEntry>,
}

/// A path segment.
#[derive(Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum SegmentEntry {
    Line {
        start: [f64; 2],
        heading: f64,
        length: f64,
    },
    Arc {
        center: [f64; 2],
        radius: f64,
        start_angle: f64,
        turn: f64,
    },
    /// A turn on the spot (version 3).
    Pivot {
        at: [f64; 2],
        heading: f64,
        radius: f64,
        turn: f64,
    },
}

/// A knot of the schedule: time, every robot's path position, and its velocity and
/// (constant) acceleration until the next knot.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct KnotEntry {
    pub t: f64,
    pub s: Vec<f64>,
    /// Absent in version 1 (the velocity to the next knot, constant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<Vec<f64>>,
    /// Absent in version 1 (zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<f64>>,
}

/// How the plan was made: the planner's parameters and the roadmap's size.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlannerEntry {
    pub samples: u64,
    pub neighbours: u64,
    pub step: f64,
    pub eta: f64,
    pub d_star: f64,
    pub u_max: f64,
    pub seed: u64,
    pub margin: f64,
    pub allow_reverse: bool,
    pub vertices: u64,
    pub edges: u64,
}
