//! Passing orders: coordination as a choice of who goes first at each conflict, timed
//! exactly.
//!
//! Robots collide pairwise, so the obstacle of the coordination space is a union of
//! cylinders over the pairs' two-dimensional obstacles. Cut each pair's obstacle (the cells
//! of its table in [`crate::space::pairs`] that collide under the inflated test or pass a
//! potential threshold) into connected pieces: the *conflicts*. A collision-free plan passes
//! every conflict of robots `i` and `j` on one side: `i` first or `j` first.
//!
//! **Fixed orders are easy.** Let `T_r[k]` be the time robot `r` reaches grid point `k` of
//! its path (for `k = 0`: the time it leaves its start). With `i` first, `j` may not reach
//! grid point `b - 1` before `i` has reached grid point `F(b)`, for every row `b` of the
//! conflict, where `F(b)` is the largest index of `i` among the conflict's cells in rows up
//! to `b` (a staircase: only the rows where `F` grows give a constraint). Every constraint
//! is a lower bound of one robot's passing time by another's, and top speeds are lower
//! bounds of the time between a robot's own grid points, so the set of feasible passing
//! times is closed under the minimum: its least element, the longest path in a small graph,
//! is the earliest arrival of *every* robot at once. For fixed orders it is optimal for the
//! makespan and the sum of arrival times alike (Pareto-optimal), and exact up to the grid.
//! A cycle in the graph is a deadlock: those orders have no plan.
//!
//! **Why it is safe.** Map a position `x` to the grid point just past it, `c(x) = k + 1`
//! for `g_k <= x < g_(k+1)` (`c(0) = 0`, and `c(L) = last`): it is within `h` of `x`, so a
//! state whose pairs' points `(c(x_i), c(x_j))` are free cells keeps the margin (the
//! inflation of [`crate::space`] covers `h`). Every robot passes its grid points at their
//! times, monotonically. When `c(x_j) = b` is a row of a conflict that `i` passes first,
//! `j` has reached `b - 1`, so `i` has reached `F(b)` and `c(x_i) > F(b)`: the cell is not
//! in the conflict, nor in any other conflict of the pair by the same argument, so it is
//! free. (A wait until `F(b) = 0` waits until `i` has reached grid point 1; a side that
//! would need a robot beyond its goal, or `j` to wait before its start, is impossible.)
//!
//! **Choosing the orders** ([`search`]): exhaustively when there are few conflicts
//! ([`EXHAUSTIVE`]), else conflict by conflict in the order the robots reach them (the
//! better of the two sides, judged on the robots decided so far), then local search: flip
//! one conflict whose constraint binds (only those can gain), keep the flip when the
//! objective improves, and perturb the best orders at random (seeded) between rounds.
//!
//! The first-come-first-served baseline ([`Rule::Fcfs`] with [`Shape::Box`]) is what fleet
//! managers commonly do: each conflict zone is reserved, as a whole, by the robot that
//! reaches it first, and the other waits before the zone until it has left it.
//!
//! [`plan_orders`] (in `pipeline`) plans a scenario by passing orders, on several
//! obstacles, each result paced and ramped.

mod pipeline;

pub use pipeline::{plan_orders, Deadlocked, RAMP_ROBOTS, SAFETY_LADDER};

use std::time::Instant;

use crate::methods::prm::roadmap::Sampler;
use crate::resources::budget::Budget;
use crate::space::pairs::PairTables;
use crate::space::Space;
use crate::timing::schedule::Plan;

/// At most this many conflicts with two possible sides are searched exhaustively.
pub const EXHAUSTIVE: usize = 14;

/// The planner's cap on the work of the local search ([`Settings::work`]): 10 to 30 s
/// here, which 16 robots do not reach (dense-warehouse-16 takes a tenth of it).
pub const WORK: u64 = 1_000_000_000;

/// What the order search minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Objective {
    /// The time until the last robot arrives.
    #[default]
    Makespan,
    /// The sum of the robots' arrival times.
    Total,
}

impl Objective {
    /// The objective's name, as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Makespan => "makespan",
            Objective::Total => "total",
        }
    }

    /// The value to minimise of `arrivals`, and the other objective's (to break ties).
    fn key(self, arrivals: &[f64]) -> (f64, f64) {
        let makespan = arrivals.iter().copied().fold(0.0, f64::max);
        let total: f64 = arrivals.iter().sum();
        match self {
            Objective::Makespan => (makespan, total),
            Objective::Total => (total, makespan),
        }
    }
}

/// Whether `a` is better than `b` by more than rounding.
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    const TOL: f64 = 1e-9;
    a.0 < b.0 - TOL || (a.0 <= b.0 + TOL && a.1 < b.1 - TOL)
}

/// The shape of the constraint a side of a conflict makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// The staircase: the robot that goes second follows the first through the conflict as
    /// closely as the cells allow (exact up to the grid).
    Staircase,
    /// The zone: the robot that goes second waits before the conflict's bounding box until
    /// the first has left it (a crossing reserved as a whole).
    Box,
    /// The staircase without the grid's padding: `j` may not reach `b` before `i` reaches
    /// `F(b)`. Necessary for any plan that passes cells that truly collide in this order,
    /// not sufficient: the relaxation of [`crate::check::bound`].
    Relaxed,
}

