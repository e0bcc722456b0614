//! The bridge's work for one robot, each cycle: the newest setpoint from the executor, the
//! newest pose from the robot (mapped from its odometry frame into the world frame), the
//! report back to the executor, and the Twist that follows the robot's path at the
//! commanded speed from where the robot is.
//!
//! Fail closed, at every link:
//! - a pose older than `pose_timeout` is not reported again: the executor's feedback goes
//!   stale and it holds that robot (alone with passing orders, the fleet with one plan
//!   clock); the robot is commanded zero meanwhile (there is no pose to steer by);
//! - setpoints older than `setpoint_timeout` (the executor stopped, or its link did) make
//!   the command zero, published at the command rate for as long as the bridge runs;
//! - the bridge itself gone: the robot's own `cmd_vel` timeout must stop it
//!   (docs/ros2.md, "Fail closed, link by link").

use paracord_executor::driver::{Driver, PoseSigma};
use paracord_executor::follower;
use paracord_shared::geometry::{vec2, Pose};
use paracord_shared::msg::Mode;
use paracord_shared::path::Path;
use paracord_shared::projection::Projection;

use crate::config::RobotTopics;
use crate::msgs::PlanarPose;

/// A pose the bridge holds: in the world frame, with when it was measured on this
/// machine's monotonic clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// World x, m.
    pub x: f64,
    /// World y, m.
    pub y: f64,
    /// World heading, rad.
    pub yaw: f64,
    /// Forward speed, m/s (the message's, or estimated from successive poses).
    pub v: f64,
    /// When it was measured, ns on the monotonic clock.
    pub measured_ns: u64,
    /// When it arrived, ns on the monotonic clock.
    pub arrived_ns: u64,
    /// Its noise, from the message's covariance.
    pub sigma: PoseSigma,
}

/// The measurement time of a message stamped `stamp_ns` (ROS clock) that arrived at
/// `arrived_ns` (monotonic), when the ROS clock now reads `ros_now_ns` and the monotonic
/// clock `mono_now_ns`: the stamp moved onto the monotonic clock when it lies within the
/// second before the arrival (the robot's clock agrees with this machine's), else the
/// arrival (a robot whose clock is off is not trusted for the age of its data).
pub fn measured_at(stamp_ns: u64, arrived_ns: u64, ros_now_ns: u64, mono_now_ns: u64) -> u64 {
    let Some(stamp_mono) = (stamp_ns as i128 - ros_now_ns as i128 + mono_now_ns as i128)
        .try_into()
        .ok()
    else {
        return arrived_ns;
    };
    let stamp_mono: u64 = stamp_mono;
    if stamp_mono <= arrived_ns && arrived_ns - stamp_mono <= 1_000_000_000 {
        stamp_mono
    } else {
        arrived_ns
    }
}

/// The Twist (forward speed, turn rate) that follows `path` at speed `v_path` along it
/// from `at` (the measured pose's projection) for a robot moving at `v`, within the
/// robot's top speed `max_speed`: the simulated robot's own path follower (the Stanley
/// law with curvature feedforward, [`follower`]).
pub fn twist_along(
    path: &Path,
    at: &Projection,
    v: f64,
    v_path: f64,
    max_speed: f64,
) -> (f64, f64) {
    if !(at.s.is_finite() && at.lateral.is_finite() && at.heading_error.is_finite()) {
        return (0.0, 0.0);
    }
    let d = follower::follow(path, at, v, v_path, 0.0);
    let v_cmd = d.v.clamp(-max_speed, max_speed);
    if v_cmd.is_finite() && d.omega.is_finite() {
        (v_cmd, d.omega)
    } else {
        (0.0, 0.0)
    }
}

/// Time from top speed to rest the bridge assumes of a robot whose schedule has no braking
/// limit, s (paracord's simulated robot's default).
pub const DEFAULT_STOP_TIME: f64 = 0.5;

/// How long a robot takes to start braking when commanded, s: its speed loop's lag and a
/// pose period (the end-of-path cap brakes this much early).
pub const END_RESPONSE: f64 = 0.1;
/// The share of its braking limit a robot is counted on to reach at the end of its path
/// (a speed loop with lag lags a braking ramp and overshoots a stop planned at the limit).
pub const END_BRAKING: f64 = 0.8;

/// The braking the bridge counts on for `driver`'s robot, m/s²: its schedule's limit, or
/// top speed in [`DEFAULT_STOP_TIME`].
fn braking(driver: &Driver) -> f64 {
    let (_, decel) = driver.accel_limits();
    if decel.is_finite() && decel > 0.0 {
        decel
    } else {
        driver.max_speed() / DEFAULT_STOP_TIME
    }
}

/// The fastest a robot `left` m before the end of its path may go forward and still stop
/// on the end braking at `decel` m/s²: a ROS 2 base does not know where its path ends, and
/// one that lags its plan is commanded a little faster to catch up, so without this it
/// would coast past its goal.
pub fn stop_by_the_end(left: f64, decel: f64) -> f64 {
    (2.0 * decel * left.max(0.0)).sqrt()
}

