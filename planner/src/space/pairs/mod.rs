//! Pairwise tables of the coordination space: a state collides exactly when some pair of
//! robots does, and `d_e` is the minimum of `d_eij` over pairs, so everything the edge checks
//! need is held in `m (m - 1) / 2` two-dimensional tables over `(s_i, s_j)`.
//!
//! Each robot's path is cut at grid points `g_k = min(k h, L)` with `h = step / 2`, and the
//! robot's placed footprint and estimated path are computed once per grid point. A table
//! cell holds, for one pair of grid points, either "collides under the inflated test" or
//! `d_eij`. Cells are filled on first use (every edge check touches only a thin part of the
//! space) and kept, so the many edges that pass near one another share the work.
//!
//! Tables are cut into blocks of [`BLOCK`] x [`BLOCK`] cells. A block whose two path chunks
//! are so far apart that no state in it can collide or have a potential (the bounding
//! circles of the chunks' positions are more than `max(d*, radii + margin + inflation)`
//! apart; `d_eij` is never shorter than the straight distance) is never stored:
//! most pairs of a large fleet meet nowhere, and so cost nothing. Nor is its slot: each row
//! of blocks (one chunk of robot `i`) lays out slots only from its first to its last near
//! block, so a pair takes memory in proportion to where its paths come near, not to the
//! product of their lengths (100 robots on long lines through one area: 5.5 GB of dense
//! slots, a few MB of rows).
//!
//! Safety with snapping: an edge is checked at points at most `h` apart in every coordinate,
//! and each check point is rounded to its nearest grid point, so every state on the edge is
//! within `h = step / 2` of a checked grid point for every robot at once, which is what the
//! inflation of [`crate::space`] covers.
//!
//! This module holds the tables and their cells; `layout` which blocks are laid out.

mod layout;
#[cfg(test)]
mod tests;

pub use layout::layout_bytes;

use std::ops::Range;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::sync::OnceLock;

use rayon::prelude::*;

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::{collides, Placed};
use paracord_shared::geometry::Vec2;
use paracord_shared::safety::{pair_distance, EstimatedPath, SafetyParams};

use layout::{chunk_circles, layout, near, reach, Pair, Row, Slot};

/// Cells per block side.
pub const BLOCK: usize = 32;
/// A cell not computed yet (a NaN that `pair_distance` never returns as stored).
const UNSET: u32 = u32::MAX;
/// A cell whose pair collides under the inflated test.
const COLLIDES: u32 = u32::MAX - 1;

/// One robot's path sampled at the grid points.
struct Samples {
    placed: Vec<Placed>,
    estimated: Vec<EstimatedPath>,
    positions: Vec<Vec2>,
    /// Bounding circle (centre, radius) of the positions in each chunk of [`BLOCK`] points.
    chunks: Vec<(Vec2, f64)>,
}

/// Bytes of one robot's sample at one grid point.
const SAMPLE_BYTES: usize = size_of::<Placed>() + size_of::<EstimatedPath>() + size_of::<Vec2>();

/// The pairwise tables of a space (see the module docs).
pub struct PairTables {
    /// Pair index of robots `(i, j)` at `i * m + j` (both orders).
    index: Vec<usize>,
    /// Per robot, the robots it can meet somewhere (a near block).
    meets: Vec<Vec<usize>>,
    h: f64,
    inv_h: f64,
    lengths: Vec<f64>,
    /// Last grid index of each robot.
    last: Vec<usize>,
    robots: Vec<Samples>,
    pairs: Vec<Pair>,
    /// The pairs that meet somewhere (the others are free with no potential everywhere).
    near_pairs: Vec<usize>,
    safety: SafetyParams,
    stored_blocks: AtomicUsize,
    computed_cells: AtomicUsize,
}

impl std::fmt::Debug for PairTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PairTables")
            .field("h", &self.h)
            .field("pairs", &self.pairs.len())
            .field("stored_blocks", &self.stored_blocks.load(Ordering::Relaxed))
            .finish()
    }
}

/// What the tables hold after use.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TableStats {
    /// Pairs that meet somewhere (have at least one block that can hold something).
    pub near_pairs: usize,
    /// Blocks that can hold something, over all pairs.
    pub near_blocks: usize,
    /// Blocks stored (touched by some check).
    pub stored_blocks: usize,
    /// Cells computed.
    pub computed_cells: usize,
    /// Bytes held by the tables and the per-robot samples.
    pub bytes: usize,
}

