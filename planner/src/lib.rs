//! The paracord planner: Pareto-optimal, safety-aware coordination of robots on fixed
//! paths, after *Pareto-optimal coordination of multiple robots with safety guarantees*
//! (sections 2 to 6).
//!
//! The pipeline, one folder per stage:
//! [`io`] (the scenario read and checked, and every file written or read back) ->
//! [`space`] (the coordination space, collision and forbidden regions, the pairwise
//! tables) -> [`methods`] (the roadmap of the paper, passing orders, the lattice
//! reference, the delay plan) -> [`timing`] (the plan at top speeds and its metrics,
//! re-timed within acceleration limits) -> [`io`] again (files) and [`figures`];
//! [`check`] judges plans apart from the methods, [`bench`](mod@bench) measures them,
//! and [`resources`] holds the time budget and the memory estimate.
//! [`plan`] runs the roadmap pipeline twice on one roadmap: time only (mu = 0) and
//! time + safety.
//!
//! # Module dependencies
//!
//! The modules depend on each other one way, with no cycle: each uses only modules of the
//! layers above its own (`tests/modules.rs` checks it; a module listed here holds the
//! modules below it that are not listed themselves).
//!
//! 1. [`resources::budget`], [`bench::meter`] and [`space::pairs`] (the pairwise tables,
//!    made from the robots' paths and footprints)
//! 2. [`space`] (the coordination space; its edge checks read the tables of
//!    [`space::pairs`])
//! 3. [`timing::schedule`], [`methods::delay`]
//! 4. [`methods::prm::roadmap`], [`methods::grid`], [`io::schedule_file`] (the one
//!    definition of `schedule.json`), [`timing::ramp`] (acceleration-limited re-timing)
//! 5. [`methods::prm::search`], [`methods::shortcut`], [`io::generate`],
//!    [`resources::need`] (the memory estimate, from the sizes of the tables, edges and
//!    roadmap), [`check::verify`] (the independent check of plans and of their ramped
//!    profiles), [`timing::pace`] (each robot timed within its own limits, for the waits
//!    of passing orders)
//! 6. [`io::scenario`] (read and check: it refuses starts and goals that collide under the
//!    inflation of [`space`] and scenarios above the memory of [`resources::need`], and
//!    makes the [`space::Space`] of a checked scenario); [`methods::orders`]
//!    (passing orders at the conflicts, timed exactly; its tests check the plans with
//!    [`check::verify`]); [`timing::room`] (the room a timed plan leaves the executor to
//!    stop, with [`timing::pace`]'s reaction time)
//! 7. [`io::export`], [`bench`](mod@bench), [`check::bound`] (the lower bound of the best
//!    plan)
//! 8. [`io::saved`], [`bench::compare`] (the coordination methods side by side, against
//!    [`check::bound`])
//! 9. [`io::outputs`] (the files of `paracord plan`)
//! 10. [`figures`]
//!
//! The pipeline starts with the scenario, yet [`io::scenario`] comes late in this order:
//! checking a scenario needs the inflation and the memory estimate, while the space, the
//! roadmap and the searches need only paths, footprints and numbers, never the file format
//! ([`io::saved`] makes a space from a schedule file, with no scenario). A folder's
//! `mod.rs` that only declares its modules needs no place in the list.

pub mod bench;
pub mod check;
pub mod figures;
pub mod io;
pub mod methods;
pub mod resources;
pub mod space;
pub mod timing;

// The modules by their names before the folders, so that callers keep their paths.
pub use bench::{compare, meter};
pub use check::{bound, verify};
pub use io::{export, generate, outputs, saved, scenario, schedule_file};
pub use methods::delay as seed;
pub use methods::prm::{roadmap, search};
pub use methods::{grid, orders, shortcut};
pub use resources::{budget, need};
pub use space::pairs;
pub use timing::{pace, ramp, room, schedule};

use std::fmt;

use rayon::prelude::*;
use std::time::{Duration, Instant};

use io::scenario::Scenario;
use methods::prm::roadmap::{Roadmap, GOAL, START};
use methods::prm::search::Adjacency;
use resources::budget::Budget;
use space::Space;
use timing::schedule::{Metrics, Plan};

/// One optimised plan.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The weight of the safety cost used in the search.
    pub mu: f64,
    /// The timed coordination path the search found (speeds that jump).
    pub plan: Plan,
    /// What the robots follow: `plan` re-timed within the robots' acceleration limits
    /// ([`ramp`]), or `plan` itself without limits.
    pub profile: ramp::Profile,
    /// Its metrics.
    pub metrics: Metrics,
    /// Time spent in the search.
    pub search_time: Duration,
    /// Vertices the search expanded.
    pub expanded: usize,
}

