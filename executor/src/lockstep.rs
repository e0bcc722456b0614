//! Lockstep hardware-in-the-loop runs in one process: the executor and one simulated
//! driver per robot on a simulated clock advanced in fixed steps, with a fault script.
//!
//! Each step: every live driver applies the setpoint of the last cycle, steps its robot
//! and reports (faults may stall, slow or perturb the robot, and delay or drop its
//! feedback); then the executor runs one cycle on what arrived. The run is checked
//! independently of the executor's own monitor: footprints at the simulated *true* poses
//! never touch, U_rep at the true state stays within U_max, a hold begins in the very
//! cycle its cause becomes observable, every setpoint reaches its live driver in order,
//! and the run finishes once transient faults end. Every cycle writes a line of the trace;
//! the same schedule, fault script and seed give byte-identical traces.

use std::fmt::Write as _;

use paracord_shared::msg::{Feedback, Mode, Setpoint};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use crate::control::{Config, Executor};
use crate::faults::{FaultScript, Kind, Trigger};
use crate::sim::{SimParams, SimRobot};

/// One run's result.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `finished`, `held` (a driver died: the others stand held), `stopped` (the executor
    /// died: the drivers stopped their robots), or `timed out`.
    pub ending: &'static str,
    /// Simulated time the run took, s.
    pub elapsed: f64,
    /// The plan's makespan, s.
    pub makespan: f64,
    /// Executor cycles run.
    pub cycles: u64,
    /// Holds: cause, start time (s since the run began), cycles.
    pub holds: Vec<(String, f64, u64)>,
    /// Smallest clearance between footprints at the true poses, m.
    pub min_clearance: f64,
    /// Largest U_rep at the true state.
    pub max_u: f64,
    /// Every property the run broke (empty: all held).
    pub violations: Vec<String>,
    /// The trace: a line per cycle.
    pub trace: String,
    /// FNV-1a hash of the trace.
    pub hash: u64,
}

/// FNV-1a, 64 bits: a stable hash of trace bytes.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Active {
    since: Option<f64>,
}

fn window(kind: &Kind) -> Option<f64> {
    match *kind {
        Kind::Stall { duration } | Kind::Dropout { duration } => Some(duration),
        _ => None,
    }
}

