//! The fixed-size messages that cross shared memory between the executor and the robot
//! drivers. Every type is `#[repr(C)]`, plain old data and [`ZeroCopySend`], with an
//! explicit iceoryx2 type name so that every binary sees the same type.
//!
//! Enumerations travel as `u32` codes, never as Rust enums: a message from another process
//! may hold any bit pattern, and an unknown code must be rejected, not trusted.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::geometry::Pose;
use crate::path::Path;
use crate::MAX_ROBOTS;

/// What the executor asks of a robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Mode {
    /// Follow the plan at its pace.
    Run = 1,
    /// Follow the plan at reduced pace (risk above the warning level).
    Slow = 2,
    /// Stand still: every setpoint is zero until the cause clears.
    Hold = 3,
    /// The run is over (finished or aborted): stand still.
    Stop = 4,
}

impl Mode {
    /// The mode of a wire code, or `None` for an unknown code.
    pub fn from_code(code: u32) -> Option<Mode> {
        match code {
            1 => Some(Mode::Run),
            2 => Some(Mode::Slow),
            3 => Some(Mode::Hold),
            4 => Some(Mode::Stop),
            _ => None,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Run => "run",
            Mode::Slow => "slow",
            Mode::Hold => "hold",
            Mode::Stop => "stop",
        }
    }
}

/// What a driver says of its robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum DriverStatus {
    /// Following setpoints.
    Ok = 1,
    /// Stopped by its own watchdog (setpoints too old).
    Watchdog = 2,
    /// A fault on the robot (motor, e-stop): it cannot move.
    Fault = 3,
    /// Never sent by a driver: the executor's link marks a report with it when the
    /// robot's reports come from another process than the one the run started with (a
    /// second driver, or a driver restarted mid-run). The fleet holds for the rest of the
    /// run.
    Replaced = 4,
}

impl DriverStatus {
    /// The status of a wire code, or `None` for an unknown code.
    pub fn from_code(code: u32) -> Option<DriverStatus> {
        match code {
            1 => Some(DriverStatus::Ok),
            2 => Some(DriverStatus::Watchdog),
            3 => Some(DriverStatus::Fault),
            4 => Some(DriverStatus::Replaced),
            _ => None,
        }
    }
}

/// One velocity setpoint for one robot, sent every control cycle.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[repr(C)]
#[type_name("paracord::Setpoint")]
pub struct Setpoint {
    /// Increases by one with every setpoint sent to this robot.
    pub seq: u64,
    /// Plan time tau the setpoint belongs to, s.
    pub plan_time: f64,
    /// Send time on the monotonic clock, ns.
    pub send_time_ns: u64,
    /// Commanded speed along the path, m/s.
    pub velocity: f64,
    /// Where the plan has the robot at `plan_time`, m along its path.
    pub reference_s: f64,
    /// [`Mode`] code.
    pub mode: u32,
    /// Index of the robot in the schedule.
    pub robot: u32,
    /// The run: a random number the executor chose when it started. Drivers report it
    /// back, so the executor counts only reports about its own run.
    pub run_id: u64,
    /// [`crate::wire::digest`] of the schedule the executor follows. A driver obeys only
    /// setpoints of the schedule it connected to.
    pub schedule_id: u64,
}

impl Setpoint {
    /// A hold setpoint for robot `robot`, before any cycle (sequence number 0).
    pub const fn hold(robot: u32) -> Setpoint {
        Setpoint {
            seq: 0,
            plan_time: 0.0,
            send_time_ns: 0,
            velocity: 0.0,
            reference_s: 0.0,
            mode: Mode::Hold as u32,
            robot,
            run_id: 0,
            schedule_id: 0,
        }
    }
}

/// A driver's report of its robot.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[repr(C)]
#[type_name("paracord::Feedback")]
pub struct Feedback {
    /// Increases by one with every report.
    pub seq: u64,
    /// Time of the measurement on the driver's monotonic clock, ns.
    pub time_ns: u64,
    /// Position along the path, m.
    pub s: f64,
    /// Speed along the path, m/s.
    pub v: f64,
    /// World x, m.
    pub x: f64,
    /// World y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
    /// Signed distance of (x, y) from the path at `s`, m, positive to the left of the
    /// direction of travel (0 for a robot that knows only s).
    pub lateral: f64,
    /// `theta` minus the path's heading at `s`, rad.
    pub heading_error: f64,
    /// Sequence number of the last setpoint the driver applied.
    pub setpoint_seq: u64,
    /// [`DriverStatus`] code.
    pub status: u32,
    /// Index of the robot in the schedule.
    pub robot: u32,
    /// The executor's run whose setpoints the driver follows (0 before it has seen one).
    pub run_id: u64,
}

