//! An exact reference: a resolution-complete solver on a lattice over the coordination
//! space, for judging how far the roadmap's plans are from the best possible.
//!
//! Robot i's lattice step is `h_i = v_i,max * dt`; a move advances any non-empty subset of
//! the robots by one step each (the moves `{0,1}^m` minus 0), so every moving robot drives
//! at top speed and a move takes `dt` (the last, shorter steps take what they need). The
//! lattice is monotone, so dynamic programming in index order visits every predecessor
//! first and finds the exact optimum of `time + mu * safety` (eq. 14) over lattice paths.
//! Lattice points are checked with the collision test inflated by half a move (see
//! [`crate::space`]), so the straight moves between them are collision-free too.

// Lattice indices and coordinates are parallel arrays indexed by robot.
#![allow(clippy::needless_range_loop)]

use std::fmt;
use std::time::Instant;

use crate::io::scenario::Scenario;
use crate::methods::outcome::{without_roadmap, Outcome, Solution};
use crate::space::Space;
use crate::timing::ramp;
use crate::timing::schedule::{self, Plan};

/// Largest lattice the solver accepts, points.
pub const MAX_POINTS: usize = 100_000_000;
/// Largest number of robots the solver accepts.
pub const MAX_ROBOTS: usize = 4;

/// Why the grid solver did not solve.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// Too many robots or lattice points.
    TooLarge {
        /// Robots.
        robots: usize,
        /// Lattice points.
        points: f64,
    },
    /// No lattice path from start to goal.
    NoPath,
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::TooLarge { robots, points } => write!(
                f,
                "the grid method handles at most {MAX_ROBOTS} robots and {MAX_POINTS} lattice points; this scenario has \
                 {robots} robots and {points:.3e} points: use --method prm, or a larger --dt for a coarser lattice"
            ),
            GridError::NoPath => write!(f, "no collision-free lattice path from start to goal (try a smaller --dt)"),
        }
    }
}

impl std::error::Error for GridError {}

/// The lattice of a space.
pub struct Lattice<'a> {
    space: &'a Space,
    dims: Vec<usize>,
    h: Vec<f64>,
    strides: Vec<usize>,
}

