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
use crate::timing::ramp::{self, Limits};
use crate::timing::schedule::{self, Metrics, Plan};
use crate::timing::{pace, room};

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
fn timed_solution(space: &Space, limits: &Limits, plan: Plan, expanded: usize) -> Solution {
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
        let fastest = p.fastest_after(k, dt);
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

/// Plans a checked scenario by passing orders ([`orders`]), minimising `objective` over the
/// orders. The search runs on the planner's obstacle and, when `mu > 0` or the robots have
/// acceleration limits, on obstacles grown to the lower potentials of [`SAFETY_LADDER`] (a
/// threshold is started only while the last one's time is left of the budget); each result
/// is timed robot by robot within each one's limits ([`pace`]) and, for fleets of at most
/// [`RAMP_ROBOTS`] or while a larger fleet has no candidate yet (no threshold paced), its
/// paths (every shape of [`orders::CRAWL`] within limits, the first without), as found and
/// shortcut, are re-timed within the limits with the fleet as one ([`ramp`]). The time-only
/// plan is the candidate with the least makespan, the time + safety plan the one with the
/// least `makespan + mu * safety cost` of those that leave the executor room to stop the
/// fleet from any moment without breaking the margin ([`room::stop_clearance`]; judged
/// within acceleration limits for fleets of up to [`RAMP_ROBOTS`]), any candidate if none
/// does. The report is the planner's obstacle's. The returned roadmap is empty.
pub fn plan_orders(
    sc: &Scenario,
    objective: orders::Objective,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Result<(Outcome, orders::Report), Deadlocked> {
    let space = Space::new(sc).with_tables();
    let mu = sc.params.mu;
    let limits = sc.accel_limits();
    let t0 = Instant::now();
    let (pool, report) = candidates(sc, &space, &limits, objective, budget, progress)?;
    let picks = Picks::new(&space, &limits, budget, sc.params.seed, t0, pool);
    let ((time_only, _), (time_safety, roomy_ts)) = rayon::join(
        || picks.best(&|s| s.cost(1e-9), 0.0, false),
        || picks.best(&|s| s.cost(mu), mu, true),
    );
    // As for the roadmap: the faster plan is the time-only plan, the cheaper one by time +
    // mu * safety the time + safety plan; but a roomy time + safety plan is not given up
    // for one that is not.
    let (time_only, settled) = settle(time_only, time_safety.clone(), mu);
    let time_safety = if roomy_ts && settled.plan != time_safety.plan && !picks.roomy(&settled) {
        time_safety
    } else {
        settled
    };
    Ok((
        without_roadmap(space, time_only, time_safety, budget.notes()),
        report,
    ))
}

/// A candidate plan of [`plan_orders`].
struct Candidate {
    /// The plan, timed.
    sol: Solution,
    /// Whether it was paced robot by robot ([`pace`]), else ramped with the fleet as one.
    paced: bool,
}

/// The candidates of every threshold of [`SAFETY_LADDER`] tried (all of them when `mu > 0`
/// or the robots have limits, else the planner's obstacle alone; a threshold is started
/// only while the last one's time is left of the budget), in the order they were found,
/// and the report of the planner's obstacle; or the robots of a deadlock on the planner's
/// obstacle (which decides whether there is a plan at all).
fn candidates(
    sc: &Scenario,
    space: &Space,
    limits: &Limits,
    objective: orders::Objective,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Result<(Vec<Candidate>, orders::Report), Deadlocked> {
    let p = &sc.params;
    let settings = orders::Settings::planner(objective, p.seed);
    let u_max = p.safety.u_max;
    let mut pool: Vec<Candidate> = Vec::new();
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
        // The grown obstacles get a tenth of the perturbation rounds.
        let settings = orders::Settings {
            rounds: if k == 0 {
                settings.rounds
            } else {
                settings.rounds / 10
            },
            ..settings
        };
        let staircase = orders::Shape::Staircase;
        let found = orders::plan(space, share * u_max, staircase, &settings, budget);
        let (plans, rep, waits) = match found {
            Ok(found) => found,
            // The planner's own obstacle decides whether there is a plan at all.
            Err(d) if k == 0 => {
                let robots = d.robots.iter().map(|&i| sc.robots[i].name.clone());
                return Err(Deadlocked {
                    robots: robots.collect(),
                });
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
            let out_of_time = || !first && budget.over();
            let at_top = plans.last().expect("a plan per shape");
            let waits = waits.as_ref();
            if let Some(sol) = paced(
                space,
                limits,
                at_top,
                waits,
                evaluated,
                &out_of_time,
                progress,
            ) {
                pool.push(Candidate { sol, paced: true });
            }
        }
        let have_one = !pool.is_empty();
        let ramped = ramped(space, limits, plans, evaluated, have_one, budget);
        pool.extend(
            ramped
                .into_iter()
                .map(|sol| Candidate { sol, paced: false }),
        );
        report.get_or_insert(rep);
        last = started.elapsed();
    }
    Ok((pool, report.expect("the planner's obstacle was searched")))
}

/// The orders' plan at top speed `at_top` paced robot by robot within each one's limits
/// ([`pace`], on the orders' `waits`, giving up once `out_of_time` says so), and checked
/// as every plan is before it may be picked (the motion, and the margin on the clearance
/// the metrics sampled); `None`, said on `progress`, when it does not settle, runs out of
/// time or fails the check.
fn paced(
    space: &Space,
    limits: &Limits,
    at_top: &Plan,
    waits: Option<&pace::Waits>,
    evaluated: usize,
    out_of_time: &dyn Fn() -> bool,
    progress: &mut dyn FnMut(&str),
) -> Option<Solution> {
    let max_knots = paracord_shared::wire::MAX_KNOTS;
    let Some(profile) = waits.and_then(|w| pace::pace_until(w, limits, max_knots, out_of_time))
    else {
        if out_of_time() {
            progress("  each robot within its own limits: out of time");
        } else {
            progress("  each robot within its own limits: not settled");
        }
        return None;
    };
    let sol = paced_solution(space, at_top.clone(), profile, evaluated);
    let checked = verify::verify_motion(space, &sol.profile, limits)
        .map_err(|e| e.to_string())
        .and_then(|()| {
            let c = sol.metrics.min_clearance;
            (c >= space.margin - 1e-9)
                .then_some(())
                .ok_or_else(|| format!("clearance {c:.4} m under the margin {} m", space.margin))
        });
    match checked {
        Ok(()) => {
            progress(&format!(
                "  each robot within its own limits: last arrival {:.3} s",
                sol.metrics.makespan,
            ));
            Some(sol)
        }
        Err(e) => {
            progress(&format!(
                "  each robot within its own limits: rejected by the check ({e})"
            ));
            None
        }
    }
}

/// The orders' `plans` (one per shape of [`orders::CRAWL`]) re-timed with the fleet as one
/// ([`ramp`]): every shape within limits, the first alone without limits or once the time
/// is up, none for a large fleet (more than [`RAMP_ROBOTS`]) that already has a candidate
/// (`have_one`; its ramps take 10 to 15 s and lose 60 to 340%).
fn ramped(
    space: &Space,
    limits: &Limits,
    plans: Vec<Plan>,
    evaluated: usize,
    have_one: bool,
    budget: &Budget,
) -> Vec<Solution> {
    let large = space.dim() > RAMP_ROBOTS;
    let shapes = if large && have_one {
        0
    } else if limits.is_none() || budget.over() {
        1
    } else {
        plans.len()
    };
    plans
        .into_par_iter()
        .take(shapes)
        .map(|plan| timed_solution(space, limits, plan, evaluated))
        .collect()
}

/// The candidates and what picking among them needs.
struct Picks<'a> {
    space: &'a Space,
    limits: &'a Limits,
    budget: &'a Budget,
    /// The seed of the shortcutting.
    seed: u64,
    /// When the planning started (the picks' search time counts from it).
    t0: Instant,
    pool: Vec<Candidate>,
    /// Whether room to stop is judged at all: for fleets of up to [`RAMP_ROBOTS`] within
    /// limits (a larger one's candidates are paced, which leave the room by construction).
    judged: bool,
    /// Whether each candidate leaves the executor room to stop (see [`Picks::roomy`]).
    room: Vec<bool>,
}

impl<'a> Picks<'a> {
    /// The picks among `pool`, each judged for its room to stop.
    fn new(
        space: &'a Space,
        limits: &'a Limits,
        budget: &'a Budget,
        seed: u64,
        t0: Instant,
        pool: Vec<Candidate>,
    ) -> Picks<'a> {
        let mut picks = Picks {
            space,
            limits,
            budget,
            seed,
            t0,
            pool,
            judged: space.dim() <= RAMP_ROBOTS && !limits.is_none(),
            room: Vec::new(),
        };
        picks.room = picks.pool.par_iter().map(|c| picks.roomy(&c.sol)).collect();
        picks
    }

    /// Whether `s` leaves the executor room to stop the fleet from any moment without
    /// breaking the margin ([`room::leaves_room`]): the time + safety plan, the one the
    /// executor runs, prefers those that do. Every plan does where room is not judged.
    fn roomy(&self, s: &Solution) -> bool {
        !self.judged || room::leaves_room(self.space, &s.profile, self.limits)
    }

    /// The best candidate by `cost` (of those the fleet ramped as one, with `ramped`), the
    /// roomy ones first with `prefer`; with whether it was paced and is roomy.
    fn pick(
        &self,
        cost: &dyn Fn(&Solution) -> f64,
        ramped: bool,
        prefer: bool,
    ) -> Option<(Solution, bool, bool)> {
        let key = |k: usize| (prefer && !self.room[k], cost(&self.pool[k].sol));
        let mut best: Option<usize> = None;
        for (k, c) in self.pool.iter().enumerate() {
            if !(ramped && c.paced) && best.is_none_or(|b| key(k) < key(b)) {
                best = Some(k);
            }
        }
        best.map(|b| (self.pool[b].sol.clone(), self.pool[b].paced, self.room[b]))
    }

    /// A pick (with whether it was paced and is roomy) shortcut, for the weight `mu`, and
    /// kept when better (and, with `prefer`, as roomy); not a large fleet's paced pick
    /// (the shortcut plan would ramp as one). With whether the plan kept is roomy.
    fn improve(
        &self,
        (sol, each, roomy_sol): (Solution, bool, bool),
        mu: f64,
        prefer: bool,
    ) -> (Solution, bool) {
        let (space, budget) = (self.space, self.budget);
        let stamped = |sol: Solution| Solution {
            mu,
            search_time: self.t0.elapsed(),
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
        let cut = shortcut::shortcut(space, found, mu, self.seed, budget);
        let states: Vec<&[f64]> = cut.iter().map(|x| x.as_slice()).collect();
        let alt = timed_solution(
            space,
            self.limits,
            Plan::timed(space, &states),
            sol.expanded,
        );
        let roomy_alt = !prefer || self.roomy(&alt);
        let better = (prefer && !roomy_alt, cost(&alt)) < (prefer && !roomy_sol, cost(&sol));
        if better {
            (stamped(alt), roomy_alt)
        } else {
            (stamped(sol), roomy_sol)
        }
    }

    /// The plan for the weight `mu` by `cost` (roomy ones first with `prefer`), with
    /// whether it is roomy: the best pick improved; when it is paced, the best ramped one
    /// too (its shortcut plan may ramp better than the paced pick's; and with less time,
    /// when no threshold was paced, it would have been the pick and been improved, so more
    /// time never gives a worse plan, roomy ones first where they are preferred). A large
    /// fleet has ramped candidates only where pacing failed. Where roomy ones are
    /// preferred, the cheapest of all is improved too: its shortcut plan may be roomy and
    /// cheaper than the roomy pick's (so that a roomy candidate found with more time does
    /// not displace it).
    fn best(&self, cost: &dyn Fn(&Solution) -> f64, mu: f64, prefer: bool) -> (Solution, bool) {
        let key = |x: &(Solution, bool)| (prefer && !x.1, cost(&x.0));
        let first = self
            .pick(cost, false, prefer)
            .expect("a candidate per threshold searched");
        let each = first.1;
        let mut picks = vec![first];
        if let Some(ramped) = self.pick(cost, true, prefer).filter(|_| each) {
            picks.push(ramped);
        }
        if let Some(cheapest) = self.pick(cost, false, false).filter(|_| prefer) {
            if picks.iter().all(|x| x.0.plan != cheapest.0.plan) {
                picks.push(cheapest);
            }
        }
        let mut improved = picks.into_iter().map(|x| self.improve(x, mu, prefer));
        let mut best = improved.next().expect("one pick");
        for x in improved {
            if key(&x) < key(&best) {
                best = x;
            }
        }
        best
    }
}
