//! The pipeline of `--method orders` ([`plan_orders`]): from a checked scenario to its two
//! plans. Passing orders are searched on the planner's obstacle and on obstacles grown to
//! lower potentials ([`SAFETY_LADDER`]); each result is paced robot by robot and ramped
//! with the fleet as one, and of these candidates the fastest is the time-only plan and
//! the cheapest by time + mu * safety, of those that leave the executor room to stop, the
//! time + safety plan.

use std::fmt;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::check::verify;
use crate::io::scenario::Scenario;
use crate::methods::outcome::{settle, without_roadmap, Outcome, Solution};
use crate::methods::{orders, shortcut};
use crate::resources::budget::Budget;
use crate::space::Space;
use crate::timing::schedule::{self, Metrics, Plan};
use crate::timing::{pace, ramp, room};

/// Why `--method orders` found no plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Deadlocked {
    /// The robots whose conflicts could not be ordered.
    pub robots: Vec<String>,
}

impl fmt::Display for Deadlocked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no order of passing works for {}: every order deadlocks (a robot's start or goal \
             lies in another's way); change a path, or try --method prm",
            self.robots.join(", ")
        )
    }
}

impl std::error::Error for Deadlocked {}

/// `plan` re-timed within `limits` and evaluated, as a solution of the time-only search.
fn timed_solution(space: &Space, limits: &ramp::Limits, plan: Plan, expanded: usize) -> Solution {
    let (profile, metrics) = ramp::timed(space, &plan, limits, schedule::evaluate(space, &plan));
    Solution {
        mu: 0.0,
        plan,
        profile,
        metrics,
        search_time: Duration::ZERO,
        expanded,
    }
}

/// A profile of [`pace`] for `plan` (the orders' plan at top speed) as a solution: its
/// makespan and clearance, and the motion and safety costs of the path it follows.
fn paced_solution(space: &Space, plan: Plan, profile: ramp::Profile, expanded: usize) -> Solution {
    let followed = followed_path(space, &profile);
    let metrics = Metrics {
        makespan: profile.makespan(),
        jump_makespan: plan.makespan(),
        min_clearance: ramp::min_clearance(space, &profile),
        ..schedule::evaluate_costs(space, &followed)
    };
    Solution {
        mu: 0.0,
        plan,
        profile,
        metrics,
        search_time: Duration::ZERO,
        expanded,
    }
}

/// The coordination path `p` follows, as a polyline through points where the fastest
/// robot has moved at most the planner's step (its chords then stray from the curve by
/// a fraction of a millimetre).
fn followed_path(space: &Space, p: &ramp::Profile) -> Plan {
    let mut times = Vec::new();
    let mut states = Vec::new();
    let mut s = vec![0.0; p.dim];
    for k in 0..p.len() {
        let Some(&next) = p.times.get(k + 1) else {
            times.push(p.times[k]);
            states.extend_from_slice(p.knot(k));
            break;
        };
        let dt = next - p.times[k];
        let fastest = (0..p.dim)
            .map(|i| {
                let v = p.velocity(k)[i];
                v.abs().max((v + p.acceleration(k, i) * dt).abs())
            })
            .fold(0.0, f64::max);
        let n = ((fastest * dt) / space.step).ceil().max(1.0) as usize;
        for j in 0..n {
            let t = p.times[k] + dt * j as f64 / n as f64;
            p.state_at(t, &mut s);
            times.push(t);
            states.extend_from_slice(&s);
        }
    }
    Plan {
        dim: p.dim,
        times,
        states,
    }
}

/// Fleets of more robots than this that [`pace`] times robot by robot are not also
/// ramped as one ([`ramp`]): at 100 robots a ramp takes 10 to 15 s and comes out 60 to
/// 340% slower.
pub const RAMP_ROBOTS: usize = 32;

/// The potential thresholds [`plan_orders`] tries, as fractions of `u_max`: the planner's
/// own obstacle and obstacles grown to lower potentials, down to keeping out of every
/// potential.
pub const SAFETY_LADDER: [f64; 6] = [1.0, 0.5, 0.25, 0.1, 0.03, 0.0];