impl Feedback {
    /// A report numbered 0 of robot `robot` at rest at the start of its path (world pose
    /// unknown, at the origin), with `status`.
    pub const fn at_start(robot: u32, status: DriverStatus) -> Feedback {
        Feedback {
            seq: 0,
            time_ns: 0,
            s: 0.0,
            v: 0.0,
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            lateral: 0.0,
            heading_error: 0.0,
            setpoint_seq: 0,
            status: status as u32,
            robot,
            run_id: 0,
        }
    }

    /// Sets the measured `pose` and its projection onto `path` (`near` as in
    /// [`Path::project`]: the previous s and how far the robot can have driven since).
    pub fn set_pose(&mut self, path: &Path, pose: &Pose, near: Option<(f64, f64)>) {
        let p = path.project(pose, near);
        self.s = p.s;
        self.x = pose.position.x;
        self.y = pose.position.y;
        self.theta = pose.heading;
        self.lateral = p.lateral;
        self.heading_error = p.heading_error;
    }

    /// Sets a position known only along the path: the pose is the path's at `s`, the
    /// lateral and heading errors are 0.
    pub fn set_path_position(&mut self, path: &Path, s: f64) {
        let pose = path.pose(s);
        self.s = s;
        self.x = pose.position.x;
        self.y = pose.position.y;
        self.theta = pose.heading;
        self.lateral = 0.0;
        self.heading_error = 0.0;
    }

    /// The reported pose (x, y, theta).
    pub fn pose(&self) -> Pose {
        Pose::new(crate::geometry::vec2(self.x, self.y), self.theta)
    }

    /// True when every number is finite and the status code is known.
    pub fn is_well_formed(&self) -> bool {
        [
            self.s,
            self.v,
            self.x,
            self.y,
            self.theta,
            self.lateral,
            self.heading_error,
        ]
        .iter()
        .all(|x| x.is_finite())
            && DriverStatus::from_code(self.status).is_some()
    }
}

/// The executor's state, published every cycle for monitors and tests.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::ExecutorStatus")]
pub struct ExecutorStatus {
    /// Cycle number.
    pub cycle: u64,
    /// Time of the cycle on the executor's clock, ns.
    pub time_ns: u64,
    /// Plan time tau, s.
    pub plan_time: f64,
    /// `U_rep` at the actual coordination state.
    pub u_rep: f64,
    /// Smallest footprint clearance at the actual state, m.
    pub min_clearance: f64,
    /// Deadlines missed so far.
    pub overruns: u64,
    /// Planned minus actual position per robot, m (robots beyond `robots` are 0).
    pub tracking_error: [f64; MAX_ROBOTS],
    /// [`Mode`] code.
    pub mode: u32,
    /// Number of robots.
    pub robots: u32,
    /// Robot that caused the current hold, or -1.
    pub hold_robot: i32,
    /// Code of the hold's cause (see the executor's `HoldCause`), 0 when not holding.
    pub hold_cause: u32,
    /// The executor's run identifier (as in [`Setpoint::run_id`]).
    pub run_id: u64,
}

impl ExecutorStatus {
    /// The status before the first cycle: holding, nothing measured.
    pub const fn initial(robots: u32) -> ExecutorStatus {
        ExecutorStatus {
            cycle: 0,
            time_ns: 0,
            plan_time: 0.0,
            u_rep: 0.0,
            min_clearance: 0.0,
            overruns: 0,
            tracking_error: [0.0; MAX_ROBOTS],
            mode: Mode::Hold as u32,
            robots,
            hold_robot: -1,
            hold_cause: 0,
            run_id: 0,
        }
    }
}

const _: () = assert!(core::mem::size_of::<Setpoint>() == 64);
const _: () = assert!(core::mem::size_of::<Feedback>() == 96);
const _: () = assert!(core::mem::size_of::<ExecutorStatus>() == 48 + 8 * MAX_ROBOTS + 24);