/// How the conflict-by-conflict pass picks a side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// The robot that reaches the conflict first goes first.
    Fcfs,
    /// The side that gives the better objective with the sides decided so far.
    Greedy,
}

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
    sides: [Option<Vec<(u32, u32)>>; 2],
    /// The nodes where `i` and `j` reach the conflict (for the order of arrival).
    entry: [u32; 2],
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
fn runs(t: &PairTables, i: usize, j: usize, threshold: f64) -> Vec<Run> {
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
fn corners(piece: &[Run], i_first: bool, shape: Shape) -> Vec<(i64, i64)> {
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

/// A conflict as found: its robots `i < j`, its runs, and the corners of its two sides.
type Piece = (usize, usize, Vec<Run>, [Vec<(i64, i64)>; 2]);

/// The order problem of a space: its conflicts and the graph of passing times.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The conflicts, pair by pair.
    pub conflicts: Vec<Conflict>,
    /// Per robot, the grid indices that are nodes, ascending (the start and the goal
    /// always).
    events: Vec<Vec<usize>>,
    /// Node id of each robot's first event.
    offset: Vec<usize>,
    /// Per node, the time from it to the robot's next node at top speed (0 at a goal).
    chain: Vec<f64>,
    /// Per node, whether it is its robot's goal.
    goal: Vec<bool>,
    /// Per node, its robot and grid index.
    owner: Vec<(u32, u32)>,
    /// Per robot, the positions of its nodes on its path, m.
    positions: Vec<Vec<f64>>,
    /// Constraints of both sides of every conflict.
    constraints: usize,
    speeds: Vec<f64>,
}

/// Passing times: one per node of a [`Problem`].
#[derive(Clone, Debug, PartialEq)]
pub struct Times {
    /// Time each node is passed, s.
    pub at: Vec<f64>,
    /// Each robot's arrival at its goal, s.
    pub arrivals: Vec<f64>,
}

impl Problem {
    /// The conflicts of `space` (which must have tables) with the obstacle of cells that
    /// collide under the inflated test or whose potential passes `threshold` (`u_max` for
    /// the planner's own obstacle, lower to keep further away), each side shaped as `shape`.
    pub fn new(space: &Space, threshold: f64, shape: Shape) -> Problem {
        use rayon::prelude::*;
        let t = space
            .tables
            .as_ref()
            .expect("the order problem needs the pairwise tables");
        let m = space.dim();
        let pairs = meeting_pairs(t);
        // Per pair, its pieces, in pair order.
        let found: Vec<Vec<(usize, usize, Vec<Run>)>> = pairs
            .par_iter()
            .map(|&(i, j)| {
                pieces(&runs(t, i, j, threshold), true, &|_, _| true)
                    .into_iter()
                    .map(|p| (i, j, p))
                    .collect()
            })
            .collect();
        let grids = grids(t, m);
        Problem::build(
            &grids,
            &space.max_speeds,
            found.into_iter().flatten().collect(),
            shape,
        )
    }

    /// The problem of robots on the grid points `grids` (each from 0 to its length) at top
    /// speeds `speeds`, with the pieces `(i, j, runs)` of their pairs' obstacles.
    pub(crate) fn build(
        grids: &[Vec<f64>],
        speeds: &[f64],
        found: Vec<(usize, usize, Vec<Run>)>,
        shape: Shape,
    ) -> Problem {
        let m = grids.len();
        let found: Vec<Piece> = found
            .into_iter()
            .map(|(i, j, p)| {
                let c = [corners(&p, true, shape), corners(&p, false, shape)];
                (i, j, p, c)
            })
            .collect();
        let last: Vec<usize> = grids.iter().map(|g| g.len() - 1).collect();
        // The nodes: every in-range index a corner names, plus starts, goals and entries.
        let mut events: Vec<Vec<usize>> = (0..m).map(|i| vec![0, last[i]]).collect();
        // Corner (b, F) of a plan: the waiter may not reach b - 1 before the other reaches
        // F; a wait at index -1 (a start in the conflict) or until the other's goal (a goal
        // in it) is impossible, and a wait until index 0 waits until the other has reached
        // grid point 1. Of the relaxation: the waiter may not reach b before the other
        // reaches F; impossible only for a start in the conflict (the waiter is at b = 0
        // from the start).
        let relaxed = shape == Shape::Relaxed;
        let ok = |waiter: usize, w: i64, other: usize, o: i64| {
            if relaxed {
                w >= 1 && (w as usize) <= last[waiter] && o >= 0 && (o as usize) <= last[other]
            } else {
                w >= 1 && (w as usize) <= last[waiter] + 1 && o >= 0 && (o as usize) < last[other]
            }
        };
        let wait = |w: i64| if relaxed { w as usize } else { w as usize - 1 };
        let until = |o: i64| {
            if relaxed {
                o as usize
            } else {
                (o as usize).max(1)
            }
        };
        for (i, j, p, c) in &found {
            let (a0, b0) = (
                p.iter().map(|r| r.row).min().unwrap_or(0),
                p.iter().map(|r| r.lo).min().unwrap_or(0),
            );
            events[*i].push(a0.saturating_sub(1));
            events[*j].push(b0.saturating_sub(1));
            for (s, side) in c.iter().enumerate() {
                let (waiter, other) = if s == 0 { (*j, *i) } else { (*i, *j) };
                if side.iter().all(|&(w, o)| ok(waiter, w, other, o)) {
                    for &(w, o) in side {
                        events[waiter].push(wait(w));
                        events[other].push(until(o));
                    }
                }
            }
        }
        let mut offset = Vec::with_capacity(m);
        let (mut chain, mut goal, mut owner, mut positions) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, ev) in events.iter_mut().enumerate() {
            ev.sort_unstable();
            ev.dedup();
            offset.push(chain.len());
            let pos: Vec<f64> = ev.iter().map(|&k| grids[i][k]).collect();
            for k in 0..ev.len() {
                let next = pos.get(k + 1).map_or(0.0, |p| (p - pos[k]) / speeds[i]);
                chain.push(next);
                goal.push(k + 1 == ev.len());
                owner.push((i as u32, ev[k] as u32));
            }
            positions.push(pos);
        }
        let node = |robot: usize, k: usize| -> u32 {
            (offset[robot] + events[robot].binary_search(&k).expect("an event")) as u32
        };
        let conflicts: Vec<Conflict> = found
            .into_iter()
            .map(|(i, j, p, c)| {
                let a = (
                    p.iter().map(|r| r.row).min().unwrap_or(0),
                    p.iter().map(|r| r.row).max().unwrap_or(0),
                );
                let b = (
                    p.iter().map(|r| r.lo).min().unwrap_or(0),
                    p.iter().map(|r| r.hi).max().unwrap_or(0),
                );
                let mut sides: [Option<Vec<(u32, u32)>>; 2] = [None, None];
                for (s, side) in c.iter().enumerate() {
                    let (waiter, other) = if s == 0 { (j, i) } else { (i, j) };
                    if side.iter().all(|&(w, o)| ok(waiter, w, other, o)) {
                        // (In the relaxation a wait until the other's start is no wait.)
                        sides[s] = Some(
                            side.iter()
                                .filter(|&&(_, o)| !relaxed || o > 0)
                                .map(|&(w, o)| (node(waiter, wait(w)), node(other, until(o))))
                                .collect(),
                        );
                    }
                }
                Conflict {
                    i,
                    j,
                    a,
                    b,
                    cells: p.iter().map(|r| r.hi - r.lo + 1).sum(),
                    sides,
                    entry: [
                        node(i, a.0.saturating_sub(1)),
                        node(j, b.0.saturating_sub(1)),
                    ],
                }
            })
            .collect();
        let constraints = conflicts
            .iter()
            .map(|c: &Conflict| c.sides.iter().flatten().map(Vec::len).sum::<usize>())
            .sum();
        Problem {
            conflicts,
            events,
            offset,
            chain,
            goal,
            owner,
            positions,
            constraints,
            speeds: speeds.to_vec(),
        }
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.offset.len()
    }

    /// Number of nodes of the graph.
    pub fn nodes(&self) -> usize {
        self.chain.len()
    }

    /// The least passing times with side `sides[c]` of each conflict (`None`: ignored), or
    /// `None` on a deadlock (a cycle of waits).
    pub fn times(&self, sides: &[Option<u8>], scratch: &mut Scratch) -> Option<Times> {
        let n = self.nodes();
        let Scratch {
            indeg,
            start,
            edges,
            queue,
            at,
        } = scratch;
        indeg.clear();
        indeg.resize(n, 0);
        start.clear();
        start.resize(n + 1, 0);
        at.clear();
        at.resize(n, 0.0);
        // Active waits, by the node waited for (counting sort). An impossible side has no
        // plan at all: it is never read as no wait.
        for (c, side) in self.conflicts.iter().zip(sides) {
            if let Some(s) = side {
                for &(w, o) in c.sides[*s as usize].as_deref()? {
                    start[o as usize + 1] += 1;
                    indeg[w as usize] += 1;
                }
            }
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        edges.clear();
        edges.resize(start[n] as usize, 0);
        let mut fill: Vec<u32> = start[..n].to_vec();
        for (c, side) in self.conflicts.iter().zip(sides) {
            if let Some(s) = side {
                for &(w, o) in c.sides[*s as usize].as_deref()? {
                    edges[fill[o as usize] as usize] = w;
                    fill[o as usize] += 1;
                }
            }
        }
        queue.clear();
        for r in 0..self.robots() {
            if indeg[self.offset[r]] == 0 {
                queue.push(self.offset[r] as u32);
            }
        }
        for k in 0..n {
            if !self.goal[k] {
                indeg[k + 1] += 1;
            }
        }
        // Kahn's order; a node's time is final when it leaves the queue.
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head] as usize;
            head += 1;
            let tv = at[v];
            if !self.goal[v] {
                let next = v + 1;
                at[next] = at[next].max(tv + self.chain[v]);
                indeg[next] -= 1;
                if indeg[next] == 0 {
                    queue.push(next as u32);
                }
            }
            for &w in &edges[start[v] as usize..start[v + 1] as usize] {
                let w = w as usize;
                at[w] = at[w].max(tv);
                indeg[w] -= 1;
                if indeg[w] == 0 {
                    queue.push(w as u32);
                }
            }
        }
        if queue.len() < n {
            return None;
        }
        let arrivals = (0..self.robots())
            .map(|r| at[self.offset[r] + self.events[r].len() - 1])
            .collect();
        Some(Times {
            at: at.clone(),
            arrivals,
        })
    }

    /// Whether side `s` of conflict `c` holds at `times` (its waits are kept), and whether
    /// one of them binds (holds with equality).
    fn holds(&self, c: usize, s: usize, times: &Times) -> (bool, bool) {
        let Some(side) = &self.conflicts[c].sides[s] else {
            return (false, false);
        };
        let mut binds = false;
        for &(w, o) in side {
            let (tw, to) = (times.at[w as usize], times.at[o as usize]);
            if tw < to - 1e-9 {
                return (false, false);
            }
            binds |= tw <= to + 1e-9;
        }
        (true, binds)
    }

    /// The coordination path of `times`: every robot passes each of its nodes at its time,
    /// waiting at a node and then driving at top speed to the next when it would otherwise
    /// drive slower than `crawl` times its top speed (0: never wait, 1: always wait), else
    /// at the constant speed that arrives on time; a knot wherever some robot changes
    /// speed. Consecutive equal states are merged.
    pub fn path(&self, times: &Times, crawl: f64) -> Vec<Vec<f64>> {
        let m = self.robots();
        // Per robot, its (time, position) breakpoints.
        let mut tracks: Vec<Vec<(f64, f64)>> = Vec::with_capacity(m);
        for r in 0..m {
            let pos = &self.positions[r];
            let base = self.offset[r];
            let mut track = vec![(0.0, 0.0)];
            for (k, &s1) in pos.iter().enumerate() {
                let t1 = times.at[base + k];
                let &(t0, s0) = track.last().expect("a first breakpoint");
                let drive = (s1 - s0) / self.speeds[r];
                // Wait, then drive, rather than crawl.
                if crawl > 0.0 && (t1 - t0) * crawl > drive + 1e-9 {
                    track.push((t1 - drive, s0));
                }
                if t1 > track.last().map_or(0.0, |b| b.0) + 1e-12 || s1 > s0 {
                    track.push((t1, s1));
                }
            }
            // Drop breakpoints where the speed does not change.
            let mut kept: Vec<(f64, f64)> = vec![track[0]];
            for k in 1..track.len() {
                let (t, s) = track[k];
                if let (Some(&(t0, s0)), Some(&(t2, s2))) = (kept.last(), track.get(k + 1)) {
                    let (v1, v2) = (
                        (s - s0) / (t - t0).max(1e-12),
                        (s2 - s) / (t2 - t).max(1e-12),
                    );
                    if (v1 - v2).abs() <= 1e-9 * (1.0 + v1.abs()) {
                        continue;
                    }
                }
                kept.push((t, s));
            }
            tracks.push(kept);
        }
        let mut knots: Vec<f64> = tracks.iter().flatten().map(|&(t, _)| t).collect();
        knots.sort_by(f64::total_cmp);
        knots.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let at = |track: &[(f64, f64)], t: f64| -> f64 {
            let k = track.partition_point(|&(tk, _)| tk <= t);
            if k == 0 {
                return track[0].1;
            }
            if k == track.len() {
                return track[k - 1].1;
            }
            let ((t0, s0), (t1, s1)) = (track[k - 1], track[k]);
            s0 + (s1 - s0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        };
        let mut path: Vec<Vec<f64>> = knots
            .iter()
            .map(|&t| (0..m).map(|r| at(&tracks[r], t)).collect())
            .collect();
        // Exactly the start and the goal at the ends.
        if let Some(first) = path.first_mut() {
            first.iter_mut().for_each(|x| *x = 0.0);
        }
        if let Some(last) = path.last_mut() {
            for (r, x) in last.iter_mut().enumerate() {
                *x = *self.positions[r].last().expect("a goal");
            }
        }
        path.dedup();
        if path.len() == 1 {
            path.push(path[0].clone());
        }
        path
    }

    /// The waits of `found`'s orders and what else [`crate::timing::pace`] needs to time
    /// each robot within its own limits, or `None` if a side is impossible.
    pub fn waits(&self, found: &Found) -> Option<crate::timing::pace::Waits> {
        let mut waits = Vec::with_capacity(self.constraints);
        for (c, &s) in self.conflicts.iter().zip(&found.sides) {
            waits.extend_from_slice(c.sides[s as usize].as_deref()?);
        }
        Some(crate::timing::pace::Waits {
            positions: self.positions.clone(),
            waits,
            speeds: self.speeds.clone(),
            least: found.times.at.clone(),
        })
    }

    /// The robot and grid index of node `n`.
    pub fn node(&self, n: usize) -> (usize, usize) {
        let (r, k) = self.owner[n];
        (r as usize, k as usize)
    }
}

