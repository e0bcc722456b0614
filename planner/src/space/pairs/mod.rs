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

use std::ops::Range;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::sync::OnceLock;

use rayon::prelude::*;

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::{collides, Placed};
use paracord_shared::geometry::Vec2;
use paracord_shared::safety::{pair_distance, EstimatedPath, SafetyParams};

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

/// The slot of one block: `None` for a block that can hold neither a collision nor a
/// potential.
type Slot = Option<OnceLock<Box<[AtomicU32]>>>;

/// One row of blocks of a pair's table (one chunk of robot `i`): the chunks `lo..hi` of
/// robot `j` have slots, from `start` in [`Pair::slots`]; every other block of the row is
/// far.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    lo: u32,
    hi: u32,
    start: u32,
}

/// One pair's table.
struct Pair {
    i: usize,
    j: usize,
    /// `margin + inflation_i + inflation_j`.
    need: f64,
    /// Beyond this distance between the robots' positions a cell is free with no potential.
    reach: f64,
    /// From this distance between the robots' positions on a cell cannot collide (the
    /// circumscribed circles, `need` apart).
    touch: f64,
    /// Per chunk of robot `i`, its span of slots (empty when the pair meets nowhere).
    rows: Box<[Row]>,
    slots: Box<[Slot]>,
}

impl Pair {
    /// The slot of the block of chunks `(a, b)`, or `None` when it is far.
    #[inline]
    fn slot(&self, a: usize, b: usize) -> Option<&OnceLock<Box<[AtomicU32]>>> {
        let row = self.rows.get(a)?;
        let b = b as u32;
        if b < row.lo || b >= row.hi {
            return None;
        }
        self.slots[(row.start + b - row.lo) as usize].as_ref()
    }

    /// The near blocks, as chunk indices `(a, b)`.
    fn near(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.rows.iter().enumerate().flat_map(move |(a, row)| {
            (row.lo..row.hi)
                .filter(move |&b| self.slots[(row.start + b - row.lo) as usize].is_some())
                .map(move |b| (a, b as usize))
        })
    }
}

/// Whether chunks `a` and `b` (bounding circles) can hold a state within `reach`.
fn near(a: &(Vec2, f64), b: &(Vec2, f64), reach: f64) -> bool {
    (a.0 - b.0).norm() - a.1 - b.1 <= reach
}

/// The rows and slot count of a pair whose robots' chunks are `ci` and `cj` (see
/// [`Row`]); no rows when no block is near.
fn layout(ci: &[(Vec2, f64)], cj: &[(Vec2, f64)], reach: f64) -> (Vec<Row>, usize) {
    let whole = |c: &[(Vec2, f64)]| {
        let centres: Vec<Vec2> = c.iter().map(|x| x.0).collect();
        let (centre, r) = bounding_circle(&centres);
        (centre, r + c.iter().map(|x| x.1).fold(0.0, f64::max))
    };
    if ci.is_empty() || cj.is_empty() || !near(&whole(ci), &whole(cj), reach) {
        return (Vec::new(), 0);
    }
    let mut rows = Vec::with_capacity(ci.len());
    let mut count = 0usize;
    for a in ci {
        let mut lo = u32::MAX;
        let mut hi = 0u32;
        for (b, c) in cj.iter().enumerate() {
            if near(a, c, reach) {
                lo = lo.min(b as u32);
                hi = b as u32 + 1;
            }
        }
        let row = if hi == 0 {
            Row::default()
        } else {
            Row {
                lo,
                hi,
                start: u32::try_from(count).expect("fewer than 2^32 slots a pair"),
            }
        };
        count += (row.hi - row.lo) as usize;
        rows.push(row);
    }
    if count == 0 {
        rows.clear();
    }
    (rows, count)
}

/// Bounding circles of the positions of one robot, per chunk of [`BLOCK`] grid points.
fn chunk_circles(positions: &[Vec2]) -> Vec<(Vec2, f64)> {
    positions.chunks(BLOCK).map(bounding_circle).collect()
}