/// Plans a checked scenario by passing orders ([`orders`]), minimising `objective` over
/// the orders. The search runs on the planner's obstacle and, when `mu > 0` or the robots
/// have acceleration limits, on obstacles grown to the lower potentials of
/// [`SAFETY_LADDER`] (a threshold is started only while the last one's time is left of
/// the budget); each result is timed robot by robot within each one's limits ([`pace`])
/// and, for fleets of at most [`RAMP_ROBOTS`] or while a larger fleet has no candidate yet
/// (no threshold paced), its paths
/// (every shape of [`orders::CRAWL`] within limits, the first without), as found and
/// shortcut, are re-timed within the limits with the fleet as one ([`ramp`]). The
/// time-only plan is the candidate with the least makespan, the time + safety plan the one
/// with the least `makespan + mu * safety cost` of those that leave the executor room to
/// stop the fleet from any moment without breaking the margin ([`room::stop_clearance`];
/// judged within acceleration limits for fleets of up to [`RAMP_ROBOTS`]), any candidate
/// if none does. The report is the planner's obstacle's.
/// The returned roadmap is empty.
pub fn plan_orders(
    sc: &Scenario,
    objective: orders::Objective,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Result<(Outcome, orders::Report), Deadlocked> {
    let space = Space::new(sc).with_tables();
    let p = &sc.params;
    let limits = sc.accel_limits();
    let settings = orders::Settings::planner(objective, p.seed);
    let u_max = sc.params.safety.u_max;
    let names = |r: &[usize]| r.iter().map(|&i| sc.robots[i].name.clone()).collect();
    let t0 = Instant::now();
    let mut pool: Vec<Solution> = Vec::new();
    // Whether each of the pool was paced robot by robot.
    let mut paced: Vec<bool> = Vec::new();
    let mut report: Option<orders::Report> = None;
    let ladder = if p.mu > 0.0 || !limits.is_none() {
        &SAFETY_LADDER[..]
    } else {
        &SAFETY_LADDER[..1]
    };
    // How long the last threshold took: the next one starts only if that much is left.
    let mut last = Duration::ZERO;
    for (k, share) in ladder.iter().enumerate() {
        if k > 0 && (budget.over() || budget.short_of(last)) {
            budget.note("fewer potential thresholds were tried");
            break;
        }
        let started = Instant::now();
        let threshold = share * u_max;
        // The grown obstacles get a tenth of the perturbation rounds.
        let settings = orders::Settings {
            rounds: if k == 0 {
                settings.rounds
            } else {
                settings.rounds / 10
            },
            ..settings
        };
        let found = orders::plan(
            &space,
            threshold,
            orders::Shape::Staircase,
            &settings,
            budget,
        );
        let (plans, rep, waits) = match found {
            Ok(found) => found,
            // The planner's own obstacle decides whether there is a plan at all.
            Err(d) if k == 0 => {
                return Err(Deadlocked {
                    robots: names(&d.robots),
                })
            }
            Err(_) => continue,
        };
        progress(&format!(
            "U_rep > {share} u_max: {} conflicts, {} orders evaluated ({}), last arrival {:.3} s",
            rep.conflicts,
            rep.evaluated,
            rep.how,
            rep.arrivals.iter().copied().fold(0.0, f64::max)
        ));
        let evaluated = rep.evaluated;
        // Each robot within its own limits: the waits of the orders are all they keep.
        if !limits.is_none() {
            // Without a candidate yet, the pace runs to its end whatever the time: a large
            // fleet's ramp would take longer and lose more.
            let first = pool.is_empty();
            match waits.as_ref().and_then(|w| {
                pace::pace_until(w, &limits, paracord_shared::wire::MAX_KNOTS, &|| {
                    !first && budget.over()
                })
            }) {
                Some(profile) => {
                    let at_top = plans.last().expect("a plan per shape").clone();
                    let sol = paced_solution(&space, at_top, profile, evaluated);
                    // Checked as every plan is, before it may be picked: the motion, and the
                    // margin on the clearance the metrics sampled.
                    let checked = verify::verify_motion(&space, &sol.profile, &limits)
                        .map_err(|e| e.to_string())
                        .and_then(|()| {
                            let c = sol.metrics.min_clearance;
                            (c >= space.margin - 1e-9).then_some(()).ok_or_else(|| {
                                format!("clearance {c:.4} m under the margin {} m", space.margin)
                            })
                        });
                    match checked {
                        Ok(()) => {
                            progress(&format!(
                                "  each robot within its own limits: last arrival {:.3} s",
                                sol.metrics.makespan,
                            ));
                            pool.push(sol);
                            paced.push(true);
                        }
                        Err(e) => progress(&format!(
                            "  each robot within its own limits: rejected by the check ({e})"
                        )),
                    }
                }
                None if !first && budget.over() => {
                    progress("  each robot within its own limits: out of time")
                }
                None => progress("  each robot within its own limits: not settled"),
            }
        }
        // The fleet ramped as one along each shape: one shape without limits or once the
        // time is up, none for a large fleet paced robot by robot or with a candidate
        // already (its ramps take 10 to 15 s and lose 60 to 340%).
        let large = space.dim() > RAMP_ROBOTS;
        let shapes = if large && !pool.is_empty() {
            0
        } else if limits.is_none() || budget.over() {
            1
        } else {
            plans.len()
        };
        let timed: Vec<Solution> = plans
            .into_par_iter()
            .take(shapes)
            .map(|plan| timed_solution(&space, &limits, plan, evaluated))
            .collect();
        paced.extend(timed.iter().map(|_| false));
        pool.extend(timed);
        report.get_or_insert(rep);
        last = started.elapsed();
    }
    let report = report.expect("the planner's obstacle was searched");
    // Whether a candidate leaves the executor room to stop the fleet from any moment
    // without breaking the margin (room.rs): the time + safety plan, the one the executor
    // runs, prefers those that do. Judged for fleets of up to RAMP_ROBOTS (a larger one's
    // candidates are paced, which leave the room by construction).
    let judged = space.dim() <= RAMP_ROBOTS && !limits.is_none();
    let roomy = |s: &Solution| !judged || room::leaves_room(&space, &s.profile, &limits);
    let room: Vec<bool> = pool.par_iter().map(roomy).collect();
    // The best candidate by `cost` (of those the fleet ramped as one, with `ramped`), the
    // roomy ones first with `prefer`; with whether it was paced and is roomy.
    let pick = |cost: &dyn Fn(&Solution) -> f64,
                ramped: bool,
                prefer: bool|
     -> Option<(Solution, bool, bool)> {
        let key = |k: usize| (prefer && !room[k], cost(&pool[k]));
        let mut best: Option<usize> = None;
        for (k, &each) in paced.iter().enumerate() {
            if !(ramped && each) && best.is_none_or(|b| key(k) < key(b)) {
                best = Some(k);
            }
        }
        best.map(|b| (pool[b].clone(), paced[b], room[b]))
    };
    // The two picks shortcut (for time alone, and for time + safety), kept when better
    // (and, with `prefer`, as roomy); not a large fleet's paced pick (the shortcut plan
    // would ramp as one).
    let improve = |(sol, each, roomy_sol): (Solution, bool, bool),
                   mu: f64,
                   prefer: bool|
     -> (Solution, bool) {
        let stamped = |sol: Solution| Solution {
            mu,
            search_time: t0.elapsed(),
            ..sol
        };
        if each && space.dim() > RAMP_ROBOTS {
            return (stamped(sol), roomy_sol);
        }
        if budget.over() {
            budget.note(format!("the plan for mu = {mu} was not shortcut"));
            return (stamped(sol), roomy_sol);
        }
        let cost = |s: &Solution| s.cost(mu.max(1e-9));
        let found: Vec<Vec<f64>> = (0..sol.plan.len())
            .map(|k| sol.plan.knot(k).to_vec())
            .collect();
        let cut = shortcut::shortcut(&space, found, mu, p.seed, budget);
        let states: Vec<&[f64]> = cut.iter().map(|x| x.as_slice()).collect();
        let alt = timed_solution(&space, &limits, Plan::timed(&space, &states), sol.expanded);
        let roomy_alt = !prefer || roomy(&alt);
        let better = (prefer && !roomy_alt, cost(&alt)) < (prefer && !roomy_sol, cost(&sol));
        if better {
            (stamped(alt), roomy_alt)
        } else {
            (stamped(sol), roomy_sol)
        }
    };
    // The best pick improved; when it is paced, the best ramped one too (its shortcut plan
    // may ramp better than the paced pick's; and with less time, when no threshold was
    // paced, it would have been the pick and been improved, so more time never gives a
    // worse plan, roomy ones first where they are preferred). A large fleet has ramped
    // candidates only where pacing failed.
    // Where roomy ones are preferred, the cheapest of all is improved too: its shortcut
    // plan may be roomy and cheaper than the roomy pick's (so that a roomy candidate found
    // with more time does not displace it).
    let best = |cost: &dyn Fn(&Solution) -> f64, mu: f64, prefer: bool| -> (Solution, bool) {
        let key = |x: &(Solution, bool)| (prefer && !x.1, cost(&x.0));
        let first = pick(cost, false, prefer).expect("a candidate per threshold searched");
        let each = first.1;
        let mut picks = vec![first];
        if let Some(ramped) = pick(cost, true, prefer).filter(|_| each) {
            picks.push(ramped);
        }
        if let Some(cheapest) = pick(cost, false, false).filter(|_| prefer) {
            if picks.iter().all(|x| x.0.plan != cheapest.0.plan) {
                picks.push(cheapest);
            }
        }
        let mut improved = picks.into_iter().map(|x| improve(x, mu, prefer));
        let mut best = improved.next().expect("one pick");
        for x in improved {
            if key(&x) < key(&best) {
                best = x;
            }
        }
        best
    };
    let ((time_only, _), (time_safety, roomy_ts)) = rayon::join(
        || best(&|s| s.cost(1e-9), 0.0, false),
        || best(&|s| s.cost(p.mu), p.mu, true),
    );
    // As for the roadmap: the faster plan is the time-only plan, the cheaper one by time +
    // mu * safety the time + safety plan; but a roomy time + safety plan is not given up
    // for one that is not.
    let (time_only, settled) = settle(time_only, time_safety.clone(), p.mu);
    let time_safety = if roomy_ts && settled.plan != time_safety.plan && !roomy(&settled) {
        time_safety
    } else {
        settled
    };

    Ok((
        without_roadmap(space, time_only, time_safety, budget.notes()),
        report,
    ))
}
