//! What the executor saw over a run, for the summary and the tests.

use paracord_shared::MAX_ROBOTS;

use super::{HoldRecord, RescheduleRecord, MAX_HOLD_RECORDS, MAX_RESCHEDULE_RECORDS};

/// What the executor saw over a run.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Cycles run.
    pub cycles: u64,
    /// Largest |tracking error| per robot, m.
    pub max_error: [f64; MAX_ROBOTS],
    /// Largest |lateral error| per robot, m.
    pub max_lateral: [f64; MAX_ROBOTS],
    /// Largest `U_rep` at the actual state.
    pub max_u: f64,
    /// Smallest clearance at the reported poses, m.
    pub min_clearance: f64,
    /// Smallest clearance the fleet would have had if it stopped, m.
    pub min_stop_clearance: f64,
    /// Cycles spent slowed.
    pub slow_cycles: u64,
    /// Cycles spent holding.
    pub hold_cycles: u64,
    /// Cycles in which plan time was slowed or stopped because robots lagged.
    pub lag_cycles: u64,
    /// Robot-cycles in which a robot ahead of its plan was told to wait.
    pub ahead_cycles: u64,
    /// Robot-cycles in which a robot's command was lowered so that it can still stop where
    /// the plan next has it at rest.
    pub braked_cycles: u64,
    /// Cycles in which a robot was moved to recover from a hold.
    pub recovery_cycles: u64,
    /// Robot-cycles in which a robot's plan time was held by a passing order (it waited
    /// for a robot that passes first).
    pub blocked_cycles: u64,
    /// Cycles in which robots that wait for each other advanced together on one plan time.
    pub joint_cycles: u64,
    /// Decisions of the rescheduler that changed orders.
    pub reschedule_count: u64,
    /// The first [`MAX_RESCHEDULE_RECORDS`] of them.
    pub reschedules: heapless::Vec<RescheduleRecord, MAX_RESCHEDULE_RECORDS>,
    /// Decisions not ready when they were due (real time only), refused.
    pub reschedules_refused: u64,
    /// Holds in order (the first [`MAX_HOLD_RECORDS`]).
    pub holds: heapless::Vec<HoldRecord, MAX_HOLD_RECORDS>,
    /// Holds that began, including those not recorded.
    pub hold_count: u64,
}

impl Stats {
    /// Nothing seen yet.
    pub(super) fn new() -> Stats {
        Stats {
            cycles: 0,
            max_error: [0.0; MAX_ROBOTS],
            max_lateral: [0.0; MAX_ROBOTS],
            max_u: 0.0,
            min_clearance: f64::INFINITY,
            min_stop_clearance: f64::INFINITY,
            slow_cycles: 0,
            hold_cycles: 0,
            lag_cycles: 0,
            ahead_cycles: 0,
            braked_cycles: 0,
            recovery_cycles: 0,
            blocked_cycles: 0,
            joint_cycles: 0,
            reschedule_count: 0,
            reschedules: heapless::Vec::new(),
            reschedules_refused: 0,
            holds: heapless::Vec::new(),
            hold_count: 0,
        }
    }
}