/// The bytes of the rows and slots [`PairTables::new`] lays out up front for `fleet` with
/// these parameters (the per-robot samples and the blocks filled later come on top): what
/// [`crate::resources::need`] adds to its estimate. Samples the paths chunk by chunk, so it
/// holds no more than the chunks' circles.
pub fn layout_bytes(
    fleet: Fleet<'_>,
    inflation: &[f64],
    margin: f64,
    safety: SafetyParams,
    step: f64,
) -> f64 {
    let h = step / 2.0;
    let chunks: Vec<Vec<(Vec2, f64)>> = fleet
        .paths
        .iter()
        .map(|path| {
            let l = path.length();
            let count = (l / h).ceil() as usize + 1;
            let mut buf = [Vec2::zeros(); BLOCK];
            (0..count.div_ceil(BLOCK))
                .map(|c| {
                    let n = BLOCK.min(count - c * BLOCK);
                    for (k, p) in buf[..n].iter_mut().enumerate() {
                        let s = ((c * BLOCK + k) as f64 * h).min(l);
                        *p = path.pose_and_curvature(s).0.position;
                    }
                    bounding_circle(&buf[..n])
                })
                .collect()
        })
        .collect();
    let m = chunks.len();
    let per_robot: Vec<f64> = (0..m)
        .into_par_iter()
        .map(|i| {
            (i + 1..m)
                .map(|j| {
                    let reach = reach(fleet, inflation, margin, safety, i, j);
                    let (rows, slots) = layout(&chunks[i], &chunks[j], reach);
                    (rows.len() * size_of::<Row>() + slots * size_of::<Slot>() + size_of::<Pair>())
                        as f64
                })
                .sum()
        })
        .collect();
    per_robot.iter().sum()
}

/// Bytes of one robot's sample at one grid point.
const SAMPLE_BYTES: usize = size_of::<Placed>() + size_of::<EstimatedPath>() + size_of::<Vec2>();

/// The collision need and the reach of robots `i` and `j` (see [`Pair`]).
fn reach(
    fleet: Fleet<'_>,
    inflation: &[f64],
    margin: f64,
    safety: SafetyParams,
    i: usize,
    j: usize,
) -> f64 {
    let need = margin + inflation[i] + inflation[j];
    let radii = fleet.footprints[i].radius() + fleet.footprints[j].radius();
    safety.d_star.max(radii + need)
}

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

