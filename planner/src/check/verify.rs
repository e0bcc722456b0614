//! An independent check of a finished plan, for tests and the benchmark: it uses only the
//! shared crate's exact geometry (no roadmap, no tables, no inflation).

// Index loops over robots read clearer in checks.
#![allow(clippy::needless_range_loop)]

use std::fmt;

use crate::space::Space;
use crate::timing::ramp::{Limits, Profile};
use crate::timing::schedule::Plan;

/// Tolerance of the speed and end-state checks.
const TOL: f64 = 1e-9;

/// The first property a plan violates.
#[derive(Clone, Debug, PartialEq)]
pub enum VerifyError {
    /// A robot does not start at the start of its path.
    Start {
        /// The robot's index.
        robot: usize,
        /// Its first position, m.
        s: f64,
    },
    /// A robot does not end at the end of its path.
    End {
        /// The robot's index.
        robot: usize,
        /// Its last position, m.
        s: f64,
        /// The path's length, m.
        length: f64,
    },
    /// A robot moves backwards on a leg.
    Backwards {
        /// The robot's index.
        robot: usize,
        /// The leg (from knot `leg` to `leg + 1`).
        leg: usize,
        /// Its speed on the leg, m/s (negative).
        v: f64,
    },
    /// A robot is faster than its top speed on a leg.
    TooFast {
        /// The robot's index.
        robot: usize,
        /// The leg (from knot `leg` to `leg + 1`).
        leg: usize,
        /// Its speed on the leg, m/s.
        v: f64,
        /// Its top speed, m/s.
        max_speed: f64,
    },
    /// No robot is at its top speed on a leg (the leg could be shorter).
    NoneAtTopSpeed {
        /// The leg (from knot `leg` to `leg + 1`).
        leg: usize,
        /// The largest fraction of its top speed any robot drives at.
        best: f64,
    },
    /// A robot's piece of a profile does not arrive where the next knot has it, or (with
    /// a limit) at the speed that leaves it, or a limited robot does not start at rest, or
    /// a robot does not end at rest.
    Discontinuous {
        /// The robot's index.
        robot: usize,
        /// The knot.
        knot: usize,
        /// What differs: `position`, `speed`, `start` or `end`.
        what: &'static str,
        /// By how much (m or m/s).
        by: f64,
    },
    /// A robot accelerates beyond its limit on a piece of a profile.
    TooSharp {
        /// The robot's index.
        robot: usize,
        /// The piece (from knot `piece` to `piece + 1`).
        piece: usize,
        /// Its acceleration, m/s².
        a: f64,
        /// The limit that applies, m/s².
        limit: f64,
    },
    /// On a piece of a profile no robot is at its top speed or at one of its acceleration
    /// limits (the piece could be shorter).
    NoneAtALimit {
        /// The piece (from knot `piece` to `piece + 1`).
        piece: usize,
    },
    /// Two robots come closer than the margin.
    Clearance {
        /// Their clearance, m.
        clearance: f64,
        /// The margin, m.
        margin: f64,
        /// The coordination state where it happens.
        state: Vec<f64>,
        /// The closest pair of robots there, if the fleet names one.
        pair: Option<(usize, usize)>,
    },
}

impl fmt::Display for VerifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VerifyError::Start { robot, s } => write!(f, "robot {robot} starts at s = {s}"),
            VerifyError::End { robot, s, length } => {
                write!(f, "robot {robot} ends at s = {s} of {length}")
            }
            VerifyError::Backwards { robot, leg, v } => {
                write!(f, "robot {robot} moves backwards on leg {leg}: v = {v}")
            }
            VerifyError::TooFast {
                robot,
                leg,
                v,
                max_speed,
            } => write!(
                f,
                "robot {robot} exceeds its top speed on leg {leg}: {v} > {max_speed}"
            ),
            VerifyError::NoneAtTopSpeed { leg, best } => {
                write!(f, "no robot at top speed on leg {leg} (best {best})")
            }
            VerifyError::Discontinuous {
                robot,
                knot,
                what,
                by,
            } => write!(f, "robot {robot}'s {what} differs by {by} at knot {knot}"),
            VerifyError::TooSharp {
                robot,
                piece,
                a,
                limit,
            } => write!(
                f,
                "robot {robot} accelerates at {a} m/s² on piece {piece}, beyond {limit}"
            ),
            VerifyError::NoneAtALimit { piece } => write!(
                f,
                "on piece {piece} no robot is at its top speed or at an acceleration limit"
            ),
            VerifyError::Clearance {
                clearance,
                margin,
                state,
                pair,
            } => write!(
                f,
                "clearance {clearance} < margin {margin} at {state:?} (pair {pair:?})"
            ),
        }
    }
}

