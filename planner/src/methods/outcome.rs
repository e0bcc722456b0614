//! What every coordination method returns: a [`Solution`] per objective (the plan at top
//! speeds, the profile the robots follow, its metrics) and the [`Outcome`] of a scenario
//! (both solutions, the space, the roadmap where the method has one).

use std::time::Duration;

use crate::methods::prm::roadmap::Roadmap;
use crate::space::Space;
use crate::timing::ramp;
use crate::timing::schedule::{Metrics, Plan};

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
    /// The roadmap both plans were found on (empty for a method without one).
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

impl Solution {
    /// Its cost with the safety weighted by `mu`: `makespan + mu * safety_cost`
    /// ([`Metrics::cost`]).
    pub fn cost(&self, mu: f64) -> f64 {
        self.metrics.cost(mu)
    }
}

/// The outcome of a method without a roadmap (its roadmap is empty).
pub(crate) fn without_roadmap(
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
        roadmap_time: Duration::ZERO,
        time_only,
        time_safety,
        cut_short,
    }
}

/// The two plans swapped in where one is better at the other's objective: should the time +
/// safety plan be the faster one, it is also the better time-only plan, and should the
/// time-only plan cost less time + `mu` * safety, it is also the better time + safety plan.
pub(crate) fn settle(time_only: Solution, time_safety: Solution, mu: f64) -> (Solution, Solution) {
    if time_safety.metrics.makespan < time_only.metrics.makespan {
        let t = Solution {
            mu: 0.0,
            ..time_safety.clone()
        };
        (t, time_safety)
    } else if time_only.cost(mu) < time_safety.cost(mu) {
        let s = Solution {
            mu,
            ..time_only.clone()
        };
        (time_only, s)
    } else {
        (time_only, time_safety)
    }
}