/// Buffers reused between evaluations.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    indeg: Vec<u32>,
    start: Vec<u32>,
    edges: Vec<u32>,
    queue: Vec<u32>,
    at: Vec<f64>,
}

/// Orders found and their times.
#[derive(Clone, Debug)]
pub struct Found {
    /// The side of each conflict (0: its `i` first, 1: its `j` first).
    pub sides: Vec<u8>,
    /// Their least passing times.
    pub times: Times,
    /// Orders evaluated.
    pub evaluated: usize,
    /// How the orders were found.
    pub how: &'static str,
}

/// Settings of [`search`].
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// What to minimise.
    pub objective: Objective,
    /// The first pass's rule.
    pub rule: Rule,
    /// Local search and perturbation after the first pass (off: the first pass alone, as
    /// the first-come-first-served baseline).
    pub improve: bool,
    /// Rounds of perturbation after the first local optimum.
    pub rounds: usize,
    /// Seed of the perturbation.
    pub seed: u64,
    /// At most this many conflicts with two possible sides are searched exhaustively.
    pub exhaustive: usize,
    /// Local search and perturbation stop once the evaluations of orders have visited
    /// this many nodes and constraints in all (a count, not a time, so that the plan is
    /// the same on every machine; about 10 ns each here).
    pub work: u64,
}