/// Both plans of a scenario and how they were found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The coordination space.
    pub space: Space,
    /// The roadmap both plans were found on.
    pub roadmap: Roadmap,
    /// Time spent building the roadmap.
    pub roadmap_time: Duration,
    /// The plan that minimises time only (mu = 0).
    pub time_only: Solution,
    /// The plan that minimises time + mu * safety cost.
    pub time_safety: Solution,
    /// What a time limit cut short (empty when nothing was): the plans are then the best
    /// found in time, not the best the roadmap holds.
    pub cut_short: Vec<String>,
}

/// Why no plan was found.
#[derive(Clone, Debug, PartialEq)]
pub struct NoPath {
    /// Robot names.
    pub robots: Vec<String>,
    /// Roadmap vertices.
    pub vertices: usize,
    /// Roadmap edges.
    pub edges: usize,
    /// Vertices connected to the start, ignoring direction.
    pub start_component: usize,
    /// Vertices connected to the goal, ignoring direction.
    pub goal_component: usize,
    /// Whether start and goal are connected when edge direction is ignored.
    pub same_component: bool,
    /// Samples drawn, and dropped because they could not be made usable.
    pub drawn: usize,
    /// Samples dropped.
    pub dropped: usize,
    /// What a time limit cut short before any plan was found (empty when nothing was).
    pub cut_short: Vec<String>,
}

impl fmt::Display for NoPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.cut_short.is_empty() {
            return write!(
                f,
                "the time limit ran out before any collision-free coordination of {} was found \
                 ({}); allow more time, or fewer samples",
                self.robots.join(", "),
                self.cut_short.join("; ")
            );
        }
        writeln!(
            f,
            "no collision-free coordination of {} was found on the roadmap.",
            self.robots.join(", ")
        )?;
        writeln!(
            f,
            "  roadmap: {} vertices, {} edges ({} samples drawn, {} could not be made collision-free)",
            self.vertices, self.edges, self.drawn, self.dropped
        )?;
        if self.same_component {
            writeln!(
                f,
                "  start and goal are connected, but only through edges that move some robot backwards"
            )?;
        } else {
            writeln!(
                f,
                "  start and goal are in different components ({} vertices reach the start, {} the goal)",
                self.start_component, self.goal_component
            )?;
        }
        write!(
            f,
            "  try: more samples (--samples {}), more neighbours (planner.neighbours), a smaller \
             planner.step or planner.margin, a higher planner.u_max (or lower eta / d_star), or \
             planner.allow_reverse = true; if the robots block each other for good, change a path",
            (self.vertices * 4).max(1000)
        )
    }
}

impl std::error::Error for NoPath {}

/// The delay plan of `rm` as a found path, its legs checked (they are candidate edges the
/// search may not have reached); `None` without one or when a leg fails.
/// The delay plan as a found path, its legs checked once for both searches (each check of
/// a long leg of a large fleet takes seconds): `once` holds it.
fn delay_found_once(
    space: &Space,
    rm: &Roadmap,
    once: &std::sync::OnceLock<Option<search::Found>>,
) -> Option<search::Found> {
    once.get_or_init(|| delay_found(space, rm)).clone()
}

fn delay_found(space: &Space, rm: &Roadmap) -> Option<search::Found> {
    let vertices = rm.delay_plan.clone()?;
    for w in vertices.windows(2) {
        let (a, b) = (w[0], w[1]);
        space.check_edge(rm.state(a), rm.potentials[a], rm.state(b), rm.potentials[b])?;
    }
    Some(search::Found {
        vertices,
        cost: f64::NAN,
        expanded: 0,
    })
}

/// The solution of a found path: shortcut (unless `as_found`), timed, re-timed within
/// `limits`, evaluated.
#[allow(clippy::too_many_arguments)]
fn finish(
    space: &Space,
    rm: &Roadmap,
    found: &search::Found,
    mu: f64,
    seed: u64,
    limits: &ramp::Limits,
    budget: &Budget,
    as_found: bool,
) -> Solution {
    let t0 = Instant::now();
    let path: Vec<Vec<f64>> = found
        .vertices
        .iter()
        .map(|&v| rm.state(v).to_vec())
        .collect();
    let path = if as_found {
        path
    } else {
        shortcut::shortcut(space, path, mu, seed, budget)
    };
    let timing = Instant::now();
    let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
    let plan = Plan::timed(space, &states);
    let (profile, metrics) = ramp::timed(space, &plan, limits, schedule::evaluate(space, &plan));
    budget.reserve(timing.elapsed());
    Solution {
        mu,
        plan,
        profile,
        metrics,
        search_time: t0.elapsed(),
        expanded: found.expanded,
    }
}

