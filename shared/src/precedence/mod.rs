//! Who lets whom pass first: the precedence constraints of a schedule, so that each robot
//! can run on its own clock and wait only for the robots it must let pass.
//!
//! Take one pair of robots, `f` and `g`, and the plane of their positions `(x_f, x_g)`.
//! Their *obstacle* is the set of positions where the two footprints come closer than the
//! margin. The plan is a monotone curve through this plane that avoids the obstacle; every
//! piece of the obstacle lies on one side of it. A piece on the upper left (the plan has
//! `f` past it before `g` gets there) is one that `f` passes first.
//!
//! **Derivation** ([`Precedence::derive`], before the run): each path is cut into grid
//! points at most `h` apart ([`Derivation::step`]); a cell `(a, b)` of the pair's grid is
//! in the obstacle when the footprints at grid points `a` and `b` come closer than
//! `margin + band + (L_f h_f + L_g h_g) / 2` (`L` = how far a footprint point moves per
//! metre of path, so every position within half a cell of the grid point keeps
//! `margin + band`), or when their safety potential `U_rep` there exceeds
//! [`Derivation::risk`] of `U_max`. A cell entirely on the upper left of the plan's curve is one `f`
//! passes first, one entirely on the lower right one `g` passes first, and a cell the
//! curve touches counts for both if it is within the margin (without the band) and for
//! neither otherwise. For every row `b` of `g`'s grid, `G(b)` is the largest
//! column of an `f`-first cell in the rows up to `b`: `g` may stand in row `b` only once
//! `f` has left column `G(b)` behind, a staircase of *steps* `(from, need)`: `g` may be at
//! `from` or beyond only once `f` has reached `need`. A following robot thus trails up to
//! the obstacle's boundary (plus `band`), not until the other has left the conflict.
//!
//! **The rule** ([`Precedence::limit`]): `g` may be at `x_g` when, for every `f`, either
//! the staircase allows it, or the plan itself had `g` at least that far when `f` was last
//! at its current position (`x_g <= plan_g(T_f(x_f))`, `T_f(x)` the latest plan time with
//! `f` at or before `x`). The second lets the plan through where it passes closer than the
//! band, so the plan always satisfies its own constraints, and robots that keep to their
//! plan never wait: no deadlock for any verified schedule.
//!
//! **Why it is safe.** A position pair closer than the margin rounds to an obstacle cell.
//! If the cell is `f`-first, the staircase forbids it, and the plan rule puts the pair on
//! or right of the curve, which the cell lies strictly left of; if `g`-first, the same with
//! the roles swapped; if it counts for both, both plan rules must hold, which leaves only
//! points on the curve: a planned state, which keeps the margin. Both rules only loosen as
//! `f` moves on, so a lower bound of `f`'s position (its estimate less its uncertainty) and
//! an upper bound of `g`'s (where it stands after braking, plus its uncertainty) keep it.
//!
//! Schedules whose robots move backwards (`allow_reverse`) have no monotone curve and are
//! refused ([`PrecedenceError::Reverses`]); [`Precedence::check`] verifies that every
//! corner of every staircase keeps the margin (a derivation checked, not trusted).

mod derive;
#[cfg(test)]
mod tests;

use core::fmt;

use alloc::vec::Vec;

use crate::wire::Schedule;

pub use derive::Derivation;

/// One step of a staircase: the second robot may be at `from` or beyond only once the
/// first has reached `need`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Position of the second robot where the step begins, m.
    pub from: f64,
    /// Position the first robot must have reached, m.
    pub need: f64,
}

/// One conflict: a connected piece of a pair's obstacle that the plan has `first` pass
/// before `second`, with the staircases of both orders.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conflict {
    /// The robot the plan has pass first.
    pub first: usize,
    /// The robot the plan has wait.
    pub second: usize,
    planned: (u32, u32),
    swapped: (u32, u32),
    /// Where the conflict begins along the first robot's path, m.
    pub first_from: f64,
    /// Where it begins along the second's, m.
    pub second_from: f64,
}

/// What binds a robot: how far it may go and because of whom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    /// The furthest position the robot may reach, m (infinite: nothing binds).
    pub position: f64,
    /// The robot it waits for, if any binds.
    pub by: Option<usize>,
    /// The conflict at which it waits (an index into [`Precedence::conflicts`]).
    pub conflict: Option<usize>,
}

/// Why a schedule's constraints cannot be derived or do not hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrecedenceError {
    /// The schedule has robot `robot` move backwards in the piece after knot `knot`.
    Reverses {
        /// The robot.
        robot: usize,
        /// The knot.
        knot: usize,
    },
    /// A staircase corner of `second` waiting for `first` comes closer than the margin.
    Unsafe {
        /// The robot that passes first.
        first: usize,
        /// The robot that waits.
        second: usize,
        /// The first robot's position, m.
        at_first: f64,
        /// The second robot's position, m.
        at_second: f64,
        /// Their clearance, m.
        clearance: f64,
    },
}

