//! The sparse layout of the pairwise tables: which blocks of a pair's table can hold a
//! collision or a potential (the bounding circles of the two path chunks come within
//! reach), each row of blocks laid out only from its first to its last near block, and
//! what that layout takes before any block is filled ([`layout_bytes`]).

use std::sync::atomic::AtomicU32;
use std::sync::OnceLock;

use rayon::prelude::*;

use paracord_shared::fleet::Fleet;
use paracord_shared::geometry::Vec2;
use paracord_shared::safety::SafetyParams;

use super::BLOCK;

/// The slot of one block: `None` for a block that can hold neither a collision nor a
/// potential.
pub(super) type Slot = Option<OnceLock<Box<[AtomicU32]>>>;

/// One row of blocks of a pair's table (one chunk of robot `i`): the chunks `lo..hi` of
/// robot `j` have slots, from `start` in [`Pair::slots`]; every other block of the row is
/// far.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Row {
    pub(super) lo: u32,
    pub(super) hi: u32,
    pub(super) start: u32,
}

/// One pair's table.
pub(super) struct Pair {
    pub(super) i: usize,
    pub(super) j: usize,
    /// `margin + inflation_i + inflation_j`.
    pub(super) need: f64,
    /// Beyond this distance between the robots' positions a cell is free with no potential.
    pub(super) reach: f64,
    /// From this distance between the robots' positions on a cell cannot collide (the
    /// circumscribed circles, `need` apart).
    pub(super) touch: f64,
    /// Per chunk of robot `i`, its span of slots (empty when the pair meets nowhere).
    pub(super) rows: Box<[Row]>,
    pub(super) slots: Box<[Slot]>,
}

impl Pair {
    /// The slot of the block of chunks `(a, b)`, or `None` when it is far.
    #[inline]
    pub(super) fn slot(&self, a: usize, b: usize) -> Option<&OnceLock<Box<[AtomicU32]>>> {
        let row = self.rows.get(a)?;
        let b = b as u32;
        if b < row.lo || b >= row.hi {
            return None;
        }
        self.slots[(row.start + b - row.lo) as usize].as_ref()
    }

    /// The near blocks, as chunk indices `(a, b)`.
    pub(super) fn near(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.rows.iter().enumerate().flat_map(move |(a, row)| {
            (row.lo..row.hi)
                .filter(move |&b| self.slots[(row.start + b - row.lo) as usize].is_some())
                .map(move |b| (a, b as usize))
        })
    }
}

/// Whether chunks `a` and `b` (bounding circles) can hold a state within `reach`.
pub(super) fn near(a: &(Vec2, f64), b: &(Vec2, f64), reach: f64) -> bool {
    (a.0 - b.0).norm() - a.1 - b.1 <= reach
}

/// The rows and slot count of a pair whose robots' chunks are `ci` and `cj` (see
/// [`Row`]); no rows when no block is near.
pub(super) fn layout(ci: &[(Vec2, f64)], cj: &[(Vec2, f64)], reach: f64) -> (Vec<Row>, usize) {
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
pub(super) fn chunk_circles(positions: &[Vec2]) -> Vec<(Vec2, f64)> {
    positions.chunks(BLOCK).map(bounding_circle).collect()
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

/// The bytes of the rows and slots [`PairTables::new`](super::PairTables::new) lays out up
/// front for `fleet` with these parameters (the per-robot samples and the blocks filled
/// later come on top): what [`crate::resources::need`] adds to its estimate. Samples the
/// paths chunk by chunk, so it holds no more than the chunks' circles.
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

/// The collision need and the reach of robots `i` and `j` (see [`Pair`]).
pub(super) fn reach(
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
