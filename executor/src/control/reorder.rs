//! The executor's side of rescheduling ([`crate::reschedule`]): asking for a decision
//! while some robot is behind, taking it [`LATENCY`] s later, checking each flip
//! against the state of that cycle, and keeping a record. Allocation-free.

use paracord_shared::MAX_ROBOTS;

use super::monitor::stopping_distance;
use super::observe::Seen;
use super::Executor;
use crate::reschedule::{may_flip, Snapshot, Worker, LATENCY, MAX_CONFLICTS, PERIOD, STALE};

/// Most reschedules kept in [`super::Stats::reschedules`].
pub const MAX_RESCHEDULE_RECORDS: usize = 32;

/// One decision applied: when, how many conflicts changed order and the predicted gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RescheduleRecord {
    /// The fleet's plan time when it was applied, s.
    pub plan_time: f64,
    /// Conflicts that changed order.
    pub flips: usize,
    /// The predicted sum of arrival times keeping the orders, robot-seconds from the
    /// snapshot.
    pub keep: f64,
    /// The same with the new orders.
    pub new: f64,
    /// Wall time the decision took, s (differs from run to run).
    pub took: f64,
}

/// The state of rescheduling between cycles.
#[derive(Debug)]
pub(super) struct Reorder {
    pub(super) worker: Option<Worker>,
    next_ns: u64,
    pending: Option<(u64, u64)>,
    seq: u64,
    /// Wait for each decision LATENCY after its snapshot (lockstep, repeatable) instead of
    /// taking it when it is ready.
    pub(super) wait: bool,
    /// Each robot's own pace while it moves (its plan time's, as its lag and holds of it
    /// alone allow, before any passing order binds), filtered over PACE_TAU; 1 again
    /// when it goes on after standing.
    pace: [f64; MAX_ROBOTS],
    /// Since when (ns) each robot's own pace has been below STANDING.
    standing_since: [Option<u64>; MAX_ROBOTS],
    /// Until when (ns) each robot that went on after standing is catching up with its
    /// plan: its lag then is its speeding up from rest, which the prediction models
    /// itself, not a slow robot (its pace stays 1).
    catching_up_until: [u64; MAX_ROBOTS],
}

/// Time constant of the filter of each robot's own pace, s.
const PACE_TAU: f64 = 1.0;
/// A robot whose own pace is below this stands (stalled, or held alone).
const STANDING: f64 = 0.05;
/// A robot that has stood this long, or whose plan time is this far behind the one's that
/// waits for it, is behind, s: rescheduling is asked about it (a prediction from a stall
/// just begun knows nothing of its length).
const DELAYED_AFTER: f64 = 1.0;
/// How much further than its stopping distance a robot must be able to stop short of a
/// conflict for the conflict to change order (2: braking at half its limit).
const FLIP_BRAKING: f64 = 2.0;
/// A robot whose own pace is below this is behind.
const SLOW: f64 = 0.6;

impl Reorder {
    pub(super) fn new(worker: Option<Worker>) -> Reorder {
        Reorder {
            worker,
            next_ns: 0,
            pending: None,
            seq: 0,
            wait: true,
            pace: [1.0; MAX_ROBOTS],
            standing_since: [None; MAX_ROBOTS],
            catching_up_until: [0; MAX_ROBOTS],
        }
    }
}

impl Executor {
    /// Refuses a decision not ready when it is due, instead of waiting for it: for an
    /// executor on the real clock (`paracord-exec` without `--lockstep`).
    pub fn reschedule_in_real_time(&mut self) {
        self.reorder.wait = false;
    }

    /// True while a rescheduling decision has been asked for and not yet taken or
    /// refused.
    pub fn reschedule_pending(&self) -> bool {
        self.reorder.pending.is_some()
    }

    /// Follows each robot's own pace `rate` (before the passing orders bind) for the
    /// prediction: how fast a slow robot goes and how long a stalled one has stood. Not
    /// while the fleet is held (that is no robot's own pace).
    pub(super) fn follow_pace(&mut self, now_ns: u64, dt: f64, rate: &[f64], held: bool) {
        if self.reorder.worker.is_none() || held {
            return;
        }
        let k = (dt / PACE_TAU).min(1.0);
        for (i, &r) in rate.iter().enumerate().take(self.schedule.dim()) {
            let standing = &mut self.reorder.standing_since[i];
            let p = &mut self.reorder.pace[i];
            if r < STANDING {
                standing.get_or_insert(now_ns);
            } else if standing.take().is_some() {
                // Going on after a stand: at its plan's pace until seen otherwise, and not
                // seen while it speeds up from rest to catch up with its plan (as long as
                // reaching top speed takes, and the filter's time constant).
                *p = 1.0;
                let catch_up = self.schedule.max_speeds[i] / self.speed_up_limit(i) + PACE_TAU;
                self.reorder.catching_up_until[i] = now_ns + (catch_up * 1e9) as u64;
            } else if now_ns >= self.reorder.catching_up_until[i] {
                *p += k * (r - *p);
            }
        }
    }

    /// How fast robot `i` speeds up at most, m/s^2: its schedule's `max_accel`, else its
    /// braking limit.
    fn speed_up_limit(&self, i: usize) -> f64 {
        let own = self
            .schedule
            .max_accels
            .get(i)
            .copied()
            .unwrap_or(f64::INFINITY);
        if own.is_finite() {
            own
        } else {
            self.limits.decel[i]
        }
    }