impl fmt::Display for PrecedenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PrecedenceError::Reverses { robot, knot } => write!(
                f,
                "robot {robot} moves backwards after knot {knot}: passing orders need every robot to move forwards only (run it with one plan clock)"
            ),
            PrecedenceError::Unsafe {
                first,
                second,
                at_first,
                at_second,
                clearance,
            } => write!(
                f,
                "robot {second} waiting for robot {first} would be allowed at {at_second:.3} m with robot {first} at {at_first:.3} m, {clearance:.3} m apart: below the margin"
            ),
        }
    }
}

impl core::error::Error for PrecedenceError {}

/// The precedence constraints of a schedule (allocates when derived; queried and its
/// orders swapped without allocating).
#[derive(Clone, Debug, Default)]
pub struct Precedence {
    conflicts: Vec<Conflict>,
    steps: Vec<Step>,
    /// The conflicts each robot takes part in: `by_robot[ranges[i]]`.
    by_robot: Vec<u32>,
    ranges: Vec<(u32, u32)>,
    /// Per conflict: passed in the other order than the plan's.
    swapped: Vec<bool>,
}

impl Precedence {
    /// Every conflict, in the order of the pairs.
    pub fn conflicts(&self) -> &[Conflict] {
        &self.conflicts
    }

    /// The steps of conflict `c` in the plan's order (`second` waits for `first`), in
    /// order of the second's position, each `need` larger than the one before.
    pub fn planned_steps(&self, c: &Conflict) -> &[Step] {
        &self.steps[c.planned.0 as usize..c.planned.1 as usize]
    }

    /// The steps of conflict `c` in the other order (`first` waits for `second`).
    pub fn swapped_steps(&self, c: &Conflict) -> &[Step] {
        &self.steps[c.swapped.0 as usize..c.swapped.1 as usize]
    }

    /// The conflicts robot `i` takes part in (indices into [`Precedence::conflicts`]).
    pub fn conflicts_of(&self, i: usize) -> &[u32] {
        match self.ranges.get(i) {
            Some(&(a, b)) => &self.by_robot[a as usize..b as usize],
            None => &[],
        }
    }

    /// True when conflict `k` is passed in the other order than the plan's.
    pub fn is_swapped(&self, k: usize) -> bool {
        self.swapped.get(k).copied().unwrap_or(false)
    }

    /// Passes conflict `k` in the other order than the plan's (`swapped`) or in the plan's.
    /// A swapped conflict is kept by its staircase alone: the plan's own relation, which
    /// lets the plan through where it passes closer than the band, holds only for the
    /// plan's order. Allocation-free.
    pub fn set_swapped(&mut self, k: usize, swapped: bool) {
        if let Some(s) = self.swapped.get_mut(k) {
            *s = swapped;
        }
    }

    /// Who waits for whom at conflict `k` as it is now passed: `(passes first, waits)`.
    pub fn order(&self, k: usize) -> (usize, usize) {
        let c = &self.conflicts[k];
        if self.is_swapped(k) {
            (c.second, c.first)
        } else {
            (c.first, c.second)
        }
    }

    /// Robot `g`'s bound at conflict `k` with the robot it waits for there at `lower` or
    /// beyond (infinite when it does not wait there).
    pub fn bound_at(&self, schedule: &Schedule, k: usize, g: usize, lower: f64) -> f64 {
        let c = &self.conflicts[k];
        let swapped = self.is_swapped(k);
        let (f, steps) = match (swapped, c.second == g, c.first == g) {
            (false, true, _) => (c.first, self.planned_steps(c)),
            (true, _, true) => (c.second, self.swapped_steps(c)),
            _ => return f64::INFINITY,
        };
        let i = steps.partition_point(|s| s.need <= lower);
        let Some(step) = steps.get(i) else {
            return f64::INFINITY;
        };
        if swapped {
            return step.from;
        }
        // Or as far as the plan had `g` when it last had `f` at `lower` or before.
        let planned = schedule.position_at(g, last_time_at_or_before(schedule, f, lower));
        step.from.max(planned)
    }

    /// How far robot `g` may go with every other robot `f` at `lower[f]` or beyond
    /// (`lower` indexed by robot): the smallest bound over the conflicts in which it waits.
    /// Allocation-free; the plan's relation costs a binary search over the knots, and only
    /// for a staircase that binds.
    pub fn limit(&self, schedule: &Schedule, g: usize, lower: &[f64]) -> Limit {
        self.limit_ignoring(schedule, g, lower, &[])
    }