impl PairTables {
    /// Samples every path of `fleet` every `step / 2` and lays out the (empty) tables for
    /// the inflated collision test (`margin + inflation[i] + inflation[j]` between robots `i`
    /// and `j`, see [`crate::space`]) and the potential of `safety`.
    pub fn new(
        fleet: Fleet<'_>,
        inflation: &[f64],
        margin: f64,
        safety: SafetyParams,
        step: f64,
    ) -> PairTables {
        let h = step / 2.0;
        let robots: Vec<Samples> = fleet
            .paths
            .iter()
            .zip(fleet.footprints)
            .map(|(path, fp)| {
                let l = path.length();
                let count = (l / h).ceil() as usize + 1;
                let mut s = Samples {
                    placed: Vec::with_capacity(count),
                    estimated: Vec::with_capacity(count),
                    positions: Vec::with_capacity(count),
                    chunks: Vec::new(),
                };
                for k in 0..count {
                    let (pose, kappa) = path.pose_and_curvature((k as f64 * h).min(l));
                    s.placed.push(fp.place(&pose));
                    s.estimated.push(EstimatedPath::at(&pose, kappa));
                    s.positions.push(pose.position);
                }
                s.chunks = chunk_circles(&s.positions);
                s
            })
            .collect();
        let m = robots.len();
        // Laid out in parallel, robot by robot; the order of the pairs stays (0, 1), (0, 2), ...
        let pairs: Vec<Pair> = (0..m)
            .into_par_iter()
            .flat_map_iter(|i| {
                let robots = &robots;
                (i + 1..m).map(move |j| {
                    let need = margin + inflation[i] + inflation[j];
                    let reach = reach(fleet, inflation, margin, safety, i, j);
                    let (ci, cj) = (&robots[i].chunks, &robots[j].chunks);
                    let (rows, _) = layout(ci, cj, reach);
                    let slots = rows
                        .iter()
                        .enumerate()
                        .flat_map(|(a, row)| (row.lo..row.hi).map(move |b| (a, b as usize)))
                        .map(|(a, b)| near(&ci[a], &cj[b], reach).then(OnceLock::new))
                        .collect();
                    let radii = fleet.footprints[i].radius() + fleet.footprints[j].radius();
                    Pair {
                        i,
                        j,
                        need,
                        reach,
                        touch: radii + need,
                        rows: rows.into_boxed_slice(),
                        slots,
                    }
                })
            })
            .collect();
        let mut index = vec![usize::MAX; m * m];
        let mut meets = vec![Vec::new(); m];
        let mut near_pairs = Vec::new();
        for (k, p) in pairs.iter().enumerate() {
            index[p.i * m + p.j] = k;
            index[p.j * m + p.i] = k;
            if !p.rows.is_empty() {
                near_pairs.push(k);
                meets[p.i].push(p.j);
                meets[p.j].push(p.i);
            }
        }
        PairTables {
            index,
            meets,
            h,
            inv_h: 1.0 / h,
            lengths: fleet.paths.iter().map(|p| p.length()).collect(),
            last: robots.iter().map(|r| r.positions.len() - 1).collect(),
            robots,
            pairs,
            near_pairs,
            safety,
            stored_blocks: AtomicUsize::new(0),
            computed_cells: AtomicUsize::new(0),
        }
    }

    /// The grid spacing `h`, m.
    pub fn spacing(&self) -> f64 {
        self.h
    }

    /// The grid index nearest to arc length `s` of robot `i`.
    #[inline]
    pub fn snap(&self, i: usize, s: f64) -> usize {
        // `as` saturates (NaN and negatives give 0), so truncating gives the point below.
        let below = ((s * self.inv_h) as usize).min(self.last[i]);
        if below == self.last[i] {
            return below;
        }
        // The last gap may be shorter than h (the goal is at L, not at last * h), so compare
        // the distances to both neighbours instead of rounding.
        let up = self.at(i, below + 1);
        if up - s < s - below as f64 * self.h {
            below + 1
        } else {
            below
        }
    }