fn bounding_circle(points: &[Vec2]) -> (Vec2, f64) {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    let c = (lo + hi) * 0.5;
    let r = points.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    (c, r)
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

#[cfg(test)]
mod tests {
    use paracord_shared::footprint::Footprint;
    use paracord_shared::path::{point, straight, Path};

    use super::*;

    const STEP: f64 = 0.05;

    /// Robots with discs of 0.3 m on the straight paths `from -> to`, their inflation
    /// (half a step on a straight path) and the default safety map.
    fn robots(ends: &[([f64; 2], [f64; 2])]) -> (Vec<Path>, Vec<Footprint>, Vec<f64>) {
        let paths: Vec<Path> = ends
            .iter()
            .map(|(a, b)| straight(point(a[0], a[1]), point(b[0], b[1])).unwrap())
            .collect();
        let fps = vec![Footprint::circle(0.3).unwrap(); ends.len()];
        let inflation = vec![STEP / 2.0; ends.len()];
        (paths, fps, inflation)
    }

    /// The default safety map, or one with a low `u_max` whose forbidden region reaches
    /// beyond the collisions.
    fn safety(u_max: f64) -> SafetyParams {
        SafetyParams::new(1.0, 1.0, u_max).unwrap()
    }

    fn tables(
        paths: &[Path],
        fps: &[Footprint],
        inflation: &[f64],
        margin: f64,
        safety: SafetyParams,
    ) -> PairTables {
        let fleet = Fleet {
            paths,
            footprints: fps,
        };
        PairTables::new(fleet, inflation, margin, safety, STEP)
    }

    #[test]
    fn cells_agree_with_the_direct_footprint_test_and_potential() {
        // Crossing at right angles near both midpoints, with a margin; B's path is 10.01 m
        // long, so its last grid gap is shorter than the others.
        let (paths, fps, inflation) =
            robots(&[([-5.0, 0.0], [5.0, 0.0]), ([0.3, -5.0], [0.3, 5.01])]);
        let margin = 0.1;
        // Forbidden where d_e < 0.876 m, which states 0.76 m apart (discs and need) and
        // more reach.
        let safety = safety(0.01);
        let t = tables(&paths, &fps, &inflation, margin, safety);
        let fleet = Fleet {
            paths: &paths,
            footprints: &fps,
        };
        let need = margin + inflation[0] + inflation[1];
        let (mut colliding, mut forbidden, mut with_potential) = (0, 0, 0);
        // Every third grid point of each robot, and both last points.
        let ks = |i: usize| (0..=t.last[i]).step_by(3).chain([t.last[i]]);
        for ka in ks(0) {
            for kb in ks(1) {
                let s = [t.at(0, ka), t.at(1, kb)];
                let placed_a = fps[0].place(&paths[0].pose(s[0]));
                let placed_b = fps[1].place(&paths[1].pose(s[1]));
                let collide = collides(&placed_a, &placed_b, need);
                let u = fleet.risk(&s, &safety).potential;
                let table = t.usable(&[ka, kb]);
                assert_eq!(t.pair_ok(0, 1, ka, kb), table.is_some());
                assert_eq!(t.pair_ok(1, 0, kb, ka), table.is_some());
                if collide {
                    colliding += 1;
                    assert_eq!(table, None, "{s:?} collides");
                    continue;
                }
                // d_eij is held as f32: the potential agrees to its precision, and the
                // forbidden test but right at u_max.
                if (u - safety.u_max).abs() < 1e-6 {
                    continue;
                }
                if u > safety.u_max {
                    forbidden += 1;
                    assert_eq!(table, None, "{s:?} is forbidden (U = {u})");
                } else {
                    let tu = table.unwrap_or_else(|| panic!("{s:?} is usable (U = {u})"));
                    assert!((tu - u).abs() <= 1e-5 * (1.0 + u), "{s:?}: {tu} vs {u}");
                    with_potential += usize::from(u > 0.0);
                }
            }
        }
        assert!(
            colliding > 100 && forbidden > 10 && with_potential > 10,
            "{colliding} {forbidden} {with_potential}"
        );
        assert_eq!(t.meets(0), &[1]);
        let stats = t.stats();
        assert_eq!(stats.near_pairs, 1);
        assert!(stats.stored_blocks > 0 && stats.stored_blocks <= stats.near_blocks);
        assert!(stats.computed_cells > 0);
    }

    #[test]
    fn robots_that_never_come_near_store_nothing() {
        let (paths, fps, inflation) = robots(&[
            ([0.0, 0.0], [10.0, 0.0]),
            ([0.0, 100.0], [10.0, 100.0]),
            ([0.0, 3.0], [10.0, 3.0]),
        ]);
        let t = tables(&paths, &fps, &inflation, 0.0, safety(10.0));
        // Robots 0 and 2 are 3 m apart, more than d* = 1 m beyond their discs and need:
        // no pair meets.
        for k in [
            [0, 0, 0],
            [100, 200, 300],
            [t.last[0], t.last[1], t.last[2]],
        ] {
            assert_eq!(t.usable(&k), Some(0.0));
        }
        assert!((0..3).all(|i| t.meets(i).is_empty()));
        let stats = t.stats();
        assert_eq!((stats.near_pairs, stats.near_blocks), (0, 0));
        assert_eq!((stats.stored_blocks, stats.computed_cells), (0, 0));
    }

    #[test]
    fn the_sparse_layout_and_the_obstacle_shortcut_lose_no_cell() {
        // Long lines through one area at small angles (near along much of their length),
        // one far away, one crossing: every cell the rows leave out is free with no
        // potential, `in_obstacle` answers as the cell itself at several thresholds, and
        // the estimate is what is laid out.
        let (paths, fps, inflation) = robots(&[
            ([-20.0, -1.0], [20.0, 1.0]),
            ([-20.0, 1.0], [20.0, -1.0]),
            ([-20.0, 0.5], [20.0, 0.0]),
            ([0.0, -20.0], [0.5, 20.0]),
            ([-20.0, 50.0], [20.0, 50.0]),
        ]);
        let margin = 0.05;
        let safety = SafetyParams::new(1.0, 1.5, 2.0).unwrap();
        let t = tables(&paths, &fps, &inflation, margin, safety);
        let fleet = Fleet {
            paths: &paths,
            footprints: &fps,
        };
        let (mut skipped, mut obstacle) = (0usize, 0usize);
        for i in 0..5 {
            for j in i + 1..5 {
                let blocks = t.near_blocks(i, j);
                let near = |a: usize, b: usize| {
                    blocks
                        .iter()
                        .any(|(ra, rb)| ra.contains(&a) && rb.contains(&b))
                };
                let thresholds = [0.0, 0.1, 1.0, safety.u_max];
                let kept: Vec<_> = thresholds
                    .iter()
                    .map(|&u| t.obstacle_blocks(i, j, u))
                    .collect();
                for a in (0..=t.last[i]).step_by(7) {
                    for b in (0..=t.last[j]).step_by(7) {
                        // The truth at the poses, apart from the tables.
                        let (pa, ka) = paths[i].pose_and_curvature(t.at(i, a));
                        let (pb, kb) = paths[j].pose_and_curvature(t.at(j, b));
                        let need = margin + inflation[i] + inflation[j];
                        let collide = collides(&fps[i].place(&pa), &fps[j].place(&pb), need);
                        let u = safety.potential(pair_distance(
                            &EstimatedPath::at(&pa, ka),
                            pa.position,
                            &EstimatedPath::at(&pb, kb),
                            pb.position,
                        ));
                        if !near(a, b) {
                            skipped += 1;
                            assert!(
                                !collide && u == 0.0,
                                "a left-out cell ({i} {a}, {j} {b}) collides or has U = {u}"
                            );
                        }
                        for (k, &threshold) in thresholds.iter().enumerate() {
                            // The cells hold d_eij as f32: skip states right at a threshold.
                            if !collide && (u - threshold).abs() <= 1e-5 * (1.0 + u) {
                                continue;
                            }
                            let want = collide || u > threshold;
                            assert_eq!(t.in_obstacle(i, j, a, b, threshold), want);
                            if want {
                                obstacle += 1;
                                let inside = kept[k]
                                    .iter()
                                    .any(|(ra, rb)| ra.contains(&a) && rb.contains(&b));
                                assert!(inside, "({i} {a}, {j} {b}) at {threshold}: no block");
                            }
                        }
                    }
                }
            }
        }
        assert!(skipped > 1000 && obstacle > 100, "{skipped} {obstacle}");
        assert!(t.meets(4).is_empty());
        assert_eq!(
            layout_bytes(fleet, &inflation, margin, safety, STEP) as usize
                + t.robots
                    .iter()
                    .map(|r| r.positions.len() * SAMPLE_BYTES)
                    .sum::<usize>(),
            {
                let fresh = tables(&paths, &fps, &inflation, margin, safety);
                fresh.stats().bytes
            }
        );
    }

    #[test]
    fn grid_points_snap_back_and_the_goal_is_on_the_grid() {
        let (paths, fps, inflation) =
            robots(&[([0.0, 0.0], [10.01, 0.0]), ([0.0, 5.0], [3.0, 5.0])]);
        let t = tables(&paths, &fps, &inflation, 0.0, safety(10.0));
        assert_eq!(t.spacing(), STEP / 2.0);
        for (i, path) in paths.iter().enumerate() {
            let l = path.length();
            assert_eq!(t.at(i, t.last[i]), l, "the last grid point is the goal");
            assert!(t.at(i, t.last[i] - 1) < l);
            for k in 0..=t.last[i] {
                assert_eq!(t.snap(i, t.at(i, k)), k);
            }
            // Any arc length snaps to a nearest grid point, one of those around it.
            for j in 0..=1000 {
                let s = l * j as f64 / 1000.0;
                let k = t.snap(i, s);
                let (lo, hi) = t.around(i, s);
                assert!(k == lo || k == hi, "{s}: {k} not in {lo}..={hi}");
                let d = (t.at(i, k) - s).abs();
                assert!(d <= (t.at(i, lo) - s).abs() && d <= (t.at(i, hi) - s).abs());
                assert!(d <= t.spacing() / 2.0 + 1e-12);
            }
        }
    }
}
