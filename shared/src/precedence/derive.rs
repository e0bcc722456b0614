//! The derivation of the staircases from a schedule (see [`super`]): the pairs' grids, the
//! obstacle cells near where their paths meet, each cell's side of the plan, and the
//! cumulative maxima that make the steps.

use alloc::vec;
use alloc::vec::Vec;

use super::{first_time_at_or_beyond, Conflict, Precedence, PrecedenceError, Step};
use crate::footprint::{collides, Placed};
use crate::geometry::Vec2;
use crate::safety::{pair_distance, EstimatedPath, SafetyParams};
use crate::wire::Schedule;

/// Grid points per chunk: chunks whose bounding circles are far apart are skipped whole.
const CHUNK: usize = 16;
/// Slack of the reverse-motion test, m/s.
const REVERSE_SLACK: f64 = 1e-9;

/// How the staircases are derived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivation {
    /// Largest distance between two grid points of a path, m: the finer, the closer a
    /// following robot may trail, and the longer the derivation takes.
    pub step: f64,
    /// Clearance kept above the margin at a staircase's corners, m: room for the monitor's
    /// own bands, so that a robot waiting at its step does not slow the fleet.
    pub band: f64,
    /// A state whose safety potential `U_rep` exceeds this fraction of `U_max` is in the
    /// obstacle too (the executor's `u_warn_fraction`: a robot waiting at its step is not
    /// slowed for risk either).
    pub risk: f64,
}

impl Default for Derivation {
    fn default() -> Derivation {
        Derivation {
            step: 0.02,
            band: 0.04,
            risk: 0.7,
        }
    }
}

/// One robot's grid: its points' positions along the path and in the plane.
struct Grid {
    h: f64,
    n: usize,
    lipschitz: f64,
    reach: f64,
    /// Per chunk: centre and radius of the circle around its points.
    chunks: Vec<(Vec2, f64)>,
}

impl Grid {
    fn new(schedule: &Schedule, i: usize, step: f64) -> Grid {
        let path = &schedule.paths[i];
        let len = path.length();
        let n = (libm::ceil(len / step.max(1e-4)) as usize).max(1) + 1;
        let h = len / (n - 1) as f64;
        let radius = schedule.footprints[i].radius();
        let mut chunks = Vec::with_capacity(n.div_ceil(CHUNK));
        let mut k = 0;
        while k < n {
            let end = (k + CHUNK).min(n);
            let pts: Vec<Vec2> = (k..end).map(|a| path.pose(a as f64 * h).position).collect();
            let c = pts.iter().fold(Vec2::zeros(), |acc, p| acc + p) / pts.len() as f64;
            let r = pts.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
            chunks.push((c, r));
            k = end;
        }
        Grid {
            h,
            n,
            lipschitz: 1.0 + path.max_abs_curvature() * radius,
            reach: radius,
            chunks,
        }
    }

    fn at(&self, a: usize) -> f64 {
        a as f64 * self.h
    }

    fn range(&self, chunk: usize) -> core::ops::Range<usize> {
        chunk * CHUNK..((chunk + 1) * CHUNK).min(self.n)
    }
}

/// The schedule's first backward motion, if any.
fn first_reverse(schedule: &Schedule) -> Option<PrecedenceError> {
    let knots = &schedule.knots;
    for (k, w) in knots.windows(2).enumerate() {
        let dt = w[1].t - w[0].t;
        for i in 0..schedule.dim() {
            let (v0, v1) = (w[0].v[i], w[0].velocity(i, dt));
            if v0 < -REVERSE_SLACK || v1 < -REVERSE_SLACK || w[1].s[i] < w[0].s[i] - 1e-9 {
                return Some(PrecedenceError::Reverses { robot: i, knot: k });
            }
        }
    }
    None
}

/// The obstacle cells of one pair `f < g`, each as `(row of the waiting robot, column of
/// the robot that passes first)`: those `f` passes first (rows of `g`) and those `g`
/// passes first (rows of `f`).
struct Cells {
    f_first: Vec<(usize, usize)>,
    g_first: Vec<(usize, usize)>,
}

