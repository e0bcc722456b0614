//! The records of an encoded schedule, each postcard-encoded in turn: the header, one
//! robot (name, limits, path and footprint) per robot, one knot (time, positions,
//! velocities, accelerations) per knot.

use serde::{Deserialize, Serialize};

use super::MAX_NAME;
use crate::{MAX_FOOTPRINT_VERTICES, MAX_ROBOTS, MAX_SEGMENTS};

/// The header of an encoded schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireHeader {
    /// [`MAGIC`](super::MAGIC).
    pub magic: [u8; 4],
    /// [`VERSION`](super::VERSION).
    pub version: u16,
    /// Number of robots that follow.
    pub robots: u16,
    /// Number of knots that follow the robots.
    pub knots: u32,
    /// Trajectory period of the plan, s.
    pub dt: f64,
    /// Safety potential eta.
    pub eta: f64,
    /// Safety potential d*, m.
    pub d_star: f64,
    /// Potential limit U_max.
    pub u_max: f64,
    /// Clearance margin, m.
    pub margin: f64,
    /// Planner step, m.
    pub step: f64,
    /// 0 for a plan that starts with every robot at the start of its path at rest; `k > 0`
    /// for the `k`-th revision of a running fleet's schedule, which starts where the
    /// robots are at its handover (moving or not).
    pub revision: u32,
}

/// One segment of a robot's path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WireSegment {
    /// A straight line of this length, m.
    Line(f64),
    /// An arc: radius (m) and signed turn (rad, positive left).
    Arc(f64, f64),
    /// A turn on the spot: the radius giving its length (m) and the signed turn (rad,
    /// positive left).
    Pivot(f64, f64),
}

/// One robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireRobot {
    /// Name.
    pub name: heapless::String<MAX_NAME>,
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Acceleration limit when speeding up, m/s² (`f64::INFINITY`: none, the plan may
    /// jump).
    pub max_accel: f64,
    /// Acceleration limit when slowing down, m/s² (`f64::INFINITY`: none).
    pub max_decel: f64,
    /// Start of the path, m.
    pub start: [f64; 2],
    /// Heading at the start, rad.
    pub heading: f64,
    /// The path's segments.
    pub segments: heapless::Vec<WireSegment, MAX_SEGMENTS>,
    /// The footprint polygon, body frame, counter-clockwise.
    pub footprint: heapless::Vec<[f64; 2], MAX_FOOTPRINT_VERTICES>,
}

/// One knot of the schedule: where each robot is at time `t`, and its velocity and
/// (constant) acceleration on the piece of the schedule that leaves the knot, so that
/// `s + v dt + a dt² / 2` is its position `dt` later, up to the next knot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireKnot {
    /// Time, s.
    pub t: f64,
    /// Position of each robot along its path, m.
    pub s: heapless::Vec<f64, MAX_ROBOTS>,
    /// Velocity of each robot leaving the knot, m/s.
    pub v: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration of each robot until the next knot, m/s² (0 at the last).
    pub a: heapless::Vec<f64, MAX_ROBOTS>,
}

/// Fills the velocities of `knots` as a schedule that jumps: each piece at the constant
/// velocity that takes it from its knot to the next (`a = 0`), at rest after the last.
pub fn jump_velocities(knots: &mut [WireKnot]) {
    for k in 0..knots.len() {
        let m = knots[k].s.len();
        knots[k].v.clear();
        knots[k].a.clear();
        for i in 0..m {
            let v = match knots.get(k + 1) {
                Some(next) if next.t > knots[k].t => {
                    (next.s[i] - knots[k].s[i]) / (next.t - knots[k].t)
                }
                _ => 0.0,
            };
            // Both capacities are MAX_ROBOTS.
            let _ = knots[k].v.push(v);
            let _ = knots[k].a.push(0.0);
        }
    }
}