/// What the bridge knows of one robot between cycles.
pub struct RobotState {
    /// The robot's name.
    pub name: String,
    /// Its ROS 2 side.
    pub topics: RobotTopics,
    /// The newest pose.
    pub seen: Option<Seen>,
    /// Sequence number of the newest setpoint a command was published for.
    pub commanded_seq: u64,
    /// When the last command was published, ns.
    pub commanded_ns: Option<u64>,
    /// When the last report went to the executor, ns.
    pub reported_ns: Option<u64>,
    /// Since when the pose has been stale (for the log), ns.
    pub stale_since: Option<u64>,
    /// Since when the executor has told this robot to stop (the run is over), ns.
    pub stop_since: Option<u64>,
    /// Pose messages refused (not finite).
    pub refused: u64,
    /// Poses received.
    pub poses: u64,
    /// Commands published.
    pub commands: u64,
}

impl RobotState {
    /// A robot not seen yet.
    pub fn new(name: &str, topics: RobotTopics) -> RobotState {
        RobotState {
            name: name.to_string(),
            topics,
            seen: None,
            commanded_seq: 0,
            commanded_ns: None,
            reported_ns: None,
            stale_since: None,
            stop_since: None,
            refused: 0,
            poses: 0,
            commands: 0,
        }
    }

    /// Takes a pose `p` (in the robot's odometry frame) measured at `measured_ns` and
    /// arrived at `arrived_ns`; the speed, when the message has none, is estimated from
    /// the previous pose.
    pub fn take_pose(&mut self, p: &PlanarPose, measured_ns: u64, arrived_ns: u64) {
        let (x, y, yaw) = self.topics.odom_to_world.to_world(p.x, p.y, p.yaw);
        let v = p.v.unwrap_or_else(|| match self.seen {
            Some(old) if measured_ns > old.measured_ns => {
                let dt = (measured_ns - old.measured_ns) as f64 * 1e-9;
                let (dx, dy) = (x - old.x, y - old.y);
                let forward = dx * yaw.cos() + dy * yaw.sin();
                forward / dt
            }
            _ => 0.0,
        });
        self.poses += 1;
        self.seen = Some(Seen {
            x,
            y,
            yaw,
            v: if v.is_finite() { v } else { 0.0 },
            measured_ns,
            arrived_ns,
            sigma: p.sigma,
        });
    }

    /// The newest pose, when it arrived within `timeout_ns` of `now_ns`.
    pub fn fresh(&self, now_ns: u64, timeout_ns: u64) -> Option<Seen> {
        self.seen
            .filter(|s| now_ns.saturating_sub(s.arrived_ns) <= timeout_ns)
    }

    /// One cycle at `now_ns` for this robot through `driver`: reports the fresh pose to
    /// the executor when `report_due`, and returns the command to publish now (`None`:
    /// nothing due) as (forward speed, turn rate, the setpoint's send time or `now_ns`).
    pub fn cycle(
        &mut self,
        driver: &mut Driver,
        now_ns: u64,
        pose_timeout_ns: u64,
        period_ns: u64,
        new_pose: bool,
    ) -> Option<(f64, f64, u64)> {
        let new_setpoint = driver.poll(now_ns);
        let fresh = self.fresh(now_ns, pose_timeout_ns);
        match fresh {
            Some(s) => {
                self.stale_since = None;
                let due = new_pose
                    || self
                        .reported_ns
                        .is_none_or(|t| now_ns.saturating_sub(t) >= period_ns);
                if due {
                    let pose = Pose::new(vec2(s.x, s.y), s.yaw);
                    // What the message does not state, the robot's table may.
                    let stated = PoseSigma {
                        position: Some(s.sigma.position)
                            .filter(|&p| p > 0.0)
                            .or(self.topics.pose_sigma)
                            .unwrap_or(0.0),
                        heading: Some(s.sigma.heading)
                            .filter(|&h| h > 0.0)
                            .or(self.topics.heading_sigma)
                            .unwrap_or(0.0),
                    };
                    let sigma = Some(stated).filter(|g| *g != PoseSigma::default());
                    driver.report_pose_with_sigma(s.measured_ns, &pose, s.v, sigma, false);
                    self.reported_ns = Some(now_ns);
                }
            }
            None => {
                self.stale_since.get_or_insert(now_ns);
            }
        }
        match driver.last_setpoint() {
            Some((sp, _)) if sp.mode == Mode::Stop as u32 => {
                self.stop_since.get_or_insert(now_ns);
            }
            _ => self.stop_since = None,
        }
        let due = new_setpoint.is_some_and(|sp| sp.seq != self.commanded_seq)
            || self
                .commanded_ns
                .is_none_or(|t| now_ns.saturating_sub(t) >= period_ns);
        if !due {
            return None;
        }
        let (v, omega) = match (fresh, driver.last_report()) {
            (Some(s), Some(fb)) if fb.s.is_finite() => {
                // Where the robot is now, and where it is when it starts braking.
                let age = now_ns.saturating_sub(s.measured_ns) as f64 * 1e-9;
                let ahead = s.v.max(0.0) * (age + END_RESPONSE);
                let left = driver.path().length() - fb.s - ahead;
                let v_path = driver
                    .command(now_ns)
                    .min(stop_by_the_end(left, END_BRAKING * braking(driver)));
                twist_along(
                    driver.path(),
                    &Projection {
                        s: fb.s,
                        lateral: fb.lateral,
                        heading_error: fb.heading_error,
                    },
                    s.v,
                    v_path,
                    driver.max_speed(),
                )
            }
            _ => (0.0, 0.0),
        };
        let stamp = match driver.last_setpoint() {
            Some((sp, _)) if !driver.watchdog_expired(now_ns) && sp.send_time_ns > 0 => {
                sp.send_time_ns
            }
            _ => now_ns,
        };
        if let Some(sp) = new_setpoint {
            self.commanded_seq = sp.seq;
        }
        self.commanded_ns = Some(now_ns);
        self.commands += 1;
        Some((v, omega, stamp))
    }

