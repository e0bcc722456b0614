//! The simulated ROS 2 robot's base: the differential-drive model of paracord's simulated
//! robot ([`paracord_executor::sim::unicycle::Base`]: first-order lag, acceleration and
//! braking limits, turn-rate limits) driven directly by the Twist it receives, with the
//! `cmd_vel` timeout every ROS 2 base driver has: a command older than the timeout is
//! replaced by zero, and the base brakes to rest at its braking limit.

use paracord_executor::sim::unicycle::{Base, Limits};
use paracord_shared::geometry::{vec2, Pose};

/// Default `cmd_vel` timeout, s (`diff_drive_controller`'s `cmd_vel_timeout` default).
pub const DEFAULT_CMD_TIMEOUT: f64 = 0.5;

/// A base that follows `cmd_vel`.
#[derive(Clone, Debug)]
pub struct CmdBase {
    base: Base,
    limits: Limits,
    cmd_timeout_ns: u64,
    command: Option<(f64, f64, u64)>,
    driven: f64,
    timeouts: u64,
    timed_out: bool,
}

impl CmdBase {
    /// A base at rest at (`x`, `y`, `yaw`) of its odometry frame, with `limits` and a
    /// command timeout of `cmd_timeout` s.
    pub fn new(x: f64, y: f64, yaw: f64, limits: Limits, cmd_timeout: f64) -> CmdBase {
        CmdBase {
            base: Base::at_rest(Pose::new(vec2(x, y), yaw)),
            limits,
            cmd_timeout_ns: (cmd_timeout * 1e9) as u64,
            command: None,
            driven: 0.0,
            timeouts: 0,
            timed_out: true,
        }
    }

    /// A command (forward speed `v`, turn rate `omega`) received at `now_ns`; beyond the
    /// base's limits it is clipped to them (as a base driver does).
    pub fn command(&mut self, v: f64, omega: f64, now_ns: u64) {
        let v = v.clamp(-self.limits.max_speed, self.limits.max_speed);
        let w = omega.clamp(-self.limits.max_turn_rate, self.limits.max_turn_rate);
        self.command = Some((v, w, now_ns));
    }

    /// True when no command arrived within the timeout before `now_ns`.
    pub fn timed_out(&self, now_ns: u64) -> bool {
        self.command
            .is_none_or(|(_, _, t)| now_ns.saturating_sub(t) > self.cmd_timeout_ns)
    }

    /// Advances `dt` s to `now_ns`.
    pub fn step(&mut self, now_ns: u64, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let timed_out = self.timed_out(now_ns);
        if timed_out && !self.timed_out && self.command.is_some() {
            self.timeouts += 1;
        }
        self.timed_out = timed_out;
        let (v, w) = match self.command {
            Some((v, w, _)) if !timed_out => (v, w),
            _ => (0.0, 0.0),
        };
        let before = self.base.position;
        self.base.actuate(v, w, dt, &self.limits);
        let (p, theta) = self.base.advance(dt);
        self.base.position = p;
        self.base.theta = theta;
        self.driven += (p - before).norm();
    }

    /// The newest command (forward speed, turn rate, when it arrived), clipped to the
    /// limits.
    pub fn last_command(&self) -> Option<(f64, f64, u64)> {
        self.command
    }

    /// The base's true pose and speeds.
    pub fn base(&self) -> &Base {
        &self.base
    }

    /// Path length driven, m.
    pub fn driven(&self) -> f64 {
        self.driven
    }

    /// How often the command timed out while the base had been commanded.
    pub fn timeouts(&self) -> u64 {
        self.timeouts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            max_speed: 1.0,
            accel: 0.5,
            decel: 1.0,
            max_turn_rate: 2.0,
            turn_accel: 8.0,
            lag: 0.05,
        }
    }

    #[test]
    fn a_steady_command_is_reached_and_driven_straight() {
        let mut b = CmdBase::new(0.0, 0.0, 0.0, limits(), 0.5);
        let dt = 0.002;
        for k in 0..2000u64 {
            let now = k * 2_000_000;
            b.command(0.5, 0.0, now);
            b.step(now, dt);
        }
        assert!((b.base().v - 0.5).abs() < 1e-6, "v = {}", b.base().v);
        assert!(b.base().position.y.abs() < 1e-12);
        assert!(b.base().position.x > 1.5);
    }

    #[test]
    fn without_commands_the_base_stops_after_its_timeout_within_its_braking_distance() {
        let mut b = CmdBase::new(0.0, 0.0, 0.0, limits(), 0.5);
        let dt = 0.002;
        let mut now = 0;
        for _ in 0..3000 {
            now += 2_000_000;
            b.command(1.0, 0.0, now);
            b.step(now, dt);
        }
        let last = now;
        let x_at_last = b.base().position.x;
        // Commands stop: it drives on for the timeout, then brakes at 1 m/s² (the lag's
        // last few time constants to a crawl).
        while b.base().v > 0.01 && now < last + 5_000_000_000 {
            now += 2_000_000;
            b.step(now, dt);
        }
        let stopped_after = (now - last) as f64 * 1e-9;
        assert!(
            stopped_after <= 0.5 + 1.0 / 1.0 + 3.0 * 0.05,
            "stopped after {stopped_after} s"
        );
        assert!(
            stopped_after >= 0.5 + 0.9,
            "stopped after {stopped_after} s"
        );
        let travelled = b.base().position.x - x_at_last;
        assert!(travelled <= 0.5 * 1.0 + 0.5 * 1.0 + 0.01, "{travelled} m");
        assert_eq!(b.timeouts(), 1);
    }
}
