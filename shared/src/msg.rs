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

/// Why the executor holds the fleet, with the robots it names. It travels as the code of
/// its [`HoldKind`] in [`ExecutorStatus::hold_cause`] (and the first robot in
/// [`ExecutorStatus::hold_robot`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoldCause {
    /// No feedback ever received from the robot.
    NoFeedback(usize),
    /// The robot's newest feedback is older than the timeout (or its driver died).
    StaleFeedback(usize),
    /// The robot's feedback is malformed (not finite, unknown status, wrong robot).
    Malformed(usize),
    /// The robot's driver reports a fault.
    DriverFault(usize),
    /// `U_rep` at the actual state is above `U_max`; the pair at risk.
    Risk(usize, usize),
    /// Two footprints overlap, or would come closer than the margin if the fleet stopped
    /// now (each robot's stopping distance from its speed, deceleration and latency).
    Clearance(usize, usize),
    /// Stopped on request (a signal).
    Stopped,
    /// The robot is lost: its reports agree neither with its estimate nor with each
    /// other (a run of outliers of the estimator's gate, see
    /// [`crate::estimate::LOST_RUN`]). Lasts until a run of its reports agree again.
    Lost(usize),
    /// The robot keeps moving while commanded to stand.
    Disobeying(usize),
    /// The robot is further from its path (laterally or in heading) than twice the
    /// tolerance.
    OffPath(usize),
    /// The robot's reports come from another driver process than the one the run started
    /// with (a second driver, or one restarted mid-run). Lasts for the rest of the run.
    Replaced(usize),
    /// The robot's localisation jumped and its reports agree with each other at the new
    /// place (a relocalisation): its estimate starts again there, and the fleet stands
    /// for `relocalisation_hold` s.
    Relocalised(usize),
    /// The run has not started: not every driver has reported within its timeout at the
    /// same moment yet. Every robot is told to stand.
    Starting,
}

/// The kind of a [`HoldCause`], without its robots: what [`ExecutorStatus::hold_cause`]
/// carries as a code (0 there means no hold).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u32)]
pub enum HoldKind {
    /// [`HoldCause::NoFeedback`].
    NoFeedback = 1,
    /// [`HoldCause::StaleFeedback`].
    StaleFeedback = 2,
    /// [`HoldCause::Malformed`].
    Malformed = 3,
    /// [`HoldCause::DriverFault`].
    DriverFault = 4,
    /// [`HoldCause::Risk`].
    Risk = 5,
    /// [`HoldCause::Clearance`].
    Clearance = 6,
    /// [`HoldCause::Stopped`].
    Stopped = 7,
    /// [`HoldCause::Lost`].
    Lost = 8,
    /// [`HoldCause::Disobeying`].
    Disobeying = 9,
    /// [`HoldCause::OffPath`].
    OffPath = 10,
    /// [`HoldCause::Replaced`].
    Replaced = 11,
    /// [`HoldCause::Relocalised`].
    Relocalised = 12,
    /// [`HoldCause::Starting`].
    Starting = 13,
}

impl HoldKind {
    /// Every kind, in code order (code 1 first).
    pub const ALL: [HoldKind; 13] = [
        HoldKind::NoFeedback,
        HoldKind::StaleFeedback,
        HoldKind::Malformed,
        HoldKind::DriverFault,
        HoldKind::Risk,
        HoldKind::Clearance,
        HoldKind::Stopped,
        HoldKind::Lost,
        HoldKind::Disobeying,
        HoldKind::OffPath,
        HoldKind::Replaced,
        HoldKind::Relocalised,
        HoldKind::Starting,
    ];

    /// The kind of a wire code, or `None` for 0 (no hold) and unknown codes.
    pub fn from_code(code: u32) -> Option<HoldKind> {
        (code as usize)
            .checked_sub(1)
            .and_then(|i| Self::ALL.get(i))
            .copied()
    }

    /// Wire code for [`ExecutorStatus::hold_cause`].
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// A short name (`clearance`, `disobeying`, ...).
    pub fn name(self) -> &'static str {
        HoldCause::NAMES[self as usize - 1]
    }
}

impl core::fmt::Display for HoldKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl HoldCause {
    /// Every cause's name, in code order (code 1 first).
    pub const NAMES: [&'static str; 13] = [
        "no-feedback",
        "stale-feedback",
        "malformed",
        "driver-fault",
        "risk",
        "clearance",
        "stopped",
        "lost",
        "disobeying",
        "off-path",
        "replaced",
        "relocalised",
        "starting",
    ];

