//! The documented range of every number that crosses a boundary into paracord: scenario
//! keys, the schedule's parameters in shared memory, runtime settings and command-line
//! flags. The planner checks a scenario against these before it allocates anything, the
//! schedule checker checks a decoded schedule against the same ranges, so a value the
//! planner would refuse cannot be slipped in through a tampered file either.
//!
//! The bounds are generous for real fleets (warehouse AGVs drive at most a few m/s on
//! paths of at most a few hundred metres) and tight enough that the planner's memory and
//! time stay bounded and no arithmetic overflows.

use core::fmt;

/// A closed or half-open interval of finite values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Upper end (always allowed).
    pub max: f64,
}

impl Range {
    /// `(min, max]`: above `min`, at most `max`.
    pub const fn above(min: f64, max: f64) -> Range {
        Range {
            min,
            min_inclusive: false,
            max,
        }
    }

    /// `[min, max]`.
    pub const fn within(min: f64, max: f64) -> Range {
        Range {
            min,
            min_inclusive: true,
            max,
        }
    }

    /// True when `x` is finite and inside the range.
    pub fn contains(&self, x: f64) -> bool {
        x.is_finite()
            && x <= self.max
            && if self.min_inclusive {
                x >= self.min
            } else {
                x > self.min
            }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_inclusive { '[' } else { '(' };
        write!(f, "{open}{}, {}]", self.min, self.max)
    }
}

/// A robot's top speed, m/s.
pub const MAX_SPEED: Range = Range::above(0.0, 10.0);
/// A world coordinate (waypoint, path start), m.
pub const COORDINATE: Range = Range::within(-10_000.0, 10_000.0);
/// The length of one robot's whole path, m.
pub const PATH_LENGTH: Range = Range::above(0.0, 1_000.0);
/// The length of one straight segment, m.
pub const LINE_LENGTH: Range = Range::above(0.0, 1_000.0);
/// The radius of an arc segment or a rounded corner, m.
pub const ARC_RADIUS: Range = Range::above(0.0, 1_000.0);
/// The absolute turn of one arc segment, rad (at most one full turn).
pub const ARC_TURN: Range = Range::above(0.0, 2.0 * core::f64::consts::PI);
/// A footprint's extent (length, width, radius, |vertex coordinate|), m.
pub const FOOTPRINT_EXTENT: Range = Range::above(0.0, 10.0);
/// The planner's step (largest motion between two collision checks), m.
pub const STEP: Range = Range::within(0.001, 1.0);
/// The period of the trajectory rows and the schedule's knots, s.
pub const DT: Range = Range::within(0.001, 10.0);
/// The safety potential's scaling factor eta.
pub const ETA: Range = Range::above(0.0, 1.0e6);
/// The safety potential's range d*, m.
pub const D_STAR: Range = Range::above(0.0, 100.0);
/// The safety potential's limit U_max.
pub const U_MAX: Range = Range::above(0.0, 1.0e6);
/// The weight mu of the safety cost.
pub const MU: Range = Range::within(0.0, 1.0e6);
/// The clearance margin kept between footprints, m.
pub const MARGIN: Range = Range::within(0.0, 1.0);
/// A schedule's makespan, s (a knot time is at most this).
pub const MAKESPAN: Range = Range::within(0.0, 1.0e5);
/// Number of roadmap samples.
pub const MAX_SAMPLES: u64 = 1_000_000;
/// Number of roadmap neighbours.
pub const MAX_NEIGHBOURS: u64 = 1_000;

/// The executor's control rate, Hz.
pub const RATE_HZ: Range = Range::within(1.0, 1000.0);
/// A timeout or waiting time of a process (schedule, drivers, run length), s.
pub const WAIT: Range = Range::above(0.0, 86_400.0);
/// A driver's watchdog: the age of the newest setpoint at which it stops its robot, s.
pub const WATCHDOG: Range = Range::above(0.0, 5.0);
/// A distance tolerance of the monitor, m.
pub const TOLERANCE: Range = Range::above(0.0, 10.0);
/// The age of a robot's newest feedback at which the executor holds the fleet, s: from
/// two control periods at the highest rate (and at least two periods at the rate set,
/// checked with it).
pub const FEEDBACK_TIMEOUT: Range = Range::within(0.002, 10.0);

/// A simulated robot's linear acceleration limit (`[sim] accel`, `paracord-sim --accel`),
/// m/s².
pub const ACCEL: Range = Range::above(0.0, 100.0);
/// A simulated unicycle's top angular rate (`[sim] max_turn_rate`), rad/s.
pub const TURN_RATE: Range = Range::above(0.0, 100.0);
/// A simulated unicycle's angular acceleration limit (`[sim] turn_accel`), rad/s².
pub const TURN_ACCEL: Range = Range::above(0.0, 1_000.0);

/// The front-avoid behaviour of `paracord experiment` (`[reactive]`, eq. 19 of the paper):
/// its safety range `d_avoid`, m.
pub const D_AVOID: Range = Range::above(0.0, 100.0);
/// Its turn away from the robot in front at each command, `delta_theta`, rad.
pub const AVOID_TURN: Range = Range::above(0.0, core::f64::consts::PI);
/// Its speed at the safety range, `v_avoid`, m/s.
pub const V_AVOID: Range = Range::above(0.0, 100.0);
/// The half-angle of the front sector it sees, `sector`, rad.
pub const SECTOR: Range = Range::above(0.0, core::f64::consts::PI);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_reject_what_is_outside_and_not_finite() {
        assert!(MAX_SPEED.contains(10.0));
        assert!(!MAX_SPEED.contains(0.0));
        assert!(!MAX_SPEED.contains(1e6));
        assert!(MARGIN.contains(0.0));
        assert!(!MARGIN.contains(-1e-9));
        for r in [MAX_SPEED, STEP, DT, U_MAX, MARGIN, RATE_HZ, WATCHDOG] {
            assert!(!r.contains(f64::NAN));
            assert!(!r.contains(f64::INFINITY));
            assert!(!r.contains(f64::NEG_INFINITY));
        }
    }
}
