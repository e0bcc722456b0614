//! The executor's decision, one control cycle at a time: a pure function of the time, the
//! schedule and the newest feedback (read, update, write with time as an argument, as in
//! ros2_control). Nothing here allocates after [`Executor::new`], reads a clock or does I/O.
//!
//! Each cycle it reads the newest feedback per robot, the planned state at plan time tau,
//! each tracking error, and `U_rep` and footprint clearance at the *actual* coordination
//! state, computed by the same `paracord_shared` functions the planner used. Then:
//!
//! - nominal: tau advances with real time; setpoint = planned velocity plus a bounded
//!   correction toward the planned position;
//! - a robot lags by more than `lag_tolerance`: tau slows, and stops at twice the tolerance,
//!   so the whole fleet stays on the planned coordination path (which is collision-free at
//!   any pace) and every crossing keeps its planned order;
//! - `U_rep` at the actual state above `u_warn`: slow; above `U_max`, or a clearance below
//!   the margin: hold (every setpoint zero);
//! - feedback missing, older than `feedback_timeout`, malformed or reporting a fault: hold,
//!   naming the robot;
//! - done when tau has reached the makespan and every robot is at its goal.

use std::fmt;

use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

/// Tuning of the control policy (see `config/runtime/executor.toml` for the defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Control rate, Hz (1 to 1000).
    pub rate_hz: f64,
    /// Tracking error beyond which tau slows down, m; at twice this it stops.
    pub lag_tolerance: f64,
    /// Gain of the correction toward the planned position, 1/s.
    pub gain: f64,
    /// Largest correction, as a fraction of the robot's top speed.
    pub max_correction: f64,
    /// Feedback older than this holds the fleet, s.
    pub feedback_timeout: f64,
    /// Above `u_warn_fraction * U_max` at the actual state the fleet slows.
    pub u_warn_fraction: f64,
    /// Pace of tau while slowed (0 to 1).
    pub slow_factor: f64,
    /// A robot within this of its goal has arrived, m.
    pub goal_tolerance: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            rate_hz: 100.0,
            lag_tolerance: 0.1,
            gain: 2.0,
            max_correction: 0.25,
            feedback_timeout: 0.1,
            u_warn_fraction: 0.7,
            slow_factor: 0.5,
            goal_tolerance: 0.02,
        }
    }
}

/// A configuration value out of range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError(pub &'static str);

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "executor configuration: {}", self.0)
    }
}

impl std::error::Error for ConfigError {}

impl Config {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !(pos(self.rate_hz) && self.rate_hz <= 1000.0) {
            return Err(ConfigError("rate_hz must be in (0, 1000]"));
        }
        if !pos(self.lag_tolerance) || !pos(self.feedback_timeout) || !pos(self.goal_tolerance) {
            return Err(ConfigError(
                "lag_tolerance, feedback_timeout and goal_tolerance must be > 0",
            ));
        }
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        if !(non_negative(self.gain) && non_negative(self.max_correction)) {
            return Err(ConfigError("gain and max_correction must be >= 0"));
        }
        let fraction = |x: f64| x > 0.0 && x <= 1.0;
        if !(fraction(self.u_warn_fraction) && fraction(self.slow_factor)) {
            return Err(ConfigError(
                "u_warn_fraction and slow_factor must be in (0, 1]",
            ));
        }
        Ok(())
    }

    /// The control period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
}

/// Why the fleet is held.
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
    /// Two footprints are closer than the margin at the actual state.
    Clearance(usize, usize),
    /// Stopped on request (a signal).
    Stopped,
}

impl HoldCause {
    /// Wire code for [`ExecutorStatus::hold_cause`].
    pub fn code(&self) -> u32 {
        match self {
            HoldCause::NoFeedback(_) => 1,
            HoldCause::StaleFeedback(_) => 2,
            HoldCause::Malformed(_) => 3,
            HoldCause::DriverFault(_) => 4,
            HoldCause::Risk(..) => 5,
            HoldCause::Clearance(..) => 6,
            HoldCause::Stopped => 7,
        }
    }

