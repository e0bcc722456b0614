//! `paracord hil CELL --missions FILE`: a cell's missions run in lockstep on a simulated
//! clock: the lifelong planner ([`paracord_planner::lifelong`]) plans every revision at the
//! moment it is due, the executor of each revision takes over from the last one at its
//! handover, and the simulated drivers move onto their new paths there. Deterministic: the
//! same cell, missions, faults and seed give the same run.
//!
//! Every cycle the properties are checked at the simulated robots' true poses: no contact,
//! the clearance at least the margin, `U_rep` at most `U_max`; a revision that fails the
//! schedule check, a robot that does not complete its missions in time and a revision
//! whose handover passes before it is ready are reported too.

use std::fmt::Write as _;

use paracord_executor::control::{Config, Execution, Executor};
use paracord_executor::faults::FaultScript;
use paracord_executor::lockstep::{LockstepDriver, START_NS};
use paracord_executor::sim::SimParams;
use paracord_planner::io::cell::Cell;
use paracord_planner::io::missions::Mission;
use paracord_planner::lifelong::{Lifelong, Revision, Snapshot, Summary};
use paracord_shared::geometry::Pose;
use paracord_shared::msg::{Feedback, Setpoint};
use paracord_shared::MAX_ROBOTS;

/// A revision is handed over this long after it is planned, s.
pub(crate) const LEAD: f64 = 0.5;
/// A refused revision's missions are planned again this long after, s.
const RETRY: f64 = 1.0;
/// The run stops this long after the last mission is posted if missions are still open, s
/// (plus the time every mission would take driven alone, one after another per robot).
const GRACE: f64 = 120.0;

/// What a lifelong run did.
pub(crate) struct LifelongRun {
    /// The missions' figures.
    pub(crate) summary: Summary,
    /// Run time at the end, s.
    pub(crate) elapsed: f64,
    /// Revisions handed over (the first schedule included).
    pub(crate) revisions: u32,
    /// Revisions refused (failed check, or late), with why.
    pub(crate) refused: Vec<String>,
    /// The smallest clearance at the true poses, m.
    pub(crate) min_clearance: f64,
    /// The largest `U_rep` at the true poses.
    pub(crate) max_u: f64,
    /// Holds of the fleet or of one robot, as started.
    pub(crate) holds: usize,
    /// Properties broken.
    pub(crate) violations: Vec<String>,
    /// How plan time ran.
    pub(crate) execution: Execution,
    /// The trace: a line per cycle (time, each robot's plan time and true position).
    pub(crate) trace: String,
    /// FNV-1a of the trace.
    pub(crate) hash: u64,
}

/// Whether robot `i` of `exec` is done with its schedule: its plan time past its arrival,
/// its newest report at its path's end, at rest.
fn arrived(exec: &Executor, i: usize, tolerance: f64) -> bool {
    let sch = exec.schedule();
    let end = sch.paths[i].length();
    let Some(fb) = exec.latest_feedback(i) else {
        return false;
    };
    exec.plan_time_of(i) >= sch.time_reaching(i, end - tolerance)
        && fb.s >= end - tolerance
        && fb.v.abs() < 0.02 * sch.max_speeds[i]
}

/// Where each robot with an open mission is and what holds it, said.
fn stuck(exec: &Executor, life: &Lifelong, drivers: &[LockstepDriver], tolerance: f64) -> String {
    let sch = exec.schedule();
    let names = &life.cell.vehicles;
    let mut parts = Vec::new();
    for (i, r) in life.robots.iter().enumerate() {
        if r.mission.is_none() {
            continue;
        }
        let end = sch.paths[i].length();
        let mut why = format!(
            "{} at {:.2} of {end:.2} m, plan time {:.2} s (its plan arrives at {:.2} s)",
            names[i].name,
            drivers[i].sim().s(),
            exec.plan_time_of(i),
            sch.time_reaching(i, end - tolerance)
        );
        if let Some(j) = exec.waits_for(i) {
            why.push_str(&format!(", waits for {}", names[j].name));
        }
        if let Some(c) = exec.held_alone(i) {
            why.push_str(&format!(", held alone: {}", c.name()));
        }
        parts.push(why);
    }
    if let Some(c) = exec.hold() {
        parts.push(format!("the fleet is held: {}", c.name()));
    }
    parts.join("; ")
}

