//! The executor's decision, one control cycle at a time: a pure function of the time, the
//! schedule and the newest feedback (read, update, write with time as an argument, as in
//! ros2_control). Nothing here allocates after [`Executor::new`], reads a clock or does I/O.
//!
//! Each cycle, held or not, it reads the newest report per robot (its pose, speed and the
//! pose's projection onto its path), the planned state at plan time tau, and computes
//! clearance and `U_rep` at the reported poses with the same `paracord_shared` functions
//! the planner used (docs/executing.md, "How the monitor keeps robots apart", explains it
//! all):
//!
//! - nominal: tau advances with real time; setpoint = planned velocity (divided by the
//!   fraction of its commands the robot is seen to achieve) plus a bounded correction;
//! - tau slows where a robot's lag, kept as it is, would bring the plan within
//!   `LAG_BAND` of the margin over the slack horizon, and in any case past `lag_tolerance`;
//!   a robot ahead of its plan is told to wait;
//! - each robot's position is estimated from its reports (a Kalman filter, `estimates`),
//!   whose gate skips lone outliers: feedback missing, stale, malformed, faulty, a robot
//!   lost (reports that agree with nothing) or relocalised (for `relocalisation_hold`), or
//!   moving while told to stand: hold, naming the robot;
//! - lateral or heading error past its tolerance: slow; past twice it: hold;
//! - contact, or a clearance below the margin plus `uncertainty_k` standard deviations
//!   of the pair's estimates now, half way through stopping or stopped: a protective hold,
//!   and within `STOP_SLOW_BAND` above that bound: slow (the stopping distances shrink
//!   before the bound is reached); `U_rep` above `U_max`: hold, above `u_warn`: slow;
//! - a clearance, risk or off-path hold with every robot at rest: one robot is moved on
//!   alone if that opens the gap;
//! - done when tau has reached the makespan and every robot is at its goal.

mod clocks;
mod config;
mod cycle;
mod estimates;
mod hold;
mod isolate;
pub mod monitor;
mod noise;
mod obeyed;
mod observe;
mod pace;
mod recovery;
mod reorder;
mod rests;
mod robot;
mod stats;

pub use config::{
    out_of_range, range_of, short, Config, ConfigError, Execution, OutOfRange, MIN_TIMEOUT_PERIODS,
    RANGES,
};
pub use hold::{HoldRecord, MAX_HOLD_RECORDS};
pub use noise::{NamedNoise, RobotName, RobotNoise, MAX_NAMED};
pub use paracord_shared::msg::{HoldCause, HoldDescription, HoldKind};
pub use reorder::{RescheduleRecord, MAX_RESCHEDULE_RECORDS};
pub use stats::Stats;

use paracord_shared::msg::{ExecutorStatus, Feedback, Setpoint};
use paracord_shared::precedence::{Derivation, Precedence};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use clocks::Clocks;
use estimates::Estimates;
use monitor::{Limits, SlackTable};
use obeyed::Obeyed;
use reorder::Reorder;
use rests::Rests;
use robot::RobotState;

/// The output of a cycle.
#[derive(Clone, Debug)]
pub struct Output {
    /// One setpoint per robot (the first `dim` are used).
    pub setpoints: [Setpoint; MAX_ROBOTS],
    /// The executor's status.
    pub status: ExecutorStatus,
}

const ZERO_SETPOINT: Setpoint = Setpoint::hold(0);

/// A robot's speed below this fraction of its top speed counts as standing.
const AT_REST: f64 = 0.02;
/// A hold on clearance, risk or off path lasts this long with every robot at rest before
/// a robot is moved to recover, s.
const RECOVER_AFTER: f64 = 0.3;
/// A clearance hold lasts until the clearance after stopping is this far above the
/// margin, m.
const CLEARANCE_HYSTERESIS: f64 = 0.01;
/// The fleet slows when its clearance after stopping, less the uncertainty allowance,
/// comes within this of the margin, m.
const STOP_SLOW_BAND: f64 = 0.03;
/// Plan time slows when the lagged plan comes within this of the margin, m.
const LAG_BAND: f64 = 0.01;
/// A command that changes by more than this fraction of top speed is not steady.
const STEADY_BAND: f64 = 0.02;
/// A search for a robot to move that found none is repeated after this, s.
const RECOVER_RETRY: f64 = 0.1;