    /// The robot it names (the first of a pair), or -1.
    pub fn robot(&self) -> i32 {
        match *self {
            HoldCause::NoFeedback(i)
            | HoldCause::StaleFeedback(i)
            | HoldCause::Malformed(i)
            | HoldCause::DriverFault(i)
            | HoldCause::Risk(i, _)
            | HoldCause::Clearance(i, _) => i as i32,
            HoldCause::Stopped => -1,
        }
    }

    /// A description naming the robots.
    pub fn describe(&self, names: &[heapless::String<32>]) -> String {
        let n = |i: usize| names.get(i).map(|s| s.as_str()).unwrap_or("?").to_string();
        match *self {
            HoldCause::NoFeedback(i) => format!("no feedback from {}", n(i)),
            HoldCause::StaleFeedback(i) => {
                format!("feedback from {} too old (driver stalled or dead)", n(i))
            }
            HoldCause::Malformed(i) => format!("malformed feedback from {}", n(i)),
            HoldCause::DriverFault(i) => format!("driver of {} reports a fault", n(i)),
            HoldCause::Risk(i, j) => format!("U_rep above U_max between {} and {}", n(i), n(j)),
            HoldCause::Clearance(i, j) => {
                format!("clearance below the margin between {} and {}", n(i), n(j))
            }
            HoldCause::Stopped => "stopped on request".to_string(),
        }
    }
}

/// One hold, for the summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldRecord {
    /// Why.
    pub cause: HoldCause,
    /// Plan time when it began, s.
    pub plan_time: f64,
    /// Cycles it lasted (so far).
    pub cycles: u64,
}

/// Largest number of distinct holds recorded for the summary (later ones are counted).
pub const MAX_HOLD_RECORDS: usize = 64;

/// What the executor saw over a run.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Cycles run.
    pub cycles: u64,
    /// Largest |tracking error| per robot, m.
    pub max_error: [f64; MAX_ROBOTS],
    /// Largest `U_rep` at the actual state.
    pub max_u: f64,
    /// Smallest clearance at the actual state, m.
    pub min_clearance: f64,
    /// Cycles spent slowed.
    pub slow_cycles: u64,
    /// Cycles spent holding.
    pub hold_cycles: u64,
    /// Holds in order (the first [`MAX_HOLD_RECORDS`]).
    pub holds: heapless::Vec<HoldRecord, MAX_HOLD_RECORDS>,
    /// Holds that began, including those not recorded.
    pub hold_count: u64,
}

/// The output of a cycle.
#[derive(Clone, Debug)]
pub struct Output {
    /// One setpoint per robot (the first `dim` are used).
    pub setpoints: [Setpoint; MAX_ROBOTS],
    /// The executor's status.
    pub status: ExecutorStatus,
}

const ZERO_SETPOINT: Setpoint = Setpoint::hold(0);

/// The executor's state between cycles.
pub struct Executor {
    schedule: Box<Schedule>,
    config: Config,
    tau: f64,
    last_now: Option<u64>,
    seq: u64,
    latest: [Option<Feedback>; MAX_ROBOTS],
    fresh_ns: [u64; MAX_ROBOTS],
    hold: Option<HoldCause>,
    finished: bool,
    stopped: bool,
    output: Output,
    stats: Stats,
}

impl Executor {
    /// An executor for a decoded, non-empty schedule.
    pub fn new(schedule: Box<Schedule>, config: Config) -> Result<Executor, ConfigError> {
        config.validate()?;
        if schedule.is_empty() {
            return Err(ConfigError("the schedule is empty"));
        }
        let status = ExecutorStatus::initial(schedule.dim() as u32);
        Ok(Executor {
            schedule,
            config,
            tau: 0.0,
            last_now: None,
            seq: 0,
            latest: [None; MAX_ROBOTS],
            fresh_ns: [0; MAX_ROBOTS],
            hold: None,
            finished: false,
            stopped: false,
            output: Output {
                setpoints: [ZERO_SETPOINT; MAX_ROBOTS],
                status,
            },
            stats: Stats {
                cycles: 0,
                max_error: [0.0; MAX_ROBOTS],
                max_u: 0.0,
                min_clearance: f64::INFINITY,
                slow_cycles: 0,
                hold_cycles: 0,
                holds: heapless::Vec::new(),
                hold_count: 0,
            },
        })
    }