/// Runs `missions` on `cell` in lockstep with `faults`, the executor's `config` and the
/// simulated robots' `sim`, seeded with `seed`.
pub(crate) fn run(
    cell: Cell,
    missions: Vec<Mission>,
    faults: &FaultScript,
    mut config: Config,
    sim: SimParams,
    seed: u64,
) -> Result<LifelongRun, String> {
    // Each revision is a schedule of its own: the rescheduler's orders belong to one.
    if config.execution == Execution::Reschedule {
        config.execution = Execution::Orders;
    }
    let m = cell.vehicles.len();
    let last_post = missions.iter().map(|x| x.at).fold(0.0, f64::max);
    let mut life = Lifelong::new(cell, missions);
    let limit = last_post
        + GRACE
        + (0..m)
            .map(|i| {
                let d = life.drive(i);
                life.missions
                    .iter()
                    .filter(|r| r.mission.robot == i)
                    .count() as f64
                    * (40.0 / d.max_speed + 10.0)
            })
            .fold(0.0, f64::max);
    let first = life.first().map_err(|e| e.to_string())?;
    let mut exec = Executor::new(first.schedule.boxed_copy(), config).map_err(|e| e.to_string())?;
    let mut drivers: Vec<LockstepDriver> = (0..m)
        .map(|i| LockstepDriver::new(&first.schedule, i, faults, sim, seed))
        .collect();
    for (i, d) in drivers.iter_mut().enumerate() {
        d.place(first.schedule.paths[i].length());
    }
    let period = config.period_ns();
    let dt = period as f64 * 1e-9;
    let tolerance = config
        .goal_tolerance
        .max(paracord_executor::lockstep::ARRIVED);
    let mut out = LifelongRun {
        summary: life.summary(0.0),
        elapsed: 0.0,
        revisions: 1,
        refused: Vec::new(),
        min_clearance: f64::INFINITY,
        max_u: 0.0,
        holds: 0,
        violations: Vec::new(),
        execution: config.execution,
        trace: String::new(),
        hash: 0,
    };
    let note = |v: String, out: &mut Vec<String>| {
        if out.len() < 20 && !out.contains(&v) {
            out.push(v);
        }
    };
    let mut inflight: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut pending: Option<(Revision, Box<Executor>)> = None;
    let mut last_tau = vec![0.0; m];
    let mut last_hold = None;
    let mut retry_at = 0.0;
    let mut k: u64 = 0;
    loop {
        let t = k as f64 * dt;
        let now = START_NS + k * period;
        let mut delivered: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for (i, d) in drivers.iter_mut().enumerate() {
            delivered[i] = d.step(k, period, exec.plan_time_of(i), inflight[i].take());
        }
        // The handover: the new revision's executor takes over, its robots onto their
        // new paths.
        if pending
            .as_ref()
            .is_some_and(|(r, _)| r.handover <= t + 1e-9)
        {
            let (rev, mut next) = pending.take().expect("a pending revision");
            next.take_over(&exec, &rev.from, &rev.changed);
            for (i, d) in drivers.iter_mut().enumerate() {
                if rev.changed[i] {
                    let ds = exec.schedule().paths[i].length();
                    d.set_path(rev.schedule.paths[i].clone(), ds);
                    // What reached the executor this cycle was said on the old path.
                    if let Some(fb) = &mut delivered[i] {
                        fb.s = (fb.s - ds).max(0.0);
                    }
                }
            }
            exec = *next;
            last_tau = (0..m).map(|i| exec.plan_time_of(i)).collect();
            out.revisions += 1;
        }
        exec.cycle(now, &delivered[..m]);
        for (i, sp) in inflight.iter_mut().enumerate().take(m) {
            *sp = Some(exec.output().setpoints[i]);
        }
        if exec.hold() != last_hold {
            last_hold = exec.hold();
            if last_hold.is_some() {
                out.holds += 1;
            }
        }
        // What the executor knows, for the planner.
        let tau: Vec<f64> = (0..m).map(|i| exec.plan_time_of(i)).collect();
        let advancing: Vec<bool> = (0..m).map(|i| tau[i] > last_tau[i] + 1e-12).collect();
        last_tau.clone_from(&tau);
        let done: Vec<bool> = (0..m).map(|i| arrived(&exec, i, tolerance)).collect();
        let standing: Vec<bool> = (0..m)
            .map(|i| !advancing[i] && !done[i] && exec.waits_for(i).is_none())
            .collect();
        let heading: Vec<f64> = (0..m)
            .map(|i| exec.latest_feedback(i).map_or(f64::NAN, |f| f.theta))
            .collect();
        let snap = Snapshot {
            now: t,
            tau: &tau,
            advancing: &advancing,
            arrived: &done,
            revision: exec.schedule().revision,
            heading: &heading,
            standing: &standing,
        };
        if pending.is_none() && t >= retry_at {
            match life.revise(&snap, t + LEAD) {
                Some(Ok(rev)) => match Executor::new(rev.schedule.boxed_copy(), config) {
                    Ok(next) => pending = Some((rev, Box::new(next))),
                    Err(e) => {
                        // Its missions start again from the planner's state before it.
                        life.withdraw(&rev);
                        note(
                            format!("revision {} at {t:.2} s: {e}", rev.number),
                            &mut out.refused,
                        );
                        retry_at = t + RETRY;
                    }
                },
                Some(Err(e)) => {
                    note(format!("[revision] at {t:.2} s: {e}"), &mut out.refused);
                    retry_at = t + RETRY;
                }
                None => {}
            }
        } else {
            life.observe(&snap);
        }
        // The properties, at the true poses.
        let poses: Vec<Pose> = drivers.iter().map(|d| d.sim().true_pose()).collect();
        let sch = exec.schedule();
        let fleet = sch.fleet();
        let c = fleet.closest_at(&poses).clearance;
        let curvature: Vec<f64> = drivers
            .iter()
            .map(|d| d.sim().path().curvature(d.sim().true_projection().s))
            .collect();
        let u = fleet.risk_at(&poses, &curvature, &sch.safety).potential;
        out.min_clearance = out.min_clearance.min(c);
        out.max_u = out.max_u.max(u);
        if c <= 0.0 {
            note(
                format!("[contact] footprints touch at t = {t:.2} s"),
                &mut out.violations,
            );
        } else if c < sch.margin {
            note(
                format!(
                    "[margin] clearance {c:.4} m below the margin {} m at t = {t:.2} s (true poses)",
                    sch.margin
                ),
                &mut out.violations,
            );
        }
        if u > sch.safety.u_max {
            note(
                format!("[risk] U_rep {u:.3} above U_max at t = {t:.2} s (true poses)"),
                &mut out.violations,
            );
        }
        let _ = write!(out.trace, "{k} {}", exec.schedule().revision);
        for (i, d) in drivers.iter().enumerate() {
            let _ = write!(out.trace, " {:.6} {:.6}", tau[i], d.sim().s());
        }
        out.trace.push('\n');
        let still = drivers
            .iter()
            .enumerate()
            .all(|(i, d)| d.sim().v().abs() <= 0.02 * sch.max_speeds[i]);
        if life.done() && pending.is_none() && still {
            break;
        }
        if t > limit {
            note(
                format!(
                    "[missions] not all completed within {limit:.0} s: {}",
                    stuck(&exec, &life, &drivers, tolerance)
                ),
                &mut out.violations,
            );
            break;
        }
        k += 1;
    }
    out.elapsed = k as f64 * dt;
    out.summary = life.summary(out.elapsed);
    out.hash = paracord_executor::lockstep::fnv1a(out.trace.as_bytes());
    Ok(out)
}