    /// Where each robot is and would stand at most after braking, its plan time, and the
    /// orders as they are.
    fn snapshot(&self, seen: &Seen, seq: u64) -> Snapshot {
        let m = self.schedule.dim();
        let k = self.config.uncertainty_k;
        let mut at = Snapshot {
            seq,
            s: [0.0; MAX_ROBOTS],
            stop: [0.0; MAX_ROBOTS],
            tau: [0.0; MAX_ROBOTS],
            v: [0.0; MAX_ROBOTS],
            accel: [1.0; MAX_ROBOTS],
            waits_at: [u32::MAX; MAX_ROBOTS],
            pace: [1.0; MAX_ROBOTS],
            stood: [0.0; MAX_ROBOTS],
            swapped: [0; MAX_CONFLICTS / 64],
        };
        let now_ns = self.last_now.unwrap_or(0);
        for i in 0..m {
            let d = stopping_distance(
                seen.v[i],
                self.robots[i].last_cmd,
                self.limits.decel[i],
                self.config.reaction(),
            )
            .max(0.0);
            at.s[i] = seen.s[i];
            // Braking at half its limit: a robot made to wait by a flip stops without
            // coming near the monitor's stopping check.
            at.stop[i] = seen.s[i] + FLIP_BRAKING * d + k * seen.sigma[i];
            at.tau[i] = self.clocks.tau[i];
            at.v[i] = seen.v[i];
            at.accel[i] = self.speed_up_limit(i);
            at.waits_at[i] = self.clocks.waits_at[i].map_or(u32::MAX, |k| k as u32);
            at.pace[i] = self.reorder.pace[i].clamp(0.0, 1.0);
            at.stood[i] = self.reorder.standing_since[i]
                .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        }
        if let Some(p) = &self.clocks.precedence {
            for c in 0..p.conflicts().len().min(MAX_CONFLICTS) {
                if p.is_swapped(c) {
                    at.swapped[c / 64] |= 1 << (c % 64);
                }
            }
        }
        at
    }

    /// Asks for a decision every PERIOD s while some robot is behind and nothing holds
    /// the fleet; takes a pending one when it is due.
    pub(super) fn reorder(&mut self, now_ns: u64, seen: &Seen, held: bool) {
        if self.reorder.worker.is_none() {
            return;
        }
        let wait = self.reorder.wait;
        if let Some((seq, asked)) = self.reorder.pending {
            // In lockstep: LATENCY after the snapshot, waiting for it; on the real clock:
            // as soon as it is ready, until it is STALE.
            let age = now_ns.saturating_sub(asked) as f64 * 1e-9;
            if wait && age < LATENCY {
                return;
            }
            // On the real clock a decision not taken within STALE of its snapshot is
            // refused, ready or not (a cycle that came that late found a fleet that has
            // moved on); its answer is dropped when the next one is taken.
            if !wait && age >= STALE {
                self.reorder.pending = None;
                self.stats.reschedules_refused += 1;
                return;
            }
            let decision = self.reorder.worker.as_mut().and_then(|w| w.take(seq, wait));
            let Some(d) = decision else {
                return;
            };
            self.reorder.pending = None;
            if d.flips.is_empty() {
                return;
            }
            // Each flip again against this cycle's state: the robot that is to wait must
            // still be able to stop short of the conflict.
            let at = self.snapshot(seen, seq);
            let mut flipped = 0;
            if let Some(p) = self.clocks.precedence.as_mut() {
                for &k in &d.flips {
                    let k = k as usize;
                    if may_flip(p, k, &at) {
                        let was = p.is_swapped(k);
                        p.set_swapped(k, !was);
                        flipped += 1;
                    }
                }
            }
            if flipped > 0 {
                self.stats.reschedule_count += 1;
                let _ = self.stats.reschedules.push(RescheduleRecord {
                    plan_time: self.tau,
                    flips: flipped,
                    keep: d.keep,
                    new: d.new,
                    took: d.took,
                });
            }
            return;
        }
        // Only while some robot is behind: it has stood for DELAYED_AFTER (stalled, or held
        // alone) or goes slower than SLOW (before anyone waits for it: the others may
        // still stop short of conflicts they would come to wait at), or a robot waits for
        // one whose plan time is DELAYED_AFTER behind its own.
        let m = self.schedule.dim();
        let behind = (0..m).any(|f| {
            self.reorder.pace[f] < SLOW
                || self.reorder.standing_since[f]
                    .is_some_and(|t| now_ns.saturating_sub(t) as f64 * 1e-9 >= DELAYED_AFTER)
        });
        let far_behind =
            |i: usize, f: usize| self.clocks.tau[f] + DELAYED_AFTER < self.clocks.tau[i];
        let waiting = behind || (0..m).any(|i| self.waits_for(i).is_some_and(|f| far_behind(i, f)));
        if held || !waiting || now_ns < self.reorder.next_ns {
            return;
        }
        self.reorder.seq += 1;
        let seq = self.reorder.seq;
        let at = self.snapshot(seen, seq);
        let asked = self.reorder.worker.as_mut().is_some_and(|w| w.ask(&at));
        self.reorder.next_ns = now_ns + (PERIOD * 1e9) as u64;
        if asked {
            self.reorder.pending = Some((seq, now_ns));
        }
    }
}