impl Precedence {
    /// Derives the constraints of a checked `schedule` (allocates: before the run).
    pub fn derive(schedule: &Schedule, how: Derivation) -> Result<Precedence, PrecedenceError> {
        if let Some(e) = first_reverse(schedule) {
            return Err(e);
        }
        let m = schedule.dim();
        let grids: Vec<Grid> = (0..m).map(|i| Grid::new(schedule, i, how.step)).collect();
        let mut conflicts = Vec::new();
        let mut steps = Vec::new();
        for f in 0..m {
            for g in f + 1..m {
                let cells = pair_cells(schedule, &grids, f, g, &how);
                for (first, second, list) in [(f, g, cells.f_first), (g, f, cells.g_first)] {
                    for piece in pieces(list) {
                        conflicts.push(conflict(
                            (first, &grids[first]),
                            (second, &grids[second]),
                            piece,
                            &mut steps,
                        ));
                    }
                }
            }
        }
        let mut involved = vec![Vec::new(); m];
        for (k, c) in conflicts.iter().enumerate() {
            involved[c.first].push(k as u32);
            involved[c.second].push(k as u32);
        }
        let mut by_robot = Vec::new();
        let mut ranges = Vec::with_capacity(m);
        for list in involved {
            let start = by_robot.len() as u32;
            by_robot.extend(list);
            ranges.push((start, by_robot.len() as u32));
        }
        Ok(Precedence {
            swapped: vec![false; conflicts.len()],
            conflicts,
            steps,
            by_robot,
            ranges,
        })
    }
}