/// The delay plan as found, timed and evaluated once for both searches (neither the
/// timing nor the evaluation depends on `mu`; each takes seconds for a large fleet):
/// their fallback and, within acceleration limits, a candidate every plan must beat.
/// `None` without a delay plan.
fn delay_solved_once(
    space: &Space,
    rm: &Roadmap,
    delay: &Delay,
    seed: u64,
    limits: &ramp::Limits,
    budget: &Budget,
) -> Option<Solution> {
    delay
        .solved
        .get_or_init(|| {
            let found = delay_found_once(space, rm, &delay.found)?;
            Some(finish(space, rm, &found, 0.0, seed, limits, budget, true))
        })
        .clone()
}

/// The delay plan, found and solved, each once for both searches.
#[derive(Default)]
struct Delay {
    found: std::sync::OnceLock<Option<search::Found>>,
    solved: std::sync::OnceLock<Option<Solution>>,
}

#[allow(clippy::too_many_arguments)]
fn solve(
    space: &Space,
    rm: &Roadmap,
    adj: &Adjacency,
    mu: f64,
    seed: u64,
    limits: &ramp::Limits,
    budget: &Budget,
    delay: &Delay,
) -> Option<Solution> {
    let t0 = Instant::now();
    let found = match search::astar_within(space, rm, adj, mu, budget) {
        Some(found) => found,
        // Out of time: the delay plan, when there is one, is the best plan found so far.
        None if budget.over() || budget.short_of(budget.reserved()) => {
            let solved = delay_solved_once(space, rm, delay, seed, limits, budget)?;
            budget.note(format!("the plan for mu = {mu} is the delay plan"));
            return Some(Solution {
                mu,
                search_time: t0.elapsed(),
                ..solved
            });
        }
        None => return None,
    };
    let mut best = finish(space, rm, &found, mu, seed, limits, budget, false);
    // With limits the search's best plan that jumps need not ramp best: a path with fewer
    // corners may be faster once every corner costs a blend. The delay plan (a few long
    // legs), as it is and shortcut, is the other candidate, so that more planning never
    // writes a slower schedule than the delay plan's (what a run cut short writes).
    // (The delay plan as found is timed and evaluated once for both searches; shortcut,
    // only when there is the time for it: each evaluation of a large fleet takes seconds.)
    if !limits.is_none() {
        let joint = |s: &Solution| s.metrics.makespan + mu * s.metrics.safety_cost;
        let keep = |alt: Solution, best: &mut Solution| {
            if joint(&alt) < joint(best) {
                *best = Solution {
                    mu,
                    expanded: found.expanded,
                    ..alt
                };
            }
        };
        if let Some(as_found) = delay_solved_once(space, rm, delay, seed, limits, budget) {
            keep(as_found, &mut best);
        }
        if !budget.short_of(budget.reserved() * 2) {
            if let Some(d) = delay_found_once(space, rm, &delay.found) {
                let cut = finish(space, rm, &d, mu, seed, limits, budget, false);
                keep(cut, &mut best);
            }
        }
    }
    best.search_time = t0.elapsed();
    Some(best)
}

/// The two plans swapped in where one is better at the other's objective: should the time +
/// safety plan be the faster one, it is also the better time-only plan, and should the
/// time-only plan cost less time + `mu` * safety, it is also the better time + safety plan.
fn settle(time_only: Solution, time_safety: Solution, mu: f64) -> (Solution, Solution) {
    let joint = |s: &Solution| s.metrics.makespan + mu * s.metrics.safety_cost;
    if time_safety.metrics.makespan < time_only.metrics.makespan {
        let t = Solution {
            mu: 0.0,
            ..time_safety.clone()
        };
        (t, time_safety)
    } else if joint(&time_only) < joint(&time_safety) {
        let s = Solution {
            mu,
            ..time_only.clone()
        };
        (time_only, s)
    } else {
        (time_only, time_safety)
    }
}

/// Plans a checked scenario: builds one roadmap and searches it twice. `progress`
/// receives a line per stage.
pub fn plan(sc: &Scenario, progress: &mut dyn FnMut(&str)) -> Result<Outcome, NoPath> {
    plan_within(sc, &Budget::unlimited(), progress)
}

