//! The driver API: what connects a robot (real or simulated) to paracord. A driver takes
//! setpoints and gives feedback; the robot's own controller follows the commanded speed.
//!
//! ```no_run
//! use paracord_executor::driver::Driver;
//! # fn read_odometry() -> (f64, f64) { (0.0, 0.0) }
//! # fn set_wheel_speed(_: f64) {}
//! let mut driver = Driver::connect("demo", "A1", std::time::Duration::from_secs(10)).unwrap();
//! loop {
//!     let now = paracord_executor::clock::monotonic_ns();
//!     driver.poll(now);
//!     set_wheel_speed(driver.command(now)); // 0 when setpoints are too old
//!     let (s, v) = read_odometry();
//!     driver.report(now, s, v, false);
//!     std::thread::sleep(std::time::Duration::from_millis(10));
//! }
//! ```

use std::fmt;
use std::time::Duration;

use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};
use paracord_shared::path::Path;
use paracord_shared::wire::Schedule;

use crate::transport::{receive_schedule, DriverPorts, TransportError};

/// Default age after which a driver stops its robot, s (the convention of real drivers).
pub const DEFAULT_WATCHDOG: f64 = 0.5;

/// Why a driver could not connect.
#[derive(Debug, Clone, PartialEq)]
pub enum DriverError {
    /// IPC failed.
    Transport(TransportError),
    /// The schedule could not be decoded.
    Schedule(String),
    /// The robot is not in the schedule.
    UnknownRobot {
        /// The robot asked for.
        robot: String,
        /// The robots the schedule has.
        known: Vec<String>,
    },
}

impl fmt::Display for DriverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriverError::Transport(e) => write!(f, "{e}"),
            DriverError::Schedule(e) => write!(f, "the fleet's schedule is invalid: {e}"),
            DriverError::UnknownRobot { robot, known } => {
                write!(
                    f,
                    "robot {robot:?} is not in the schedule (it has {})",
                    known.join(", ")
                )
            }
        }
    }
}

impl std::error::Error for DriverError {}

impl From<TransportError> for DriverError {
    fn from(e: TransportError) -> Self {
        DriverError::Transport(e)
    }
}

/// A robot's connection to the executor.
pub struct Driver {
    ports: DriverPorts,
    index: u32,
    path: Path,
    max_speed: f64,
    watchdog: f64,
    last: Option<(Setpoint, u64)>,
    seq: u64,
}

impl Driver {
    /// Waits up to `timeout` for the fleet's schedule, finds `robot` in it and connects.
    pub fn connect(fleet: &str, robot: &str, timeout: Duration) -> Result<Driver, DriverError> {
        let bytes = receive_schedule(fleet, &format!("driver-{robot}"), timeout)?;
        let mut schedule = Box::new(Schedule::new());
        schedule
            .decode_from(&bytes)
            .map_err(|e| DriverError::Schedule(e.to_string()))?;
        let Some(index) = schedule.names.iter().position(|n| n.as_str() == robot) else {
            return Err(DriverError::UnknownRobot {
                robot: robot.to_string(),
                known: schedule.names.iter().map(|n| n.to_string()).collect(),
            });
        };
        let ports = DriverPorts::open(fleet, robot, index as u32)?;
        Ok(Driver {
            ports,
            index: index as u32,
            path: schedule.paths[index].clone(),
            max_speed: schedule.max_speeds[index],
            watchdog: DEFAULT_WATCHDOG,
            last: None,
            seq: 0,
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

    /// Reports the robot at `s` along its path moving at `v`; `fault` when it cannot move.
    /// The first fault report also raises the fleet's alarm, so the executor holds every
    /// robot at once rather than at its next cycle.
    pub fn report(&mut self, now_ns: u64, s: f64, v: f64, fault: bool) -> bool {
        self.seq += 1;
        let pose = self.path.pose(s);
        let status = if fault {
            DriverStatus::Fault
        } else if self.watchdog_expired(now_ns) {
            DriverStatus::Watchdog
        } else {
            DriverStatus::Ok
        };
        self.send(Feedback {
            seq: self.seq,
            time_ns: now_ns,
            s,
            v,
            x: pose.position.x,
            y: pose.position.y,
            theta: pose.heading,
            setpoint_seq: self.last.map(|(sp, _)| sp.seq).unwrap_or(0),
            status: status as u32,
            robot: self.index,
        })
    }

    /// Sends a complete feedback message as it is.
    pub fn send(&self, fb: Feedback) -> bool {
        self.ports.send_feedback(fb)
    }
}
