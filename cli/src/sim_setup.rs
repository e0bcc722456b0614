//! The simulated robots of `demo` and `hil`: the scenario's `[sim]` limits over the
//! simulator's defaults, in process (`SimParams`) and as `paracord-sim` flags.

use paracord_executor::sim::{Model, SimParams};
use paracord_planner::scenario::SimLimits;

/// The simulated robots of a hil run or a demo: `model` with the scenario's limits over
/// the simulator's defaults.
pub(crate) fn sim_params(limits: &SimLimits, model: Model) -> SimParams {
    SimParams::with_limits(model, limits.accel, limits.max_turn_rate, limits.turn_accel)
}

/// The paracord-sim arguments that give [`sim_params`] (numbers print exactly: a
/// cross-process run simulates the very same robots).
pub(crate) fn sim_flags(model: Model, limits: &SimLimits) -> Vec<String> {
    let mut v = vec!["--model".to_string(), model.name().to_string()];
    for (flag, value) in [
        ("--accel", limits.accel),
        ("--max-turn-rate", limits.max_turn_rate),
        ("--turn-accel", limits.turn_accel),
    ] {
        if let Some(x) = value {
            v.push(flag.into());
            v.push(x.to_string());
        }
    }
    v
}
