//! A lower bound of the best plan, computed apart from every search: no plan that keeps
//! the margin (the exact footprints, as [`crate::check::verify`] checks them) can have a
//! smaller makespan or sum of arrival times.
//!
//! Two things bound a fleet from below:
//! - **each robot alone**: it cannot arrive before `L_i / v_i`;
//! - **each pair alone**: restricted to robots `i` and `j`, a plan of the fleet is a plan
//!   of the two. Their obstacle, sampled at the grid points of [`crate::space::pairs`] with
//!   the exact footprints and the margin (no inflation), is cut into pieces of cells joined
//!   side by side, where the point half way between two joined cells collides too; a plan
//!   passes each piece in one order. For each order, the relaxed staircase of
//!   [`crate::methods::orders`] ([`Shape::Relaxed`]: `j` may not reach grid point `b`
//!   before `i` reaches `F(b)`, a condition every plan of that order meets) gives the least
//!   arrival times of the two, and the least over every combination of orders bounds the
//!   pair.
//!
//! The makespan bound is the largest of these; the bound of the sum of arrival times adds
//! the robots alone and, for pairs that share no robot (chosen greedily, largest extra
//! first), each pair's least extra over its two alone. What it assumes: that cells joined
//! this way belong to one connected piece of the true obstacle (they are a grid step apart,
//! with a colliding point between them). Speeds only: with acceleration limits the robots
//! alone on their trapezoids ([`crate::timing::ramp::lower_bound`]) bound the ramped plans.

use rayon::prelude::*;

use paracord_shared::footprint::{collides, Placed};

use crate::methods::orders::{grids, meeting_pairs, pieces, Problem, Run, Scratch, Shape};
use crate::space::Space;

/// Pairs with more pieces than this are bounded by their robots alone (every combination
/// of orders would be too many).
pub const MAX_PIECES: usize = 16;

/// The lower bounds of a space.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// No plan arrives sooner than this, s.
    pub makespan: f64,
    /// No plan has a smaller sum of arrival times, s.
    pub total: f64,
    /// The longest drive alone, s.
    pub alone_makespan: f64,
    /// The sum of the drives alone, s.
    pub alone_total: f64,
    /// The pair that sets the makespan bound, when a pair does.
    pub by: Option<(usize, usize)>,
    /// Pairs that meet somewhere.
    pub pairs: usize,
    /// Pairs left to their robots alone (more than [`MAX_PIECES`] pieces).
    pub skipped: usize,
}

/// The footprints of robot `i` placed at its grid points and half way between them.
fn placements(space: &Space, grid: &[f64], i: usize) -> (Vec<Placed>, Vec<Placed>) {
    let place = |s: f64| space.footprints[i].place(&space.paths[i].pose(s));
    let at = grid.iter().map(|&s| place(s)).collect();
    let mid = grid
        .windows(2)
        .map(|w| place(0.5 * (w[0] + w[1])))
        .collect();
    (at, mid)
}

/// The least (makespan, sum) of the pair `i`, `j` alone over every order of its pieces, or
/// `None` when it has too many pieces; `Some((inf, inf))` when no order is possible.
fn pair_bound(
    space: &Space,
    grids: &[Vec<f64>],
    places: &[(Vec<Placed>, Vec<Placed>)],
    i: usize,
    j: usize,
) -> Option<(f64, f64)> {
    let t = space
        .tables
        .as_ref()
        .expect("the bound needs the pairwise tables");
    let margin = space.margin;
    let ((pi, mi), (pj, mj)) = (&places[i], &places[j]);
    let hit = |a: &Placed, b: &Placed| collides(a, b, margin);
    let mut blocks = t.near_blocks(i, j);
    blocks.sort_by_key(|(a, b)| (a.start, b.start));
    let mut runs: Vec<Run> = Vec::new();
    for (rows, cols) in &blocks {
        for a in rows.clone() {
            let mut open: Option<Run> = None;
            for b in cols.clone() {
                if !hit(&pi[a], &pj[b]) {
                    runs.extend(open.take());
                    continue;
                }
                // Joined to the run on its left only through a colliding midpoint.
                match &mut open {
                    Some(r) if r.hi + 1 == b && hit(&pi[a], &mj[b - 1]) => r.hi = b,
                    _ => {
                        runs.extend(open.take());
                        open = Some(Run {
                            row: a,
                            lo: b,
                            hi: b,
                        });
                    }
                }
            }
            runs.extend(open);
        }
    }
    if runs.is_empty() {
        return Some((
            space.lengths[i] / space.max_speeds[i],
            space.lengths[j] / space.max_speeds[j],
        ))
        .map(|(x, y)| (x.max(y), x + y));
    }
    // Runs split by block borders join again below (same row, touching, colliding midpoint).
    runs.sort_by_key(|r| (r.row, r.lo));
    let mut merged: Vec<Run> = Vec::with_capacity(runs.len());
    for r in runs {
        match merged.last_mut() {
            Some(p) if p.row == r.row && p.hi + 1 == r.lo && hit(&pi[r.row], &mj[p.hi]) => {
                p.hi = r.hi
            }
            _ => merged.push(r),
        }
    }
    let join = |row: usize, b: usize| hit(&mi[row], &pj[b]);
    let found: Vec<(usize, usize, Vec<Run>)> = pieces(&merged, false, &join)
        .into_iter()
        .map(|p| (0, 1, p))
        .collect();
    if found.len() > MAX_PIECES {
        return None;
    }
    let problem = Problem::build(
        &[grids[i].clone(), grids[j].clone()],
        &[space.max_speeds[i], space.max_speeds[j]],
        found,
        Shape::Relaxed,
    );
    let n = problem.conflicts.len();
    let mut scratch = Scratch::default();
    let mut best = (f64::INFINITY, f64::INFINITY);
    'orders: for bits in 0u32..(1 << n) {
        let mut sides = Vec::with_capacity(n);
        for (k, c) in problem.conflicts.iter().enumerate() {
            let s = ((bits >> k) & 1) as usize;
            if !c.possible(s) {
                continue 'orders;
            }
            sides.push(Some(s as u8));
        }
        if let Some(times) = problem.times(&sides, &mut scratch) {
            let (a, b) = (times.arrivals[0], times.arrivals[1]);
            best = (best.0.min(a.max(b)), best.1.min(a + b));
        }
    }
    Some(best)
}

