//! The knots: their count, times and positions, the start and the end, and the speed on
//! every leg.

use super::{
    CheckError, TimeProblem, PATH_END_TOLERANCE, POSITION_TOLERANCE, SPEED_SLACK, SPEED_TOLERANCE,
};
use crate::limits;
use crate::wire::{Schedule, MAX_KNOTS};

/// 2 to [`MAX_KNOTS`] knots; times finite, from 0, increasing, within the makespan;
/// positions on the paths, from the start to the end; no robot faster than its top speed.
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
    for i in 0..m {
        if first.s[i].abs() > POSITION_TOLERANCE {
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
        let dt = b.t - a.t;
        for i in 0..m {
            let ds = b.s[i] - a.s[i];
            let v = s.max_speeds[i];
            // Knot times are finite and increasing and within the makespan, so `dt` is a
            // finite number > 0.
            if ds.abs() > v * dt * (1.0 + SPEED_TOLERANCE) + SPEED_SLACK {
                return Err(CheckError::Speed {
                    knot: k,
                    t: a.t,
                    robot: s.names[i].clone(),
                    speed: ds / dt,
                    max_speed: v,
                });
            }
        }
    }
    Ok(())
}
