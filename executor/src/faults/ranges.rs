//! The range of every number of a fault script, with its unit (`config/faults/README.md`
//! documents them). A parameter's range depends on the kind; see
//! [`parse`](fn@super::parse).

use paracord_shared::limits::{self, Range};

/// `at_time`: time since the start of the run, s (a run lasts at most a day).
pub const AT_TIME: Range = Range::within(0.0, limits::WAIT.max);
/// `at_plan_time`: plan time, s (at most a schedule's longest makespan).
pub const AT_PLAN_TIME: Range = Range::within(0.0, limits::MAKESPAN.max);
/// `at_position`: distance along the robot's path, m (at most the longest path).
pub const AT_POSITION: Range = Range::within(0.0, limits::PATH_LENGTH.max);
/// `duration` of a `stall` or a `dropout`, s.
pub const DURATION: Range = Range::within(0.0, limits::WAIT.max);
/// `duration` of an `ignore-hold`, s.
pub const IGNORE_HOLD: Range = Range::within(0.0, 60.0);
/// `seconds` of a `delay`.
pub const DELAY: Range = Range::within(0.0, 10.0);
/// `seconds` of a `jitter`.
pub const JITTER: Range = Range::within(0.0, 1.0);
/// `sigma` and `stated` of a `noise`, m.
pub const SIGMA: Range = Range::within(0.0, 0.3);
/// `tau` of a `noise`, s.
pub const TAU: Range = Range::within(0.0, 60.0);
/// `hz` of a `report-rate`.
pub const REPORT_HZ: Range = Range::within(1.0, 1000.0);
/// `duration` of a `pose-jump`, s.
pub const JUMP_DURATION: Range = Range::within(0.0, limits::WAIT.max);
/// `factor` of a `slow`.
pub const SLOW: Range = Range::within(0.0, 1.0);
/// `factor` of an `overspeed`.
pub const OVERSPEED: Range = Range::above(1.0, 2.0);
/// `offset` of a `drift`, m.
pub const DRIFT_OFFSET: Range = Range::within(-0.5, 0.5);
/// `rate` of a `drift`, m/s.
pub const DRIFT_RATE: Range = Range::within(-0.2, 0.2);
/// `dx` and `dy` of a `pose-jump`, m.
pub const JUMP: Range = Range::within(-2.0, 2.0);
/// `fraction` of an `odometry-bias`.
pub const ODOMETRY_BIAS: Range = Range::within(0.0, 0.1);
