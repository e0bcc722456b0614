//! Which conflicts to pass in the other order: those at which a robot is predicted to wait
//! for one that has not committed to the conflict yet, flipped one at a time and kept
//! when the prediction from the current state gains.

use paracord_shared::precedence::Precedence;
use paracord_shared::wire::Schedule;

use super::predict::{self, predict};
use super::{Decision, Snapshot};

/// A flip is kept when it gains at least this, robot-seconds.
pub const MIN_GAIN: f64 = 0.5;
/// At most this many predictions per decision (the bound on its work).
pub const MAX_PREDICTIONS: usize = 24;

/// True when conflict `k` may change order at `at`: the robot that would wait after the
/// change can still stop before its part of the conflict.
pub fn may_flip(precedence: &Precedence, k: usize, at: &Snapshot) -> bool {
    let c = &precedence.conflicts()[k];
    let (first, _) = precedence.order(k);
    // The robot passing first now would wait: where it stands after braking must be
    // short of where the conflict begins on its path.
    let from = if first == c.first {
        c.first_from
    } else {
        c.second_from
    };
    at.stop[first] < from
}

/// The flips that gain from `at`, with the costs of keeping the orders and of the new
/// ones (the orders of `precedence` are left as they were).
pub fn decide(
    schedule: &Schedule,
    precedence: &mut Precedence,
    done_at: &[f64],
    at: &Snapshot,
    horizon: f64,
) -> Decision {
    let started = std::time::Instant::now();
    let mut decision = Decision {
        seq: at.seq,
        flips: heapless::Vec::new(),
        keep: f64::INFINITY,
        new: f64::INFINITY,
        took: 0.0,
    };
    // Keeping the orders: a prediction that deadlocks (robots whose speeds made swapped
    // orders wait on each other) costs infinitely much, and any flip that resolves it gains.
    let base = predict(schedule, precedence, done_at, at, horizon);
    let keep = base.as_ref().map_or(f64::INFINITY, |p| p.cost);
    decision.keep = keep;
    decision.new = keep;
    // The conflicts that hold a robot longest in the prediction first, then those that
    // hold one now.
    let mut waits = base.map(|p| p.waits).unwrap_or_default();
    waits.resize(precedence.conflicts().len(), 0.0);
    for &k in &at.waits_at[..schedule.dim()] {
        if let Some(w) = waits.get_mut(k as usize) {
            *w = w.max(predict::STEP);
        }
    }
    let mut candidates: Vec<(usize, f64)> = waits
        .iter()
        .enumerate()
        .filter(|&(k, &w)| w > 0.0 && may_flip(precedence, k, at))
        .map(|(k, &w)| (k, w))
        .collect();
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut best = keep;
    for &(k, _) in candidates.iter().take(MAX_PREDICTIONS - 1) {
        if decision.flips.is_full() {
            break;
        }
        let was = precedence.is_swapped(k);
        precedence.set_swapped(k, !was);
        match predict(schedule, precedence, done_at, at, horizon) {
            Some(p) if p.cost < best - MIN_GAIN => {
                best = p.cost;
                let _ = decision.flips.push(k as u32);
            }
            _ => precedence.set_swapped(k, was),
        }
    }
    decision.new = best;
    decision.took = started.elapsed().as_secs_f64();
    // Leave the orders as they came: the executor applies the decision.
    for &k in &decision.flips {
        let k = k as usize;
        let now = precedence.is_swapped(k);
        precedence.set_swapped(k, !now);
    }
    decision
}