    /// The grid indices just below and just above arc length `s` of robot `i` (equal when
    /// `s` is on a grid point): a point within `h / 2` of `s` snaps to one of them.
    pub fn around(&self, i: usize, s: f64) -> (usize, usize) {
        let x = (s * self.inv_h).max(0.0);
        let last = self.last[i];
        (
            (x.floor() as usize).min(last),
            (x.ceil() as usize).min(last),
        )
    }

    /// The arc length of grid point `k` of robot `i`.
    pub fn at(&self, i: usize, k: usize) -> f64 {
        (k as f64 * self.h).min(self.lengths[i])
    }

    /// The cell of `pair` at grid indices `(ki, kj)`, computed on first use.
    #[inline]
    fn cell(&self, pair: &Pair, ki: usize, kj: usize) -> u32 {
        let Some(block) = pair.slot(ki / BLOCK, kj / BLOCK) else {
            return f32::INFINITY.to_bits();
        };
        let block = block.get_or_init(|| {
            self.stored_blocks.fetch_add(1, Ordering::Relaxed);
            (0..BLOCK * BLOCK).map(|_| AtomicU32::new(UNSET)).collect()
        });
        let c = &block[(ki % BLOCK) * BLOCK + kj % BLOCK];
        let v = c.load(Ordering::Relaxed);
        if v != UNSET {
            return v;
        }
        let (a, b) = (&self.robots[pair.i], &self.robots[pair.j]);
        let (pa, pb) = (a.positions[ki], b.positions[kj]);
        let v = if (pa - pb).norm() > pair.reach {
            f32::INFINITY.to_bits()
        } else if collides(&a.placed[ki], &b.placed[kj], pair.need) {
            COLLIDES
        } else {
            let d = pair_distance(&a.estimated[ki], pa, &b.estimated[kj], pb);
            // A NaN distance counts as touching (infinite potential).
            (if d.is_nan() { 0.0 } else { d as f32 }).to_bits()
        };
        self.computed_cells.fetch_add(1, Ordering::Relaxed);
        // Every thread computes the same value for a cell, so a race only repeats work.
        c.store(v, Ordering::Relaxed);
        v
    }

    /// `U_rep` at the grid state `k` (one index per robot), or `None` when some pair collides
    /// or the potential exceeds `u_max`.
    #[inline]
    pub fn usable(&self, k: &[usize]) -> Option<f64> {
        let mut d = f64::INFINITY;
        for &p in &self.near_pairs {
            let pair = &self.pairs[p];
            let v = self.cell(pair, k[pair.i], k[pair.j]);
            if v == COLLIDES {
                return None;
            }
            d = d.min(f32::from_bits(v) as f64);
        }
        let u = self.safety.potential(d);
        (u <= self.safety.u_max).then_some(u)
    }

    /// True when robots `i` and `j` (different) at grid indices `ki` and `kj` neither
    /// collide nor come so close that the potential passes `u_max` (the forbidden region is
    /// a bound on each pair's `d_eij`, so this is a pairwise test too).
    pub fn pair_ok(&self, i: usize, j: usize, ki: usize, kj: usize) -> bool {
        let m = self.robots.len();
        let pair = &self.pairs[self.index[i * m + j]];
        let (a, b) = if pair.i == i { (ki, kj) } else { (kj, ki) };
        let v = self.cell(pair, a, b);
        v != COLLIDES && self.safety.potential(f32::from_bits(v) as f64) <= self.safety.u_max
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.robots.len()
    }

    /// The last grid index of robot `i` (its goal).
    pub fn last(&self, i: usize) -> usize {
        self.last[i]
    }

    /// The grid index ranges `(of i, of j)` of the blocks of the table of robots `i < j`
    /// that can hold a collision or a potential, row of blocks by row of blocks: every cell
    /// outside them is free with no potential.
    pub fn near_blocks(&self, i: usize, j: usize) -> Vec<(Range<usize>, Range<usize>)> {
        let m = self.robots.len();
        let pair = &self.pairs[self.index[i * m + j]];
        debug_assert!(pair.i == i && pair.j == j, "near_blocks takes i < j");
        let span = |k: usize, robot: usize| k * BLOCK..((k + 1) * BLOCK).min(self.last[robot] + 1);
        pair.near().map(|(a, b)| (span(a, i), span(b, j))).collect()
    }

