//! A differential-drive (unicycle) base in the plane: true pose (x, y, θ), forward speed v
//! and angular rate ω, driven by the follower's demand through a first-order lag and
//! limits on speed, acceleration, turn rate and turn acceleration, with an optional
//! sideways drift. It stops at the end of its path.

use paracord_shared::geometry::{vec2, Pose, Vec2};
use paracord_shared::path::Path;
use paracord_shared::projection::Projection;

use crate::follower::{self, GATE_SPEED};

/// Arc length searched around the previous projection of the true pose beyond the distance
/// driven since, m.
pub const TRACK_WINDOW: f64 = 0.5;

/// The base's limits for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Top forward speed, m/s (both directions).
    pub max_speed: f64,
    /// Largest change of forward speed while it grows, m/s².
    pub accel: f64,
    /// Largest change of forward speed while it falls, m/s².
    pub decel: f64,
    /// Top angular rate, rad/s.
    pub max_turn_rate: f64,
    /// Largest change of angular rate, rad/s².
    pub turn_accel: f64,
    /// Time constant of the first-order lag of v and ω, s.
    pub lag: f64,
}

/// What pushes the base or shifts what it aims at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Disturbance {
    /// Sideways velocity to the left of the path while the wheels turn, m/s (faded out
    /// below the follower's gate speed: a base at rest does not slide).
    pub drift: f64,
    /// Lateral offset the follower aims at, m (left positive).
    pub offset: f64,
    /// Achieved fraction of the demanded speed (wheel slip below 1, overspeed above).
    pub speed_factor: f64,
    /// Wheels blocked: v = ω = 0.
    pub blocked: bool,
}

/// A differential-drive base on its own: its pose and speeds, driven towards commanded
/// speeds through the lag and limits of [`Limits`]. [`Unicycle`] adds the path it follows;
/// the simulated ROS 2 robot drives one directly from `cmd_vel`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Base {
    /// Position, m.
    pub position: Vec2,
    /// Heading, rad.
    pub theta: f64,
    /// Forward speed, m/s.
    pub v: f64,
    /// Angular rate, rad/s.
    pub omega: f64,
}

impl Base {
    /// A base at rest at `pose`.
    pub fn at_rest(pose: Pose) -> Base {
        Base {
            position: pose.position,
            theta: pose.heading,
            v: 0.0,
            omega: 0.0,
        }
    }

    /// The pose.
    pub fn pose(&self) -> Pose {
        Pose::new(self.position, self.theta)
    }

    /// Moves the speeds over `dt` s towards `v_target` and `w_target` (within the limits
    /// already) through the first-order lag, the acceleration and braking limits and the
    /// turn limits.
    pub fn actuate(&mut self, v_target: f64, w_target: f64, dt: f64, lim: &Limits) {
        let lag = 1.0 - (-dt / lim.lag.max(1e-6)).exp();
        let dv = limited_change(self.v, (v_target - self.v) * lag, lim.accel, lim.decel, dt);
        let dw = ((w_target - self.omega) * lag).clamp(-lim.turn_accel * dt, lim.turn_accel * dt);
        self.v += dv;
        self.omega = (self.omega + dw).clamp(-lim.max_turn_rate, lim.max_turn_rate);
    }

    /// Where the base is after `dt` s at its speeds (the midpoint rule on the heading:
    /// exact for straight motion, second order on arcs), and its heading then.
    pub fn advance(&self, dt: f64) -> (Vec2, f64) {
        let mid = self.theta + 0.5 * self.omega * dt;
        let p = self.position + vec2(mid.cos(), mid.sin()) * (self.v * dt);
        (
            p,
            paracord_shared::geometry::wrap_angle(self.theta + self.omega * dt),
        )
    }
}

/// The base's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unicycle {
    base: Base,
    at: Projection,
}

impl Unicycle {
    /// A base at rest at the start of `path`, `lateral` m to its left and turned by
    /// `heading` rad from it.
    pub fn at_start(path: &Path, lateral: f64, heading: f64) -> Unicycle {
        let pose = path.offset_pose(0.0, lateral, heading);
        Unicycle {
            base: Base::at_rest(pose),
            at: path.project(&pose, Some((0.0, TRACK_WINDOW))),
        }
    }