impl std::error::Error for VerifyError {}

/// Every pair of exact footprints at state `x` keeps the margin.
fn keeps_margin(space: &Space, x: &[f64]) -> Result<(), VerifyError> {
    let c = space.fleet().closest(x);
    if c.clearance < space.margin - TOL {
        return Err(VerifyError::Clearance {
            clearance: c.clearance,
            margin: space.margin,
            state: x.to_vec(),
            pair: c.pair,
        });
    }
    Ok(())
}

/// Every robot starts at its path's start (`first`) and ends at its end (`last`).
fn ends(space: &Space, first: &[f64], last: &[f64]) -> Result<(), VerifyError> {
    for i in 0..space.dim() {
        if first[i].abs() > TOL {
            return Err(VerifyError::Start {
                robot: i,
                s: first[i],
            });
        }
        if (last[i] - space.lengths[i]).abs() > TOL {
            return Err(VerifyError::End {
                robot: i,
                s: last[i],
                length: space.lengths[i],
            });
        }
    }
    Ok(())
}

/// Re-checks a plan and returns the first violated property: it starts at the start state
/// and ends at the goal, no robot reverses or exceeds its top speed, some robot is at top
/// speed on every leg, and every pair keeps the margin (exact footprints, no inflation) at
/// points `step / 10` apart along every leg, ten times the planner's resolution.
pub fn verify(space: &Space, plan: &Plan) -> Result<(), VerifyError> {
    let m = space.dim();
    ends(space, plan.knot(0), plan.knot(plan.len() - 1))?;
    let fine = space.step / 10.0;
    let mut x = vec![0.0; m];
    for k in 0..plan.len() - 1 {
        let v = plan.leg_velocity(k);
        let mut top = 0.0f64;
        for i in 0..m {
            if v[i] < -TOL {
                return Err(VerifyError::Backwards {
                    robot: i,
                    leg: k,
                    v: v[i],
                });
            }
            let ratio = v[i].abs() / space.max_speeds[i];
            if ratio > 1.0 + 1e-9 {
                return Err(VerifyError::TooFast {
                    robot: i,
                    leg: k,
                    v: v[i],
                    max_speed: space.max_speeds[i],
                });
            }
            top = top.max(ratio);
        }
        if top < 1.0 - 1e-9 {
            return Err(VerifyError::NoneAtTopSpeed { leg: k, best: top });
        }
        let (a, b) = (plan.knot(k), plan.knot(k + 1));
        let n = space.pieces(a, b, fine);
        for j in 0..=n {
            let f = j as f64 / n as f64;
            for i in 0..m {
                x[i] = a[i] + (b[i] - a[i]) * f;
            }
            keeps_margin(space, &x)?;
        }
    }
    Ok(())
}

/// Tolerance of a profile's continuity, m and m/s.
const CONTINUITY: f64 = 1e-9;

/// Re-checks a profile (what the robots follow) against `limits` and returns the first
/// violated property: it starts at the start state and ends at the goal, at rest (a limited
/// robot also starts at rest); every piece arrives at the next knot's position and, for a
/// limited robot, at the speed that leaves it; no robot reverses or exceeds its top speed;
/// accelerations keep the limits (the acceleration limit speeding up, the deceleration
/// limit slowing down); on every piece some robot is at its top speed or accelerates or
/// brakes at its limit; and every pair keeps the margin (exact footprints) at points where
/// the fastest robot has moved `step / 10`, along the curve.
pub fn verify_profile(space: &Space, p: &Profile, limits: &Limits) -> Result<(), VerifyError> {
    check_profile(space, p, limits, true)
}

