//! The paper's roadmap method (`--method prm`): a probabilistic roadmap of the
//! coordination space ([`roadmap`]: sampling with transfer, k-nearest connection, the
//! delay plan's legs as candidate edges) searched by A* ([`search`]) twice, side by side:
//! for time only (mu = 0) and for time + safety, each path found then shortcut, timed and
//! re-timed within the acceleration limits. [`plan`] runs the whole pipeline from a
//! checked scenario.

pub mod roadmap;
pub mod search;
mod solve;

use std::fmt;
use std::time::Instant;

use crate::io::scenario::Scenario;
use crate::methods::outcome::{settle, Outcome};
use crate::resources::budget::Budget;
use crate::space::Space;
use roadmap::{Roadmap, GOAL, START};
use search::Adjacency;
use solve::Searches;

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

/// Plans a checked scenario: builds one roadmap and searches it twice. `progress`
/// receives a line per stage.
pub fn plan(sc: &Scenario, progress: &mut dyn FnMut(&str)) -> Result<Outcome, NoPath> {
    plan_within(sc, &Budget::unlimited(), progress)
}

/// [`plan`] within a time budget: sampling stops at [`crate::resources::budget::SAMPLING_SHARE`] of it, and
/// the searches and shortcutting when it is spent; [`Outcome::cut_short`] says what was cut.
/// A search cut short falls back on the delay plan ([`crate::methods::delay`]) when there
/// is one.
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
    let limits = sc.accel_limits();
    let searches = Searches::new(&space, &roadmap, &adj, p.seed, &limits, budget);
    // Under a time limit the delay plan is timed and evaluated first: the searches then
    // know how long a plan's evaluation takes and stop in time for theirs.
    if budget.limited() {
        let t = Instant::now();
        if searches.delay_solved().is_some() {
            progress(&format!(
                "delay plan timed and evaluated ({:.1} ms)",
                t.elapsed().as_secs_f64() * 1e3
            ));
        }
    }
    // The two searches run side by side and share the edge checks; an edge's check gives
    // the same result whichever search makes it, so the plans do not depend on the timing.
    progress("searching: time only and time + safety, side by side");
    let (time_only, time_safety) = rayon::join(|| searches.solve(0.0), || searches.solve(p.mu));
    drop(searches);
    let (Some(time_only), Some(time_safety)) = (time_only, time_safety) else {
        return Err(no_path(sc, &space, &mut roadmap, budget));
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

/// Why `roadmap` holds no plan: its components (of every edge checked, unless under a time
/// limit, where they are not worth waiting for) and what the time limit cut short.
fn no_path(sc: &Scenario, space: &Space, roadmap: &mut Roadmap, budget: &Budget) -> NoPath {
    if !budget.limited() {
        roadmap.check_all(space);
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
}