impl Settings {
    /// The planner's settings: greedy first pass, local search, `rounds` perturbations.
    pub fn planner(objective: Objective, seed: u64) -> Settings {
        Settings {
            objective,
            rule: Rule::Greedy,
            improve: true,
            rounds: 200,
            seed,
            exhaustive: EXHAUSTIVE,
            work: WORK,
        }
    }

    /// First come, first served, no improvement.
    pub fn fcfs() -> Settings {
        Settings {
            objective: Objective::Makespan,
            rule: Rule::Fcfs,
            improve: false,
            rounds: 0,
            seed: 0,
            exhaustive: 0,
            work: 0,
        }
    }
}

/// Why no orders were found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Deadlock {
    /// The robots of the conflicts that could not be ordered.
    pub robots: Vec<usize>,
}

/// Evaluates orders, counting.
struct Eval<'a> {
    problem: &'a Problem,
    scratch: Scratch,
    count: usize,
    /// Nodes and constraints visited by the evaluations so far.
    work: u64,
    /// The improvement stops once `work` reaches this.
    cap: u64,
}

impl Eval<'_> {
    /// Whether the improvement must stop: the budget is spent or the cap reached.
    fn spent(&self, budget: &Budget) -> bool {
        self.work >= self.cap || budget.over()
    }

    fn times(&mut self, sides: &[Option<u8>]) -> Option<Times> {
        self.count += 1;
        self.work += (self.problem.nodes() + self.problem.constraints) as u64;
        self.problem.times(sides, &mut self.scratch)
    }
}

