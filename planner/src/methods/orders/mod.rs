//! Passing orders: coordination as a choice of who goes first at each conflict, timed
//! exactly.
//!
//! Robots collide pairwise, so the obstacle of the coordination space is a union of
//! cylinders over the pairs' two-dimensional obstacles. Cut each pair's obstacle (the cells
//! of its table in [`crate::space::pairs`] that collide under the inflated test or pass a
//! potential threshold) into connected pieces: the *conflicts*. A collision-free plan passes
//! every conflict of robots `i` and `j` on one side: `i` first or `j` first.
//!
//! **Fixed orders are easy.** Let `T_r[k]` be the time robot `r` reaches grid point `k` of
//! its path (for `k = 0`: the time it leaves its start). With `i` first, `j` may not reach
//! grid point `b - 1` before `i` has reached grid point `F(b)`, for every row `b` of the
//! conflict, where `F(b)` is the largest index of `i` among the conflict's cells in rows up
//! to `b` (a staircase: only the rows where `F` grows give a constraint). Every constraint
//! is a lower bound of one robot's passing time by another's, and top speeds are lower
//! bounds of the time between a robot's own grid points, so the set of feasible passing
//! times is closed under the minimum: its least element, the longest path in a small graph,
//! is the earliest arrival of *every* robot at once. For fixed orders it is optimal for the
//! makespan and the sum of arrival times alike (Pareto-optimal), and exact up to the grid.
//! A cycle in the graph is a deadlock: those orders have no plan.
//!
//! **Why it is safe.** Map a position `x` to the grid point just past it, `c(x) = k + 1`
//! for `g_k <= x < g_(k+1)` (`c(0) = 0`, and `c(L) = last`): it is within `h` of `x`, so a
//! state whose pairs' points `(c(x_i), c(x_j))` are free cells keeps the margin (the
//! inflation of [`crate::space`] covers `h`). Every robot passes its grid points at their
//! times, monotonically. When `c(x_j) = b` is a row of a conflict that `i` passes first,
//! `j` has reached `b - 1`, so `i` has reached `F(b)` and `c(x_i) > F(b)`: the cell is not
//! in the conflict, nor in any other conflict of the pair by the same argument, so it is
//! free. (A wait until `F(b) = 0` waits until `i` has reached grid point 1; a side that
//! would need a robot beyond its goal, or `j` to wait before its start, is impossible.)
//!
//! **Choosing the orders** ([`search()`]): exhaustively when there are few conflicts
//! ([`EXHAUSTIVE`]), else conflict by conflict in the order the robots reach them (the
//! better of the two sides, judged on the robots decided so far), then local search: flip
//! one conflict whose constraint binds (only those can gain), keep the flip when the
//! objective improves, and perturb the best orders at random (seeded) between rounds.
//!
//! The first-come-first-served baseline ([`Rule::Fcfs`] with [`Shape::Box`]) is what fleet
//! managers commonly do: each conflict zone is reserved, as a whole, by the robot that
//! reaches it first, and the other waits before the zone until it has left it.
//!
//! The modules: `conflicts` (each pair's obstacle cut into pieces, and the corners of
//! their sides), `problem` (the graph of passing times, and the coordination path of given
//! times), `evaluation` (the least passing times of given orders), `search` (choosing
//! them), `local` (the local search and its perturbation) and `pipeline` ([`plan_orders`]:
//! a scenario planned by passing orders on several obstacles, each result paced and
//! ramped).

mod conflicts;
mod evaluation;
mod local;
mod pipeline;
mod problem;
mod search;
#[cfg(test)]
mod tests;

pub use conflicts::Conflict;
pub(crate) use conflicts::{grids, meeting_pairs, pieces, Run};
pub use evaluation::Scratch;
pub use pipeline::{plan_orders, Deadlocked, RAMP_ROBOTS, SAFETY_LADDER};
pub use problem::{Problem, Times};
pub use search::{search, Deadlock, Found, Settings, EXHAUSTIVE, WORK};

use std::time::Instant;

use crate::resources::budget::Budget;
use crate::space::Space;
use crate::timing::pace::Waits;
use crate::timing::schedule::Plan;