    /// `U_rep` of robots `i < j` alone at grid indices `(ki, kj)`, or `None` when they
    /// collide under the inflated test (computed on first use and kept, as for the edge
    /// checks).
    #[inline]
    pub fn pair_potential(&self, i: usize, j: usize, ki: usize, kj: usize) -> Option<f64> {
        let m = self.robots.len();
        let pair = &self.pairs[self.index[i * m + j]];
        let (a, b) = if pair.i == i { (ki, kj) } else { (kj, ki) };
        let v = self.cell(pair, a, b);
        (v != COLLIDES).then(|| self.safety.potential(f32::from_bits(v) as f64))
    }

    /// Whether robots `i < j` at grid indices `(ki, kj)` are in the obstacle of
    /// `threshold`: they collide under the inflated test or `U_rep` passes `threshold`.
    /// Cells whose positions are further apart than both the collision test's reach and the
    /// distance at which the potential falls to `threshold` are answered from the positions
    /// alone (`d_eij` is never shorter than the straight distance), without computing or
    /// storing them.
    #[inline]
    pub fn in_obstacle(&self, i: usize, j: usize, ki: usize, kj: usize, threshold: f64) -> bool {
        let m = self.robots.len();
        let pair = &self.pairs[self.index[i * m + j]];
        debug_assert!(pair.i == i && pair.j == j, "in_obstacle takes i < j");
        let d = (self.robots[i].positions[ki] - self.robots[j].positions[kj]).norm();
        // Some slack for the f32 cells and the rounding of the bound.
        if d > self.obstacle_reach(pair, threshold) * (1.0 + 1e-6) + 1e-9 {
            return false;
        }
        self.pair_potential(i, j, ki, kj)
            .is_none_or(|u| u > threshold)
    }

    /// The distance between the positions of `pair` from which on no cell is in the
    /// obstacle of `threshold` (see [`PairTables::in_obstacle`]).
    fn obstacle_reach(&self, pair: &Pair, threshold: f64) -> f64 {
        let s = &self.safety;
        let potential = if threshold > 0.0 {
            1.0 / ((2.0 * threshold / s.eta).sqrt() + 1.0 / s.d_star)
        } else {
            s.d_star
        };
        pair.touch.max(potential).min(pair.reach)
    }

    /// The near blocks of robots `i < j` (as [`PairTables::near_blocks`]) that can hold a
    /// cell of the obstacle of `threshold` (see [`PairTables::in_obstacle`]).
    pub fn obstacle_blocks(
        &self,
        i: usize,
        j: usize,
        threshold: f64,
    ) -> Vec<(Range<usize>, Range<usize>)> {
        let m = self.robots.len();
        let pair = &self.pairs[self.index[i * m + j]];
        debug_assert!(pair.i == i && pair.j == j, "obstacle_blocks takes i < j");
        let r = self.obstacle_reach(pair, threshold) * (1.0 + 1e-6) + 1e-9;
        let (ci, cj) = (&self.robots[i].chunks, &self.robots[j].chunks);
        let span = |k: usize, robot: usize| k * BLOCK..((k + 1) * BLOCK).min(self.last[robot] + 1);
        pair.near()
            .filter(|&(a, b)| near(&ci[a], &cj[b], r))
            .map(|(a, b)| (span(a, i), span(b, j)))
            .collect()
    }

    /// The robots that robot `i` can meet somewhere on the paths (all others may be
    /// ignored when checking it).
    pub fn meets(&self, i: usize) -> &[usize] {
        &self.meets[i]
    }

    /// What the tables hold now.
    pub fn stats(&self) -> TableStats {
        let samples: usize = self
            .robots
            .iter()
            .map(|r| r.positions.len() * SAMPLE_BYTES)
            .sum();
        let stored = self.stored_blocks.load(Ordering::Relaxed);
        let layout: usize = self
            .pairs
            .iter()
            .map(|p| {
                p.rows.len() * size_of::<Row>()
                    + p.slots.len() * size_of::<Slot>()
                    + size_of::<Pair>()
            })
            .sum();
        TableStats {
            near_pairs: self.pairs.iter().filter(|p| !p.rows.is_empty()).count(),
            near_blocks: self.pairs.iter().map(|p| p.near().count()).sum(),
            stored_blocks: stored,
            computed_cells: self.computed_cells.load(Ordering::Relaxed),
            bytes: samples + layout + stored * BLOCK * BLOCK * 4,
        }
    }
}
