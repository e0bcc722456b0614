//! Lockstep hardware-in-the-loop runs: the executor and one simulated driver per robot on
//! a simulated clock advanced in fixed steps, with a fault script, either in one process
//! ([`run`]) or as separate processes over iceoryx2 ([`exec_loop`] in `paracord-exec
//! --lockstep`, [`LockstepDriver`] in `paracord-sim --lockstep`), each step acknowledged
//! before the next.
//!
//! Step k (time `k * period`): every live driver applies the setpoint of cycle k - 1,
//! steps its robot and reports (faults may stall, slow or perturb the robot, and delay or
//! drop its feedback); then the executor runs cycle k on what arrived. Both modes run the
//! same code on the same numbers, so they write the same trace: a line per cycle with plan
//! time, mode, U_rep, clearance, hold cause, and per robot the setpoint speed and the
//! feedback position the executor holds. Its FNV-1a hash is the run's fingerprint.
//!
//! In one process the run is also checked independently of the executor's own monitor:
//! footprints at the simulated *true* poses never touch, U_rep there stays within U_max, a
//! hold begins in the very cycle its cause becomes observable, every setpoint reaches its
//! live driver in order, and the run finishes once transient faults end.

use std::fmt::Write as _;

use paracord_shared::geometry::Pose;
use paracord_shared::msg::{Feedback, HoldCause, Mode, Setpoint};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use crate::control::{Config, Executor, HoldRecord};
use crate::faults::{FaultScript, Kind, Trigger};
use crate::sim::SimParams;
use crate::trace::Trace;
use paracord_shared::estimate::Innovations;

mod cross_process;
mod driver;

pub use cross_process::{exec_loop, LockstepError};
pub use driver::LockstepDriver;

/// Simulated time of step 0, ns.
pub const START_NS: u64 = 1_000_000_000;
/// A hold that lasts this long, with no robot being moved to recover from it, ends the run
/// as [`Ending::Held`] (a driver died, or a fault that does not clear), s.
pub const HELD_FOR: f64 = 3.0;
/// A robot commanded and reported below this fraction of its top speed stands (for the
/// ending of a run whose only hold is of one robot alone).
const STANDS: f64 = 0.02;

/// How a lockstep run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Ending {
    /// The plan was carried out: every robot at its goal.
    Finished,
    /// The fleet stood held for [`HELD_FOR`] with no robot moved to recover (a driver
    /// died and the others stand held, or a fault that does not clear).
    Held,
    /// The executor died and the drivers' watchdogs stopped their robots.
    Stopped,
    /// The run outlasted its time limit ([`crate::runner::time_limit`]).
    TimedOut,
    /// The executor refused the schedule or the configuration (the reason is among the
    /// outcome's violations); nothing ran.
    Rejected,
}

impl Ending {
    /// Every ending, in order.
    pub const ALL: [Ending; 5] = [
        Ending::Finished,
        Ending::Held,
        Ending::Stopped,
        Ending::TimedOut,
        Ending::Rejected,
    ];

    /// Its name in traces, golden files and summaries: `finished`, `held`, `stopped`,
    /// `timed out` or `rejected`.
    pub fn name(self) -> &'static str {
        match self {
            Ending::Finished => "finished",
            Ending::Held => "held",
            Ending::Stopped => "stopped",
            Ending::TimedOut => "timed out",
            Ending::Rejected => "rejected",
        }
    }
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A robot whose true position is this close to its path's end has arrived, m (its
/// estimate, which the executor judges arrival by, may be a few centimetres off the truth).
pub const ARRIVED: f64 = 0.05;