/// What the order search minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Objective {
    /// The time until the last robot arrives.
    #[default]
    Makespan,
    /// The sum of the robots' arrival times.
    Total,
}

impl Objective {
    /// The objective's name, as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Makespan => "makespan",
            Objective::Total => "total",
        }
    }

    /// The value to minimise of `arrivals`, and the other objective's (to break ties).
    fn key(self, arrivals: &[f64]) -> (f64, f64) {
        let makespan = arrivals.iter().copied().fold(0.0, f64::max);
        let total: f64 = arrivals.iter().sum();
        match self {
            Objective::Makespan => (makespan, total),
            Objective::Total => (total, makespan),
        }
    }
}

/// Whether `a` is better than `b` by more than rounding.
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    const TOL: f64 = 1e-9;
    a.0 < b.0 - TOL || (a.0 <= b.0 + TOL && a.1 < b.1 - TOL)
}

/// The shape of the constraint a side of a conflict makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// The staircase: the robot that goes second follows the first through the conflict as
    /// closely as the cells allow (exact up to the grid).
    Staircase,
    /// The zone: the robot that goes second waits before the conflict's bounding box until
    /// the first has left it (a crossing reserved as a whole).
    Box,
    /// The staircase without the grid's padding: `j` may not reach `b` before `i` reaches
    /// `F(b)`. Necessary for any plan that passes cells that truly collide in this order,
    /// not sufficient: the relaxation of [`crate::check::bound`].
    Relaxed,
}

/// How the conflict-by-conflict pass picks a side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// The robot that reaches the conflict first goes first.
    Fcfs,
    /// The side that gives the better objective with the sides decided so far.
    Greedy,
}

/// Everything [`plan`] found, for reporting.
#[derive(Clone, Debug)]
pub struct Report {
    /// Conflicts of the problem.
    pub conflicts: usize,
    /// Nodes of its graph.
    pub nodes: usize,
    /// Orders evaluated.
    pub evaluated: usize,
    /// How the orders were found.
    pub how: &'static str,
    /// Time to build the problem (reading the tables), s.
    pub build_time: f64,
    /// Time to search, s.
    pub search_time: f64,
    /// Arrival of each robot in the least times, s.
    pub arrivals: Vec<f64>,
}

/// The shapes of the paths [`plan`] returns: the `crawl` of [`Problem::path`].
pub const CRAWL: [f64; 3] = [0.5, 0.0, 1.0];

/// Plans `space` (with tables) by passing orders: one timed coordination path per shape of
/// [`CRAWL`] (the same passing times; within acceleration limits they ramp differently),
/// a report, and the orders' waits (for [`crate::timing::pace`]); or the robots of a
/// deadlock.
pub fn plan(
    space: &Space,
    threshold: f64,
    shape: Shape,
    settings: &Settings,
    budget: &Budget,
) -> Result<(Vec<Plan>, Report, Option<Waits>), Deadlock> {
    let t0 = Instant::now();
    let problem = Problem::new(space, threshold, shape);
    let build_time = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let found = search(&problem, settings, budget)?;
    let search_time = t1.elapsed().as_secs_f64();
    let waits = problem.waits(&found);
    let plans = CRAWL
        .iter()
        .map(|&crawl| {
            let path = problem.path(&found.times, crawl);
            let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
            Plan::timed(space, &states)
        })
        .collect();
    Ok((
        plans,
        Report {
            conflicts: problem.conflicts.len(),
            nodes: problem.nodes(),
            evaluated: found.evaluated,
            how: found.how,
            build_time,
            search_time,
            arrivals: found.times.arrivals,
        },
        waits,
    ))
}

/// Each robot's arrival in `plan`: the first knot time at which it is at its goal, s.
pub fn arrivals(space: &Space, plan: &Plan) -> Vec<f64> {
    (0..space.dim())
        .map(|i| {
            (0..plan.len())
                .find(|&k| plan.knot(k)[i] >= space.lengths[i] - 1e-9)
                .map_or(plan.makespan(), |k| plan.times[k])
        })
        .collect()
}