impl<'a> Lattice<'a> {
    /// The lattice of `space` (whose `step` should be the largest `h_i`) at period `dt`.
    pub fn new(space: &'a Space, dt: f64) -> Result<Lattice<'a>, GridError> {
        let m = space.dim();
        let h: Vec<f64> = space.max_speeds.iter().map(|v| v * dt).collect();
        let dims: Vec<usize> = space
            .lengths
            .iter()
            .zip(&h)
            .map(|(l, h)| (l / h - 1e-9).ceil() as usize + 1)
            .collect();
        let points: f64 = dims.iter().map(|d| *d as f64).product();
        if m > MAX_ROBOTS || points > MAX_POINTS as f64 {
            return Err(GridError::TooLarge { robots: m, points });
        }
        let mut strides = vec![1usize; m];
        for i in (0..m.saturating_sub(1)).rev() {
            strides[i] = strides[i + 1] * dims[i + 1];
        }
        Ok(Lattice {
            space,
            dims,
            h,
            strides,
        })
    }

    /// Number of lattice points.
    pub fn points(&self) -> usize {
        self.dims.iter().product()
    }

    fn state(&self, mut idx: usize, out: &mut [f64]) {
        for i in 0..self.dims.len() {
            let j = idx / self.strides[i];
            idx %= self.strides[i];
            out[i] = (j as f64 * self.h[i]).min(self.space.lengths[i]);
        }
    }

    /// Solves for the least `time + mu * safety`; returns the lattice path as states.
    pub fn solve(
        &self,
        mu: f64,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Vec<Vec<f64>>, GridError> {
        let m = self.dims.len();
        let n = self.points();
        // U_rep per point, NaN where the point is not usable.
        progress(&format!("grid: checking {n} lattice points"));
        let potential: Vec<f32> = {
            use rayon::prelude::*;
            (0..n)
                .into_par_iter()
                .map_init(
                    || vec![0.0; m],
                    |x, idx| {
                        self.state(idx, x);
                        self.space.usable(x).map(|u| u as f32).unwrap_or(f32::NAN)
                    },
                )
                .collect()
        };
        let moves: Vec<usize> = (1..(1usize << m)).collect();
        let mut cost = vec![f64::INFINITY; n];
        let mut via = vec![0u8; n];
        if potential[0].is_nan() {
            return Err(GridError::NoPath);
        }
        cost[0] = 0.0;
        let mut idx_digits = vec![0usize; m];
        let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
        progress("grid: dynamic programming over the lattice");
        for idx in 1..n {
            if potential[idx].is_nan() {
                continue;
            }
            let mut rest = idx;
            for i in 0..m {
                idx_digits[i] = rest / self.strides[i];
                rest %= self.strides[i];
            }
            self.state(idx, &mut b);
            let ub = potential[idx] as f64;
            let mut best = (f64::INFINITY, 0u8);
            for &mv in &moves {
                let mut p = idx;
                let mut ok = true;
                for i in 0..m {
                    if mv >> i & 1 == 1 {
                        if idx_digits[i] == 0 {
                            ok = false;
                            break;
                        }
                        p -= self.strides[i];
                    }
                }
                if !ok || cost[p].is_infinite() || potential[p].is_nan() {
                    continue;
                }
                self.state(p, &mut a);
                let ua = potential[p] as f64;
                let time = self.space.motion_cost(&a, &b);
                let len: f64 = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (y - x) * (y - x))
                    .sum::<f64>()
                    .sqrt();
                let safety = if ub > ua { 0.5 * (ua + ub) * len } else { 0.0 };
                let c = cost[p] + time + mu * safety;
                if c < best.0 {
                    best = (c, mv as u8);
                }
            }
            cost[idx] = best.0;
            via[idx] = best.1;
        }
        let goal = n - 1;
        if cost[goal].is_infinite() {
            return Err(GridError::NoPath);
        }
        let mut path = Vec::new();
        let mut idx = goal;
        loop {
            let mut x = vec![0.0; m];
            self.state(idx, &mut x);
            path.push(x);
            if idx == 0 {
                break;
            }
            let mv = via[idx] as usize;
            for i in 0..m {
                if mv >> i & 1 == 1 {
                    idx -= self.strides[i];
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}

/// Merges consecutive moves in the same direction into one leg (same plan, fewer knots).
pub fn merge_legs(path: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for x in path {
        if out.len() >= 2 {
            let (p, q) = (&out[out.len() - 2], &out[out.len() - 1]);
            let d1: Vec<f64> = p.iter().zip(q).map(|(a, b)| b - a).collect();
            let d2: Vec<f64> = q.iter().zip(&x).map(|(a, b)| b - a).collect();
            let same = d1.iter().zip(&d2).all(|(u, v)| {
                (u == &0.0) == (v == &0.0) && (u - v).abs() <= 1e-9 * (1.0 + u.abs())
            });
            if same {
                let last = out.len() - 1;
                out[last] = x;
                continue;
            }
        }
        out.push(x);
    }
    out
}

/// `space` with its collision test inflated for the lattice's moves at period `dt` (the
/// largest step `v_max * dt` of any robot).
pub fn lattice_space(space: &Space, dt: f64) -> Space {
    let h_max = space.max_speeds.iter().map(|v| v * dt).fold(0.0, f64::max);
    Space::from_parts(
        space.paths.clone(),
        space.footprints.clone(),
        space.max_speeds.clone(),
        space.margin,
        space.safety,
        h_max,
    )
}

/// The grid plan of `space` at period `dt` with weight `mu`.
pub fn plan(
    space: &Space,
    dt: f64,
    mu: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<Plan, GridError> {
    let lattice_space = lattice_space(space, dt);
    let lattice = Lattice::new(&lattice_space, dt)?;
    let path = merge_legs(lattice.solve(mu, progress)?);
    let refs: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
    Ok(Plan::timed(space, &refs))
}

/// Plans a scenario on the lattice reference (an upper bound of the optimum) at
/// period `dt`, both objectives. The returned roadmap is empty; `lattice_points` says how
/// large the lattice was.
pub fn plan_grid(
    sc: &Scenario,
    dt: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<(Outcome, usize), GridError> {
    let space = Space::new(sc);
    let points = Lattice::new(&lattice_space(&space, dt), dt)?.points();
    let solve = |mu: f64, progress: &mut dyn FnMut(&str)| -> Result<Solution, GridError> {
        let t = Instant::now();
        let plan = plan(&space, dt, mu, progress)?;
        let search_time = t.elapsed();
        let (profile, metrics) = ramp::timed(
            &space,
            &plan,
            &sc.accel_limits(),
            schedule::evaluate(&space, &plan),
        );
        Ok(Solution {
            mu,
            plan,
            profile,
            metrics,
            search_time,
            expanded: points,
        })
    };
    let time_only = solve(0.0, progress)?;
    let time_safety = solve(sc.params.mu, progress)?;
    Ok((
        without_roadmap(space, time_only, time_safety, Vec::new()),
        points,
    ))
}