/// The connected pieces (cells sharing a side or a corner) of a list of cells.
fn pieces(mut cells: Vec<(usize, usize)>) -> Vec<Vec<(usize, usize)>> {
    cells.sort_unstable();
    cells.dedup();
    let n = cells.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let find = |key: (usize, usize)| cells.binary_search(&key).ok();
    for (k, &(r, c)) in cells.iter().enumerate() {
        let mut near = [None; 4];
        if c > 0 {
            near[0] = find((r, c - 1));
        }
        if r > 0 {
            for (slot, dc) in near[1..].iter_mut().zip([-1i64, 0, 1]) {
                let cc = c as i64 + dc;
                if cc >= 0 {
                    *slot = find((r - 1, cc as usize));
                }
            }
        }
        for j in near.into_iter().flatten() {
            let (a, b) = (root(&mut parent, k), root(&mut parent, j));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut out: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut index = vec![usize::MAX; n];
    for (k, &cell) in cells.iter().enumerate() {
        let r = root(&mut parent, k);
        if index[r] == usize::MAX {
            index[r] = out.len();
            out.push(Vec::new());
        }
        out[index[r]].push(cell);
    }
    out
}

/// The conflict of one piece of cells `(row of second, column of first)`: its two
/// staircases appended to `steps`.
fn conflict(
    (first, gf): (usize, &Grid),
    (second, gs): (usize, &Grid),
    piece: Vec<(usize, usize)>,
    steps: &mut Vec<Step>,
) -> Conflict {
    let first_from = piece.iter().map(|&(_, c)| c).min().unwrap_or(0);
    let second_from = piece.iter().map(|&(r, _)| r).min().unwrap_or(0);
    let start = steps.len() as u32;
    staircase(gf, gs, piece.clone(), steps);
    let planned = (start, steps.len() as u32);
    let start = steps.len() as u32;
    let transposed: Vec<(usize, usize)> = piece.into_iter().map(|(r, c)| (c, r)).collect();
    staircase(gs, gf, transposed, steps);
    let swapped = (start, steps.len() as u32);
    Conflict {
        first,
        second,
        planned,
        swapped,
        first_from: edge(gf, first_from),
        second_from: edge(gs, second_from),
    }
}

/// The lower edge of grid point `k`'s cell, m.
fn edge(grid: &Grid, k: usize) -> f64 {
    ((k as f64 - 0.5) * grid.h).max(0.0)
}

/// The estimated paths (eq. 8's, on the path) and positions of robot `i` at the grid
/// points of `range`.
fn estimated(
    schedule: &Schedule,
    grid: &Grid,
    i: usize,
    range: core::ops::Range<usize>,
) -> Vec<(EstimatedPath, Vec2)> {
    range
        .map(|a| {
            let (pose, k) = schedule.paths[i].pose_and_curvature(grid.at(a));
            (EstimatedPath::at(&pose, k), pose.position)
        })
        .collect()
}

/// The footprints of robot `i` at the grid points of `range`.
fn placed(
    schedule: &Schedule,
    grid: &Grid,
    i: usize,
    range: core::ops::Range<usize>,
) -> Vec<Placed> {
    range
        .map(|a| schedule.footprints[i].place(&schedule.paths[i].pose(grid.at(a))))
        .collect()
}

/// The obstacle cells of robots `f < g`, each on its side of the plan. A cell the plan's
/// curve touches is on both lists when it is within the margin and the grid's motion of
/// the other robot (a *core* cell: a state closer than the margin may round to it), and on
/// neither when only the band puts it in the obstacle: the plan passes there closer than
/// the band, and a constraint the plan itself just meets would leave robots that are
/// a little behind their plans waiting for each other.
fn pair_cells(schedule: &Schedule, grids: &[Grid], f: usize, g: usize, how: &Derivation) -> Cells {
    let (gf, gg) = (&grids[f], &grids[g]);
    let core = schedule.margin + 0.5 * (gf.lipschitz * gf.h + gg.lipschitz * gg.h);
    let threshold = core + how.band;
    // The potential passes `risk * U_max` only nearer than this (`d_e` is never shorter
    // than the straight distance).
    let safety = &schedule.safety;
    let warn = how.risk * safety.u_max;
    let risky = SafetyParams {
        u_max: warn,
        ..*safety
    }
    .forbidden_distance();
    let reach = (gf.reach + gg.reach + threshold).max(risky);
    let mut out = Cells {
        f_first: Vec::new(),
        g_first: Vec::new(),
    };
    for (cf, &(center_f, rf)) in gf.chunks.iter().enumerate() {
        let mut pf: Option<Vec<Placed>> = None;
        // The plan's g when f first reaches the left edge of each column.
        let mut q: Option<Vec<f64>> = None;
        for (cg, &(center_g, rg)) in gg.chunks.iter().enumerate() {
            if (center_f - center_g).norm() > rf + rg + reach {
                continue;
            }
            let pf = pf.get_or_insert_with(|| placed(schedule, gf, f, gf.range(cf)));
            let pg = placed(schedule, gg, g, gg.range(cg));
            let ef = estimated(schedule, gf, f, gf.range(cf));
            let eg = estimated(schedule, gg, g, gg.range(cg));
            let q = q.get_or_insert_with(|| {
                gf.range(cf)
                    .map(|a| {
                        let x = (gf.at(a) - 0.5 * gf.h).max(0.0);
                        schedule.position_at(g, first_time_at_or_beyond(schedule, f, x))
                    })
                    .collect()
            });
            // The plan's f when g first reaches the lower edge of each row.
            let p: Vec<f64> = gg
                .range(cg)
                .map(|b| {
                    let y = (gg.at(b) - 0.5 * gg.h).max(0.0);
                    schedule.position_at(f, first_time_at_or_beyond(schedule, g, y))
                })
                .collect();
            for (ia, a) in gf.range(cf).enumerate() {
                for (ib, b) in gg.range(cg).enumerate() {
                    let near = collides(&pf[ia], &pg[ib], threshold);
                    let (ua, ub) = (&ef[ia], &eg[ib]);
                    let potential = if (ua.1 - ub.1).norm() < risky {
                        safety.potential(pair_distance(&ua.0, ua.1, &ub.0, ub.1))
                    } else {
                        0.0
                    };
                    if !near && potential <= warn {
                        continue;
                    }
                    // Entirely left of the curve: f passes first; entirely below: g does.
                    let left = gf.at(a) + 0.5 * gf.h < p[ib];
                    let below = gg.at(b) + 0.5 * gg.h < q[ia];
                    let hard = potential > safety.u_max || collides(&pf[ia], &pg[ib], core);
                    if !left && !below && !hard {
                        continue;
                    }
                    if left || !below {
                        out.f_first.push((b, a));
                    }
                    if below || !left {
                        out.g_first.push((a, b));
                    }
                }
            }
        }
    }
    out
}

/// Appends the steps of `second` waiting for `first` from its cells `(row of second,
/// column of first)`: the cumulative maximum of the column over the rows.
fn staircase(first: &Grid, second: &Grid, mut cells: Vec<(usize, usize)>, out: &mut Vec<Step>) {
    cells.sort_unstable();
    let start = out.len();
    let mut need = f64::NEG_INFINITY;
    for (row, col) in cells {
        // Past column `col`: at or beyond its upper edge (rounding to the next column).
        let n = (col as f64 + 0.5) * first.h;
        if n <= need {
            continue;
        }
        need = n;
        let from = edge(second, row);
        let own = out.len() > start;
        match out.last_mut() {
            Some(last) if own && last.from == from => last.need = need,
            _ => out.push(Step { from, need }),
        }
    }
}
