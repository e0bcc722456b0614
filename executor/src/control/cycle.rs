//! One control cycle in its phases, as ros2_control reads, updates and writes with time as
//! an argument: [`Executor::ingest`] (the newest reports into each robot's estimate),
//! [`Executor::judge`] (the fleet's clearance now and after stopping, its risk, how far
//! each robot is off its path, and what holds it), [`Executor::hold_and_recover`] (hold
//! bookkeeping, and the robot to move when a hold would last for ever), [`Executor::pace`]
//! (each robot's plan time: its lag, the slow-downs, the passing orders, rescheduling,
//! arrival) and [`Executor::command`] (each robot's setpoint), then the status.

use paracord_shared::fleet::{Closest, Risk};
use paracord_shared::msg::{DriverStatus, Feedback, HoldCause, Mode, Setpoint};
use paracord_shared::MAX_ROBOTS;

use super::hold::HoldRecord;
use super::observe::{Seen, StandOrder};
use super::rests::stoppable_speed;
use super::{isolate, Execution, Executor, Output};
use super::{
    AT_REST, CLEARANCE_HYSTERESIS, RECOVER_AFTER, RECOVER_RETRY, STEADY_BAND, STOP_SLOW_BAND,
};

/// What [`Executor::judge`] found: the fleet as seen, and what holds it.
struct Judgement {
    /// The reported state, moved on to now.
    seen: Seen,
    /// The closest pair now.
    closest: Closest,
    /// The closest pair while the fleet stops (now, half way, stopped), less each pair's
    /// uncertainty.
    at_stop: Closest,
    /// The fleet's risk at the seen poses.
    risk: Risk,
    /// Some robot is beyond its lateral or heading tolerance.
    off_path: bool,
    /// Which robots are.
    off: [bool; MAX_ROBOTS],
    /// What holds the fleet, if anything.
    cause: Option<HoldCause>,
}

/// What [`Executor::pace`] decided for the command.
struct Paced {
    /// The fleet (or some robots of it) slows.
    slow: bool,
    /// Which robots slow.
    slowed: [bool; MAX_ROBOTS],
    /// Each robot's tracking error at the start of the cycle (planned less seen), m.
    error: [f64; MAX_ROBOTS],
}

impl Executor {
    /// One control cycle at time `now_ns` with the newest feedback received per robot
    /// since the last cycle (`None`: nothing new). Returns the setpoints to send.
    pub fn cycle(&mut self, now_ns: u64, feedback: &[Option<Feedback>]) -> &Output {
        let (now_ns, dt) = self.ingest(now_ns, feedback);
        let judged = self.judge(now_ns);
        self.hold_and_recover(now_ns, &judged);
        let paced = self.pace(now_ns, dt, &judged);
        let mode = self.command(now_ns, &judged, &paced);
        self.stats.cycles += 1;
        let m = self.schedule.dim();
        let st = &mut self.output.status;
        st.cycle = self.stats.cycles;
        st.time_ns = now_ns;
        st.plan_time = self.tau;
        st.u_rep = judged.risk.potential;
        st.min_clearance = judged.closest.clearance;
        st.tracking_error = paced.error;
        st.position_sigma = judged.seen.sigma;
        st.mode = mode as u32;
        // The fleet's hold, else the first robot held alone (the mode then not hold).
        let shown = judged
            .cause
            .or_else(|| self.robots[..m].iter().find_map(|r| r.isolated));
        st.hold_robot = shown.map(|c| c.robot()).unwrap_or(-1);
        st.hold_cause = shown.map(|c| c.code()).unwrap_or(0);
        &self.output
    }

    /// Takes the new reports (into each robot's estimate, a malformed one not), and
    /// returns the cycle's time (never before the last cycle's) and the step since it, s.
    fn ingest(&mut self, now_ns: u64, feedback: &[Option<Feedback>]) -> (u64, f64) {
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
        (now_ns, dt)
    }

    /// The fleet as seen at `now_ns` and what holds it: feedback faults, clearance now and
    /// after stopping, risk, off path, the protective stop, the start and a stop.
    fn judge(&mut self, now_ns: u64) -> Judgement {
        let m = self.schedule.dim();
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
        Judgement {
            seen,
            closest,
            at_stop,
            risk,
            off_path,
            off,
            cause,
        }
    }

    /// Records a hold as it begins and counts its cycles; when a hold that every robot at
    /// rest would keep for ever has lasted RECOVER_AFTER, chooses the robot to move.
    fn hold_and_recover(&mut self, now_ns: u64, judged: &Judgement) {
        let m = self.schedule.dim();
        let (cause, seen) = (judged.cause, &judged.seen);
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
                let k = self.choose_mover(c, seen);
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
    }