/// Runs `schedule` in lockstep with `faults` and returns what happened.
pub fn run(
    schedule: &Schedule,
    faults: &FaultScript,
    config: Config,
    sim: SimParams,
    seed: u64,
) -> Outcome {
    let m = schedule.dim();
    let names: Vec<&str> = schedule.names.iter().map(|n| n.as_str()).collect();
    let period = config.period_ns();
    let dt = period as f64 * 1e-9;
    let mut exec = match Executor::new(Box::new(schedule.clone()), config) {
        Ok(e) => e,
        Err(e) => {
            return Outcome {
                ending: "rejected",
                elapsed: 0.0,
                makespan: schedule.makespan(),
                cycles: 0,
                holds: Vec::new(),
                min_clearance: 0.0,
                max_u: 0.0,
                violations: vec![e.to_string()],
                trace: String::new(),
                hash: 0,
            }
        }
    };
    let mut sims: Vec<SimRobot> = (0..m)
        .map(|i| {
            let p = SimParams {
                seed: seed.wrapping_add(i as u64 * 7919),
                ..sim
            };
            SimRobot::new(
                i as u32,
                schedule.paths[i].clone(),
                schedule.max_speeds[i],
                p,
            )
        })
        .collect();
    let targets: Vec<Vec<usize>> = faults
        .faults
        .iter()
        .map(|f| match &f.robot {
            Some(r) => r.resolve(&names).into_iter().collect(),
            None => (0..m).collect(),
        })
        .collect();
    let mut active: Vec<Active> = faults
        .faults
        .iter()
        .map(|_| Active { since: None })
        .collect();
    let mut driver_alive = vec![true; m];
    let mut exec_alive = true;
    let mut died_at: Option<f64> = None;
    let mut inflight: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut queues: Vec<std::collections::VecDeque<(f64, Feedback)>> = vec![Default::default(); m];
    let mut last_delivery = vec![0.0f64; m];
    let mut last_seq = vec![0u64; m];
    let mut violations: Vec<String> = Vec::new();
    let note = |v: String, list: &mut Vec<String>| {
        if list.len() < 20 && !list.contains(&v) {
            list.push(v);
        }
    };
    let mut jitter_rng = seed | 1;
    let fleet = schedule.fleet();
    let mut trace = String::new();
    let (mut min_clearance, mut max_u) = (f64::INFINITY, 0.0f64);
    let max_time = 3.0 * schedule.makespan() + 30.0;
    let timeout = config.feedback_timeout;
    let mut held_since: Option<f64> = None;
    let mut k: u64 = 0;
    let ending = loop {
        let t = k as f64 * dt;
        let now = 1_000_000_000 + k * period;
        // Triggers.
        for ((f, a), tg) in faults.faults.iter().zip(active.iter_mut()).zip(&targets) {
            if a.since.is_some() {
                continue;
            }
            let hit = match f.trigger {
                Trigger::Time(x) => t >= x,
                Trigger::PlanTime(x) => exec.plan_time() >= x,
                Trigger::Position(x) => sims
                    .get(tg.first().copied().unwrap_or(0))
                    .is_some_and(|s| s.s() >= x),
            };
            if hit {
                a.since = Some(t);
            }
        }
        let is_on = |a: &Active, kind: &Kind| {
            a.since
                .is_some_and(|s| window(kind).is_none_or(|d| t < s + d))
        };
        // Drivers.
        let mut delivered: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for i in 0..m {
            let mut blocked = false;
            let mut factor = sim.speed_factor;
            let mut noise = sim.noise;
            let mut delay = 0.0;
            let mut dropped = false;
            for ((f, a), tg) in faults.faults.iter().zip(&active).zip(&targets) {
                if !tg.contains(&i) || !is_on(a, &f.kind) {
                    continue;
                }
                match f.kind {
                    Kind::Stall { .. } => blocked = true,
                    Kind::Slow { factor: x } => factor = x,
                    Kind::Noise { sigma } => noise = sigma,
                    Kind::Delay { seconds } => delay = seconds,
                    Kind::Dropout { .. } => dropped = true,
                    Kind::KillDriver => driver_alive[i] = false,
                    Kind::KillExecutor | Kind::Jitter { .. } => {}
                }
            }
            let s = &mut sims[i];
            if driver_alive[i] {
                if let Some(sp) = inflight[i].take() {
                    if last_seq[i] != 0 && sp.seq != last_seq[i] + 1 {
                        note(
                            format!(
                                "{}: setpoint {} arrived after {} (lost or out of order)",
                                names[i], sp.seq, last_seq[i]
                            ),
                            &mut violations,
                        );
                    }
                    last_seq[i] = sp.seq;
                    s.apply(now, &sp);
                }
            }
            s.set_blocked(blocked);
            s.set_speed_factor(factor);
            s.set_noise(noise);
            s.step(now);
            if driver_alive[i] {
                let fb = s.feedback(now);
                if !dropped {
                    queues[i].push_back((t + delay, fb));
                }
                while queues[i].front().is_some_and(|(due, _)| *due <= t + 1e-12) {
                    if let Some((_, fb)) = queues[i].pop_front() {
                        delivered[i] = Some(fb);
                        last_delivery[i] = t;
                    }
                }
            }
        }
        // Executor.
        if faults
            .faults
            .iter()
            .zip(&active)
            .any(|(f, a)| matches!(f.kind, Kind::KillExecutor) && a.since.is_some())
            && exec_alive
        {
            exec_alive = false;
            died_at = Some(t);
        }
        let mut line = String::new();
        if exec_alive {
            let mut jitter = 0i64;
            for (f, a) in faults.faults.iter().zip(&active) {
                if let (Kind::Jitter { seconds }, Some(_)) = (f.kind, a.since) {
                    jitter_rng ^= jitter_rng << 13;
                    jitter_rng ^= jitter_rng >> 7;
                    jitter_rng ^= jitter_rng << 17;
                    let u = (jitter_rng >> 11) as f64 / (1u64 << 53) as f64;
                    jitter = ((u * 2.0 - 1.0) * seconds * 1e9) as i64;
                }
            }
            let out = exec
                .cycle((now as i64 + jitter) as u64, &delivered[..m])
                .clone();
            let mode = Mode::from_code(out.status.mode).unwrap_or(Mode::Hold);
            for i in 0..m {
                inflight[i] = Some(out.setpoints[i]);
                // A hold must begin in the cycle its cause becomes observable.
                if k > 0
                    && t - last_delivery[i] > timeout + dt + 1e-9
                    && !matches!(mode, Mode::Hold | Mode::Stop)
                {
                    note(
                        format!(
                            "{}: no feedback for {:.3} s but mode is {}",
                            names[i],
                            t - last_delivery[i],
                            mode.name()
                        ),
                        &mut violations,
                    );
                }
            }
            let _ = write!(
                line,
                "{k} {:.6} {} {:.6} {:.6} {} |",
                out.status.plan_time,
                mode.name(),
                out.status.u_rep,
                out.status.min_clearance.min(1e9),
                out.status.hold_cause
            );
            for (sp, fb) in out.setpoints.iter().zip(&delivered).take(m) {
                let fb = fb.map(|f| f.s).unwrap_or(f64::NAN);
                let _ = write!(line, " {:.6} {:.6}", sp.velocity, fb);
            }
            held_since = if mode == Mode::Hold {
                held_since.or(Some(t))
            } else {
                None
            };
        } else {
            let _ = write!(line, "{k} dead |");
        }
        // Independent checks at the true poses.
        let truth: Vec<f64> = sims.iter().map(|s| s.s()).collect();
        let c = fleet.closest(&truth).clearance;
        let u = fleet.risk(&truth, &schedule.safety).potential;
        min_clearance = min_clearance.min(c);
        max_u = max_u.max(u);
        if c <= 0.0 {
            note(
                format!("footprints touch at t = {t:.2} s (true positions {truth:?})"),
                &mut violations,
            );
        }
        if u > schedule.safety.u_max {
            note(
                format!("U_rep {u:.3} above U_max at t = {t:.2} s (true positions)"),
                &mut violations,
            );
        }
        for s in &truth {
            let _ = write!(line, " {s:.6}");
        }
        trace.push_str(&line);
        trace.push('\n');
        // Endings.
        if exec.finished() {
            break "finished";
        }
        if let Some(d) = died_at {
            if t > d + sim.watchdog + sim.accel_time + 1.0 {
                for (i, s) in sims.iter().enumerate() {
                    if s.v().abs() > 1e-9 {
                        note(
                            format!(
                                "{} still moving {:.2} s after the executor died",
                                names[i],
                                t - d
                            ),
                            &mut violations,
                        );
                    }
                }
                break "stopped";
            }
        }
        if driver_alive.iter().any(|a| !a) && held_since.is_some_and(|h| t > h + 3.0) {
            for (i, s) in sims.iter().enumerate() {
                if driver_alive[i] && s.v().abs() > 1e-9 {
                    note(
                        format!("{} still moving while the fleet is held", names[i]),
                        &mut violations,
                    );
                }
            }
            break "held";
        }
        if t > max_time {
            break "timed out";
        }
        k += 1;
    };
    if !faults.is_permanent() && ending != "finished" {
        violations.push(format!(
            "the run did not finish after its transient faults ({ending})"
        ));
    }
    let st = exec.stats();
    let holds = st
        .holds
        .iter()
        .map(|h| (h.cause.describe(&schedule.names), h.plan_time, h.cycles))
        .collect();
    let hash = fnv1a(trace.as_bytes());
    Outcome {
        ending,
        elapsed: k as f64 * dt,
        makespan: schedule.makespan(),
        cycles: st.cycles,
        holds,
        min_clearance,
        max_u,
        violations,
        trace,
        hash,
    }
}