/// One run's result.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// How the run ended.
    pub ending: Ending,
    /// Simulated time the run took, s.
    pub elapsed: f64,
    /// The plan's makespan, s.
    pub makespan: f64,
    /// Executor cycles run.
    pub cycles: u64,
    /// The executor's record of its holds: cause, plan time when each began, cycles, the
    /// robot moved to recover (describe one with [`HoldRecord::describe`] and the
    /// schedule's names).
    pub holds: Vec<HoldRecord>,
    /// Smallest clearance between footprints at the true poses, m.
    pub min_clearance: f64,
    /// Smallest clearance the executor saw the fleet would have after stopping, at its
    /// estimates, m (what its stopping check compares with the margin).
    pub min_stop_clearance: f64,
    /// Largest U_rep at the true state.
    pub max_u: f64,
    /// Every property the run broke (empty: all held).
    pub violations: Vec<String>,
    /// The trace: a line per cycle (what the executor saw and did).
    pub trace: String,
    /// The robots' true positions, a line per cycle (not part of the hash).
    pub truth: String,
    /// FNV-1a hash of the trace.
    pub hash: u64,
    /// When each hold began (s since the start), in order.
    pub hold_starts: Vec<HoldStart>,
    /// When each fault struck, in robot order then the executor's.
    pub onsets: Vec<Onset>,
    /// The true tracking errors, m: every cycle the executor ran, for every robot, how far
    /// its true position along the path is from where the plan has it at the executor's
    /// plan time (positive: behind).
    pub tracking_errors: Vec<f64>,
    /// Cycles in which the executor slowed or stopped plan time because robots lagged.
    pub lag_cycles: u64,
    /// The simulated robots' true poses at every cycle, with its time (s since the start);
    /// only [`run_recording`] keeps them (empty otherwise).
    pub true_poses: Vec<(f64, Vec<Pose>)>,
    /// The wall time of each executor decision ([`Executor::cycle`] alone), ns: what the
    /// run's fleet costs the executor per cycle on this machine (not part of the hash).
    pub cycle_ns: Vec<u64>,
    /// Each robot's reports against the executor's estimate of it, at the end of the run:
    /// fused, outliers, relocalisations, lost, normalised innovations.
    pub innovations: Vec<Innovations>,
    /// When each robot arrived (s since the start): the first cycle at which its true
    /// position was within [`ARRIVED`] (or the goal tolerance, if larger) of its path's end
    /// (infinite: never).
    pub arrivals: Vec<f64>,
    /// When the plan has each robot arrive there, s.
    pub planned_arrivals: Vec<f64>,
    /// The rescheduler's decisions that changed orders (the first
    /// [`crate::control::MAX_RESCHEDULE_RECORDS`]), and how many there were.
    pub reschedules: (Vec<crate::control::RescheduleRecord>, u64),
    /// Robot-cycles in which a robot waited at a passing order.
    pub blocked_cycles: u64,
}

impl Outcome {
    /// Robot-seconds lost against the plan: the sum over robots of how much later than
    /// planned each arrived (a robot early counts 0; one that never arrived counts the
    /// run's time after its planned arrival).
    pub fn robot_seconds_lost(&self) -> f64 {
        self.arrivals
            .iter()
            .zip(&self.planned_arrivals)
            .map(|(&a, &p)| (a.min(self.elapsed) - p).max(0.0))
            .sum()
    }
}

/// The properties a lockstep run checks, by the tag its violations carry, with what each
/// means. Checked at the simulated true poses, independently of the executor's monitor.
pub const PROPERTIES: [(&str, &str); 7] = [
    ("contact", "footprints never touch"),
    ("margin", "footprints keep the schedule's clearance margin"),
    ("risk", "U_rep stays within U_max"),
    (
        "hold-latency",
        "a hold begins in the cycle missing feedback becomes observable",
    ),
    ("order", "every setpoint reaches its live driver in order"),
    (
        "stop",
        "robots stand still while held, and after the executor dies",
    ),
    ("finish", "the run finishes once transient faults end"),
];

/// When a fault struck in a lockstep run.
#[derive(Clone, Debug, PartialEq)]
pub struct Onset {
    /// The fault's kind.
    pub kind: Kind,
    /// The robot it struck (`None`: the executor).
    pub robot: Option<usize>,
    /// Time since the start of the run, s.
    pub t: f64,
}

/// The beginning of a hold in a lockstep run.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldStart {
    /// Time since the start of the run, s.
    pub t: f64,
    /// Its cause (the robot it names: [`HoldCause::robot`]).
    pub cause: HoldCause,
}

/// FNV-1a, 64 bits: a stable hash of trace bytes.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The seed of robot `i`'s simulation.
pub fn robot_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add(i as u64 * 7919)
}

