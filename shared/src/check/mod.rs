//! The schedule checker: what `paracord publish` and `paracord-exec` run on a decoded
//! [`Schedule`] before anything moves, with the same geometry the planner used.
//!
//! [`check`] returns the first violated property as a [`CheckError`] naming the robots,
//! the knot and the time:
//!
//! - **robots and paths**: 2 to [`MAX_ROBOTS`](crate::MAX_ROBOTS) robots, as many names, top speeds, paths and
//!   footprints; names non-empty, without control characters and unique; top speed, path
//!   length, start point, every segment and every footprint vertex within the ranges of
//!   [`crate::limits`];
//! - **parameters**: `dt`, `step`, `eta`, `d_star`, `u_max` and `margin` within their ranges;
//! - **knots**: 2 to [`MAX_KNOTS`](crate::wire::MAX_KNOTS); times finite, the first 0, strictly increasing, the
//!   makespan within [`limits::MAKESPAN`](crate::limits::MAKESPAN); positions finite and on the path, every robot
//!   starting at 0 (in a revision, `revision > 0`: where it is at the handover) and ending
//!   at the end of its path;
//! - **pieces**: between two knots each robot moves at constant acceleration,
//!   `s + v dt + a dt² / 2`, which must arrive at the next knot's position; its speed is at
//!   most its top speed at both ends (backwards motion is allowed: plans of
//!   `allow_reverse = true` scenarios have it); a robot with acceleration limits keeps
//!   them (its acceleration limit speeding up, its deceleration limit slowing down), starts
//!   from rest (a revision: as it moves at the handover) and its speed never jumps at a
//!   knot; every robot is at rest at the end;
//! - **collisions**: along the continuous schedule every pair of footprints keeps at
//!   least `margin` and never overlaps.
//!
//! The collision walk looks at points no further apart than `step / 10` of the fastest
//! robot's motion, as the planner's own verification does (ten times finer than the
//! planner's check points), and takes longer strides only where the clearance proves them
//! safe: a footprint point at distance `R` from the path point of a robot whose path
//! curvature is at most `K` moves at most `(1 + R K)` metres per metre of path, so a state
//! with clearance `c > margin` keeps the margin for every state whose motions `δ_i` satisfy
//! `(1 + R_i K_i) δ_i + (1 + R_j K_j) δ_j <= c - margin` for every pair. The work is
//! bounded: at most [`MAX_STATES`] states and [`MAX_CHECKS`] exact pair clearances, and a
//! schedule that would need more is refused ([`CheckError::TooMuchWork`]).
//!
//! The planner keeps the margin along the whole continuous schedule (its check points keep
//! `margin` plus an inflation that covers the motion between them), so every plan it
//! writes passes. What the checker cannot see: a margin lowered below the clearance the plan
//! actually keeps (the plan is still collision-free with the lower margin; only the range
//! of [`limits::MARGIN`](crate::limits::MARGIN) bounds it), slower timing (safe, only later), and the safety
//! potential between knots (the planner bounds it at its check points only; the executor
//! monitors it at run time).
//!
//! The parameters and the robots are checked in `robots`, the knots and the speeds in
//! `knots`, the collision walk in `collisions`; the errors and their messages are in
//! `error`.

mod collisions;
mod error;
mod knots;
mod robots;
#[cfg(test)]
mod tests;

pub use error::{CheckError, TimeProblem};
pub use knots::limit_of;

use crate::wire::{Schedule, MAX_NAME};

/// Largest number of exact pair clearances of the collision walk (pairs whose bounding
/// circles do not settle them). The 100-robot plans measured pass well within it (their
/// whole check takes 0.6 to 1.2 s); a walk that needs more is refused. With
/// [`MAX_STATES`] the budget bounds the time of any check, but loosely: an exact clearance
/// of two 32-gons costs some microseconds, so a crafted schedule just under both limits
/// could take minutes (a budget in units of vertex work would be tighter).
pub const MAX_CHECKS: usize = 20_000_000;
/// Largest number of states the collision walk visits (each costs a bounding-circle test
/// per pair of robots). Plans of 100 robots need some ten thousand.
pub const MAX_STATES: usize = 200_000;
/// Tolerance on positions at the start and the end of the paths, m (the decoded paths are
/// rebuilt from their segments and may differ from the planner's in the last bits).
pub const POSITION_TOLERANCE: f64 = 1e-6;
/// Tolerance on a position beyond the ends of its path, m (the decoder's).
pub const PATH_END_TOLERANCE: f64 = 1e-9;
/// Relative tolerance of the speed check (the knot times are sums of leg durations and
/// lose their last bits).
pub const SPEED_TOLERANCE: f64 = 1e-6;
/// Absolute tolerance of the speed check: a leg may move this much more than its top
/// speed allows, m.
pub const SPEED_SLACK: f64 = 1e-9;
/// Tolerance on a limited robot's speed jump at a knot, m/s (the planner's ramps are
/// continuous to the last bits).
pub const VELOCITY_TOLERANCE: f64 = 1e-6;
/// Tolerance of the clearance check, m.
pub const CLEARANCE_TOLERANCE: f64 = 1e-6;

/// A robot name, as a schedule holds it.
pub type Name = heapless::String<MAX_NAME>;

/// What a successful check found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checked {
    /// Coordination states the collision walk checked.
    pub checks: usize,
    /// The smallest clearance at those states, m (the strides between them are proven to
    /// keep the margin or are at most `step / 10` long).
    pub min_clearance: f64,
}

/// Checks a decoded schedule (see the module docs).
pub fn check(s: &Schedule) -> Result<Checked, CheckError> {
    robots::check_parameters(s)?;
    robots::check_robots(s)?;
    knots::check_knots(s)?;
    collisions::check_collisions(s)
}
