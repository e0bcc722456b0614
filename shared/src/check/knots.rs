//! The knots: their count, times and positions, the start and the end, and on every piece
//! between two knots the continuity, the speed and the acceleration.

use super::{
    CheckError, TimeProblem, PATH_END_TOLERANCE, POSITION_TOLERANCE, SPEED_SLACK, SPEED_TOLERANCE,
    VELOCITY_TOLERANCE,
};
use crate::limits;
use crate::wire::{Schedule, MAX_KNOTS};

/// 2 to [`MAX_KNOTS`] knots; times finite, from 0, increasing, within the makespan;
/// positions on the paths, from the start to the end (a revision from where the robots
/// are); every piece arriving at the next knot; no robot faster than its top speed; a
/// robot with limits within them, its speed continuous and from rest (a revision: from its
/// speed at the handover); every robot at rest at the end.
/// Needs the robots checked.
pub(super) fn check_knots(s: &Schedule) -> Result<(), CheckError> {
    let n = s.knots.len();
    if !(2..=MAX_KNOTS).contains(&n) {
        return Err(CheckError::KnotCount { found: n });
    }
    let m = s.dim();
    for (k, knot) in s.knots.iter().enumerate() {
        let t = knot.t;
        let time = |problem| {
            Err(CheckError::Time {
                knot: k,
                t,
                problem,
            })
        };
        if !t.is_finite() {
            return time(TimeProblem::NotFinite);
        }
        if k == 0 && t != 0.0 {
            return time(TimeProblem::NotZero);
        }
        if k > 0 && t <= s.knots[k - 1].t {
            return time(TimeProblem::NotIncreasing);
        }
        if t > limits::MAKESPAN.max {
            return time(TimeProblem::TooLate);
        }
        for i in 0..m {
            let (x, length) = (knot.s[i], s.paths[i].length());
            if !(x.is_finite() && x >= -PATH_END_TOLERANCE && x <= length + PATH_END_TOLERANCE) {
                return Err(CheckError::OffPath {
                    knot: k,
                    t,
                    robot: s.names[i].clone(),
                    s: x,
                    length,
                });
            }
        }
    }
    let (first, last) = (&s.knots[0], &s.knots[n - 1]);
    // A revision starts where the robots are at its handover.
    let from_start = s.revision == 0;
    for i in 0..m {
        if from_start && first.s[i].abs() > POSITION_TOLERANCE {
            return Err(CheckError::Start {
                robot: s.names[i].clone(),
                s: first.s[i],
            });
        }
        let length = s.paths[i].length();
        if (last.s[i] - length).abs() > POSITION_TOLERANCE {
            return Err(CheckError::End {
                robot: s.names[i].clone(),
                s: last.s[i],
                length,
            });
        }
    }
    for k in 0..n - 1 {
        let (a, b) = (&s.knots[k], &s.knots[k + 1]);
        // Knot times are finite and increasing and within the makespan, so `dt` is a
        // finite number > 0.
        let dt = b.t - a.t;
        for i in 0..m {
            let robot = || s.names[i].clone();
            let (v0, v1) = (a.v[i], a.velocity(i, dt));
            let arrives = a.position(i, dt);
            if (arrives - b.s[i]).abs() > POSITION_TOLERANCE {
                return Err(CheckError::Discontinuous {
                    knot: k,
                    t: a.t,
                    robot: robot(),
                    arrives,
                    next: b.s[i],
                });
            }
            // The speed is linear on a piece: its largest is at one end.
            let vmax = s.max_speeds[i];
            let fastest = if v0.abs() >= v1.abs() { v0 } else { v1 };
            if fastest.abs() > vmax * (1.0 + SPEED_TOLERANCE) + SPEED_SLACK {
                return Err(CheckError::Speed {
                    knot: k,
                    t: a.t,
                    robot: robot(),
                    speed: fastest,
                    max_speed: vmax,
                });
            }
            let limit = limit_of(s.max_accels[i], s.max_decels[i], v0, v1);
            if a.a[i].abs() > limit * (1.0 + SPEED_TOLERANCE) + SPEED_SLACK {
                return Err(CheckError::Acceleration {
                    knot: k,
                    t: a.t,
                    robot: robot(),
                    accel: a.a[i],
                    limit,
                });
            }
            if s.is_limited(i) && (v1 - b.v[i]).abs() > VELOCITY_TOLERANCE {
                return Err(CheckError::SpeedJump {
                    knot: k + 1,
                    t: b.t,
                    robot: robot(),
                    from: v1,
                    to: b.v[i],
                });
            }
        }
    }
    // A limited robot starts from rest (unless the schedule is a revision, which starts
    // as the robots move at its handover), and every robot ends at rest.
    for i in 0..m {
        let (v0, end) = (s.knots[0].v[i], s.knots[n - 1].v[i]);
        if (from_start && s.is_limited(i) && v0.abs() > VELOCITY_TOLERANCE) || end != 0.0 {
            let (knot, from, to) = if end != 0.0 {
                (n - 1, end, 0.0)
            } else {
                (0, 0.0, v0)
            };
            return Err(CheckError::SpeedJump {
                knot,
                t: s.knots[knot].t,
                robot: s.names[i].clone(),
                from,
                to,
            });
        }
    }
    Ok(())
}

/// The acceleration limit a robot is held to when its speed changes from `from` to `to`:
/// `accel` speeding up, `decel` slowing down, the smaller when it reverses. A speed within
/// [`VELOCITY_TOLERANCE`] of zero is a stop, not a reversal (a piece that brakes to rest
/// ends a rounding error beyond it).
pub fn limit_of(accel: f64, decel: f64, from: f64, to: f64) -> f64 {
    if from * to < 0.0 && from.abs().min(to.abs()) > VELOCITY_TOLERANCE {
        accel.min(decel)
    } else if to.abs() >= from.abs() {
        accel
    } else {
        decel
    }
}
