//! Which conflicts to pass in the other order: those at which a robot is predicted to wait
//! for one that has not committed to the conflict yet, flipped one at a time, then in
//! pairs of those that gained nothing alone, and kept when the prediction from the current
//! state gains.

use paracord_shared::precedence::Precedence;
use paracord_shared::wire::Schedule;

use super::predict::{self, predict};
use super::{Decision, Snapshot, MAX_FLIPS};

/// A flip is kept when it gains at least this, robot-seconds.
pub const MIN_GAIN: f64 = 1.0;
/// At most this many predictions per decision (the bound on its work).
pub const MAX_PREDICTIONS: usize = 32;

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

/// The stalls' lengths a flip must gain under, as fractions of how long each standing
/// robot has stood: a stall that has lasted `d` is as likely to end within `d` as after it
/// (half), and ends within `d / 3` one time in four. A flip must gain in both, so that a
/// stall that ends sooner than the median does not make it lose.
pub const STALL_FRACTIONS: [f64; 2] = [1.0, 1.0 / 3.0];

/// Of the conflicts that gain nothing flipped alone, pairs among the first this many are
/// tried flipped together.
pub const PAIRS: usize = 4;

/// One set of flips tried under every stall length: kept when each prediction gains at
/// least [`MIN_GAIN`] over the best so far.
struct Trial<'a> {
    schedule: &'a Schedule,
    done_at: &'a [f64],
    scenarios: &'a [Snapshot],
    horizon: f64,
    /// The costs to beat, one per scenario.
    best: Vec<f64>,
    /// Predictions made so far.
    predictions: usize,
}

impl Trial<'_> {
    /// True while one more trial fits in [`MAX_PREDICTIONS`].
    fn room(&self) -> bool {
        self.predictions + self.scenarios.len() <= MAX_PREDICTIONS
    }

    /// Flips `ks` in `precedence`; keeps them (and the new best costs) when they gain
    /// under every scenario, else flips them back.
    fn gains(&mut self, precedence: &mut Precedence, ks: &[usize]) -> bool {
        for &k in ks {
            let was = precedence.is_swapped(k);
            precedence.set_swapped(k, !was);
        }
        let mut costs = [f64::INFINITY; STALL_FRACTIONS.len()];
        let mut gains = true;
        for (n, s) in self.scenarios.iter().enumerate() {
            self.predictions += 1;
            match predict(self.schedule, precedence, self.done_at, s, self.horizon) {
                Some(p) if p.cost < self.best[n] - MIN_GAIN => costs[n] = p.cost,
                _ => {
                    gains = false;
                    break;
                }
            }
        }
        if gains {
            self.best.copy_from_slice(&costs[..self.scenarios.len()]);
        } else {
            for &k in ks {
                let was = precedence.is_swapped(k);
                precedence.set_swapped(k, !was);
            }
        }
        gains
    }
}

/// `at` with every standing robot's stand taken to last `fraction` of how long it stood.
fn scenario(at: &Snapshot, fraction: f64) -> Snapshot {
    let mut s = *at;
    for d in s.stood.iter_mut() {
        *d *= fraction;
    }
    s
}

/// The flips that gain from `at`, with the costs of keeping the orders and of the new
/// ones (the orders of `precedence` are left as they were). Costs are the prediction's
/// with each stall lasting as long again as it has; a flip is kept only when it gains
/// at least [`MIN_GAIN`] under every fraction of [`STALL_FRACTIONS`].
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
    let standing = at.stood[..schedule.dim()].iter().any(|&d| d > 0.0);
    let fractions = if standing {
        &STALL_FRACTIONS[..]
    } else {
        &STALL_FRACTIONS[..1]
    };
    let scenarios: Vec<Snapshot> = fractions.iter().map(|&f| scenario(at, f)).collect();
    // Keeping the orders: a prediction that deadlocks (robots whose speeds made swapped
    // orders wait on each other) costs infinitely much, and any flip that resolves it gains.
    let base: Vec<_> = scenarios
        .iter()
        .map(|s| predict(schedule, precedence, done_at, s, horizon))
        .collect();
    let best: Vec<f64> = base
        .iter()
        .map(|p| p.as_ref().map_or(f64::INFINITY, |p| p.cost))
        .collect();
    decision.keep = best[0];
    // The conflicts that hold a robot longest in the prediction first, then those that
    // hold one now.
    let mut waits = base[0]
        .as_ref()
        .map(|p| p.waits.clone())
        .unwrap_or_default();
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
    let mut trial = Trial {
        schedule,
        done_at,
        scenarios: &scenarios,
        horizon,
        best,
        predictions: scenarios.len(),
    };
    let mut left_out = Vec::new();
    for &(k, _) in &candidates {
        if decision.flips.is_full() || !trial.room() {
            break;
        }
        if trial.gains(precedence, &[k]) {
            let _ = decision.flips.push(k as u32);
        } else {
            left_out.push(k);
        }
    }
    // Pairs of the conflicts that gained nothing alone (a robot that must let two others
    // pass first gains only when both change), the most holding first.
    let pairs = left_out.len().min(PAIRS);
    'pairs: for a in 0..pairs {
        for b in a + 1..pairs {
            if decision.flips.len() + 2 > MAX_FLIPS || !trial.room() {
                break 'pairs;
            }
            let (ka, kb) = (left_out[a], left_out[b]);
            if trial.gains(precedence, &[ka, kb]) {
                let _ = decision.flips.push(ka as u32);
                let _ = decision.flips.push(kb as u32);
            }
        }
    }
    decision.new = trial.best[0];
    decision.took = started.elapsed().as_secs_f64();
    // Leave the orders as they came: the executor applies the decision.
    for &k in &decision.flips {
        let k = k as usize;
        let now = precedence.is_swapped(k);
        precedence.set_swapped(k, !now);
    }
    decision
}