/// The first pass: decide conflicts one at a time, the one whose robots arrive first
/// first, by `rule`. Conflicts that the times keep anyway stay undecided until the end.
fn first_pass(
    ev: &mut Eval<'_>,
    rule: Rule,
    objective: Objective,
) -> Result<(Vec<u8>, Times), Deadlock> {
    let p = ev.problem;
    let n = p.conflicts.len();
    let mut sides: Vec<Option<u8>> = vec![None; n];
    // Conflicts with one possible side are decided from the start.
    for (c, conf) in p.conflicts.iter().enumerate() {
        match (conf.possible(0), conf.possible(1)) {
            (true, false) => sides[c] = Some(0),
            (false, true) => sides[c] = Some(1),
            (false, false) => {
                return Err(Deadlock {
                    robots: vec![conf.i, conf.j],
                })
            }
            _ => {}
        }
    }
    let mut times = ev.times(&sides).ok_or_else(|| Deadlock {
        robots: forced_robots(p, &sides),
    })?;
    loop {
        // The undecided conflict that the times break and that the robots reach first.
        let mut pick: Option<(f64, usize)> = None;
        for c in (0..n).filter(|&c| sides[c].is_none()) {
            if p.holds(c, 0, &times).0 || p.holds(c, 1, &times).0 {
                continue;
            }
            let conf = &p.conflicts[c];
            let reach = times.at[conf.entry[0] as usize].min(times.at[conf.entry[1] as usize]);
            if pick.is_none_or(|(t, _)| reach < t) {
                pick = Some((reach, c));
            }
        }
        let Some((_, c)) = pick else { break };
        let conf = &p.conflicts[c];
        let first: u8 = match rule {
            Rule::Fcfs => {
                u8::from(times.at[conf.entry[1] as usize] < times.at[conf.entry[0] as usize])
            }
            Rule::Greedy => 0,
        };
        let mut best: Option<(Times, u8)> = None;
        for s in [first, 1 - first] {
            sides[c] = Some(s);
            if let Some(t) = ev.times(&sides) {
                let keep = match &best {
                    None => true,
                    Some((b, _)) => {
                        rule == Rule::Greedy
                            && better(objective.key(&t.arrivals), objective.key(&b.arrivals))
                    }
                };
                if keep {
                    best = Some((t, s));
                }
                if rule == Rule::Fcfs {
                    break;
                }
            }
        }
        let Some((t, s)) = best else {
            return Err(Deadlock {
                robots: vec![conf.i, conf.j],
            });
        };
        sides[c] = Some(s);
        times = t;
    }
    // The rest are kept by the times as they are: take the side they keep.
    let sides = sides
        .iter()
        .enumerate()
        .map(|(c, s)| s.unwrap_or_else(|| u8::from(!p.holds(c, 0, &times).0)))
        .collect();
    Ok((sides, times))
}

fn forced_robots(p: &Problem, sides: &[Option<u8>]) -> Vec<usize> {
    let mut r: Vec<usize> = p
        .conflicts
        .iter()
        .zip(sides)
        .filter(|(_, s)| s.is_some())
        .flat_map(|(c, _)| [c.i, c.j])
        .collect();
    r.sort_unstable();
    r.dedup();
    r
}

/// Local search from `sides`: flip single binding conflicts while the objective improves.
fn descend(
    ev: &mut Eval<'_>,
    objective: Objective,
    sides: &mut [Option<u8>],
    times: &mut Times,
    budget: &Budget,
) {
    let p = ev.problem;
    loop {
        let mut improved = false;
        for c in 0..p.conflicts.len() {
            if ev.spent(budget) {
                return;
            }
            let Some(s) = sides[c] else { continue };
            let s = s as usize;
            if !p.conflicts[c].possible(1 - s) || !p.holds(c, s, times).1 {
                continue;
            }
            sides[c] = Some(1 - s as u8);
            match ev.times(sides) {
                Some(t) if better(objective.key(&t.arrivals), objective.key(&times.arrivals)) => {
                    *times = t;
                    improved = true;
                }
                _ => sides[c] = Some(s as u8),
            }
        }
        if !improved {
            return;
        }
    }
}

/// All combinations of the conflicts with two possible sides.
fn exhaustive(
    ev: &mut Eval<'_>,
    objective: Objective,
    budget: &Budget,
) -> Option<(Vec<u8>, Times)> {
    let p = ev.problem;
    let free: Vec<usize> = (0..p.conflicts.len())
        .filter(|&c| p.conflicts[c].possible(0) && p.conflicts[c].possible(1))
        .collect();
    let mut sides: Vec<Option<u8>> = p
        .conflicts
        .iter()
        .map(|c| Some(u8::from(!c.possible(0))))
        .collect();
    let mut best: Option<(Vec<u8>, Times)> = None;
    for bits in 0u64..(1u64 << free.len().min(32)) {
        // Under a time limit, the best combination so far.
        if budget.over() && best.is_some() {
            break;
        }
        for (k, &c) in free.iter().enumerate() {
            sides[c] = Some(((bits >> k) & 1) as u8);
        }
        if let Some(t) = ev.times(&sides) {
            if best
                .as_ref()
                .is_none_or(|(_, b)| better(objective.key(&t.arrivals), objective.key(&b.arrivals)))
            {
                best = Some((sides.iter().map(|s| s.unwrap_or(0)).collect(), t));
            }
        }
    }
    best
}

