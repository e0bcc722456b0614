//! The driver API: what connects a robot (real or simulated) to paracord. A driver takes
//! setpoints and gives feedback; the robot's own controller follows the commanded speed.
//!
//! ```no_run
//! use paracord_executor::driver::Driver;
//! # fn read_localisation() -> (f64, f64, f64, f64) { (0.0, 0.0, 0.0, 0.0) }
//! # fn set_wheel_speed(_: f64) {}
//! let mut driver = Driver::connect("demo", "A1", std::time::Duration::from_secs(10)).unwrap();
//! loop {
//!     let now = paracord_executor::clock::monotonic_ns();
//!     driver.poll(now);
//!     set_wheel_speed(driver.command(now)); // 0 when setpoints are too old
//!     let (x, y, theta, v) = read_localisation(); // world frame, m and rad; m/s
//!     driver.report_pose(now, x, y, theta, v, false);
//!     std::thread::sleep(std::time::Duration::from_millis(10));
//! }
//! ```

use std::time::Duration;

use paracord_shared::check::CheckError;
use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};
use paracord_shared::path::Path;
use paracord_shared::wire::{Schedule, WireError};

use crate::transport::{receive_schedule, DriverPorts, TransportError};

/// Default age after which a driver stops its robot, s (the convention of real drivers).
pub const DEFAULT_WATCHDOG: f64 = 0.5;

/// Why a driver could not connect.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    /// IPC failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The schedule's bytes do not decode.
    #[error("the fleet's schedule is invalid")]
    Decode(#[source] WireError),
    /// The schedule decodes but fails the executor's check (it would collide, or breaks a
    /// limit).
    #[error("the fleet's schedule is invalid")]
    Check(#[source] CheckError),
    /// The robot is not in the schedule.
    #[error("robot {robot:?} is not in the schedule (it has {})", .known.join(", "))]
    UnknownRobot {
        /// The robot asked for.
        robot: String,
        /// The robots the schedule has.
        known: Vec<String>,
    },
}

/// The noise of a reported pose, as its localiser states it (one standard deviation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoseSigma {
    /// Of the position on each of x and y, m (0: unstated).
    pub position: f64,
    /// Of the heading, rad (0: unstated).
    pub heading: f64,
}

impl PoseSigma {
    /// The noise of a planar pose from a row-major 6 x 6 covariance of (x, y, z, roll,
    /// pitch, yaw), as ROS messages carry it: the larger of the x and y deviations, and
    /// the yaw's. Entries that are negative, not finite or 0 (unknown, by the ROS
    /// conventions) give 0, unstated.
    pub fn from_covariance(covariance: &[f64; 36]) -> PoseSigma {
        let sd = |v: f64| {
            if v.is_finite() && v > 0.0 {
                v.sqrt()
            } else {
                0.0
            }
        };
        let (x, y) = (sd(covariance[0]), sd(covariance[7]));
        PoseSigma {
            position: if x > 0.0 && y > 0.0 { x.max(y) } else { 0.0 },
            heading: sd(covariance[35]),
        }
    }
}

/// A robot's connection to the executor.
pub struct Driver {
    ports: DriverPorts,
    index: u32,
    path: Path,
    max_speed: f64,
    accel_limits: (f64, f64),
    watchdog: f64,
    last: Option<(Setpoint, u64)>,
    seq: u64,
    previous: Option<(f64, u64)>,
    last_report: Option<Feedback>,
}

/// Arc length around the previous projection searched for the next one, beyond what the
/// robot can have driven at twice its top speed, m.
pub const PROJECTION_WINDOW: f64 = 0.5;

/// What a robot is, as its driver declares it when it connects: the executor refuses a
/// schedule whose footprint does not contain this one or whose top speed or
/// acceleration limits are above these, and judges clearance with this footprint.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotBody {
    /// The footprint in the body frame (x forward, y left), m.
    pub footprint: paracord_shared::footprint::Footprint,
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Largest acceleration, m/s² (`f64::INFINITY`: not stated).
    pub max_accel: f64,
    /// Largest deceleration, m/s² (`f64::INFINITY`: not stated).
    pub max_decel: f64,
}