    /// The same base on `path` instead, its pose kept, seen near `s` of the new path.
    pub fn onto(&mut self, path: &Path, s: f64) {
        self.at = path.project(&self.pose(), Some((s, TRACK_WINDOW)));
    }

    /// A base at rest `s` along `path`, `lateral` m to its left and turned by `heading` rad
    /// from it.
    pub fn at(path: &Path, s: f64, lateral: f64, heading: f64) -> Unicycle {
        let pose = path.offset_pose(s, lateral, heading);
        Unicycle {
            base: Base::at_rest(pose),
            at: path.project(&pose, Some((s, TRACK_WINDOW))),
        }
    }

    /// The true pose.
    pub fn pose(&self) -> Pose {
        self.base.pose()
    }

    /// Forward speed, m/s.
    pub fn v(&self) -> f64 {
        self.base.v
    }

    /// Angular rate, rad/s.
    pub fn omega(&self) -> f64 {
        self.base.omega
    }

    /// The true pose seen from the path (tracked near the previous projection).
    pub fn projection(&self) -> Projection {
        self.at
    }

    /// Advances by `dt` s towards commanded speed `v_path` along the path.
    pub fn step(&mut self, path: &Path, v_path: f64, dt: f64, lim: &Limits, d: &Disturbance) {
        if dt <= 0.0 {
            return;
        }
        // Turning on the spot, the wheels' limits bound the turn: the path speed there is
        // the turn's arc length per second.
        let pivot;
        let lim = if path.pivots_at(self.at.s) {
            let k = path.curvature(self.at.s).abs();
            pivot = Limits {
                max_turn_rate: lim.max_turn_rate.min(lim.max_speed * k),
                turn_accel: lim.turn_accel.min(lim.accel.max(lim.decel) * k),
                ..*lim
            };
            &pivot
        } else {
            lim
        };
        let b = &mut self.base;
        let demand = follower::follow(path, &self.at, b.v, v_path, d.offset);
        let v_target = demand.v.clamp(-lim.max_speed, lim.max_speed) * d.speed_factor;
        let w_target = demand.omega.clamp(-lim.max_turn_rate, lim.max_turn_rate);
        if d.blocked {
            b.v = 0.0;
            b.omega = 0.0;
        } else {
            b.actuate(v_target, w_target, dt, lim);
        }
        let (mut p, theta) = b.advance(dt);
        if d.drift != 0.0 && !d.blocked {
            let t = path.pose(self.at.s).tangent;
            let fade = (b.v.abs() / GATE_SPEED).min(1.0);
            p += vec2(-t.y, t.x) * (d.drift * fade * dt);
        }
        b.theta = theta;
        // The ends of the path: a base that crosses the line through an end, square to
        // the path, stops on it (the goal is reached; it never drives off its path).
        let (end, start) = (path.pose(path.length()), path.pose(0.0));
        let past_end = (p - end.position).dot(&end.tangent);
        let before_start = (p - start.position).dot(&start.tangent);
        let near = TRACK_WINDOW + b.v.abs() * dt;
        if past_end >= 0.0 && b.v > 0.0 && self.at.s >= path.length() - near {
            p -= end.tangent * past_end;
            b.v = 0.0;
            b.omega = 0.0;
        } else if before_start <= 0.0 && b.v < 0.0 && self.at.s <= near {
            p -= start.tangent * before_start;
            b.v = 0.0;
            b.omega = 0.0;
        }
        let moved = (p - b.position).norm();
        b.position = p;
        self.at = path.project(&self.pose(), Some((self.at.s, moved + TRACK_WINDOW)));
    }
}

/// The change `dv` of a speed `v` over `dt` within the limits: at most `accel * dt` while
/// the speed grows in magnitude, `decel * dt` while it falls (through zero: falling to
/// zero, then growing the other way).
pub fn limited_change(v: f64, dv: f64, accel: f64, decel: f64, dt: f64) -> f64 {
    let falls = v * dv < 0.0;
    if !falls {
        return dv.clamp(-accel * dt, accel * dt);
    }
    // Braking first, at the deceleration limit, down to zero at most.
    let brake = dv.abs().min(v.abs()).min(decel * dt);
    if brake < v.abs() || dv.abs() <= v.abs() {
        return dv.signum() * brake;
    }
    // Through zero: what is left of the step speeds up the other way.
    let left = dt - brake / decel;
    dv.signum() * (brake + (dv.abs() - brake).min(accel * left.max(0.0)))
}