/// Chooses the orders of `problem` by `settings` (see the module docs), within `budget`
/// (checked between evaluations; more time never gives worse orders).
pub fn search(problem: &Problem, settings: &Settings, budget: &Budget) -> Result<Found, Deadlock> {
    let mut ev = Eval {
        problem,
        scratch: Scratch::default(),
        count: 0,
        work: 0,
        cap: settings.work,
    };
    let objective = settings.objective;
    // A conflict that neither robot can pass first (each one's start or goal in it): no
    // plan at all, whatever the other orders.
    if let Some(c) = problem
        .conflicts
        .iter()
        .find(|c| !c.possible(0) && !c.possible(1))
    {
        return Err(Deadlock {
            robots: vec![c.i, c.j],
        });
    }
    let free = problem
        .conflicts
        .iter()
        .filter(|c| c.possible(0) && c.possible(1))
        .count();
    if settings.improve && free <= settings.exhaustive {
        return exhaustive(&mut ev, objective, budget)
            .map(|(sides, times)| Found {
                sides,
                times,
                evaluated: ev.count,
                how: "every combination of orders",
            })
            .ok_or(Deadlock {
                robots: forced_robots(problem, &vec![Some(0); problem.conflicts.len()]),
            });
    }
    let (mut sides, mut times) = first_pass(&mut ev, settings.rule, objective)?;
    if settings.improve {
        // Local search from the first-come-first-served orders too: the better start wins,
        // so the plan is never worse than those orders.
        if let Ok((s, t)) = first_pass(&mut ev, Rule::Fcfs, objective) {
            let mut s: Vec<Option<u8>> = s.into_iter().map(Some).collect();
            let mut t = t;
            descend(&mut ev, objective, &mut s, &mut t, budget);
            let mut g: Vec<Option<u8>> = sides.iter().copied().map(Some).collect();
            descend(&mut ev, objective, &mut g, &mut times, budget);
            sides = g.iter().map(|x| x.unwrap_or(0)).collect();
            if better(objective.key(&t.arrivals), objective.key(&times.arrivals)) {
                sides = s.iter().map(|x| x.unwrap_or(0)).collect();
                times = t;
            }
        }
    }
    if !settings.improve {
        return Ok(Found {
            sides,
            times,
            evaluated: ev.count,
            how: match settings.rule {
                Rule::Fcfs => "first come, first served",
                Rule::Greedy => "greedy, in the order the robots arrive",
            },
        });
    }
    let mut cur: Vec<Option<u8>> = sides.into_iter().map(Some).collect();
    let mut cur_t = times;
    descend(&mut ev, objective, &mut cur, &mut cur_t, budget);
    let (mut best, mut best_t) = (cur.clone(), cur_t.clone());
    let mut rng = Sampler::new(settings.seed ^ 0x6f72_6465_7273);
    for _ in 0..settings.rounds {
        if ev.spent(budget) {
            break;
        }
        // Perturb the best orders: flip two or three binding conflicts at random.
        let binding: Vec<usize> = (0..problem.conflicts.len())
            .filter(|&c| {
                let s = best[c].unwrap_or(0) as usize;
                problem.conflicts[c].possible(1 - s) && problem.holds(c, s, &best_t).1
            })
            .collect();
        if binding.is_empty() {
            break;
        }
        cur.clone_from(&best);
        let flips = 2 + rng.below(2);
        for _ in 0..flips {
            let c = binding[rng.below(binding.len())];
            cur[c] = cur[c].map(|s| 1 - s);
        }
        let Some(t) = ev.times(&cur) else { continue };
        cur_t = t;
        descend(&mut ev, objective, &mut cur, &mut cur_t, budget);
        if better(
            objective.key(&cur_t.arrivals),
            objective.key(&best_t.arrivals),
        ) {
            best.clone_from(&cur);
            best_t = cur_t.clone();
        }
    }
    Ok(Found {
        sides: best.iter().map(|s| s.unwrap_or(0)).collect(),
        times: best_t,
        evaluated: ev.count,
        how: "greedy, then local search over the binding orders",
    })
}

/// Everything [`plan`] found, for reporting.
#[derive(Clone, Debug)]
pub struct Report {
    /// Conflicts of the problem.
    pub conflicts: usize,
    /// Nodes of its graph.
    pub nodes: usize,
    /// Orders evaluated.
    pub evaluated: usize,
    /// How the orders were found.
    pub how: &'static str,
    /// Time to build the problem (reading the tables), s.
    pub build_time: f64,
    /// Time to search, s.
    pub search_time: f64,
    /// Arrival of each robot in the least times, s.
    pub arrivals: Vec<f64>,
}

/// The shapes of the paths [`plan`] returns: the `crawl` of [`Problem::path`].
pub const CRAWL: [f64; 3] = [0.5, 0.0, 1.0];

/// Plans `space` (with tables) by passing orders: one timed coordination path per shape of
/// [`CRAWL`] (the same passing times; within acceleration limits they ramp differently),
/// a report, and the orders' waits (for [`crate::timing::pace`]); or the robots of a
/// deadlock.
pub fn plan(
    space: &Space,
    threshold: f64,
    shape: Shape,
    settings: &Settings,
    budget: &Budget,
) -> Result<(Vec<Plan>, Report, Option<crate::timing::pace::Waits>), Deadlock> {
    let t0 = Instant::now();
    let problem = Problem::new(space, threshold, shape);
    let build_time = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let found = search(&problem, settings, budget)?;
    let search_time = t1.elapsed().as_secs_f64();
    let waits = problem.waits(&found);
    let plans = CRAWL
        .iter()
        .map(|&crawl| {
            let path = problem.path(&found.times, crawl);
            let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
            Plan::timed(space, &states)
        })
        .collect();
    Ok((
        plans,
        Report {
            conflicts: problem.conflicts.len(),
            nodes: problem.nodes(),
            evaluated: found.evaluated,
            how: found.how,
            build_time,
            search_time,
            arrivals: found.times.arrivals,
        },
        waits,
    ))
}

