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

use paracord_shared::precedence::{first_time_at_or_beyond, ring_through, Precedence};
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
    /// The conflict at which each robot waits, if its bound holds its plan time (an index
    /// into the precedence's conflicts).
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
        let k = self.clocks.waits_at.get(i).copied().flatten()?;
        self.clocks.precedence.as_ref().map(|p| p.order(k).0)
    }

    /// Advances plan time by `dt` at each robot's pace `rate` (0 to 1; with one clock the
    /// first is the fleet's), within the passing orders' bounds, and sets the fleet's tau:
    /// the least over the robots whose plan has not yet brought them to their goals (the
    /// makespan once none is left).
    pub(super) fn advance_clocks(&mut self, rate: &[f64; MAX_ROBOTS], dt: f64, seen: &Seen) {
        let m = self.schedule.dim();
        let makespan = self.schedule.makespan();
        let k = self.config.uncertainty_k;
        // Where each robot is at least.
        let mut lower = [0.0f64; MAX_ROBOTS];
        for (f, low) in lower.iter_mut().enumerate().take(m) {
            if self.robots[f].latest.is_some() {
                *low = seen.s[f] - k * seen.sigma[f];
            }
        }
        // Each robot's bound and the plan time its pace would take it to.
        let mut latest = [makespan; MAX_ROBOTS];
        let mut free = [makespan; MAX_ROBOTS];
        let mut waits_for = [None; MAX_ROBOTS];
        for (i, &pace) in rate.iter().enumerate().take(m) {
            let limit = self.limit_of(i, &lower[..m], &[]);
            let old = self.clocks.tau[i];
            free[i] = (old + pace * dt).min(makespan);
            latest[i] = self.latest_for(i, limit.position - self.allowance(i, limit.by, seen));
            let held = latest[i] < free[i] - 1e-12;
            self.clocks.waits_at[i] = if held { limit.conflict } else { None };
            waits_for[i] = if held { limit.by } else { None };
        }
        // Robots that wait for each other in a ring (where the plan moves them together
        // through a tight spot, each a little behind its plan is held by the other) advance
        // together on one plan time, the slowest's pace, as the whole fleet does with one
        // clock, bound only by the robots outside the ring.
        let mut ring = [false; MAX_ROBOTS];
        for start in 0..m {
            if ring_through(&waits_for[..m], start, &mut ring[..m]) {
                let mut common = f64::INFINITY;
                let mut pace = 1.0f64;
                for i in (0..m).filter(|&i| ring[i]) {
                    common = common.min(self.clocks.tau[i]);
                    pace = pace.min(rate[i]);
                }
                let common = (common + pace * dt).min(makespan);
                for i in (0..m).filter(|&i| ring[i]) {
                    let limit = self.limit_of(i, &lower[..m], &ring[..m]);
                    let own =
                        self.latest_for(i, limit.position - self.allowance(i, limit.by, seen));
                    free[i] = common.max(self.clocks.tau[i]);
                    latest[i] = own;
                    self.clocks.waits_at[i] = None;
                    waits_for[i] = None;
                }
                self.stats.joint_cycles += 1;
                ring[..m].fill(false);
            }
        }
        if self.config.execution == Execution::Clock {
            // One plan time for all; the bounds only cap the commands.
            self.tau = (self.tau + rate[0] * dt).min(makespan);
            for (i, &until) in latest.iter().enumerate().take(m) {
                self.clocks.tau[i] = self.tau;
                self.clocks.rate[i] = rate[0];
                self.clocks.bound[i] = self.bound_of(i, until);
            }
            return;
        }
        let mut least = makespan;
        for (i, &pace) in rate.iter().enumerate().take(m) {
            let old = self.clocks.tau[i];
            let new = free[i].min(latest[i].max(old));
            let held = new < free[i] - 1e-12;
            if held && pace > 0.0 {
                self.stats.blocked_cycles += 1;
            }
            self.clocks.rate[i] = if dt > 0.0 {
                ((new - old) / dt).clamp(0.0, 1.0)
            } else {
                pace
            };
            self.clocks.tau[i] = new;
            self.clocks.bound[i] = self.bound_of(i, latest[i]);
            if new < self.clocks.done_at[i] {
                least = least.min(new);
            }
        }
        self.tau = least;
    }

    /// Robot `i`'s limit with the others at `lower`, ignoring those with `ignore` set.
    fn limit_of(
        &self,
        i: usize,
        lower: &[f64],
        ignore: &[bool],
    ) -> paracord_shared::precedence::Limit {
        match &self.clocks.precedence {
            Some(p) => p.limit_ignoring(&self.schedule, i, lower, ignore),
            None => paracord_shared::precedence::Limit {
                position: f64::INFINITY,
                by: None,
                conflict: None,
            },
        }
    }

    /// How far short of its limit robot `i` stays when it waits for `by`: its own
    /// `uncertainty_k` standard deviations, and the monitor's allowance for the pair
    /// (`uncertainty_k` times the hypotenuse of both standard deviations), so that a robot
    /// waiting at its bound is not inside the clearance the monitor holds for.
    fn allowance(&self, i: usize, by: Option<usize>, seen: &Seen) -> f64 {
        let k = self.config.uncertainty_k;
        let other = by.map_or(0.0, |f| seen.sigma[f]);
        k * seen.sigma[i] + k * seen.sigma[i].hypot(other)
    }

    /// The latest plan time at which robot `i`'s plan is within `bound` (the makespan
    /// when unbound).
    fn latest_for(&self, i: usize, bound: f64) -> f64 {
        if bound.is_finite() {
            first_time_at_or_beyond(&self.schedule, i, bound)
        } else {
            self.schedule.makespan()
        }
    }

    /// The position robot `i` may go to: its plan's at `latest` when that binds.
    fn bound_of(&self, i: usize, latest: f64) -> f64 {
        if latest >= self.schedule.makespan() {
            f64::INFINITY
        } else {
            self.schedule.position_at(i, latest)
        }
    }
}