/// [`verify_profile`] without the margin: the motion alone (ends, continuity, speeds,
/// limits, some robot at a limit on every piece). For a caller that has sampled the
/// clearance along the profile itself (as [`crate::timing::ramp::min_clearance`] does, at
/// the same points).
pub fn verify_motion(space: &Space, p: &Profile, limits: &Limits) -> Result<(), VerifyError> {
    check_profile(space, p, limits, false)
}

fn check_profile(
    space: &Space,
    p: &Profile,
    limits: &Limits,
    margin: bool,
) -> Result<(), VerifyError> {
    let m = space.dim();
    let n = p.len();
    ends(space, p.knot(0), p.knot(n - 1))?;
    for i in 0..m {
        let limited = limits.accel[i].is_finite() || limits.decel[i].is_finite();
        let (v0, end) = (p.velocity(0)[i], p.velocity(n - 1)[i]);
        if limited && v0 != 0.0 {
            return Err(VerifyError::Discontinuous {
                robot: i,
                knot: 0,
                what: "start",
                by: v0,
            });
        }
        if end != 0.0 {
            return Err(VerifyError::Discontinuous {
                robot: i,
                knot: n - 1,
                what: "end",
                by: end,
            });
        }
    }
    let fine = space.step / 10.0;
    let mut x = vec![0.0; m];
    for k in 0..n - 1 {
        let dt = p.times[k + 1] - p.times[k];
        let mut at_limit = false;
        let mut fastest = 0.0f64;
        for i in 0..m {
            let (v0, a) = (p.velocity(k)[i], p.acceleration(k, i));
            let v1 = v0 + a * dt;
            let arrives = p.knot(k)[i] + v0 * dt + 0.5 * a * dt * dt;
            let off = arrives - p.knot(k + 1)[i];
            if off.abs() > CONTINUITY * space.lengths[i].max(1.0) {
                return Err(VerifyError::Discontinuous {
                    robot: i,
                    knot: k + 1,
                    what: "position",
                    by: off,
                });
            }
            let limited = limits.accel[i].is_finite() || limits.decel[i].is_finite();
            let jump = v1 - p.velocity(k + 1)[i];
            if limited && jump.abs() > 1e-6 {
                return Err(VerifyError::Discontinuous {
                    robot: i,
                    knot: k + 1,
                    what: "speed",
                    by: jump,
                });
            }
            for v in [v0, v1] {
                if v < -TOL {
                    return Err(VerifyError::Backwards {
                        robot: i,
                        leg: k,
                        v,
                    });
                }
                if v.abs() > space.max_speeds[i] * (1.0 + 1e-9) {
                    return Err(VerifyError::TooFast {
                        robot: i,
                        leg: k,
                        v,
                        max_speed: space.max_speeds[i],
                    });
                }
            }
            let limit = limits.of(i, v0, v1);
            if a.abs() > limit * (1.0 + 1e-9) + TOL {
                return Err(VerifyError::TooSharp {
                    robot: i,
                    piece: k,
                    a,
                    limit,
                });
            }
            let top = a == 0.0 && v0.abs() >= space.max_speeds[i] * (1.0 - 1e-9);
            at_limit |= top || (a != 0.0 && a.abs() >= limit * (1.0 - 1e-6));
            fastest = fastest.max(v0.abs()).max(v1.abs());
        }
        if !at_limit {
            return Err(VerifyError::NoneAtALimit { piece: k });
        }
        if !margin {
            continue;
        }
        let pieces = ((fastest * dt) / fine).ceil().max(1.0) as usize;
        for j in 0..=pieces {
            p.state_at(p.times[k] + dt * j as f64 / pieces as f64, &mut x);
            if j == pieces {
                x.copy_from_slice(p.knot(k + 1));
            }
            keeps_margin(space, &x)?;
        }
    }
    Ok(())
}