    /// [`Precedence::limit`] ignoring the conflicts in which `g` waits for a robot `f`
    /// with `ignore[f]` (robots that advance together with `g` on one plan time).
    pub fn limit_ignoring(
        &self,
        schedule: &Schedule,
        g: usize,
        lower: &[f64],
        ignore: &[bool],
    ) -> Limit {
        let mut out = Limit {
            position: f64::INFINITY,
            by: None,
            conflict: None,
        };
        for &k in self.conflicts_of(g) {
            let (first, waits) = self.order(k as usize);
            if waits != g || ignore.get(first).copied().unwrap_or(false) {
                continue;
            }
            let p = lower.get(first).copied().unwrap_or(0.0);
            let bound = self.bound_at(schedule, k as usize, g, p);
            if bound < out.position {
                out = Limit {
                    position: bound,
                    by: Some(first),
                    conflict: Some(k as usize),
                };
            }
        }
        out
    }

    /// Checks every corner of every staircase of both orders: the robot passing first at
    /// a step's `need`, the waiting one at the end of the step (the furthest the staircase
    /// lets it go) keep the margin. The plan's relation needs no check: it allows only
    /// what the plan does.
    pub fn check(&self, schedule: &Schedule) -> Result<(), PrecedenceError> {
        for c in &self.conflicts {
            check_corners(schedule, c.first, c.second, self.planned_steps(c))?;
            check_corners(schedule, c.second, c.first, self.swapped_steps(c))?;
        }
        Ok(())
    }
}

/// The corners of `second` waiting for `first` on `steps` keep the margin.
fn check_corners(
    schedule: &Schedule,
    first: usize,
    second: usize,
    steps: &[Step],
) -> Result<(), PrecedenceError> {
    let fleet = schedule.fleet();
    let (lf, lg) = (
        schedule.paths[first].length(),
        schedule.paths[second].length(),
    );
    for (k, step) in steps.iter().enumerate() {
        if step.need > lf {
            break;
        }
        let end = steps.get(k + 1).map(|n| n.from).unwrap_or(lg).min(lg);
        let (pf, pg) = (
            fleet.paths[first].pose(step.need),
            fleet.paths[second].pose(end),
        );
        let clearance = crate::footprint::clearance(
            &fleet.footprints[first].place(&pf),
            &fleet.footprints[second].place(&pg),
        );
        if clearance < schedule.margin - 1e-9 {
            return Err(PrecedenceError::Unsafe {
                first,
                second,
                at_first: step.need,
                at_second: end,
                clearance,
            });
        }
    }
    Ok(())
}

/// True, with the ring's robots set in `ring`, when following from robot `start` the
/// robot each one waits for (`waits_for`) comes back to `start`: robots that wait for each
/// other (where the plan moves them together through a tight spot, each a little behind
/// its plan is held by the other), which must advance together. Allocation-free.
pub fn ring_through(waits_for: &[Option<usize>], start: usize, ring: &mut [bool]) -> bool {
    let mut at = start;
    for _ in 0..waits_for.len() {
        match waits_for.get(at).copied().flatten() {
            Some(next) if next == start => {
                let mut i = start;
                loop {
                    ring[i] = true;
                    match waits_for[i] {
                        Some(n) if n != start => i = n,
                        _ => break,
                    }
                }
                return true;
            }
            Some(next) => at = next,
            None => return false,
        }
    }
    false
}

/// The boundary within `[0, dt]` between the times at which `before` holds (the earlier
/// ones) and those at which it does not: (the last that does, the first that does not),
/// by bisection.
fn boundary(dt: f64, before: impl Fn(f64) -> bool) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0, dt);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if before(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}

/// The latest plan time at which robot `i` is at `p` or before (infinite when the plan
/// never passes `p`). Needs a forward-only schedule; allocation-free.
pub fn last_time_at_or_before(schedule: &Schedule, i: usize, p: f64) -> f64 {
    let knots = &schedule.knots;
    let k = knots.partition_point(|k| k.s[i] <= p);
    if k >= knots.len() {
        return f64::INFINITY;
    }
    if k == 0 {
        return 0.0;
    }
    let a = &knots[k - 1];
    // In the piece the position rises from <= p to > p: the last time at or before p.
    a.t + boundary(knots[k].t - a.t, |t| a.position(i, t) <= p).0
}

/// The earliest plan time at which robot `i` is at `p` or beyond (the makespan when never).
/// Needs a forward-only schedule; allocation-free.
pub fn first_time_at_or_beyond(schedule: &Schedule, i: usize, p: f64) -> f64 {
    let knots = &schedule.knots;
    let k = knots.partition_point(|k| k.s[i] < p);
    if k >= knots.len() {
        return schedule.makespan();
    }
    if k == 0 {
        return 0.0;
    }
    let a = &knots[k - 1];
    a.t + boundary(knots[k].t - a.t, |t| a.position(i, t) < p).1
}
