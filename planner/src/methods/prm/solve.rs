//! The two searches of the roadmap, each from the roadmap to a finished [`Solution`]: A*
//! for its weight `mu`, the path found shortcut, timed and re-timed within the limits;
//! the delay plan the fallback of a search cut short and, within acceleration limits, a
//! candidate every plan must beat.

use std::sync::OnceLock;
use std::time::Instant;

use crate::methods::outcome::Solution;
use crate::methods::prm::roadmap::Roadmap;
use crate::methods::prm::search::{self, Adjacency, Found};
use crate::methods::shortcut;
use crate::resources::budget::Budget;
use crate::space::Space;
use crate::timing::ramp::{self, Limits};
use crate::timing::schedule::{self, Plan};

/// What the two searches share: the roadmap and its space, the seed of the shortcutting,
/// the limits, the budget, and the delay plan (found and solved once for both).
pub(super) struct Searches<'a> {
    /// The coordination space.
    pub space: &'a Space,
    /// The roadmap searched.
    pub rm: &'a Roadmap,
    /// Its adjacency.
    pub adj: &'a Adjacency,
    /// The seed of the shortcutting.
    pub seed: u64,
    /// The robots' acceleration limits.
    pub limits: &'a Limits,
    /// The time budget.
    pub budget: &'a Budget,
    /// The delay plan as a found path, its legs checked once for both searches (each
    /// check of a long leg of a large fleet takes seconds).
    delay_found: OnceLock<Option<Found>>,
    /// The delay plan solved, once for both searches.
    delay_solved: OnceLock<Option<Solution>>,
}

impl<'a> Searches<'a> {
    /// The searches of `rm` in `space`.
    pub fn new(
        space: &'a Space,
        rm: &'a Roadmap,
        adj: &'a Adjacency,
        seed: u64,
        limits: &'a Limits,
        budget: &'a Budget,
    ) -> Searches<'a> {
        Searches {
            space,
            rm,
            adj,
            seed,
            limits,
            budget,
            delay_found: OnceLock::new(),
            delay_solved: OnceLock::new(),
        }
    }

    /// The delay plan of the roadmap as a found path, its legs checked (they are candidate
    /// edges the search may not have reached); `None` without one or when a leg fails.
    fn delay_found(&self) -> Option<Found> {
        self.delay_found
            .get_or_init(|| {
                let (space, rm) = (self.space, self.rm);
                let vertices = rm.delay_plan.clone()?;
                for w in vertices.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    space.check_edge(
                        rm.state(a),
                        rm.potentials[a],
                        rm.state(b),
                        rm.potentials[b],
                    )?;
                }
                Some(Found {
                    vertices,
                    cost: f64::NAN,
                    expanded: 0,
                })
            })
            .clone()
    }

    /// The solution of a found path: shortcut (unless `as_found`), timed, re-timed within
    /// the limits, evaluated.
    fn finish(&self, found: &Found, mu: f64, as_found: bool) -> Solution {
        let (space, budget) = (self.space, self.budget);
        let t0 = Instant::now();
        let path: Vec<Vec<f64>> = found
            .vertices
            .iter()
            .map(|&v| self.rm.state(v).to_vec())
            .collect();
        let path = if as_found {
            path
        } else {
            shortcut::shortcut(space, path, mu, self.seed, budget)
        };
        let timing = Instant::now();
        let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
        let plan = Plan::timed(space, &states);
        let (profile, metrics) =
            ramp::timed(space, &plan, self.limits, schedule::evaluate(space, &plan));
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
    pub fn delay_solved(&self) -> Option<Solution> {
        self.delay_solved
            .get_or_init(|| {
                let found = self.delay_found()?;
                Some(self.finish(&found, 0.0, true))
            })
            .clone()
    }

    /// The search for `mu`, finished; the delay plan when the search runs out of time;
    /// `None` when it finds no path.
    pub fn solve(&self, mu: f64) -> Option<Solution> {
        let budget = self.budget;
        let t0 = Instant::now();
        let found = match search::astar_within(self.space, self.rm, self.adj, mu, budget) {
            Some(found) => found,
            // Out of time: the delay plan, when there is one, is the best plan found so far.
            None if budget.over() || budget.short_of(budget.reserved()) => {
                let solved = self.delay_solved()?;
                budget.note(format!("the plan for mu = {mu} is the delay plan"));
                return Some(Solution {
                    mu,
                    search_time: t0.elapsed(),
                    ..solved
                });
            }
            None => return None,
        };
        let mut best = self.finish(&found, mu, false);
        // With limits the search's best plan that jumps need not ramp best: a path with fewer
        // corners may be faster once every corner costs a blend. The delay plan (a few long
        // legs), as it is and shortcut, is the other candidate, so that more planning never
        // writes a slower schedule than the delay plan's (what a run cut short writes).
        // (The delay plan as found is timed and evaluated once for both searches; shortcut,
        // only when there is the time for it: each evaluation of a large fleet takes seconds.)
        if !self.limits.is_none() {
            let keep = |alt: Solution, best: &mut Solution| {
                if alt.cost(mu) < best.cost(mu) {
                    *best = Solution {
                        mu,
                        expanded: found.expanded,
                        ..alt
                    };
                }
            };
            if let Some(as_found) = self.delay_solved() {
                keep(as_found, &mut best);
            }
            if !budget.short_of(budget.reserved() * 2) {
                if let Some(d) = self.delay_found() {
                    let cut = self.finish(&d, mu, false);
                    keep(cut, &mut best);
                }
            }
        }
        best.search_time = t0.elapsed();
        Some(best)
    }
}