/// The lower bounds of `space` (which must have tables), see the module docs.
pub fn lower_bound(space: &Space) -> Bound {
    let t = space
        .tables
        .as_ref()
        .expect("the bound needs the pairwise tables");
    let m = space.dim();
    let alone: Vec<f64> = (0..m)
        .map(|i| space.lengths[i] / space.max_speeds[i])
        .collect();
    let grids = grids(t, m);
    let places: Vec<(Vec<Placed>, Vec<Placed>)> = (0..m)
        .into_par_iter()
        .map(|i| {
            if t.meets(i).is_empty() {
                (Vec::new(), Vec::new())
            } else {
                placements(space, &grids[i], i)
            }
        })
        .collect();
    let pairs = meeting_pairs(t);
    let bounds: Vec<Option<(f64, f64)>> = pairs
        .par_iter()
        .map(|&(i, j)| pair_bound(space, &grids, &places, i, j))
        .collect();
    let alone_makespan = alone.iter().copied().fold(0.0, f64::max);
    let alone_total: f64 = alone.iter().sum();
    let mut makespan = alone_makespan;
    let mut by = None;
    let mut extras: Vec<(f64, usize, usize)> = Vec::new();
    for (&(i, j), b) in pairs.iter().zip(&bounds) {
        let Some((mk, sum)) = b else { continue };
        if *mk > makespan {
            makespan = *mk;
            by = Some((i, j));
        }
        extras.push((sum - alone[i] - alone[j], i, j));
    }
    extras.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut used = vec![false; m];
    let mut total = alone_total;
    for (extra, i, j) in extras {
        if extra > 0.0 && !used[i] && !used[j] {
            used[i] = true;
            used[j] = true;
            total += extra;
        }
    }
    Bound {
        makespan,
        total,
        alone_makespan,
        alone_total,
        by,
        pairs: pairs.len(),
        skipped: bounds.iter().filter(|b| b.is_none()).count(),
    }
}

#[cfg(test)]
mod tests {
    use paracord_shared::footprint::CIRCLE_SIDES;

    use super::*;
    use crate::methods::orders::{self, Objective, Settings};
    use crate::resources::budget::Budget;
    use crate::space::fixtures::{self, RADIUS};

    #[test]
    fn a_right_angle_crossing_is_bounded_by_its_known_delay() {
        // Both at 1 m/s through the middle of 10 m paths, no margin: the discs' 16-gons
        // hold the discs, so the obstacle holds the disc of radius 2 r about (5, 5), and no
        // plan delays the second robot less than 2 r sqrt(2) (grid aside).
        let space = fixtures::crossing([1.0, 1.0]).with_tables();
        let b = lower_bound(&space);
        let h = space.step / 2.0;
        let corner = RADIUS / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
        let (disc, gon) = (
            10.0 + 2.0 * RADIUS * 2f64.sqrt(),
            10.0 + 2.0 * corner * 2f64.sqrt(),
        );
        assert!(b.makespan <= gon + 1e-9, "{b:?}");
        assert!(b.makespan >= disc - 2.0 * h * 2f64.sqrt(), "{b:?}");
        assert_eq!((b.by, b.pairs, b.skipped), (Some((0, 1)), 1, 0));
        assert!((b.total - (b.makespan + 10.0)).abs() < 1e-9, "{b:?}");
        // And the plan by passing orders lies above it.
        let (plans, _, _) = orders::plan(
            &space,
            space.safety.u_max,
            orders::Shape::Staircase,
            &Settings::planner(Objective::Makespan, 1),
            &Budget::unlimited(),
        )
        .unwrap();
        assert!(plans[0].makespan() >= b.makespan);
    }

    #[test]
    fn robots_that_never_meet_are_bounded_by_their_drives_alone() {
        let space = fixtures::apart([1.0, 0.5]).with_tables();
        let b = lower_bound(&space);
        assert_eq!((b.makespan, b.total, b.by), (20.0, 30.0, None));
    }
}