/// The executor's side of a fault script: its death and its clock's jitter.
pub struct ExecFaults {
    kill: Option<Trigger>,
    jitter: Option<(Trigger, f64)>,
    rng: paracord_shared::rng::XorShift64Star,
}

impl ExecFaults {
    /// The executor-side faults of `script`.
    pub fn new(script: &FaultScript, seed: u64) -> ExecFaults {
        let mut ef = ExecFaults {
            kill: None,
            jitter: None,
            rng: paracord_shared::rng::XorShift64Star::from_state(seed | 1),
        };
        for f in &script.faults {
            match f.kind {
                Kind::KillExecutor => ef.kill = Some(f.trigger),
                Kind::Jitter { seconds } => ef.jitter = Some((f.trigger, seconds)),
                _ => {}
            }
        }
        ef
    }

    fn hit(trigger: Trigger, t: f64, plan_time: f64) -> bool {
        match trigger {
            Trigger::Time(x) => t >= x,
            Trigger::PlanTime(x) => plan_time >= x,
            Trigger::Position(_) => false,
        }
    }

    /// True when the executor is dead at time `t`.
    pub fn killed(&self, t: f64, plan_time: f64) -> bool {
        self.kill.is_some_and(|tr| Self::hit(tr, t, plan_time))
    }

    /// The executor's clock at step k, with jitter.
    pub fn now(&mut self, k: u64, period: u64, plan_time: f64) -> u64 {
        let now = START_NS + k * period;
        let t = k as f64 * period as f64 * 1e-9;
        match self.jitter {
            Some((tr, seconds)) if Self::hit(tr, t, plan_time) => {
                let u = self.rng.unit();
                (now as i64 + ((u * 2.0 - 1.0) * seconds * 1e9) as i64) as u64
            }
            _ => now,
        }
    }
}

/// The rules that end a lockstep run, the same in one process ([`run`]) and across
/// processes ([`exec_loop`]).
struct Termination {
    /// [`crate::runner::time_limit`] of the plan.
    max_time: f64,
    /// How long a hold may last before the run ends held: [`HELD_FOR`], lengthened by how
    /// much longer than the executor's `stop_time` the slowest-braking robot needs to stop
    /// (a robot with a low deceleration limit is still braking when a quick one stands).
    held_for: f64,
    /// Since when the fleet stands held with no robot moved to recover (or with some
    /// robot held alone and every other told to stand), s.
    held_since: Option<f64>,
}

impl Termination {
    fn new(exec: &Executor) -> Termination {
        let braking = (exec.stop_time() - exec.config().stop_time).max(0.0);
        Termination {
            max_time: crate::runner::time_limit(exec.schedule().makespan()),
            held_for: HELD_FOR + braking,
            held_since: None,
        }
    }

    /// Notes the executor's cycle at time `t` (s since the start).
    fn observe(&mut self, t: f64, exec: &Executor) {
        let m = exec.schedule().dim();
        let fleet = exec.output().status.mode == Mode::Hold as u32 && exec.recovering().is_none();
        // A robot held alone for good (its driver dead) and the others at their goals or
        // waiting for it: nothing moves any more.
        let sch = exec.schedule();
        let alone = (0..m).any(|i| exec.held_alone(i).is_some())
            && (0..m).all(|i| {
                let standing = STANDS * sch.max_speeds[i];
                exec.held_alone(i).is_some()
                    || exec.output().setpoints[i].velocity.abs() <= standing
                        && exec
                            .latest_feedback(i)
                            .is_none_or(|f| f.v.abs() <= standing)
            });
        let held = fleet || alone;
        self.held_since = if held {
            self.held_since.or(Some(t))
        } else {
            None
        };
    }

    /// How the run ends at time `t`, if it does, in this order: finished; stopped, when
    /// the executor is gone (`executor_gone`: it died long enough ago for the drivers'
    /// watchdogs to have stopped the robots); held, after `held_for` held; timed out.
    fn ending(&self, t: f64, exec: &Executor, executor_gone: bool) -> Option<Ending> {
        if exec.finished() {
            Some(Ending::Finished)
        } else if executor_gone {
            Some(Ending::Stopped)
        } else if self.held_since.is_some_and(|h| t > h + self.held_for) {
            Some(Ending::Held)
        } else if t > self.max_time {
            Some(Ending::TimedOut)
        } else {
            None
        }
    }
}

