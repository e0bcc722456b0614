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

use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};
use paracord_shared::precedence::{Derivation, Precedence};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use clocks::Clocks;
use estimates::Estimates;
use monitor::{Limits, SlackTable};
use obeyed::Obeyed;
use observe::StandOrder;
use reorder::Reorder;
use rests::{stoppable_speed, Rests};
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

    /// One control cycle at time `now_ns` with the newest feedback received per robot
    /// since the last cycle (`None`: nothing new). Returns the setpoints to send.
    pub fn cycle(&mut self, now_ns: u64, feedback: &[Option<Feedback>]) -> &Output {
        let m = self.schedule.dim();
        // A clock that steps back must not make old reports look fresh.
        let now_ns = now_ns.max(self.last_now.unwrap_or(0));
        let dt = match self.last_now {
            Some(last) => (now_ns.saturating_sub(last) as f64 * 1e-9).min(0.1),
            None => 0.0,
        };
        self.last_now = Some(now_ns);
        let last_cmd: [f64; MAX_ROBOTS] = core::array::from_fn(|i| self.robots[i].last_cmd);
        self.obeyed.step(now_ns, dt, &last_cmd, m);
        for (i, fb) in feedback.iter().enumerate().take(m) {
            if let Some(fb) = fb {
                if self.robots[i].latest.is_none_or(|old| old.seq != fb.seq) {
                    // Into the robot's estimate (a malformed report is not).
                    if fb.is_well_formed() && fb.robot as usize == i {
                        let path = &self.schedule.paths[i];
                        let verdict = self.estimates.take(i, fb, path, now_ns, &self.config);
                        if verdict == paracord_shared::estimate::Verdict::Relocalised {
                            // Its estimate jumped, not the robot: a standing order is
                            // measured afresh from where it now is.
                            self.robots[i].stand = None;
                            self.robots[i].beyond = 0;
                        }
                    }
                    self.robots[i].fresh_ns = now_ns;
                    self.robots[i].reports = self.robots[i].reports.wrapping_add(1);
                }
                if fb.status == DriverStatus::Replaced as u32 {
                    self.robots[i].replaced = true;
                }
                self.robots[i].latest = Some(*fb);
            }
        }
        // Robots held alone, then the reported state, every cycle, held or not.
        self.isolate(now_ns);
        let seen = self.see(now_ns);
        for i in 0..m {
            if self.robots[i].latest.is_some() {
                self.check_stand(i, &seen);
            }
        }
        let fleet = self.schedule.fleet();
        let margin = self.schedule.margin;
        let closest = fleet.closest_at(&seen.poses);
        // The clearance the fleet will have while it stops: now, half way and stopped,
        // each pair's less k standard deviations of its two estimates.
        let (k, sigma) = (self.config.uncertainty_k, &seen.sigma[..m]);
        let at_stop = [
            fleet.closest_uncertain(&seen.stops, sigma, k),
            fleet.closest_uncertain(&seen.mids, sigma, k),
            fleet.closest_uncertain(&seen.poses, sigma, k),
        ]
        .into_iter()
        .min_by(|a, b| a.clearance.total_cmp(&b.clearance))
        .unwrap_or(closest);
        let risk = fleet.risk_at(&seen.poses, &seen.curvature[..m], &self.schedule.safety);
        let u = risk.potential;
        let clearance = closest.clearance;
        self.stats.max_u = self.stats.max_u.max(u);
        self.stats.min_clearance = self.stats.min_clearance.min(clearance);
        self.stats.min_stop_clearance = self.stats.min_stop_clearance.min(at_stop.clearance);
        let (lat_tol, head_tol) = (self.config.lateral_tolerance, self.config.heading_tolerance);
        let mut off_path = false;
        let mut off = [false; MAX_ROBOTS];
        let mut cause = self.feedback_fault(now_ns);
        for (i, off_i) in off.iter_mut().enumerate().take(m) {
            self.stats.max_lateral[i] = self.stats.max_lateral[i].max(seen.lateral[i].abs());
            // The heading as reported, less k of its standard deviation (the lateral
            // offset is the estimate's).
            let head = (seen.heading[i].abs() - k * seen.heading_sigma[i]).max(0.0);
            let lat = seen.lateral[i].abs();
            if lat > lat_tol || head > head_tol {
                off_path = true;
                *off_i = true;
                if cause.is_none() && (lat > 2.0 * lat_tol || head > 2.0 * head_tol) {
                    cause = Some(HoldCause::OffPath(i));
                }
            }
        }
        // A clearance hold is a protective stop, remembered across other causes: it ends
        // only once the gap after stopping is CLEARANCE_HYSTERESIS above the margin and the
        // pair has come to rest (but for a robot moved to recover), so that a robot
        // released at the edge or braking harder than assumed is not released and held
        // again cycle after cycle.
        // (Plus how much the pair's allowance grows until their next reports: released
        // just above a bound that then rises, a pair would be held again at once.)
        let hysteresis = match self.protective {
            Some((i, j)) => {
                let ahead = self
                    .estimates
                    .sigma_ahead(i, now_ns)
                    .hypot(self.estimates.sigma_ahead(j, now_ns));
                let swing = k * (ahead - seen.sigma[i].hypot(seen.sigma[j])).max(0.0);
                CLEARANCE_HYSTERESIS + swing
            }
            None => 0.0,
        };
        // Clearance and risk are judged whatever else holds the fleet, and outrank an
        // off-path hold (whose robot may be creeping back).
        let geometric = if clearance <= 0.0 {
            closest.pair.map(|(i, j)| HoldCause::Clearance(i, j))
        } else if at_stop.clearance < margin + hysteresis || at_stop.clearance <= 0.0 {
            at_stop.pair.map(|(i, j)| HoldCause::Clearance(i, j))
        } else if u > self.schedule.safety.u_max {
            risk.pair.map(|(i, j)| HoldCause::Risk(i, j))
        } else {
            None
        };
        if let Some(HoldCause::Clearance(i, j)) = geometric {
            self.protective = Some((i, j));
        } else if let Some((i, j)) = self.protective {
            let moving = |k: usize| {
                self.mover != Some(k) && seen.v[k].abs() >= AT_REST * self.schedule.max_speeds[k]
            };
            if !(moving(i) || moving(j)) {
                self.protective = None;
            }
        }
        if geometric.is_some() && (cause.is_none() || matches!(cause, Some(HoldCause::OffPath(_))))
        {
            cause = geometric;
        }
        if cause.is_none() {
            cause = self.protective.map(|(i, j)| HoldCause::Clearance(i, j));
        }
        if self.starting && cause.is_none() {
            cause = Some(HoldCause::Starting);
        }
        if self.stopped {
            cause = Some(HoldCause::Stopped);
        }
        // Hold bookkeeping.
        if cause != self.hold {
            self.mover = None;
            self.recovery_from = None;
            self.held_since_ns = cause.map(|_| now_ns);
            if let Some(c) = cause {
                self.stats.hold_count += 1;
                let _ = self.stats.holds.push(HoldRecord {
                    cause: c,
                    plan_time: self.tau,
                    cycles: 0,
                    recovered_by: None,
                    alone: false,
                });
            }
            self.hold = cause;
        }
        if cause.is_some() {
            self.stats.hold_cycles += 1;
            if let Some(last) = self.stats.holds.iter_mut().rev().find(|h| !h.alone) {
                if Some(last.cause) == cause {
                    last.cycles += 1;
                }
            }
        }
        // Recovery: a hold that every robot at rest would keep for ever.
        if let (Some(c), Some(since)) = (cause, self.held_since_ns) {
            let at_rest = (0..m).all(|i| seen.v[i].abs() < AT_REST * self.schedule.max_speeds[i]);
            let long = now_ns.saturating_sub(since) as f64 * 1e-9 >= RECOVER_AFTER;
            // A search that found no robot to move is tried again only after RECOVER_RETRY:
            // a failed walk is the most expensive thing a cycle can do.
            let due = !self.starting && (self.mover.is_some() || now_ns >= self.retry_ns);
            self.mover = if (at_rest && long || self.mover.is_some()) && due {
                let k = self.choose_mover(c, &seen);
                if k.is_none() {
                    self.retry_ns = now_ns + (RECOVER_RETRY * 1e9) as u64;
                }
                k
            } else {
                None
            };
            if let Some(k) = self.mover {
                if self.recovery_from.is_none_or(|(r, _)| r != k) {
                    self.recovery_from = Some((k, seen.s[k]));
                }
                self.stats.recovery_cycles += 1;
                if let Some(last) = self.stats.holds.iter_mut().rev().find(|h| !h.alone) {
                    last.recovered_by = Some(k);
                }
            }
        }
        self.learn_achieved(now_ns, dt, &seen);
        let orders = self.config.execution != Execution::Clock;
        let mut planned = [0.0f64; MAX_ROBOTS];
        for (i, p) in planned.iter_mut().enumerate().take(m) {
            *p = self.schedule.position_at(i, self.clocks.tau[i]);
        }
        let mut error = [0.0f64; MAX_ROBOTS];
        let mut lag = [0.0f64; MAX_ROBOTS];
        let mut worst_lag = 0.0f64;
        // How far each robot lags behind the plan, in metres of footprint motion.
        let (mut dev1, mut dev2) = (0.0f64, 0.0f64);
        for i in 0..m {
            if self.robots[i].latest.is_none() {
                continue;
            }
            error[i] = planned[i] - seen.s[i];
            self.stats.max_error[i] = self.stats.max_error[i].max(error[i].abs());
            worst_lag = worst_lag.max(error[i]);
            lag[i] = error[i].max(0.0);
            let dev = self.limits.lipschitz[i] * lag[i];
            if dev > dev1 {
                dev2 = dev1;
                dev1 = dev;
            } else if dev > dev2 {
                dev2 = dev;
            }
        }
        // Within STOP_SLOW_BAND of the stopping check's bound the fleet slows, so that its
        // stopping distances shrink before the bound is reached.
        let near_bound = at_stop.clearance < margin + STOP_SLOW_BAND;
        let warn = u > self.config.u_warn_fraction * self.schedule.safety.u_max;
        let slow = cause.is_none() && (off_path || near_bound || warn);
        // Who slows: the fleet with one clock; with passing orders the robots the cause
        // is about.
        let mut slowed = [false; MAX_ROBOTS];
        if slow {
            self.stats.slow_cycles += 1;
            let about = |pair: Option<(usize, usize)>, i: usize| {
                pair.is_some_and(|(a, b)| a == i || b == i)
            };
            for (i, sl) in slowed.iter_mut().enumerate().take(m) {
                *sl = !orders
                    || off[i]
                    || near_bound && about(at_stop.pair, i)
                    || warn && about(risk.pair, i);
            }
        }
        // Plan time slows past lag_tolerance (stopped at twice it): with one clock the
        // worst lag slows it for all, as does a lag that would bring the plan ahead within
        // LAG_BAND of the margin (see lag_rate); with passing orders each robot's own lag
        // slows its own plan time, and the orders keep the pairs apart.
        let tol = self.config.lag_tolerance;
        let pace = |lag: f64| (1.0 - (lag - tol) / tol).clamp(0.0, 1.0);
        let mut rate = [1.0f64; MAX_ROBOTS];
        if orders {
            for i in 0..m {
                rate[i] = pace(lag[i]);
            }
        } else {
            let slack_rate = self.lag_rate(&lag, dev1 + dev2);
            rate[..m].fill(pace(worst_lag).min(slack_rate));
        }
        if rate[..m].iter().any(|&r| r < 1.0 - 1e-9) && cause.is_none() {
            self.stats.lag_cycles += 1;
        }
        for i in 0..m {
            if slowed[i] {
                rate[i] = rate[i].min(self.config.slow_factor);
            }
            if cause.is_some() || self.robots[i].isolated.is_some() {
                rate[i] = 0.0;
            }
        }
        self.follow_pace(now_ns, dt, &rate[..m], cause.is_some());
        self.advance_clocks(&rate, dt, &seen);
        self.reorder(now_ns, &seen, cause.is_some());
        let makespan = self.schedule.makespan();
        // Arrival.
        if cause.is_none() && self.tau >= makespan {
            let arrived = (0..m).all(|i| {
                (self.schedule.paths[i].length() - seen.s[i]).abs() <= self.config.goal_tolerance
            });
            if arrived {
                self.finished = true;
            }
        }
        let mut v_plan = [0.0f64; MAX_ROBOTS];
        for i in 0..m {
            planned[i] = self.schedule.position_at(i, self.clocks.tau[i]);
            v_plan[i] = self.schedule.velocity_of(i, self.clocks.tau[i]);
        }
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
            let mut robot_mode = if mode == Mode::Slow && !slowed[i] {
                Mode::Run
            } else {
                mode
            };
            let v = if self.robots[i].isolated.is_some() && matches!(mode, Mode::Run | Mode::Slow) {
                robot_mode = Mode::Hold;
                0.0
            } else if matches!(mode, Mode::Run | Mode::Slow) {
                let e = planned[i] - seen.s[i];
                if e < -self.config.ahead_tolerance {
                    // Ahead of the plan: wait for it.
                    self.stats.ahead_cycles += 1;
                    0.0
                } else {
                    let c = self.config.max_correction * vmax;
                    // Feed-forward divided by what the robot makes of its commands.
                    let ff = self.clocks.rate[i] * v_plan[i] / self.robots[i].achieved;
                    let mut v = ff + (self.config.gain * e).clamp(-c, c);
                    // Never reverse unless the plan itself does.
                    if v_plan[i] >= 0.0 {
                        v = v.max(0.0);
                    }
                    // Never faster than it can still stop where the plan next rests it
                    // (catching up while the plan brakes it into a wait would run it on
                    // into the crossing the wait keeps clear): from its estimated position
                    // (moved on to now), reacting after the reaction time, and a robot
                    // that makes more of its commands than it is told, told that much less.
                    // And it can stop short of where its passing orders let it go.
                    let rest = self.rests.next(i, self.clocks.tau[i]);
                    let stop_by = rest.min(self.clocks.bound[i]);
                    let cap = stoppable_speed(
                        stop_by - seen.s[i],
                        self.limits.decel[i],
                        self.config.reaction(),
                    ) / self.robots[i].achieved.max(1.0);
                    if v > cap {
                        self.stats.braked_cycles += 1;
                        v = cap;
                    }
                    v.clamp(-vmax, vmax)
                }
            } else if mode == Mode::Hold && self.mover == Some(i) {
                robot_mode = Mode::Slow;
                self.config.max_correction * vmax
            } else {
                0.0
            };
            // Remember standing orders, to see whether they are obeyed.
            if v == 0.0 {
                if self.robots[i].stand.is_none() {
                    let speed = seen.v[i].abs().max(self.robots[i].last_cmd.abs());
                    let mut order =
                        StandOrder::at(seen.s[i], seen.poses[i].position, speed, seen.sigma[i]);
                    if isolate::frozen(self.robots[i].isolated) {
                        order.unseen = seen.v[i].abs() * self.config.feedback_timeout;
                    }
                    self.robots[i].stand = Some(order);
                }
            } else {
                self.robots[i].stand = None;
                self.robots[i].beyond = 0;
            }
            if (v - self.robots[i].last_cmd).abs() > STEADY_BAND * vmax {
                self.robots[i].steady_since_ns = now_ns;
            }
            self.robots[i].last_cmd = v;
            self.output.setpoints[i] = Setpoint {
                seq: self.seq,
                plan_time: self.clocks.tau[i],
                send_time_ns: 0,
                velocity: v,
                reference_s: planned[i],
                mode: robot_mode as u32,
                robot: i as u32,
                // The link stamps the run's and the schedule's identifiers.
                run_id: 0,
                schedule_id: 0,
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
        st.position_sigma = seen.sigma;
        st.mode = mode as u32;
        // The fleet's hold, else the first robot held alone (the mode then not hold).
        let shown = cause.or_else(|| self.robots[..m].iter().find_map(|r| r.isolated));
        st.hold_robot = shown.map(|c| c.robot()).unwrap_or(-1);
        st.hold_cause = shown.map(|c| c.code()).unwrap_or(0);
        &self.output
    }
}