    /// True when the run is over for this robot: told to stop for `after_ns` and at rest
    /// (or no longer seen).
    pub fn finished(&self, now_ns: u64, after_ns: u64, pose_timeout_ns: u64) -> bool {
        let at_rest = self
            .fresh(now_ns, pose_timeout_ns)
            .is_none_or(|s| s.v.abs() < 1e-3);
        self.stop_since
            .is_some_and(|t| now_ns.saturating_sub(t) >= after_ns)
            && at_rest
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use paracord_shared::geometry::vec2;

    fn straight() -> Path {
        paracord_shared::path::straight(vec2(0.0, 0.0), vec2(5.0, 0.0)).unwrap()
    }

    #[test]
    fn on_the_path_the_twist_is_the_commanded_speed_straight_ahead() {
        let (v, w) = twist_along(&straight(), &Projection::on_path(1.0), 0.5, 0.5, 1.0);
        assert!((v - 0.5).abs() < 1e-12 && w.abs() < 1e-12, "{v} {w}");
    }

    #[test]
    fn a_robot_left_of_its_path_is_turned_right_and_the_speed_is_capped() {
        let at = Projection {
            s: 1.0,
            lateral: 0.1,
            heading_error: 0.0,
        };
        let (v, w) = twist_along(&straight(), &at, 0.5, 0.5, 1.0);
        assert!(w < -0.1, "turn rate {w}");
        assert!(v > 0.0 && v <= 1.0);
        let (v, _) = twist_along(&straight(), &at, 2.0, 2.0, 0.8);
        assert_eq!(v, 0.8);
    }

    #[test]
    fn a_robot_is_never_commanded_past_the_end_of_its_path() {
        assert_eq!(stop_by_the_end(0.0, 0.8), 0.0);
        assert_eq!(stop_by_the_end(-0.1, 0.8), 0.0);
        // 0.1 m before the end at 0.8 m/s²: 0.4 m/s, which stops in exactly 0.1 m.
        let v = stop_by_the_end(0.1, 0.8);
        assert!((v - 0.4).abs() < 1e-12 && (v * v / (2.0 * 0.8) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_projection_that_is_not_finite_commands_zero() {
        let at = Projection {
            s: f64::NAN,
            lateral: 0.0,
            heading_error: 0.0,
        };
        assert_eq!(twist_along(&straight(), &at, 0.5, 0.5, 1.0), (0.0, 0.0));
    }

    #[test]
    fn a_stamp_is_trusted_only_within_the_second_before_arrival() {
        let (ros, mono) = (1_000_000_000_000u64, 5_000_000_000u64);
        // Stamped 30 ms before it arrived 10 ms ago.
        let arrived = mono - 10_000_000;
        let stamp = ros - 40_000_000;
        assert_eq!(measured_at(stamp, arrived, ros, mono), mono - 40_000_000);
        // From the future, or two seconds old: the arrival.
        assert_eq!(measured_at(ros + 1, arrived, ros, mono), arrived);
        assert_eq!(
            measured_at(ros - 2_000_000_000, arrived, ros, mono),
            arrived
        );
        // A zero stamp (a driver that does not stamp).
        assert_eq!(measured_at(0, arrived, ros, mono), arrived);
    }

    #[test]
    fn the_speed_of_a_pose_without_one_is_estimated_along_the_heading() {
        let mut r = RobotState::new("A1", RobotTopics::defaults("A1"));
        let p = |x: f64| PlanarPose {
            x,
            y: 0.0,
            yaw: 0.0,
            v: None,
            stamp_ns: 0,
            sigma: Default::default(),
        };
        r.take_pose(&p(0.0), 1_000_000_000, 1_000_000_000);
        r.take_pose(&p(0.05), 1_100_000_000, 1_100_000_000);
        assert!((r.seen.unwrap().v - 0.5).abs() < 1e-9);
        assert!(r.fresh(1_300_000_000, 250_000_000).is_some());
        assert!(r.fresh(1_400_000_000, 250_000_000).is_none());
    }
}
