//! Plan time: one clock for the fleet ([`Execution::Clock`]), or one per robot bound by
//! who passes whom first ([`Execution::Orders`], [`paracord_shared::precedence`]).
//!
//! With passing orders each robot's plan time advances at the pace its own lag allows
//! (slowing past `lag_tolerance`, stopped at twice it) and never beyond the time at which
//! the plan brings it to its *bound*: the furthest position the precedence constraints
//! allow it with every robot it waits for at its estimated position less `uncertainty_k`
//! standard deviations, less its own `uncertainty_k` standard deviations. Its commands
//! are capped so that it can still stop at the bound (as at the plan's rests). A robot
//! that waits for no one keeps its timing whatever the others do.

use paracord_shared::precedence::{first_time_at_or_beyond, Precedence};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use super::observe::Seen;
use super::{Execution, Executor};

/// Per-robot plan time and what binds it.
#[derive(Clone, Debug)]
pub(super) struct Clocks {
    /// Each robot's plan time, s (all equal with one clock).
    pub(super) tau: [f64; MAX_ROBOTS],
    /// The pace each robot's plan time kept in the last cycle (0 to 1).
    pub(super) rate: [f64; MAX_ROBOTS],
    /// The furthest each robot may go, m (infinite: unbound).
    pub(super) bound: [f64; MAX_ROBOTS],
    /// The robot each robot waits for, if its bound holds its plan time.
    pub(super) waits_for: [Option<usize>; MAX_ROBOTS],
    /// The conflict at which it waits (an index into the precedence's conflicts).
    pub(super) waits_at: [Option<usize>; MAX_ROBOTS],
    /// The constraints (with passing orders).
    pub(super) precedence: Option<Precedence>,
    /// The plan time from which each robot's plan keeps it at its goal, s.
    done_at: [f64; MAX_ROBOTS],
}

impl Clocks {
    pub(super) fn new(schedule: &Schedule, precedence: Option<Precedence>) -> Clocks {
        let mut done_at = [schedule.makespan(); MAX_ROBOTS];
        if precedence.is_some() {
            for (i, d) in done_at.iter_mut().enumerate().take(schedule.dim()) {
                *d = first_time_at_or_beyond(schedule, i, schedule.paths[i].length());
            }
        }
        Clocks {
            done_at,
            tau: [0.0; MAX_ROBOTS],
            rate: [1.0; MAX_ROBOTS],
            bound: [f64::INFINITY; MAX_ROBOTS],
            waits_for: [None; MAX_ROBOTS],
            waits_at: [None; MAX_ROBOTS],
            precedence,
        }
    }
}

impl Executor {
    /// Robot `i`'s plan time, s (the fleet's with one clock).
    pub fn plan_time_of(&self, i: usize) -> f64 {
        self.clocks.tau.get(i).copied().unwrap_or(self.tau)
    }

    /// The robot robot `i` waited for in the last cycle (its plan time held by a passing
    /// order), if any.
    pub fn waits_for(&self, i: usize) -> Option<usize> {
        self.clocks.waits_for.get(i).copied().flatten()
    }

    /// Advances plan time by `dt` at each robot's pace `rate` (0 to 1; with one clock the
    /// first is the fleet's), within the passing orders' bounds, and sets the fleet's tau:
    /// the least over the robots whose plan has not yet brought them to their goals (the
    /// makespan once none is left).
    pub(super) fn advance_clocks(&mut self, rate: &[f64; MAX_ROBOTS], dt: f64, seen: &Seen) {
        let m = self.schedule.dim();
        let makespan = self.schedule.makespan();
        if self.config.execution == Execution::Clock {
            self.tau = (self.tau + rate[0] * dt).min(makespan);
            for i in 0..m {
                self.clocks.tau[i] = self.tau;
                self.clocks.rate[i] = rate[0];
            }
            return;
        }
        let k = self.config.uncertainty_k;
        // Where each robot is at least.
        let mut lower = [0.0f64; MAX_ROBOTS];
        for (f, low) in lower.iter_mut().enumerate().take(m) {
            if self.latest[f].is_some() {
                *low = seen.s[f] - k * seen.sigma[f];
            }
        }
        let mut least = makespan;
        for (i, &pace) in rate.iter().enumerate().take(m) {
            let limit = match &self.clocks.precedence {
                Some(p) => p.limit(&self.schedule, i, &lower[..m]),
                None => paracord_shared::precedence::Limit {
                    position: f64::INFINITY,
                    by: None,
                    conflict: None,
                },
            };
            let bound = limit.position - k * seen.sigma[i];
            self.clocks.bound[i] = bound;
            let old = self.clocks.tau[i];
            let free = (old + pace * dt).min(makespan);
            let latest = if bound.is_finite() {
                first_time_at_or_beyond(&self.schedule, i, bound).max(old)
            } else {
                makespan
            };
            let new = free.min(latest);
            let held = new < free - 1e-12;
            self.clocks.waits_for[i] = if held { limit.by } else { None };
            self.clocks.waits_at[i] = if held { limit.conflict } else { None };
            if held && pace > 0.0 {
                self.stats.blocked_cycles += 1;
            }
            self.clocks.rate[i] = if dt > 0.0 {
                ((new - old) / dt).clamp(0.0, 1.0)
            } else {
                pace
            };
            self.clocks.tau[i] = new;
            if new < self.clocks.done_at[i] {
                least = least.min(new);
            }
        }
        self.tau = least;
    }
}
