//! The conflicts of passing orders: each pair's obstacle (the cells of its table in
//! [`crate::space::pairs`] that collide under the inflated test or pass a potential
//! threshold), as runs of cells row by row, cut into connected pieces, and the corners of
//! the staircase (or the box) that each side of a piece makes.

use crate::space::pairs::PairTables;

use super::Shape;

/// One connected piece of one pair's obstacle.
#[derive(Clone, Debug)]
pub struct Conflict {
    /// The robots, `i < j`.
    pub i: usize,
    /// The second robot.
    pub j: usize,
    /// Grid index ranges of the cells, inclusive: `i` from `a.0` to `a.1`, `j` from `b.0`
    /// to `b.1`.
    pub a: (usize, usize),
    /// `j`'s range.
    pub b: (usize, usize),
    /// Cells in the conflict.
    pub cells: usize,
    /// Per side (0: `i` first, 1: `j` first), the constraints `(waits, until)` as nodes of
    /// the graph, or `None` when that side is impossible (a robot's start or goal lies in
    /// the conflict).
    pub(super) sides: [Option<Vec<(u32, u32)>>; 2],
    /// The nodes where `i` and `j` reach the conflict (for the order of arrival).
    pub(super) entry: [u32; 2],
}

impl Conflict {
    /// Whether side `s` (0: `i` first, 1: `j` first) can be taken at all.
    pub fn possible(&self, s: usize) -> bool {
        self.sides[s].is_some()
    }
}

/// A run of obstacle cells in one row of a pair's table: robot `i` at `row`, `j` from `lo`
/// to `hi`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Run {
    /// `i`'s grid index.
    pub(crate) row: usize,
    /// `j`'s first.
    pub(crate) lo: usize,
    /// `j`'s last.
    pub(crate) hi: usize,
}

/// The obstacle runs of the pair `i < j`: cells that collide or whose potential passes
/// `threshold`, row by row.
pub(super) fn runs(t: &PairTables, i: usize, j: usize, threshold: f64) -> Vec<Run> {
    let mut blocks = t.obstacle_blocks(i, j, threshold);
    blocks.sort_by_key(|(a, b)| (a.start, b.start));
    let mut out = Vec::new();
    let mut k = 0;
    while k < blocks.len() {
        // The blocks of one row of blocks, left to right.
        let rows = blocks[k].0.clone();
        let end = k + blocks[k..]
            .iter()
            .take_while(|(a, _)| a.start == rows.start)
            .count();
        for a in rows {
            let mut open: Option<Run> = None;
            for (_, cols) in &blocks[k..end] {
                for b in cols.clone() {
                    let bad = t.in_obstacle(i, j, a, b, threshold);
                    match (&mut open, bad) {
                        (Some(r), true) if r.hi + 1 == b => r.hi = b,
                        (_, true) => {
                            if let Some(r) = open.take() {
                                out.push(r);
                            }
                            open = Some(Run {
                                row: a,
                                lo: b,
                                hi: b,
                            });
                        }
                        (_, false) => {
                            if let Some(r) = open.take() {
                                out.push(r);
                            }
                        }
                    }
                }
            }
            out.extend(open);
        }
        k = end;
    }
    out.sort_by_key(|r| (r.row, r.lo));
    out
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Groups runs (sorted by row, then `lo`) into pieces: runs of neighbouring rows join when
/// they touch, diagonally too with `diagonal`, and `join(row, b)` holds for some `b` they
/// share (the cells `(row, b)` and `(row + 1, b)` are joined; diagonal touches need no
/// such check).
pub(crate) fn pieces(
    runs: &[Run],
    diagonal: bool,
    join: &dyn Fn(usize, usize) -> bool,
) -> Vec<Vec<Run>> {
    let reach = usize::from(diagonal);
    let n = runs.len();
    let mut parent: Vec<usize> = (0..n).collect();
    // Runs of each row start at row_start[..]; compare each row with the next.
    let mut start = 0;
    let mut prev: Option<(usize, usize)> = None;
    while start < n {
        let row = runs[start].row;
        let end = start + runs[start..].iter().take_while(|r| r.row == row).count();
        if let Some((ps, pe)) = prev.filter(|&(ps, _)| runs[ps].row + 1 == row) {
            let (mut x, mut y) = (ps, start);
            while x < pe && y < end {
                let (p, q) = (runs[x], runs[y]);
                let touch = p.lo <= q.hi + reach && q.lo <= p.hi + reach;
                let joined = diagonal || (p.lo.max(q.lo)..=p.hi.min(q.hi)).any(|b| join(p.row, b));
                if touch && joined {
                    let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
                    parent[rx.max(ry)] = rx.min(ry);
                }
                if p.hi < q.hi {
                    x += 1;
                } else {
                    y += 1;
                }
            }
        }
        prev = Some((start, end));
        start = end;
    }
    let mut groups: Vec<Vec<Run>> = Vec::new();
    let mut label = vec![usize::MAX; n];
    for (k, run) in runs.iter().enumerate() {
        let r = find(&mut parent, k);
        if label[r] == usize::MAX {
            label[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[label[r]].push(*run);
    }
    groups
}

/// The constraint corners of one side of a piece, as grid indices `(waiter's row, other's
/// extent)`: with `i` first, `j` waits, and for each row `b` where `F(b)` (the largest `i`
/// index in rows up to `b`) grows, `(b, F(b))` (for a box, one corner: the first row and
/// the largest index).
pub(super) fn corners(piece: &[Run], i_first: bool, shape: Shape) -> Vec<(i64, i64)> {
    let (a0, a1) = (
        piece.iter().map(|r| r.row).min().unwrap_or(0),
        piece.iter().map(|r| r.row).max().unwrap_or(0),
    );
    let (b0, b1) = (
        piece.iter().map(|r| r.lo).min().unwrap_or(0),
        piece.iter().map(|r| r.hi).max().unwrap_or(0),
    );
    if shape == Shape::Box {
        return if i_first {
            vec![(b0 as i64, a1 as i64)]
        } else {
            vec![(a0 as i64, b1 as i64)]
        };
    }
    // (where the waiter's coordinate starts, the other's extent there)
    let mut steps: Vec<(usize, usize)> = if i_first {
        piece.iter().map(|r| (r.lo, r.row)).collect()
    } else {
        piece.iter().map(|r| (r.row, r.hi)).collect()
    };
    steps.sort();
    let mut out = Vec::new();
    let mut reach: Option<usize> = None;
    let mut k = 0;
    while k < steps.len() {
        let at = steps[k].0;
        let mut top = reach.unwrap_or(0);
        while k < steps.len() && steps[k].0 == at {
            top = top.max(steps[k].1);
            k += 1;
        }
        if reach.is_none_or(|r| top > r) {
            out.push((at as i64, top as i64));
            reach = Some(top);
        }
    }
    out
}

/// The pairs `(i, j)`, `i < j`, of robots that meet somewhere, by `i` then `j`.
pub(crate) fn meeting_pairs(t: &PairTables) -> Vec<(usize, usize)> {
    let m = t.robots();
    (0..m)
        .flat_map(|i| {
            t.meets(i)
                .iter()
                .filter(move |&&j| j > i)
                .map(move |&j| (i, j))
        })
        .collect()
}

/// Each of the `m` robots' grid points, from its start to its goal, m.
pub(crate) fn grids(t: &PairTables, m: usize) -> Vec<Vec<f64>> {
    (0..m)
        .map(|i| (0..=t.last(i)).map(|k| t.at(i, k)).collect())
        .collect()
}