/// Each robot's arrival in `plan`: the first knot time at which it is at its goal, s.
pub fn arrivals(space: &Space, plan: &Plan) -> Vec<f64> {
    (0..space.dim())
        .map(|i| {
            (0..plan.len())
                .find(|&k| plan.knot(k)[i] >= space.lengths[i] - 1e-9)
                .map_or(plan.makespan(), |k| plan.times[k])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use paracord_shared::footprint::CIRCLE_SIDES;

    use super::*;
    use crate::check::verify::verify;
    use crate::methods::prm::roadmap::Sampler;
    use crate::space::fixtures::{self, RADIUS, STEP};

    /// The collision cells alone (no forbidden region).
    const COLLISIONS: f64 = f64::INFINITY;

    fn unlimited() -> Budget {
        Budget::unlimited()
    }

    #[test]
    fn two_robots_crossing_at_right_angles_take_the_known_delay() {
        // Both at 1 m/s through the middle of their 10 m paths: the obstacle is a disc of
        // radius R about (5, 5) (R between the discs' and their 16-gons' corner circles',
        // plus the inflated need), and the best plan delays one robot by R * sqrt(2), its
        // line s_b = s_a - delay touching the disc.
        let space = fixtures::crossing([1.0, 1.0]).with_tables();
        let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
        assert_eq!(problem.conflicts.len(), 1);
        let settings = Settings::planner(Objective::Makespan, 1);
        let (plans, report, _) = plan(
            &space,
            COLLISIONS,
            Shape::Staircase,
            &settings,
            &unlimited(),
        )
        .unwrap();
        let need = STEP;
        let corner = RADIUS / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
        let low = 10.0 + (2.0 * RADIUS + need) * 2f64.sqrt();
        let high = 10.0 + (2.0 * corner + need) * 2f64.sqrt();
        let h = STEP / 2.0;
        for plan in &plans {
            let makespan = plan.makespan();
            assert!(
                makespan >= low - 1e-9 && makespan <= high + 2.0 * h,
                "{makespan} not in [{low}, {high} + grid]"
            );
            verify(&space, plan).unwrap();
        }
        // One robot drives through at once: its arrival is its drive alone.
        let first = report
            .arrivals
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert!((first - 10.0).abs() < 1e-9, "{:?}", report.arrivals);
    }

    /// `m` robots on straight 8 to 12 m paths through a 6 m square, starts and goals
    /// outside it, random top speeds.
    fn random_lines(m: usize, seed: u64) -> Space {
        let mut rng = Sampler::new(seed);
        let ends: Vec<([f64; 2], [f64; 2])> = (0..m)
            .map(|k| {
                let angle = std::f64::consts::PI * (k as f64 + rng.unit()) / m as f64;
                let (c, s) = (angle.cos(), angle.sin());
                let off = 2.0 * rng.unit() - 1.0;
                let (a, b) = (4.0 + 2.0 * rng.unit(), 4.0 + 2.0 * rng.unit());
                let flip = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                (
                    [-flip * a * c - off * s, -flip * a * s + off * c],
                    [flip * b * c - off * s, flip * b * s + off * c],
                )
            })
            .collect();
        let speeds: Vec<f64> = (0..m).map(|_| 0.5 + rng.unit()).collect();
        fixtures::lines(&ends, &speeds).with_tables()
    }

    /// The least times: every active wait holds, and every node's time is forced (0 at a
    /// start, else the robot's previous node at top speed or an active wait).
    fn least(problem: &Problem, sides: &[u8], times: &Times) {
        for (c, &s) in sides.iter().enumerate() {
            assert!(
                problem.holds(c, s as usize, times).0,
                "conflict {c} side {s}"
            );
        }
        let mut forced = vec![false; problem.nodes()];
        for r in 0..problem.robots() {
            let base = problem.offset[r];
            forced[base] |= times.at[base] == 0.0;
            let nodes = base + 1..base + problem.events[r].len();
            for (k, f) in nodes.clone().zip(&mut forced[nodes]) {
                let t = times.at[k - 1] + problem.chain[k - 1];
                assert!(times.at[k] >= t - 1e-9);
                *f |= times.at[k] <= t + 1e-9;
            }
        }
        for (c, &s) in sides.iter().enumerate() {
            for &(w, o) in problem.conflicts[c].sides[s as usize].as_ref().unwrap() {
                forced[w as usize] |= times.at[w as usize] <= times.at[o as usize] + 1e-9;
            }
        }
        assert!(forced.iter().all(|&f| f), "a node later than it must be");
    }

    #[test]
    fn fixed_orders_give_the_least_times_and_plans_that_verify() {
        let (mut checked, mut conflicts) = (0, 0);
        for seed in 1..=12 {
            let m = 2 + (seed as usize % 3);
            let space = random_lines(m, seed);
            // The collision cells alone, so that the check of the margin is tight.
            let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
            let n = problem.conflicts.len();
            let mut rng = Sampler::new(seed + 100);
            let mut scratch = Scratch::default();
            for _ in 0..8 {
                let sides: Vec<u8> = problem
                    .conflicts
                    .iter()
                    .map(|c| match (c.possible(0), c.possible(1)) {
                        (true, true) => rng.below(2) as u8,
                        (a, _) => u8::from(!a),
                    })
                    .collect();
                let Some(times) = problem.times(
                    &sides.iter().map(|&s| Some(s)).collect::<Vec<_>>(),
                    &mut scratch,
                ) else {
                    continue;
                };
                least(&problem, &sides, &times);
                for r in 0..m {
                    let alone = space.lengths[r] / space.max_speeds[r];
                    assert!(times.arrivals[r] >= alone - 1e-9);
                }
                for crawl in CRAWL {
                    let path = problem.path(&times, crawl);
                    let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
                    let plan = Plan::timed(&space, &states);
                    verify(&space, &plan).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
                    // Re-timing never makes a robot later than its least time.
                    let arrive = arrivals(&space, &plan);
                    for (a, least) in arrive.iter().zip(&times.arrivals) {
                        assert!(a <= &(least + 1e-6), "seed {seed}");
                    }
                }
                checked += 1;
            }
            conflicts += n;
        }
        assert!(
            checked >= 40 && conflicts >= 20,
            "{checked} order sets, {conflicts} conflicts"
        );
    }

    #[test]
    fn the_search_beats_first_come_first_served_and_is_repeatable() {
        for seed in 1..=6 {
            let space = random_lines(5, seed);
            let problem = Problem::new(&space, space.safety.u_max, Shape::Staircase);
            for objective in [Objective::Makespan, Objective::Total] {
                let best =
                    search(&problem, &Settings::planner(objective, 7), &unlimited()).unwrap();
                let again =
                    search(&problem, &Settings::planner(objective, 7), &unlimited()).unwrap();
                assert_eq!(best.sides, again.sides, "same seed, same orders");
                let fcfs = search(&problem, &Settings::fcfs(), &unlimited()).unwrap();
                let key = |f: &Found| objective.key(&f.times.arrivals);
                assert!(!better(key(&fcfs), key(&best)), "seed {seed}");
                // Local search alone against every combination, on few conflicts.
                let mut local = Settings::planner(objective, 7);
                local.exhaustive = 0;
                let local = search(&problem, &local, &unlimited()).unwrap();
                let mut all = Settings::planner(objective, 7);
                all.exhaustive = 20;
                if let Ok(exact) = search(&problem, &all, &unlimited()) {
                    if exact.how == "every combination of orders" {
                        assert!(!better(key(&local), key(&exact)), "seed {seed}");
                    }
                }
            }
        }
    }

    #[test]
    fn robots_that_swap_ends_on_one_line_have_no_plan() {
        // Each robot's goal is the other's start: the one conflict holds both goals, so
        // neither can go first. Every search must refuse, the exhaustive one included.
        let space = fixtures::lines(
            &[([0.0, 0.0], [10.0, 0.0]), ([10.0, 0.0], [0.0, 0.0])],
            &[1.0, 1.0],
        )
        .with_tables();
        let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
        assert!(problem
            .conflicts
            .iter()
            .any(|c| !c.possible(0) && !c.possible(1)));
        for settings in [Settings::planner(Objective::Makespan, 1), Settings::fcfs()] {
            let err = search(&problem, &settings, &unlimited()).unwrap_err();
            assert_eq!(err.robots, vec![0, 1]);
        }
        // Nor is an impossible side ever read as no wait.
        let mut scratch = Scratch::default();
        for s in [0, 1] {
            let sides = vec![Some(s); problem.conflicts.len()];
            assert_eq!(problem.times(&sides, &mut scratch), None);
        }
    }

    #[test]
    fn more_rounds_never_give_worse_orders() {
        // What a longer --time-limit buys: more rounds of the same seeded sequence, the best
        // kept, so the objective never grows.
        let mut searched = 0;
        for seed in 1..=5 {
            let space = random_lines(7, seed);
            let problem = Problem::new(&space, space.safety.u_max, Shape::Staircase);
            for objective in [Objective::Makespan, Objective::Total] {
                let mut last: Option<(f64, f64)> = None;
                for rounds in [0, 5, 20, 80] {
                    let mut s = Settings::planner(objective, seed);
                    (s.rounds, s.exhaustive) = (rounds, 0);
                    let Ok(found) = search(&problem, &s, &unlimited()) else {
                        // Random lines may overlap from a start to a goal: no plan at all.
                        let stuck = problem
                            .conflicts
                            .iter()
                            .any(|c| !c.possible(0) && !c.possible(1));
                        assert!(
                            stuck,
                            "seed {seed}: a deadlock with every conflict passable"
                        );
                        continue;
                    };
                    let key = objective.key(&found.times.arrivals);
                    if let Some(prev) = last {
                        assert!(!better(prev, key), "seed {seed}: {rounds} rounds worse");
                    }
                    last = Some(key);
                    searched += 1;
                }
            }
        }
        assert!(searched >= 24, "{searched} searches");
    }

    #[test]
    fn a_zone_reserved_as_a_whole_waits_at_least_as_long() {
        for seed in 1..=6 {
            let space = random_lines(4, seed);
            let stair = Problem::new(&space, space.safety.u_max, Shape::Staircase);
            let zone = Problem::new(&space, space.safety.u_max, Shape::Box);
            assert_eq!(stair.conflicts.len(), zone.conflicts.len());
            let mut scratch = Scratch::default();
            let sides: Vec<Option<u8>> = search(&zone, &Settings::fcfs(), &unlimited())
                .unwrap()
                .sides
                .into_iter()
                .map(Some)
                .collect();
            let z = zone.times(&sides, &mut scratch).unwrap();
            let s = stair.times(&sides, &mut scratch).unwrap();
            for r in 0..4 {
                assert!(
                    s.arrivals[r] <= z.arrivals[r] + 1e-9,
                    "seed {seed} robot {r}"
                );
            }
        }
    }
}