    /// The schedule being followed.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Plan time tau, s.
    pub fn plan_time(&self) -> f64 {
        self.tau
    }

    /// True once every robot has reached its goal at the end of the plan.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The current hold, if any.
    pub fn hold(&self) -> Option<HoldCause> {
        self.hold
    }

    /// What the run has seen so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The last cycle's output.
    pub fn output(&self) -> &Output {
        &self.output
    }

    /// From now on every setpoint is zero with mode stop (on SIGINT or SIGTERM).
    pub fn stop(&mut self) {
        self.stopped = true;
    }

    /// The newest feedback of robot `i`.
    pub fn latest_feedback(&self, i: usize) -> Option<Feedback> {
        self.latest.get(i).copied().flatten()
    }

    /// Takes over the newest feedback `other` has seen, with the times it arrived, so that
    /// an executor started after a waiting one does not hold the fleet in its first cycle
    /// for a driver whose next report is still on its way.
    pub fn adopt_feedback(&mut self, other: &Executor) {
        self.latest = other.latest;
        self.fresh_ns = other.fresh_ns;
    }

    /// Robots with no feedback, or none newer than the timeout, at `now_ns`.
    pub fn silent_robots(&self, now_ns: u64) -> heapless::Vec<usize, MAX_ROBOTS> {
        let timeout_ns = (self.config.feedback_timeout * 1e9) as u64;
        let mut out = heapless::Vec::new();
        for i in 0..self.schedule.dim() {
            if self.latest[i].is_none() || now_ns.saturating_sub(self.fresh_ns[i]) > timeout_ns {
                let _ = out.push(i);
            }
        }
        out
    }

    /// Counts a missed deadline in the status.
    pub fn count_overrun(&mut self, missed: u64) {
        self.output.status.overruns += missed;
    }

    fn feedback_fault(&self, now_ns: u64) -> Option<HoldCause> {
        let timeout_ns = (self.config.feedback_timeout * 1e9) as u64;
        for i in 0..self.schedule.dim() {
            let Some(fb) = self.latest[i] else {
                return Some(HoldCause::NoFeedback(i));
            };
            if !fb.is_well_formed() || fb.robot as usize != i {
                return Some(HoldCause::Malformed(i));
            }
            if now_ns.saturating_sub(self.fresh_ns[i]) > timeout_ns {
                return Some(HoldCause::StaleFeedback(i));
            }
            if DriverStatus::from_code(fb.status) == Some(DriverStatus::Fault) {
                return Some(HoldCause::DriverFault(i));
            }
        }
        None
    }