impl Driver {
    /// Waits up to `timeout` for the fleet's schedule, finds `robot` in it and connects,
    /// declaring the robot's body to be the schedule's: the executor cannot then tell a
    /// schedule planned for another robot. A driver of a real robot declares what it is
    /// with [`Driver::connect_as`].
    pub fn connect(fleet: &str, robot: &str, timeout: Duration) -> Result<Driver, DriverError> {
        Driver::connect_with(fleet, robot, None, timeout)
    }

    /// [`Driver::connect`], declaring the robot's `body`.
    pub fn connect_as(
        fleet: &str,
        robot: &str,
        body: &RobotBody,
        timeout: Duration,
    ) -> Result<Driver, DriverError> {
        Driver::connect_with(fleet, robot, Some(body), timeout)
    }

    fn connect_with(
        fleet: &str,
        robot: &str,
        body: Option<&RobotBody>,
        timeout: Duration,
    ) -> Result<Driver, DriverError> {
        let bytes = receive_schedule(fleet, &format!("driver-{robot}"), timeout)?;
        let mut schedule = Schedule::boxed();
        schedule.decode_from(&bytes).map_err(DriverError::Decode)?;
        // The same check as the executor's: a driver never follows a plan that collides.
        paracord_shared::check::check(&schedule).map_err(DriverError::Check)?;
        let Some(index) = schedule.names.iter().position(|n| n.as_str() == robot) else {
            return Err(DriverError::UnknownRobot {
                robot: robot.to_string(),
                known: schedule.names.iter().map(|n| n.to_string()).collect(),
            });
        };
        let ports = DriverPorts::open(
            fleet,
            robot,
            index as u32,
            paracord_shared::wire::digest(&bytes),
        )?;
        let declared = match body {
            Some(b) => paracord_shared::body::Body::new(
                index as u32,
                &b.footprint,
                b.max_speed,
                b.max_accel,
                b.max_decel,
            ),
            None => match paracord_shared::body::Body::of_schedule(&schedule, index) {
                Some(b) => b,
                None => {
                    return Err(DriverError::UnknownRobot {
                        robot: robot.to_string(),
                        known: schedule.names.iter().map(|n| n.to_string()).collect(),
                    })
                }
            },
        };
        let mut ports = ports;
        ports.declare(declared)?;
        Ok(Driver {
            ports,
            index: index as u32,
            path: schedule.paths[index].clone(),
            max_speed: schedule.max_speeds[index],
            accel_limits: (schedule.max_accels[index], schedule.max_decels[index]),
            watchdog: DEFAULT_WATCHDOG,
            last: None,
            seq: 0,
            previous: None,
            last_report: None,
        })
    }

    /// Sets the watchdog timeout, s.
    pub fn set_watchdog(&mut self, seconds: f64) {
        self.watchdog = seconds;
    }

    /// The robot's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The robot's top speed, m/s.
    pub fn max_speed(&self) -> f64 {
        self.max_speed
    }

    /// The robot's acceleration limits in the schedule, speeding up and slowing down, m/s²
    /// (`f64::INFINITY`: none, the schedule's speeds may jump).
    pub fn accel_limits(&self) -> (f64, f64) {
        self.accel_limits
    }

    /// The robot's index in the schedule.
    pub fn index(&self) -> u32 {
        self.index
    }

    /// Takes the newest setpoint, if a new one arrived; `now_ns` is its receive time.
    pub fn poll(&mut self, now_ns: u64) -> Option<Setpoint> {
        let sp = self.ports.newest_setpoint()?;
        if sp.robot != self.index || !sp.velocity.is_finite() || Mode::from_code(sp.mode).is_none()
        {
            return None;
        }
        self.last = Some((sp, now_ns));
        Some(sp)
    }

    /// The newest setpoint and when it was received.
    pub fn last_setpoint(&self) -> Option<(Setpoint, u64)> {
        self.last
    }

    /// True when no setpoint was received within the watchdog timeout.
    pub fn watchdog_expired(&self, now_ns: u64) -> bool {
        self.last
            .is_none_or(|(_, t)| now_ns.saturating_sub(t) as f64 * 1e-9 > self.watchdog)
    }

