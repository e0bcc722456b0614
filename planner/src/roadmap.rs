//! The coordination roadmap (section 4): sampling with collision transfer (Algorithm 1)
//! and k-nearest-neighbour connection with step-size checking (Algorithm 2).
//!
//! Vertex 0 is the start `(0, ..., 0)` and vertex 1 the goal `(L_1, ..., L_m)`. Samples
//! are uniform in `[0, L_1] x ... x [0, L_m]`, except that a share [`ON_FACES`] of them has
//! some coordinates put exactly at the robot's goal or start, so that the roadmap also
//! covers the faces where robots wait. With
//! `allow_reverse = false` every edge is directed so that no robot moves backwards along
//! it, and each vertex is joined to its `k` nearest vertices ahead of it and its `k`
//! nearest behind it (nearest in time: each coordinate scaled by the robot's top speed).
//! With `allow_reverse = true` edges are undirected and join the `k` nearest vertices.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::space::{EdgeCost, Space};

/// Index of the start vertex.
pub const START: usize = 0;
/// Index of the goal vertex.
pub const GOAL: usize = 1;

/// An edge of the roadmap between vertices `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// First vertex.
    pub a: u32,
    /// Second vertex (componentwise >= `a` when reversing is not allowed).
    pub b: u32,
    /// Costs in both directions.
    pub cost: EdgeCost,
}

/// How the roadmap was built.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoadmapStats {
    /// Uniform samples drawn.
    pub drawn: usize,
    /// Samples that collided and were transferred to a free state.
    pub transferred: usize,
    /// Samples that could not be transferred and were dropped.
    pub dropped: usize,
    /// Candidate edges checked.
    pub candidates: usize,
}

/// A roadmap in the coordination space.
#[derive(Clone, Debug)]
pub struct Roadmap {
    /// Number of robots.
    pub dim: usize,
    /// Vertex states, `dim` values each.
    pub states: Vec<f64>,
    /// `U_rep` at each vertex.
    pub potentials: Vec<f64>,
    /// The feasible edges.
    pub edges: Vec<Edge>,
    /// Whether edges may be travelled from `b` to `a`.
    pub undirected: bool,
    /// Build statistics.
    pub stats: RoadmapStats,
}

impl Roadmap {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.potentials.len()
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.potentials.is_empty()
    }

    /// The state of vertex `v`.
    pub fn state(&self, v: usize) -> &[f64] {
        &self.states[v * self.dim..(v + 1) * self.dim]
    }
}

/// A seeded uniform sampler: the same seed always gives the same sequence.
pub struct Sampler(Xoshiro256PlusPlus);