    /// One control cycle at time `now_ns` with the newest feedback received per robot
    /// since the last cycle (`None`: nothing new). Returns the setpoints to send.
    pub fn cycle(&mut self, now_ns: u64, feedback: &[Option<Feedback>]) -> &Output {
        let m = self.schedule.dim();
        let dt = match self.last_now {
            Some(last) => (now_ns.saturating_sub(last) as f64 * 1e-9).min(0.1),
            None => 0.0,
        };
        self.last_now = Some(now_ns);
        for (i, fb) in feedback.iter().enumerate().take(m) {
            if let Some(fb) = fb {
                if self.latest[i].is_none_or(|old| old.seq != fb.seq) {
                    self.fresh_ns[i] = now_ns;
                }
                self.latest[i] = Some(*fb);
            }
        }
        let mut actual = [0.0f64; MAX_ROBOTS];
        let mut cause = self.feedback_fault(now_ns);
        let mut u = 0.0;
        let mut clearance = f64::INFINITY;
        if cause.is_none() {
            for (a, fb) in actual.iter_mut().zip(&self.latest).take(m) {
                *a = fb.map(|f| f.s).unwrap_or(0.0);
            }
            let fleet = self.schedule.fleet();
            let risk = fleet.risk(&actual[..m], &self.schedule.safety);
            let closest = fleet.closest(&actual[..m]);
            u = risk.potential;
            clearance = closest.clearance;
            self.stats.max_u = self.stats.max_u.max(u);
            self.stats.min_clearance = self.stats.min_clearance.min(clearance);
            if clearance < self.schedule.margin {
                let (i, j) = closest.pair.unwrap_or((0, 1));
                cause = Some(HoldCause::Clearance(i, j));
            } else if u > self.schedule.safety.u_max {
                let (i, j) = risk.pair.unwrap_or((0, 1));
                cause = Some(HoldCause::Risk(i, j));
            }
        }
        if self.stopped {
            cause = Some(HoldCause::Stopped);
        }
        // Hold bookkeeping.
        if cause != self.hold {
            if let Some(c) = cause {
                self.stats.hold_count += 1;
                let _ = self.stats.holds.push(HoldRecord {
                    cause: c,
                    plan_time: self.tau,
                    cycles: 0,
                });
            }
            self.hold = cause;
        }
        if cause.is_some() {
            self.stats.hold_cycles += 1;
            if let Some(last) = self.stats.holds.last_mut() {
                if Some(last.cause) == cause {
                    last.cycles += 1;
                }
            }
        }
        let mut planned = [0.0f64; MAX_ROBOTS];
        self.schedule.state_at(self.tau, &mut planned[..m]);
        let mut error = [0.0f64; MAX_ROBOTS];
        let mut worst_lag = 0.0f64;
        if self.feedback_fault(now_ns).is_none() {
            for i in 0..m {
                error[i] = planned[i] - actual[i];
                self.stats.max_error[i] = self.stats.max_error[i].max(error[i].abs());
                worst_lag = worst_lag.max(error[i]);
            }
        }
        let slow = cause.is_none() && u > self.config.u_warn_fraction * self.schedule.safety.u_max;
        if slow {
            self.stats.slow_cycles += 1;
        }
        let tol = self.config.lag_tolerance;
        let mut rate = (1.0 - (worst_lag - tol) / tol).clamp(0.0, 1.0);
        if slow {
            rate = rate.min(self.config.slow_factor);
        }
        if cause.is_some() {
            rate = 0.0;
        }
        let makespan = self.schedule.makespan();
        self.tau = (self.tau + rate * dt).min(makespan);
        // Arrival.
        if cause.is_none() && self.tau >= makespan {
            let arrived = (0..m).all(|i| {
                (self.schedule.paths[i].length() - actual[i]).abs() <= self.config.goal_tolerance
            });
            if arrived {
                self.finished = true;
            }
        }
        self.schedule.state_at(self.tau, &mut planned[..m]);
        let mut v_plan = [0.0f64; MAX_ROBOTS];
        self.schedule.velocity_at(self.tau, &mut v_plan[..m]);
        let mode = if self.finished || self.stopped {
            Mode::Stop
        } else if cause.is_some() {
            Mode::Hold
        } else if slow {
            Mode::Slow
        } else {
            Mode::Run
        };
        self.seq += 1;
        for i in 0..m {
            let vmax = self.schedule.max_speeds[i];
            let v = if matches!(mode, Mode::Run | Mode::Slow) {
                let e = planned[i] - actual[i];
                let c = self.config.max_correction * vmax;
                let mut v = rate * v_plan[i] + (self.config.gain * e).clamp(-c, c);
                // Never reverse unless the plan itself does.
                if v_plan[i] >= 0.0 {
                    v = v.max(0.0);
                }
                v.clamp(-vmax, vmax)
            } else {
                0.0
            };
            self.output.setpoints[i] = Setpoint {
                seq: self.seq,
                plan_time: self.tau,
                send_time_ns: 0,
                velocity: v,
                reference_s: planned[i],
                mode: mode as u32,
                robot: i as u32,
            };
        }
        self.stats.cycles += 1;
        let st = &mut self.output.status;
        st.cycle = self.stats.cycles;
        st.time_ns = now_ns;
        st.plan_time = self.tau;
        st.u_rep = u;
        st.min_clearance = clearance;
        st.tracking_error = error;
        st.mode = mode as u32;
        st.hold_robot = cause.map(|c| c.robot()).unwrap_or(-1);
        st.hold_cause = cause.map(|c| c.code()).unwrap_or(0);
        &self.output
    }
}