/// [`plan`] within a time budget: sampling stops at [`budget::SAMPLING_SHARE`] of it, and
/// the searches and shortcutting when it is spent; [`Outcome::cut_short`] says what was cut.
/// A search cut short falls back on the delay plan ([`seed`]) when there is one.
pub fn plan_within(
    sc: &Scenario,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Result<Outcome, NoPath> {
    let space = Space::new(sc).with_tables();
    let p = &sc.params;
    let t0 = Instant::now();
    let mut roadmap = roadmap::build_within(
        &space,
        p.samples,
        p.neighbours,
        p.seed,
        p.allow_reverse,
        budget,
        progress,
    );
    let roadmap_time = t0.elapsed();
    let adj = Adjacency::new(&roadmap);
    let no_path = |roadmap: &mut Roadmap| {
        // Under a time limit, the components are not worth waiting for.
        if !budget.limited() {
            roadmap.check_all(&space);
        } else {
            roadmap.settle();
        }
        let comp = search::components(roadmap);
        let count = |c: usize| comp.iter().filter(|&&x| x == c).count();
        NoPath {
            robots: sc.robots.iter().map(|r| r.name.clone()).collect(),
            vertices: roadmap.len(),
            edges: roadmap.edges.len(),
            start_component: count(comp[START]),
            goal_component: count(comp[GOAL]),
            same_component: comp[START] == comp[GOAL],
            drawn: roadmap.stats.drawn,
            dropped: roadmap.stats.dropped,
            cut_short: budget.notes(),
        }
    };
    let limits = sc.accel_limits();
    let delay = Delay::default();
    // Under a time limit the delay plan is timed and evaluated first: the searches then
    // know how long a plan's evaluation takes and stop in time for theirs.
    if budget.limited() {
        let t = Instant::now();
        if delay_solved_once(&space, &roadmap, &delay, p.seed, &limits, budget).is_some() {
            progress(&format!(
                "delay plan timed and evaluated ({:.1} ms)",
                t.elapsed().as_secs_f64() * 1e3
            ));
        }
    }
    // The two searches run side by side and share the edge checks; an edge's check gives
    // the same result whichever search makes it, so the plans do not depend on the timing.
    progress("searching: time only and time + safety, side by side");
    let (time_only, time_safety) = rayon::join(
        || solve(&space, &roadmap, &adj, 0.0, p.seed, &limits, budget, &delay),
        || {
            solve(
                &space, &roadmap, &adj, p.mu, p.seed, &limits, budget, &delay,
            )
        },
    );
    let (Some(time_only), Some(time_safety)) = (time_only, time_safety) else {
        return Err(no_path(&mut roadmap));
    };
    roadmap.settle();
    progress(&roadmap::checked_summary(&space, &roadmap));
    // Shortcutting is not exhaustive, and the two searches shortcut with different effort:
    // should the time + safety plan be the faster one, it is also the better time-only plan,
    // and should the time-only plan cost less time + mu * safety, it is also the better
    // time + safety plan.
    let (time_only, time_safety) = settle(time_only, time_safety, p.mu);
    Ok(Outcome {
        space,
        roadmap,
        roadmap_time,
        time_only,
        time_safety,
        cut_short: budget.notes(),
    })
}

/// The outcome of a method without a roadmap (its roadmap is empty).
fn without_roadmap(
    space: Space,
    time_only: Solution,
    time_safety: Solution,
    cut_short: Vec<String>,
) -> Outcome {
    let roadmap = Roadmap::unchecked(
        space.dim(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        false,
        Default::default(),
    );
    Outcome {
        space,
        roadmap,
        roadmap_time: std::time::Duration::ZERO,
        time_only,
        time_safety,
        cut_short,
    }
}

/// Plans a scenario on the lattice reference ([`grid`], an upper bound of the optimum) at
/// period `dt`, both objectives. The returned roadmap is empty; `lattice_points` says how
/// large the lattice was.
pub fn plan_grid(
    sc: &Scenario,
    dt: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<(Outcome, usize), grid::GridError> {
    let space = Space::new(sc);
    let points = grid::Lattice::new(&grid::lattice_space(&space, dt), dt)?.points();
    let solve = |mu: f64, progress: &mut dyn FnMut(&str)| -> Result<Solution, grid::GridError> {
        let t = Instant::now();
        let plan = grid::plan(&space, dt, mu, progress)?;
        let search_time = t.elapsed();
        let (profile, metrics) = ramp::timed(
            &space,
            &plan,
            &sc.accel_limits(),
            schedule::evaluate(&space, &plan),
        );
        Ok(Solution {
            mu,
            plan,
            profile,
            metrics,
            search_time,
            expanded: points,
        })
    };
    let time_only = solve(0.0, progress)?;
    let time_safety = solve(sc.params.mu, progress)?;
    Ok((
        without_roadmap(space, time_only, time_safety, Vec::new()),
        points,
    ))
}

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
        let cost = |s: &Solution| s.metrics.makespan + mu.max(1e-9) * s.metrics.safety_cost;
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
        || {
            best(
                &|s| s.metrics.makespan + 1e-9 * s.metrics.safety_cost,
                0.0,
                false,
            )
        },
        || {
            best(
                &|s| s.metrics.makespan + p.mu * s.metrics.safety_cost,
                p.mu,
                true,
            )
        },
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