/// The executor's state between cycles.
pub struct Executor {
    schedule: Box<Schedule>,
    config: Config,
    limits: Limits,
    slack: SlackTable,
    rests: Rests,
    tau: f64,
    clocks: Clocks,
    reorder: Reorder,
    last_now: Option<u64>,
    seq: u64,
    /// Each robot's state between cycles.
    robots: [RobotState; MAX_ROBOTS],
    estimates: Estimates,
    protective: Option<(usize, usize)>,
    /// What the commands since did to each robot's speed (see `obeyed`).
    obeyed: Obeyed,
    held_since_ns: Option<u64>,
    mover: Option<usize>,
    recovery_from: Option<(usize, f64)>,
    retry_ns: u64,
    hold: Option<HoldCause>,
    finished: bool,
    stopped: bool,
    /// Before the run starts (see [`Executor::hold_until_start`]).
    starting: bool,
    output: Output,
    stats: Stats,
}

impl Executor {
    /// An executor for a decoded, non-empty schedule (samples the plan's clearance slack
    /// here, before any cycle).
    pub fn new(schedule: Box<Schedule>, config: Config) -> Result<Executor, ConfigError> {
        config.validate()?;
        if schedule.is_empty() {
            return Err(ConfigError::EmptySchedule);
        }
        let status = ExecutorStatus::initial(schedule.dim() as u32);
        let limits = Limits::new(&schedule, &config);
        let slack = SlackTable::new(&schedule, config.slack_horizon);
        let rests = Rests::new(&schedule);
        let noise = config.noise_of(&schedule.names)?;
        let estimates = Estimates::new(&schedule, &limits, &config, &noise);
        let obeyed = Obeyed::new(&schedule, &limits);
        // Kept out of the slow band of the risk too, so that a robot waiting at its step
        // slows no one.
        let how = Derivation {
            risk: config.u_warn_fraction,
            ..Derivation::default()
        };
        let derived =
            Precedence::derive(&schedule, how).and_then(|p| p.check(&schedule).map(|_| p));
        let precedence = match (config.execution, derived) {
            (Execution::Orders | Execution::Reschedule, Err(e)) => {
                return Err(ConfigError::Orders(e))
            }
            // With one clock the orders only cap each robot's command at where it can
            // still stop short of the robots it lets pass first, as they actually are
            // (a schedule that reverses has none).
            (Execution::Clock, _) if !config.clock_caps => None,
            (_, derived) => derived.ok(),
        };
        let worker = match (&precedence, config.execution) {
            (Some(p), Execution::Reschedule) => crate::reschedule::Worker::start(&schedule, p),
            _ => None,
        };
        let clocks = Clocks::new(&schedule, precedence);
        Ok(Executor {
            schedule,
            config,
            limits,
            slack,
            rests,
            tau: 0.0,
            clocks,
            reorder: Reorder::new(worker),
            last_now: None,
            seq: 0,
            robots: [RobotState::NEW; MAX_ROBOTS],
            estimates,
            protective: None,
            obeyed,
            held_since_ns: None,
            mover: None,
            recovery_from: None,
            retry_ns: 0,
            hold: None,
            finished: false,
            stopped: false,
            starting: false,
            output: Output {
                setpoints: [ZERO_SETPOINT; MAX_ROBOTS],
                status,
            },
            stats: Stats::new(),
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

    /// The longest time any robot needs to stop from its top speed, by the monitor's model
    /// of its braking (the schedule's `max_decel`, or `stop_time` without one), s.
    pub fn stop_time(&self) -> f64 {
        (0..self.schedule.dim())
            .map(|i| self.schedule.max_speeds[i] / self.limits.decel[i])
            .fold(0.0, f64::max)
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

    /// The robot being moved to recover from the current hold, if any.
    pub fn recovering(&self) -> Option<usize> {
        self.mover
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

    /// Holds every robot from now on (cause [`HoldCause::Starting`], or the feedback fault
    /// that names a robot) and never moves one to recover: an executor that waits for its
    /// drivers before the run, until [`Executor::ready`].
    pub fn hold_until_start(&mut self) {
        self.starting = true;
    }

    /// True when at the last cycle every robot's newest report was within
    /// `feedback_timeout`: all at the same moment, the condition for a run to start.
    pub fn ready(&self) -> bool {
        self.last_now
            .is_some_and(|now| self.silent_robots(now).is_empty())
    }

    /// The statistics of robot `i`'s reports against its position estimate: how many
    /// were fused, skipped as outliers, relocalised or found lost, and their normalised
    /// innovations.
    pub fn innovations(&self, i: usize) -> &paracord_shared::estimate::Innovations {
        self.estimates.innovations(i.min(MAX_ROBOTS - 1))
    }

    /// Robot `i`'s position estimate at `now_ns`: its position along the path (m, within
    /// the path's ends) and the standard deviation of its position (m); `None` before its
    /// first report.
    pub fn estimate(&self, i: usize, now_ns: u64) -> Option<(f64, f64)> {
        let path = self.schedule.paths.get(i)?;
        self.estimates
            .at(i, path, now_ns, 0.0)
            .map(|seen| (seen.s, seen.sigma))
    }

    /// The newest feedback of robot `i`.
    pub fn latest_feedback(&self, i: usize) -> Option<Feedback> {
        self.robots.get(i).and_then(|r| r.latest)
    }

    /// The plan's smallest clearance over the slack horizon from plan time `tau`, m.
    pub fn plan_slack(&self, tau: f64) -> f64 {
        self.slack.at(tau)
    }

    /// Takes over the newest feedback `other` has seen, with the times it arrived, so that
    /// an executor started after a waiting one does not hold the fleet in its first cycle
    /// for a driver whose next report is still on its way.
    pub fn adopt_feedback(&mut self, other: &Executor) {
        for (mine, theirs) in self.robots.iter_mut().zip(&other.robots) {
            mine.latest = theirs.latest;
            mine.fresh_ns = theirs.fresh_ns;
            mine.replaced = theirs.replaced;
        }
        self.estimates = other.estimates;
        // Setpoint numbers go on from the waiting one's: a driver that orders setpoints by
        // number must not take the run's first ones for stale.
        self.seq = other.seq;
    }

    /// Takes over from `old`, the executor of the schedule this one's revises, at its
    /// handover: the newest feedback and the estimates (a robot whose path `changed` was
    /// parked at its old path's end, where its new one starts), what each robot was told
    /// and makes of its commands, the statistics and the setpoint numbers; each robot's
    /// plan time is its old one less `from` (the old plan time this revision's time 0 is),
    /// so a robot behind or ahead of where the revision was planned stays so, and 0 for a
    /// robot whose path changed (its new path's motion starts at the revision's start). Call it
    /// before the new executor's first cycle, at the handover.
    pub fn take_over(&mut self, old: &Executor, from: &[f64], changed: &[bool]) {
        self.adopt_feedback(old);
        let m = self.schedule.dim().min(old.schedule.dim());
        for i in 0..m {
            let mine = &mut self.robots[i];
            let theirs = &old.robots[i];
            mine.disobeying = theirs.disobeying;
            mine.last_cmd = theirs.last_cmd;
            mine.steady_since_ns = theirs.steady_since_ns;
            mine.achieved = theirs.achieved;
            mine.reports = theirs.reports;
            if changed.get(i).copied().unwrap_or(false) {
                let ds = -old.schedule.paths[i].length();
                self.estimates.restart(i);
                if let Some(fb) = &mut mine.latest {
                    fb.s = (fb.s + ds).max(0.0);
                }
            }
            let f = from.get(i).copied().unwrap_or(0.0);
            self.clocks.tau[i] = if changed.get(i).copied().unwrap_or(false) {
                0.0
            } else {
                (old.clocks.tau[i] - f).max(0.0)
            };
        }
        self.tau = self.clocks.tau[..m]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        if self.config.execution == Execution::Clock {
            self.clocks.tau[..m].fill(self.tau);
        }
        self.last_now = old.last_now;
        self.stats = old.stats.clone();
        self.output = old.output.clone();
        self.starting = false;
    }

    /// Starts plan time where the robots are: at the earliest time at which the plan has
    /// some robot at its reported position, so that no robot is behind the plan and those
    /// ahead of it wait for it. That is 0 for robots at their starts; an executor started
    /// after a crash, with robots stopped part way, resumes the plan there. Call it before
    /// the first cycle, after [`Executor::adopt_feedback`].
    pub fn start_where_robots_are(&mut self) {
        let m = self.schedule.dim();
        let mut tau = self.schedule.makespan();
        for i in 0..m {
            let s = self.robots[i]
                .latest
                .filter(|fb| fb.is_well_formed())
                .map(|fb| fb.s)
                .unwrap_or(0.0);
            let own = self
                .schedule
                .time_reaching(i, s - self.config.goal_tolerance)
                .max(0.0);
            // With passing orders each robot resumes its own plan where it stands.
            self.clocks.tau[i] = own;
            tau = tau.min(own);
        }
        self.tau = tau.max(0.0);
        if self.config.execution == Execution::Clock {
            self.clocks.tau[..m].fill(self.tau);
        }
    }

    /// Robots with no feedback, or none newer than the timeout, at `now_ns`.
    pub fn silent_robots(&self, now_ns: u64) -> heapless::Vec<usize, MAX_ROBOTS> {
        let timeout_ns = (self.config.feedback_timeout * 1e9) as u64;
        let mut out = heapless::Vec::new();
        for i in 0..self.schedule.dim() {
            if self.robots[i].latest.is_none()
                || now_ns.saturating_sub(self.robots[i].fresh_ns) > timeout_ns
            {
                let _ = out.push(i);
            }
        }
        out
    }

    /// Counts a missed deadline in the status.
    pub fn count_overrun(&mut self, missed: u64) {
        self.output.status.overruns += missed;
    }
}