/// The trace line of executor cycle `k`.
pub fn trace_line(k: u64, exec: &Executor, out: &mut String) {
    let m = exec.schedule().dim();
    let o = exec.output();
    let st = &o.status;
    let mode = Mode::from_code(st.mode).map(|m| m.name()).unwrap_or("?");
    let _ = write!(
        out,
        "{k} {:.6} {mode} {:.6} {:.6} {} |",
        st.plan_time,
        st.u_rep,
        st.min_clearance.min(1e9),
        st.hold_cause
    );
    for i in 0..m {
        let s = exec.latest_feedback(i).map(|f| f.s).unwrap_or(f64::NAN);
        let _ = write!(out, " {:.6} {s:.6}", o.setpoints[i].velocity);
    }
    out.push('\n');
}

/// Runs `schedule` in lockstep with `faults` in one process and checks it: every robot
/// simulated with `sim` (each with its schedule's acceleration limits, unless `sim` sets
/// an acceleration).
pub fn run(
    schedule: &Schedule,
    faults: &FaultScript,
    config: Config,
    sim: SimParams,
    seed: u64,
) -> Outcome {
    let sims = vec![sim; schedule.dim()];
    run_robots(schedule, faults, config, &sims, seed)
}

/// [`run`] with robot `i` simulated with `sims[i]` (a robot beyond the list with the last
/// one's): to run two schedules with the very same robots, whatever limits each schedule
/// carries.
pub fn run_robots(
    schedule: &Schedule,
    faults: &FaultScript,
    config: Config,
    sims: &[SimParams],
    seed: u64,
) -> Outcome {
    run_inner(schedule, faults, config, sims, seed, None)
}

/// [`run`], also recording every cycle into a [`Trace`] (for an MCAP file,
/// [`crate::record`]); its times are the lockstep clock's, from 0.
pub fn run_recording(
    schedule: &Schedule,
    faults: &FaultScript,
    config: Config,
    sim: SimParams,
    seed: u64,
) -> (Outcome, Trace) {
    let rows =
        (crate::runner::time_limit(schedule.makespan()) * config.rate_hz).ceil() as usize + 16;
    let mut trace = Trace::new(schedule.dim(), rows);
    let sims = vec![sim; schedule.dim()];
    let out = run_inner(schedule, faults, config, &sims, seed, Some(&mut trace));
    (out, trace)
}