    /// Each robot's plan time: slowed by its lag (with one clock the fleet's worst, and
    /// where the lagged plan nears the margin), by the slow-downs of the cycle's judgement,
    /// stopped by a hold; then the passing orders, rescheduling and arrival.
    fn pace(&mut self, now_ns: u64, dt: f64, judged: &Judgement) -> Paced {
        let m = self.schedule.dim();
        let (seen, at_stop, risk) = (&judged.seen, &judged.at_stop, &judged.risk);
        let cause = judged.cause;
        let margin = self.schedule.margin;
        let u = risk.potential;
        self.learn_achieved(now_ns, dt, seen);
        let orders = self.config.execution != Execution::Clock;
        let mut error = [0.0f64; MAX_ROBOTS];
        let mut lag = [0.0f64; MAX_ROBOTS];
        let mut worst_lag = 0.0f64;
        // How far each robot lags behind the plan, in metres of footprint motion.
        let (mut dev1, mut dev2) = (0.0f64, 0.0f64);
        for i in 0..m {
            if self.robots[i].latest.is_none() {
                continue;
            }
            let planned = self.schedule.position_at(i, self.clocks.tau[i]);
            error[i] = planned - seen.s[i];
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
        let slow = cause.is_none() && (judged.off_path || near_bound || warn);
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
                    || judged.off[i]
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
        self.advance_clocks(&rate, dt, seen);
        self.reorder(now_ns, seen, cause.is_some());
        // Arrival.
        if cause.is_none() && self.tau >= self.schedule.makespan() {
            let arrived = (0..m).all(|i| {
                (self.schedule.paths[i].length() - seen.s[i]).abs() <= self.config.goal_tolerance
            });
            if arrived {
                self.finished = true;
            }
        }
        Paced {
            slow,
            slowed,
            error,
        }
    }

    /// Each robot's setpoint from its plan time: the plan's speed over what the robot
    /// makes of its commands plus a correction, capped to stop where the plan next rests
    /// it and short of where its passing orders let it go; zero when held (but for a
    /// robot moved to recover). Returns the fleet's mode.
    fn command(&mut self, now_ns: u64, judged: &Judgement, paced: &Paced) -> Mode {
        let m = self.schedule.dim();
        let (seen, cause) = (&judged.seen, judged.cause);
        let mode = if self.finished || self.stopped {
            Mode::Stop
        } else if cause.is_some() {
            Mode::Hold
        } else if paced.slow {
            Mode::Slow
        } else {
            Mode::Run
        };
        self.seq += 1;
        for i in 0..m {
            let planned = self.schedule.position_at(i, self.clocks.tau[i]);
            let v_plan = self.schedule.velocity_of(i, self.clocks.tau[i]);
            let vmax = self.schedule.max_speeds[i];
            let mut robot_mode = if mode == Mode::Slow && !paced.slowed[i] {
                Mode::Run
            } else {
                mode
            };
            let v = if self.robots[i].isolated.is_some() && matches!(mode, Mode::Run | Mode::Slow) {
                robot_mode = Mode::Hold;
                0.0
            } else if matches!(mode, Mode::Run | Mode::Slow) {
                let e = planned - seen.s[i];
                if e < -self.config.ahead_tolerance {
                    // Ahead of the plan: wait for it.
                    self.stats.ahead_cycles += 1;
                    0.0
                } else {
                    let c = self.config.max_correction * vmax;
                    // Feed-forward divided by what the robot makes of its commands.
                    let ff = self.clocks.rate[i] * v_plan / self.robots[i].achieved;
                    let mut v = ff + (self.config.gain * e).clamp(-c, c);
                    // Never reverse unless the plan itself does.
                    if v_plan >= 0.0 {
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
            self.remember(i, v, now_ns, seen);
            self.output.setpoints[i] = Setpoint {
                seq: self.seq,
                plan_time: self.clocks.tau[i],
                send_time_ns: 0,
                velocity: v,
                reference_s: planned,
                mode: robot_mode as u32,
                robot: i as u32,
                // The link stamps the run's and the schedule's identifiers.
                run_id: 0,
                schedule_id: 0,
            };
        }
        mode
    }

    /// Remembers robot `i`'s command `v`: a standing order (to see whether it is obeyed)
    /// when it is zero, and since when its commands have been steady.
    fn remember(&mut self, i: usize, v: f64, now_ns: u64, seen: &Seen) {
        let vmax = self.schedule.max_speeds[i];
        let frozen = isolate::frozen(self.robots[i].isolated);
        let timeout = self.config.feedback_timeout;
        let r = &mut self.robots[i];
        if v == 0.0 {
            if r.stand.is_none() {
                let speed = seen.v[i].abs().max(r.last_cmd.abs());
                let mut order =
                    StandOrder::at(seen.s[i], seen.poses[i].position, speed, seen.sigma[i]);
                if frozen {
                    order.unseen = seen.v[i].abs() * timeout;
                }
                r.stand = Some(order);
            }
        } else {
            r.stand = None;
            r.beyond = 0;
        }
        if (v - r.last_cmd).abs() > STEADY_BAND * vmax {
            r.steady_since_ns = now_ns;
        }
        r.last_cmd = v;
    }
}
