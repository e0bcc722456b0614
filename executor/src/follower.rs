//! The path follower a differential-drive driver steers with (the simulated unicycle, the
//! ROS 2 bridge): the Stanley law with curvature feedforward, turned from a
//! steering angle into an angular rate for a differential-drive base.
//!
//! Given the robot's projection onto its path (arc length s, signed lateral error e, left
//! positive, and heading error θe) and its forward speed v, the follower asks for
//!
//! ```text
//! ω = v κ(s + v T) + g(v) K_h wrap(θd − θe),   θd = −sign(v) atan(K_e (e − e₀) / (V_s + |v|))
//! ```
//!
//! where κ is the path's curvature previewed `T` ahead, e₀ the lateral offset the robot
//! aims at (0 unless a drift fault shifts it), and g(v) = min(1, |v| / V_g) fades the
//! correction out at a crawl, so that a held robot stands still instead of turning on the
//! spot (its footprint must stay where the plan has it). Linearised on a straight line,
//! ė = v θe and θ̇e = −K_h (θe + K_e e / (V_s + v)): a second-order system with
//! ω_n² = K_h K_e v / (V_s + v), damped 0.9 to 0.6 between 0.1 and 2 m/s with the gains
//! below.
//!
//! Why Stanley and not pure pursuit: pure pursuit steers at a point a lookahead L ahead
//! and cuts every arc of radius R by about L² / 2R; at the fleets' speeds (up to 2 m/s,
//! hence L of 0.5 to 1 m) and 1.5 to 2 m corner radii that is 6 to 25 cm, more than the
//! planner's margins. The Stanley law has no lookahead, and with the curvature feedforward
//! an arc driven at constant speed has no steady-state error; what is left is the
//! transient at the start and end of an arc, set by the turn-rate limits.
//!
//! The commanded speed is along the path; the body speed that gives it is
//! v_path (1 − κ e) / cos θe (bounded to [0.5, 1.5] times v_path for large errors).
//!
//! On a turn on the spot (a pivot segment) the base stands and turns: forward speed 0,
//! ω = v_path κ (the path speed there is the turn's arc length per second); the robot's
//! heading is its position along the turn, so there is no error to correct.

use paracord_shared::geometry::wrap_angle;
use paracord_shared::path::Path;
use paracord_shared::projection::Projection;

/// Heading gain K_h, 1/s.
pub const HEADING_GAIN: f64 = 3.0;
/// Lateral gain K_e, 1/s.
pub const LATERAL_GAIN: f64 = 2.0;
/// Softening speed V_s of the lateral term, m/s (keeps it finite at low speed).
pub const SOFT_SPEED: f64 = 0.1;
/// Below this speed the correction fades out (no turning on the spot), m/s.
pub const GATE_SPEED: f64 = 0.05;
/// Curvature preview T, s: the feedforward uses the curvature this far ahead at the
/// current speed, so that the turn starts as the arc begins rather than after.
pub const PREVIEW: f64 = 0.15;

/// What the follower asks of the base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Demand {
    /// Forward body speed, m/s.
    pub v: f64,
    /// Angular rate, rad/s (positive turns left).
    pub omega: f64,
}

/// The demand for a robot at `at` moving at `v` (m/s, forward positive) when the commanded
/// speed along the path is `v_path` and the robot aims at lateral offset `offset` (m).
pub fn follow(path: &Path, at: &Projection, v: f64, v_path: f64, offset: f64) -> Demand {
    if path.pivots_at(at.s) {
        return Demand {
            v: 0.0,
            omega: v_path * path.curvature(at.s),
        };
    }
    let ahead = (at.s + v * PREVIEW).clamp(0.0, path.length());
    // (A turn on the spot ahead is no curvature to drive: the base stops there first.)
    let kappa = if path.pivots_at(ahead) {
        path.curvature(at.s)
    } else {
        path.curvature(ahead)
    };
    let e = at.lateral - offset;
    let geometry = ((1.0 - path.curvature(at.s) * at.lateral) / at.heading_error.cos().max(0.5))
        .clamp(0.5, 1.5);
    let sign = if v < 0.0 || (v == 0.0 && v_path < 0.0) {
        -1.0
    } else {
        1.0
    };
    let desired = -sign * (LATERAL_GAIN * e / (SOFT_SPEED + v.abs())).atan();
    let gate = (v.abs() / GATE_SPEED).min(1.0);
    Demand {
        v: v_path * geometry,
        omega: v * kappa + gate * HEADING_GAIN * wrap_angle(desired - at.heading_error),
    }
}