impl Sampler {
    /// A sampler with `seed`.
    pub fn new(seed: u64) -> Sampler {
        Sampler(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (((self.0.next_u64() >> 32) * n as u64) >> 32) as usize
    }
}

/// Share of samples with at least one coordinate put exactly at a robot's goal or start.
/// The roadmap then has vertices where some robots have finished (or not yet set off), so
/// a robot can arrive early and wait there (a zero component) instead of creeping to the
/// end with the others. Two thirds of those coordinates go to the goal, one third to the
/// start.
pub const ON_FACES: f64 = 0.2;

/// Algorithm 1's transfer: move one randomly chosen robot along its path, one `step` at a
/// time, until the state is usable. Tries the other direction, then the other robots.
fn transfer(space: &Space, x: &mut [f64], rng: &mut Sampler) -> Option<f64> {
    let m = space.dim();
    let first = rng.below(m);
    let dir0 = if rng.below(2) == 0 { 1.0 } else { -1.0 };
    for r in 0..m {
        let robot = (first + r) % m;
        let orig = x[robot];
        for dir in [dir0, -dir0] {
            let mut k = 1.0;
            loop {
                let s = orig + dir * k * space.step;
                if s < 0.0 || s > space.lengths[robot] {
                    break;
                }
                x[robot] = s;
                if let Some(u) = space.usable(x) {
                    return Some(u);
                }
                k += 1.0;
            }
        }
        x[robot] = orig;
    }
    None
}

/// Draws the vertices: start, goal and `samples` usable states.
fn sample(
    space: &Space,
    samples: usize,
    rng: &mut Sampler,
    stats: &mut RoadmapStats,
) -> (Vec<f64>, Vec<f64>) {
    let m = space.dim();
    let mut states = Vec::with_capacity((samples + 2) * m);
    let mut potentials = Vec::with_capacity(samples + 2);
    for s in [space.start(), space.goal()] {
        potentials.push(space.potential(&s));
        states.extend_from_slice(&s);
    }
    let mut x = vec![0.0; m];
    // Per coordinate, so that a share ON_FACES of samples has at least one on a face.
    let per_coordinate = 1.0 - (1.0 - ON_FACES).powf(1.0 / m as f64);
    let at_goal = per_coordinate * 2.0 / 3.0;
    let budget = samples.saturating_mul(20).max(100);
    while potentials.len() < samples + 2 && stats.drawn < budget {
        stats.drawn += 1;
        for (xi, l) in x.iter_mut().zip(&space.lengths) {
            let u = rng.unit();
            *xi = if u < at_goal {
                *l
            } else if u < per_coordinate {
                0.0
            } else {
                rng.unit() * l
            };
        }
        let u = match space.usable(&x) {
            Some(u) => u,
            None => match transfer(space, &mut x, rng) {
                Some(u) => {
                    stats.transferred += 1;
                    u
                }
                None => {
                    stats.dropped += 1;
                    continue;
                }
            },
        };
        potentials.push(u);
        states.extend_from_slice(&x);
    }
    (states, potentials)
}

/// Candidate edges: each vertex to its k nearest ahead and behind (or k nearest at all
/// when reversing is allowed), deduplicated and sorted.
fn candidates(space: &Space, states: &[f64], k: usize, allow_reverse: bool) -> Vec<(u32, u32)> {
    let m = space.dim();
    let n = states.len() / m;
    let inv_v: Vec<f64> = space.max_speeds.iter().map(|v| 1.0 / v).collect();
    let per_vertex: Vec<Vec<(u32, u32)>> = (0..n)
        .into_par_iter()
        .map(|v| {
            let sv = &states[v * m..(v + 1) * m];
            let mut ahead: Vec<(f64, u32)> = Vec::new();
            let mut behind: Vec<(f64, u32)> = Vec::new();
            for w in 0..n {
                if w == v {
                    continue;
                }
                let sw = &states[w * m..(w + 1) * m];
                let mut d2 = 0.0;
                let (mut ge, mut le) = (true, true);
                for i in 0..m {
                    let d = sw[i] - sv[i];
                    ge &= d >= 0.0;
                    le &= d <= 0.0;
                    d2 += d * d * inv_v[i] * inv_v[i];
                }
                if d2 == 0.0 {
                    continue;
                }
                if allow_reverse || ge {
                    ahead.push((d2, w as u32));
                } else if le {
                    behind.push((d2, w as u32));
                }
            }
            let mut out = Vec::with_capacity(2 * k);
            for (list, forward) in [(&mut ahead, true), (&mut behind, false)] {
                let cmp = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
                if list.len() > k {
                    list.select_nth_unstable_by(k, cmp);
                    list.truncate(k);
                }
                for &(_, w) in list.iter() {
                    let e = if forward {
                        (v as u32, w)
                    } else {
                        (w, v as u32)
                    };
                    let e = if allow_reverse {
                        (e.0.min(e.1), e.0.max(e.1))
                    } else {
                        e
                    };
                    out.push(e);
                }
            }
            out
        })
        .collect();
    let mut all: Vec<(u32, u32)> = per_vertex.into_iter().flatten().collect();
    all.sort_unstable();
    all.dedup();
    all
}

/// Builds the roadmap. `progress` receives a line per stage.
pub fn build(
    space: &Space,
    samples: usize,
    neighbours: usize,
    seed: u64,
    allow_reverse: bool,
    progress: &mut dyn FnMut(&str),
) -> Roadmap {
    let mut stats = RoadmapStats::default();
    let mut rng = Sampler::new(seed);
    let (states, potentials) = sample(space, samples, &mut rng, &mut stats);
    let m = space.dim();
    progress(&format!(
        "sampled {} vertices ({} drawn, {} transferred, {} dropped)",
        potentials.len(),
        stats.drawn,
        stats.transferred,
        stats.dropped
    ));
    let cands = candidates(space, &states, neighbours, allow_reverse);
    stats.candidates = cands.len();
    progress(&format!(
        "checking {} candidate edges every {} m",
        cands.len(),
        space.step
    ));
    let edges: Vec<Edge> = cands
        .par_iter()
        .filter_map(|&(a, b)| {
            let (ai, bi) = (a as usize, b as usize);
            space
                .check_edge(
                    &states[ai * m..(ai + 1) * m],
                    potentials[ai],
                    &states[bi * m..(bi + 1) * m],
                    potentials[bi],
                )
                .map(|cost| Edge { a, b, cost })
        })
        .collect();
    progress(&format!("kept {} collision-free edges", edges.len()));
    Roadmap {
        dim: m,
        states,
        potentials,
        edges,
        undirected: allow_reverse,
        stats,
    }
}