    /// Its kind.
    pub fn kind(&self) -> HoldKind {
        match self {
            HoldCause::NoFeedback(_) => HoldKind::NoFeedback,
            HoldCause::StaleFeedback(_) => HoldKind::StaleFeedback,
            HoldCause::Malformed(_) => HoldKind::Malformed,
            HoldCause::DriverFault(_) => HoldKind::DriverFault,
            HoldCause::Risk(..) => HoldKind::Risk,
            HoldCause::Clearance(..) => HoldKind::Clearance,
            HoldCause::Stopped => HoldKind::Stopped,
            HoldCause::Lost(_) => HoldKind::Lost,
            HoldCause::Disobeying(_) => HoldKind::Disobeying,
            HoldCause::OffPath(_) => HoldKind::OffPath,
            HoldCause::Replaced(_) => HoldKind::Replaced,
            HoldCause::Relocalised(_) => HoldKind::Relocalised,
            HoldCause::Starting => HoldKind::Starting,
        }
    }

    /// Wire code for [`ExecutorStatus::hold_cause`] (its kind's).
    pub fn code(&self) -> u32 {
        self.kind().code()
    }

    /// A short name (`clearance`, `disobeying`, ...).
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// The name of a wire code, or `None` for 0 and unknown codes.
    pub fn name_of_code(code: u32) -> Option<&'static str> {
        HoldKind::from_code(code).map(HoldKind::name)
    }

    /// The robot it names (the first of a pair), or -1.
    pub fn robot(&self) -> i32 {
        match *self {
            HoldCause::NoFeedback(i)
            | HoldCause::StaleFeedback(i)
            | HoldCause::Malformed(i)
            | HoldCause::DriverFault(i)
            | HoldCause::Lost(i)
            | HoldCause::Relocalised(i)
            | HoldCause::Disobeying(i)
            | HoldCause::OffPath(i)
            | HoldCause::Replaced(i)
            | HoldCause::Risk(i, _)
            | HoldCause::Clearance(i, _) => i as i32,
            HoldCause::Stopped | HoldCause::Starting => -1,
        }
    }

    /// A description naming the robots (`names` in schedule order), to be displayed.
    pub fn describe<'a>(&self, names: &'a [heapless::String<32>]) -> HoldDescription<'a> {
        HoldDescription {
            cause: *self,
            names,
        }
    }
}

/// [`HoldCause::describe`]: a hold's cause in words, naming the robots.
#[derive(Clone, Copy, Debug)]
pub struct HoldDescription<'a> {
    cause: HoldCause,
    names: &'a [heapless::String<32>],
}

impl core::fmt::Display for HoldDescription<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let n = |i: usize| self.names.get(i).map(|s| s.as_str()).unwrap_or("?");
        match self.cause {
            HoldCause::NoFeedback(i) => write!(f, "no feedback from {}", n(i)),
            HoldCause::StaleFeedback(i) => {
                write!(f, "feedback from {} too old (driver stalled or dead)", n(i))
            }
            HoldCause::Malformed(i) => write!(f, "malformed feedback from {}", n(i)),
            HoldCause::DriverFault(i) => write!(f, "driver of {} reports a fault", n(i)),
            HoldCause::Risk(i, j) => {
                write!(f, "U_rep above U_max between {} and {}", n(i), n(j))
            }
            HoldCause::Clearance(i, j) => write!(
                f,
                "clearance after stopping below the margin between {} and {}",
                n(i),
                n(j)
            ),
            HoldCause::Stopped => f.write_str("stopped on request"),
            HoldCause::Starting => {
                f.write_str("waiting for every driver to report before the run starts")
            }
            HoldCause::Lost(i) => write!(
                f,
                "{} is lost: its reported poses agree with no motion it can make",
                n(i)
            ),
            HoldCause::Relocalised(i) => write!(
                f,
                "{} relocalised (its reported pose jumped and stayed): standing while its estimate restarts",
                n(i)
            ),
            HoldCause::Disobeying(i) => {
                write!(f, "{} keeps moving while commanded to stand", n(i))
            }
            HoldCause::OffPath(i) => write!(f, "{} is off its path", n(i)),
            HoldCause::Replaced(i) => write!(
                f,
                "the reports of {} come from another driver process than at the start of the run",
                n(i)
            ),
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
#[type_name("paracord::Feedback.v2")]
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
    /// Standard deviation of the reported x and y (each), m, as the robot's localisation
    /// states it (a `PoseWithCovarianceStamped`'s covariance); 0: not stated, the
    /// executor takes its `pose_sigma`.
    pub pose_sigma: f64,
    /// Standard deviation of the reported heading, rad; 0: not stated, the executor takes
    /// its `heading_sigma`.
    pub heading_sigma: f64,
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
            pose_sigma: 0.0,
            heading_sigma: 0.0,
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

    /// True when every number is finite, the stated standard deviations are not
    /// negative and the status code is known.
    pub fn is_well_formed(&self) -> bool {
        [
            self.s,
            self.v,
            self.x,
            self.y,
            self.theta,
            self.lateral,
            self.heading_error,
            self.pose_sigma,
            self.heading_sigma,
        ]
        .iter()
        .all(|x| x.is_finite())
            && self.pose_sigma >= 0.0
            && self.heading_sigma >= 0.0
            && DriverStatus::from_code(self.status).is_some()
    }
}