    /// The speed the robot should drive now: the newest setpoint's, or 0 when it is not a
    /// run or slow setpoint or the watchdog has expired.
    pub fn command(&self, now_ns: u64) -> f64 {
        match self.last {
            Some((sp, _)) if !self.watchdog_expired(now_ns) => match Mode::from_code(sp.mode) {
                Some(Mode::Run) | Some(Mode::Slow) => {
                    sp.velocity.clamp(-self.max_speed, self.max_speed)
                }
                _ => 0.0,
            },
            _ => 0.0,
        }
    }

    /// Reports a robot that knows only its position along the path: at `s`, moving at
    /// `v` along it (its pose is taken to be the path's at `s`); `fault` when it cannot
    /// move. The first fault report also raises the fleet's alarm, so the executor holds
    /// every robot at once rather than at its next cycle.
    pub fn report(&mut self, now_ns: u64, s: f64, v: f64, fault: bool) -> bool {
        let mut fb = self.next_feedback(now_ns, v, fault);
        fb.set_path_position(&self.path, s);
        self.remember(fb);
        self.send(fb)
    }

    /// Reports the measured pose (`x`, `y` in the scenario's world frame, m; heading
    /// `theta`, rad) and speed `v` (m/s, forward positive); `fault` when the robot cannot
    /// move. The pose is projected onto the robot's path here (near the previous report,
    /// within how far the robot can have driven since), so the executor gets s, the signed
    /// lateral error and the heading error along with the pose itself. The executor takes
    /// the pose's noise to be its configured `pose_sigma` and `heading_sigma`; a
    /// localiser that knows its own noise reports it with
    /// [`Driver::report_pose_with_sigma`].
    pub fn report_pose(
        &mut self,
        now_ns: u64,
        x: f64,
        y: f64,
        theta: f64,
        v: f64,
        fault: bool,
    ) -> bool {
        let pose =
            paracord_shared::geometry::Pose::new(paracord_shared::geometry::vec2(x, y), theta);
        self.report_pose_with_sigma(now_ns, &pose, v, None, fault)
    }

    /// As [`Driver::report_pose`], with the pose's noise when the localiser states it
    /// (`Some`: the standard deviations of its position on each axis, m, and of its
    /// heading, rad, such as the square roots of a covariance's diagonal; a value of 0
    /// is unstated, and the executor's configured one is taken).
    pub fn report_pose_with_sigma(
        &mut self,
        now_ns: u64,
        pose: &paracord_shared::geometry::Pose,
        v: f64,
        sigma: Option<PoseSigma>,
        fault: bool,
    ) -> bool {
        let mut fb = self.next_feedback(now_ns, v, fault);
        let near = self.previous.map(|(s, t)| {
            let elapsed = now_ns.saturating_sub(t) as f64 * 1e-9;
            (
                s,
                PROJECTION_WINDOW + 2.0 * self.max_speed * elapsed.min(10.0),
            )
        });
        fb.set_pose(&self.path, pose, near);
        if let Some(sigma) = sigma {
            fb.pose_sigma = sigma.position;
            fb.heading_sigma = sigma.heading;
        }
        self.remember(fb);
        self.send(fb)
    }

    fn next_feedback(&mut self, now_ns: u64, v: f64, fault: bool) -> Feedback {
        self.seq += 1;
        let status = if fault {
            DriverStatus::Fault
        } else if self.watchdog_expired(now_ns) {
            DriverStatus::Watchdog
        } else {
            DriverStatus::Ok
        };
        let mut fb = Feedback::at_start(self.index, status);
        fb.seq = self.seq;
        fb.time_ns = now_ns;
        fb.v = v;
        fb.setpoint_seq = self.last.map(|(sp, _)| sp.seq).unwrap_or(0);
        fb
    }

    fn remember(&mut self, fb: Feedback) {
        if fb.s.is_finite() {
            self.previous = Some((fb.s, fb.time_ns));
        }
        self.last_report = Some(fb);
    }

    /// The newest report made with [`Driver::report`] or [`Driver::report_pose`]: with a
    /// pose, its projection onto the path (s, lateral error, heading error), which a
    /// driver that steers its robot along the path follows.
    pub fn last_report(&self) -> Option<&Feedback> {
        self.last_report.as_ref()
    }

    /// Sends a complete feedback message as it is.
    pub fn send(&self, fb: Feedback) -> bool {
        self.ports.send_feedback(fb)
    }
}