fn run_inner(
    schedule: &Schedule,
    faults: &FaultScript,
    config: Config,
    sims: &[SimParams],
    seed: u64,
    mut record: Option<&mut Trace>,
) -> Outcome {
    let m = schedule.dim();
    let sim_of = |i: usize| sims.get(i).or(sims.last()).copied().unwrap_or_default();
    let names: Vec<&str> = schedule.names.iter().map(|n| n.as_str()).collect();
    let period = config.period_ns();
    let dt = period as f64 * 1e-9;
    let mut outcome = Outcome {
        ending: Ending::Rejected,
        elapsed: 0.0,
        makespan: schedule.makespan(),
        cycles: 0,
        holds: Vec::new(),
        min_clearance: f64::INFINITY,
        min_stop_clearance: f64::INFINITY,
        max_u: 0.0,
        violations: Vec::new(),
        trace: String::new(),
        truth: String::new(),
        hash: 0,
        hold_starts: Vec::new(),
        onsets: Vec::new(),
        tracking_errors: Vec::new(),
        lag_cycles: 0,
        cycle_ns: Vec::new(),
        true_poses: Vec::new(),
        innovations: Vec::new(),
        arrivals: vec![f64::INFINITY; m],
        reschedules: (Vec::new(), 0),
        blocked_cycles: 0,
        planned_arrivals: (0..m)
            .map(|i| {
                let goal = schedule.paths[i].length() - config.goal_tolerance.max(ARRIVED);
                schedule.time_reaching(i, goal)
            })
            .collect(),
    };
    let mut planned = [0.0f64; MAX_ROBOTS];
    let mut exec = match Executor::new(schedule.boxed_copy(), config) {
        Ok(e) => e,
        Err(e) => {
            outcome.violations.push(e.to_string());
            return outcome;
        }
    };
    let mut drivers: Vec<LockstepDriver> = (0..m)
        .map(|i| LockstepDriver::new(schedule, i, faults, sim_of(i), seed))
        .collect();
    let mut exec_faults = ExecFaults::new(faults, seed);
    // The longest any simulated robot needs to stop from its top speed.
    let stop_time = drivers
        .iter()
        .map(|d| d.sim().stop_time())
        .fold(0.0, f64::max);
    let watchdog = (0..m).map(|i| sim_of(i).watchdog).fold(0.0, f64::max);
    let mut inflight: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut violations: Vec<String> = Vec::new();
    let mut note = |v: String| {
        if violations.len() < 20 && !violations.contains(&v) {
            violations.push(v);
        }
    };
    let fleet = schedule.fleet();
    let mut rules = Termination::new(&exec);
    let timeout = config.feedback_timeout;
    let mut died_at: Option<f64> = None;
    let mut last_hold = None;
    let mut last_alone: [Option<HoldCause>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut k: u64 = 0;
    let ending = loop {
        let t = k as f64 * dt;
        let plan_time = exec.plan_time();
        let mut delivered: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for (i, d) in drivers.iter_mut().enumerate() {
            // A robot's fault at a plan time strikes at its own plan time (the one its
            // last setpoint carried: as a driver across processes sees it).
            delivered[i] = d.step(k, period, exec.plan_time_of(i), inflight[i].take());
        }
        if died_at.is_none() && exec_faults.killed(t, plan_time) {
            died_at = Some(t);
        }
        if died_at.is_none() {
            let now = exec_faults.now(k, period, plan_time);
            let started = std::time::Instant::now();
            exec.cycle(now, &delivered[..m]);
            outcome.cycle_ns.push(started.elapsed().as_nanos() as u64);
            let out = exec.output();
            for (i, d) in drivers.iter().enumerate() {
                inflight[i] = Some(out.setpoints[i]);
                // A hold of the silent robot (the fleet's, or with passing orders its own)
                // must begin in the cycle its cause becomes observable.
                let mode = Mode::from_code(out.setpoints[i].mode).unwrap_or(Mode::Hold);
                if k > 0
                    && t - d.last_delivery > timeout + dt + 1e-9
                    && !matches!(mode, Mode::Hold | Mode::Stop)
                {
                    note(format!(
                        "[hold-latency] {}: no feedback for {:.3} s but its setpoint's mode is {}",
                        names[i],
                        t - d.last_delivery,
                        mode.name()
                    ));
                }
            }
            trace_line(k, &exec, &mut outcome.trace);
            if let Some(trace) = record.as_deref_mut() {
                trace.record(t, &exec);
            }
            if exec.hold() != last_hold {
                last_hold = exec.hold();
                if let Some(cause) = last_hold {
                    outcome.hold_starts.push(HoldStart { t, cause });
                }
            }
            // Holds of one robot alone (with passing orders) begin as the fleet's do.
            for (i, last) in last_alone.iter_mut().enumerate().take(m) {
                let now = exec.held_alone(i);
                if now != *last {
                    *last = now;
                    if let Some(cause) = now {
                        outcome.hold_starts.push(HoldStart { t, cause });
                    }
                }
            }
            // A hold being recovered from (a robot moved on alone) is no dead end.
            rules.observe(t, &exec);
        } else {
            let _ = writeln!(outcome.trace, "{k} dead");
        }
        // Independent checks at the true poses (the simulated robots' own, in 2-D).
        let truth: Vec<f64> = drivers.iter().map(|d| d.sim().s()).collect();
        for (i, &s) in truth.iter().enumerate() {
            let goal = schedule.paths[i].length() - config.goal_tolerance.max(ARRIVED);
            if outcome.arrivals[i].is_infinite() && s >= goal {
                outcome.arrivals[i] = t;
            }
        }
        let poses: Vec<Pose> = drivers.iter().map(|d| d.sim().true_pose()).collect();
        let curvature: Vec<f64> = drivers
            .iter()
            .zip(&schedule.paths)
            .map(|(d, p)| p.curvature(d.sim().true_projection().s))
            .collect();
        let c = fleet.closest_at(&poses).clearance;
        let u = fleet
            .risk_at(&poses, &curvature, &schedule.safety)
            .potential;
        outcome.min_clearance = outcome.min_clearance.min(c);
        outcome.max_u = outcome.max_u.max(u);
        if record.is_some() {
            outcome.true_poses.push((t, poses.clone()));
        }
        if c <= 0.0 {
            note(format!(
                "[contact] footprints touch at t = {t:.2} s (true positions {truth:?})"
            ));
        } else if c < schedule.margin {
            note(format!(
                "[margin] clearance {c:.4} m below the margin {} m at t = {t:.2} s (true poses)",
                schedule.margin
            ));
        }
        if u > schedule.safety.u_max {
            note(format!(
                "[risk] U_rep {u:.3} above U_max at t = {t:.2} s (true poses)"
            ));
        }
        if died_at.is_none() {
            for (i, p) in planned.iter_mut().enumerate().take(m) {
                *p = schedule.position_at(i, exec.plan_time_of(i));
            }
            for (p, s) in planned.iter().zip(&truth) {
                outcome.tracking_errors.push(p - s);
            }
        }
        for s in &truth {
            let _ = write!(outcome.truth, "{s:.6} ");
        }
        outcome.truth.push('\n');
        let gone = died_at.is_some_and(|d| t > d + watchdog + stop_time + 1.0);
        if let Some(ending) = rules.ending(t, &exec, gone) {
            for (i, dr) in drivers.iter().enumerate() {
                // Ended with one robot held alone for good: the others may still creep up
                // to where they wait for it, below STANDS of their top speed.
                let creeping = exec.hold().is_none() && exec.held_alone(i).is_none();
                let still = if creeping {
                    STANDS * schedule.max_speeds[i]
                } else {
                    1e-9
                };
                let moving = dr.sim().v().abs() > still;
                match (ending, died_at) {
                    (Ending::Stopped, Some(d)) if moving => note(format!(
                        "[stop] {} still moving {:.2} s after the executor died",
                        names[i],
                        t - d
                    )),
                    // (A robot moved alone to recover from the hold is meant to move.)
                    (Ending::Held, _) if dr.alive() && moving && exec.recovering() != Some(i) => {
                        note(format!(
                            "[stop] {} still moving while the fleet is held",
                            names[i]
                        ))
                    }
                    _ => {}
                }
            }
            break ending;
        }
        k += 1;
    };
    for (i, d) in drivers.iter().enumerate() {
        for (kind, since) in d.onsets() {
            outcome.onsets.push(Onset {
                kind,
                robot: Some(i),
                t: since,
            });
        }
    }
    if let Some(d) = died_at {
        outcome.onsets.push(Onset {
            kind: Kind::KillExecutor,
            robot: None,
            t: d,
        });
    }
    for (i, d) in drivers.iter().enumerate() {
        if let Some(v) = &d.out_of_order {
            note(format!("[order] {}: {v}", names[i]));
        }
    }
    if !faults.is_permanent() && ending != Ending::Finished {
        note(format!(
            "[finish] the run did not finish after its transient faults ({ending})"
        ));
    }
    let st = exec.stats();
    outcome.holds = st.holds.to_vec();
    outcome.min_stop_clearance = st.min_stop_clearance;
    outcome.ending = ending;
    outcome.elapsed = k as f64 * dt;
    outcome.cycles = st.cycles;
    outcome.lag_cycles = st.lag_cycles;
    outcome.blocked_cycles = st.blocked_cycles;
    outcome.reschedules = (st.reschedules.to_vec(), st.reschedule_count);
    outcome.innovations = (0..m).map(|i| *exec.innovations(i)).collect();
    outcome.violations = violations;
    outcome.hash = fnv1a(outcome.trace.as_bytes());
    outcome
}
