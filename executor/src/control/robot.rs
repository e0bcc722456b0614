//! What the executor keeps of each robot between cycles: its newest report and when it
//! came, what it was last told, whether it obeys, and whether it is held alone.

use paracord_shared::msg::{Feedback, HoldCause};

use super::observe::StandOrder;

/// One robot's state between cycles (the executor holds `MAX_ROBOTS` of them, the first
/// `dim` used).
#[derive(Clone, Copy, Debug)]
pub(super) struct RobotState {
    /// Its newest report.
    pub(super) latest: Option<Feedback>,
    /// When a new report of it last arrived, ns.
    pub(super) fresh_ns: u64,
    /// Its reports came from another driver process during the run.
    pub(super) replaced: bool,
    /// It does not do what it is told (see `observe`).
    pub(super) disobeying: bool,
    /// The standing order it was last given, to see whether it is obeyed.
    pub(super) stand: Option<StandOrder>,
    /// Cycles in a row it has been seen beyond its standing order.
    pub(super) beyond: u8,
    /// The report count at which it was last seen beyond its standing order.
    pub(super) beyond_report: u32,
    /// Reports taken from it (wrapping).
    pub(super) reports: u32,
    /// The speed it was last commanded, m/s.
    pub(super) last_cmd: f64,
    /// Since when its command has been steady, ns.
    pub(super) steady_since_ns: u64,
    /// What it makes of its commands: its speed over the commanded speed, learnt while
    /// steady (1: as told).
    pub(super) achieved: f64,
    /// Why it is held alone (with passing orders, see `isolate`), if it is.
    pub(super) isolated: Option<HoldCause>,
}

impl RobotState {
    /// A robot the executor has not heard from yet.
    pub(super) const NEW: RobotState = RobotState {
        latest: None,
        fresh_ns: 0,
        replaced: false,
        disobeying: false,
        stand: None,
        beyond: 0,
        beyond_report: 0,
        reports: 0,
        last_cmd: 0.0,
        steady_since_ns: 0,
        achieved: 1.0,
        isolated: None,
    };
}