/// The executor's state, published every cycle for monitors and tests.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::ExecutorStatus.v2")]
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
    /// Standard deviation of each robot's position estimate (each axis), m: what the
    /// clearance checks add to the margin, `k` times over (robots beyond `robots` are 0).
    pub position_sigma: [f64; MAX_ROBOTS],
    /// [`Mode`] code.
    pub mode: u32,
    /// Number of robots.
    pub robots: u32,
    /// Robot that caused the current hold, or -1: the fleet's hold, or, while the fleet
    /// is not held (`mode` not hold), the first robot held alone (with passing orders a
    /// robot whose feedback is stale or malformed, or whose driver reports a fault, is
    /// told to stand by itself).
    pub hold_robot: i32,
    /// [`HoldKind`] code of the hold's cause ([`HoldCause::code`]), 0 when not holding.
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
            position_sigma: [0.0; MAX_ROBOTS],
            mode: Mode::Hold as u32,
            robots,
            hold_robot: -1,
            hold_cause: 0,
            run_id: 0,
        }
    }
}

const _: () = assert!(core::mem::size_of::<Setpoint>() == 64);
const _: () = assert!(core::mem::size_of::<Feedback>() == 112);
const _: () = assert!(core::mem::size_of::<ExecutorStatus>() == 48 + 16 * MAX_ROBOTS + 24);

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn hold_codes_round_trip_in_name_order() {
        assert_eq!(HoldKind::from_code(0), None);
        assert_eq!(HoldKind::from_code(14), None);
        assert_eq!(HoldCause::name_of_code(0), None);
        for (i, kind) in HoldKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.code() as usize, i + 1);
            assert_eq!(HoldKind::from_code(kind.code()), Some(kind));
            assert_eq!(kind.name(), HoldCause::NAMES[i]);
            assert_eq!(kind.to_string(), HoldCause::NAMES[i]);
        }
        let causes = [
            HoldCause::NoFeedback(0),
            HoldCause::StaleFeedback(0),
            HoldCause::Malformed(0),
            HoldCause::DriverFault(0),
            HoldCause::Risk(0, 1),
            HoldCause::Clearance(0, 1),
            HoldCause::Stopped,
            HoldCause::Lost(0),
            HoldCause::Disobeying(0),
            HoldCause::OffPath(0),
            HoldCause::Replaced(0),
            HoldCause::Relocalised(0),
            HoldCause::Starting,
        ];
        for (cause, kind) in causes.into_iter().zip(HoldKind::ALL) {
            assert_eq!(cause.kind(), kind);
            assert_eq!(cause.code(), kind as u32);
            assert_eq!(cause.name(), kind.name());
        }
    }

    #[test]
    fn a_hold_is_described_with_the_robots_names() {
        let names: [heapless::String<32>; 2] = ["A1".try_into().unwrap(), "A2".try_into().unwrap()];
        let d = |c: HoldCause| c.describe(&names).to_string();
        assert_eq!(
            d(HoldCause::Clearance(0, 1)),
            "clearance after stopping below the margin between A1 and A2"
        );
        assert_eq!(
            d(HoldCause::StaleFeedback(1)),
            "feedback from A2 too old (driver stalled or dead)"
        );
        assert_eq!(
            d(HoldCause::Disobeying(5)),
            "? keeps moving while commanded to stand"
        );
        assert_eq!(d(HoldCause::Stopped), "stopped on request");
    }
}
