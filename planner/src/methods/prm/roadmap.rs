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
//!
//! Edges are checked lazily, as LazyPRM and lazy A* do: building the roadmap only samples
//! the vertices and chooses the candidate edges; an edge is checked the first time the
//! search needs it (when one of its vertices is expanded) and the result is kept, so both
//! searches share every check. The search therefore finds exactly the path it would find on
//! the fully checked roadmap, having checked only the edges around the vertices it expanded.
//! [`Roadmap::check_all`] checks the rest (for drawing the whole roadmap, or to say why there
//! is no path).

use std::sync::OnceLock;

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::resources::budget::Budget;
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
    /// Candidate edges (the k-nearest connections and the delay plan's legs).
    pub candidates: usize,
    /// Knots of the delay plan added as vertices (0 when there is none).
    pub seeded: usize,
    /// Candidate edges checked so far (see [`Roadmap::settle`]).
    pub checked: usize,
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
    /// The feasible edges among those checked, in candidate order (filled by
    /// [`Roadmap::settle`]).
    pub edges: Vec<Edge>,
    /// Whether edges may be travelled from `b` to `a`.
    pub undirected: bool,
    /// Build statistics.
    pub stats: RoadmapStats,
    /// Candidate edges `(a, b)`, sorted.
    pub candidates: Vec<(u32, u32)>,
    /// The check of each candidate, once made: its costs, or `None` when it is not feasible.
    checks: Vec<OnceLock<Option<EdgeCost>>>,
    /// The delay plan's vertices from start to goal, when there is one.
    pub delay_plan: Option<Vec<usize>>,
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

    /// A roadmap of the given vertices and candidate edges, nothing checked yet.
    pub fn unchecked(
        dim: usize,
        states: Vec<f64>,
        potentials: Vec<f64>,
        candidates: Vec<(u32, u32)>,
        undirected: bool,
        stats: RoadmapStats,
    ) -> Roadmap {
        Roadmap {
            dim,
            states,
            potentials,
            edges: Vec::new(),
            undirected,
            stats: RoadmapStats {
                candidates: candidates.len(),
                ..stats
            },
            checks: (0..candidates.len()).map(|_| OnceLock::new()).collect(),
            candidates,
            delay_plan: None,
        }
    }

    /// Candidate `k` checked (on first use): its costs, or `None` when it is not feasible.
    pub fn edge(&self, space: &Space, k: usize) -> Option<EdgeCost> {
        *self.checks[k].get_or_init(|| {
            let (a, b) = self.candidates[k];
            let (a, b) = (a as usize, b as usize);
            space.check_edge(
                self.state(a),
                self.potentials[a],
                self.state(b),
                self.potentials[b],
            )
        })
    }

    /// Checks every candidate edge (in parallel) and settles the edge list.
    pub fn check_all(&mut self, space: &Space) {
        (0..self.candidates.len()).into_par_iter().for_each(|k| {
            self.edge(space, k);
        });
        self.settle();
    }

    /// Fills [`Roadmap::edges`] with the feasible edges among those checked so far.
    pub fn settle(&mut self) {
        self.stats.checked = self.checks.iter().filter(|c| c.get().is_some()).count();
        self.edges = self
            .checks
            .iter()
            .zip(&self.candidates)
            .filter_map(|(c, &(a, b))| c.get().copied().flatten().map(|cost| Edge { a, b, cost }))
            .collect();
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
fn transfer(space: &Space, x: &mut [f64], rng: &mut Sampler, budget: &Budget) -> Option<f64> {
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
                if let Some(u) = space.usable_on_grid(x) {
                    return Some(u);
                }
                // A long path at a small step has many positions to try.
                if k % 1024.0 == 0.0 && budget.spent(crate::resources::budget::SAMPLING_SHARE) {
                    x[robot] = orig;
                    return None;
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
    budget: &Budget,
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
    let draws = samples.saturating_mul(20).max(100);
    while potentials.len() < samples + 2 && stats.drawn < draws {
        if budget.spent(crate::resources::budget::SAMPLING_SHARE) {
            budget.note(format!(
                "sampling stopped at {} of {samples} samples",
                potentials.len() - 2
            ));
            break;
        }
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
        let u = match space.usable_on_grid(&mut x) {
            Some(u) => u,
            None => match transfer(space, &mut x, rng, budget) {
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

/// The `k` smallest `(distance², vertex)` seen, kept sorted (a bounded insertion list).
struct Nearest {
    k: usize,
    items: Vec<(f64, u32)>,
}

impl Nearest {
    fn new(k: usize) -> Nearest {
        Nearest {
            k,
            items: Vec::with_capacity(k + 1),
        }
    }

    /// The distance² a new item must beat to be kept.
    fn bound(&self) -> f64 {
        if self.items.len() < self.k {
            f64::INFINITY
        } else {
            self.items[self.k - 1].0
        }
    }

    fn offer(&mut self, d2: f64, w: u32) {
        if d2 >= self.bound() {
            return;
        }
        let at = self
            .items
            .partition_point(|&(d, v)| d < d2 || (d == d2 && v < w));
        self.items.insert(at, (d2, w));
        self.items.truncate(self.k);
    }
}

/// Candidate edges: each vertex to its k nearest ahead and behind (or k nearest at all
/// when reversing is allowed), deduplicated and sorted.
fn candidates(
    space: &Space,
    states: &[f64],
    k: usize,
    allow_reverse: bool,
    budget: &Budget,
) -> Vec<(u32, u32)> {
    let m = space.dim();
    let n = states.len() / m;
    // Coordinates in time (s at top speed), so that distance is comparable across robots.
    let inv_v: Vec<f64> = space.max_speeds.iter().map(|v| 1.0 / v).collect();
    let scaled: Vec<f64> = states
        .chunks(m)
        .flat_map(|s| s.iter().zip(&inv_v).map(|(x, iv)| x * iv))
        .collect();
    // Vertices in order of the sum of their coordinates. A vertex ahead of `v` has a sum at
    // least v's, and |sum(w) - sum(v)|² / m never exceeds the distance², so each scan walks
    // outwards from v and stops as soon as that bound passes its k-th best.
    let sum = |w: usize| scaled[w * m..(w + 1) * m].iter().sum::<f64>();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| sum(a as usize).total_cmp(&sum(b as usize)).then(a.cmp(&b)));
    let sums: Vec<f64> = order.iter().map(|&w| sum(w as usize)).collect();
    let mut rank = vec![0usize; n];
    for (r, &w) in order.iter().enumerate() {
        rank[w as usize] = r;
    }
    let per_vertex: Vec<Vec<(u32, u32)>> = (0..n)
        .into_par_iter()
        .map(|v| {
            // Out of time: the vertices left get no edges of their own (they may still be
            // joined from vertices done before).
            if budget.spent(crate::resources::budget::CANDIDATES_SHARE) {
                budget.note("not every vertex was joined to its nearest neighbours");
                return Vec::new();
            }
            let sv = &scaled[v * m..(v + 1) * m];
            let rv = rank[v];
            let mut ahead = Nearest::new(k);
            let mut behind = Nearest::new(k);
            let visit = |w: usize, ahead: &mut Nearest, behind: &mut Nearest| {
                let sw = &scaled[w * m..(w + 1) * m];
                let mut d2 = 0.0;
                let (mut ge, mut le) = (true, true);
                for i in 0..m {
                    let d = sw[i] - sv[i];
                    ge &= d >= 0.0;
                    le &= d <= 0.0;
                    d2 += d * d;
                }
                if d2 == 0.0 {
                    return;
                }
                if allow_reverse || ge {
                    ahead.offer(d2, w as u32);
                } else if le {
                    behind.offer(d2, w as u32);
                }
            };
            let far = |r: usize, list: &Nearest| {
                let ds = sums[r] - sums[rv];
                ds * ds / m as f64 >= list.bound()
            };
            // Upwards: vertices ahead (and, when reversing is allowed, all nearest). A vertex
            // behind v never has a larger sum.
            for (r, &w) in order.iter().enumerate().skip(rv + 1) {
                if far(r, &ahead) {
                    break;
                }
                visit(w as usize, &mut ahead, &mut behind);
            }
            // Downwards: vertices behind (or, with reversing, the nearest that way).
            for (r, &w) in order.iter().enumerate().take(rv).rev() {
                let list = if allow_reverse { &ahead } else { &behind };
                if far(r, list) {
                    break;
                }
                visit(w as usize, &mut ahead, &mut behind);
            }
            let mut out = Vec::with_capacity(2 * k);
            for (list, forward) in [(&ahead, true), (&behind, false)] {
                for &(_, w) in &list.items {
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

/// Builds the roadmap: samples the vertices and chooses the candidate edges, which are
/// checked later, on first use ([`Roadmap::edge`]). `progress` receives a line per stage.
pub fn build(
    space: &Space,
    samples: usize,
    neighbours: usize,
    seed: u64,
    allow_reverse: bool,
    progress: &mut dyn FnMut(&str),
) -> Roadmap {
    build_within(
        space,
        samples,
        neighbours,
        seed,
        allow_reverse,
        &Budget::unlimited(),
        progress,
    )
}

/// [`build`] within a time budget: sampling stops when its share is spent.
pub fn build_within(
    space: &Space,
    samples: usize,
    neighbours: usize,
    seed: u64,
    allow_reverse: bool,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> Roadmap {
    let mut stats = RoadmapStats::default();
    let mut rng = Sampler::new(seed);
    let (mut states, mut potentials) = sample(space, samples, &mut rng, &mut stats, budget);
    progress(&format!(
        "sampled {} vertices ({} drawn, {} transferred, {} dropped)",
        potentials.len(),
        stats.drawn,
        stats.transferred,
        stats.dropped
    ));
    let t_seed = std::time::Instant::now();
    let seed_path = if allow_reverse {
        None
    } else {
        crate::methods::delay::delay_plan(space, budget)
    };
    // The delay plan's knots become vertices (its first and last are the start and the
    // goal) and its legs candidate edges.
    let mut seed_edges: Vec<(u32, u32)> = Vec::new();
    if let Some(path) = &seed_path {
        let m = space.dim();
        let mut prev = START as u32;
        for (k, x) in path.iter().enumerate().skip(1) {
            let v = if k + 1 == path.len() {
                GOAL as u32
            } else {
                potentials.push(space.potential(x));
                states.extend_from_slice(x);
                (potentials.len() - 1) as u32
            };
            seed_edges.push((prev, v));
            prev = v;
        }
        stats.seeded = path.len();
        let plan = crate::timing::schedule::Plan::timed(
            space,
            &path.iter().map(|x| x.as_slice()).collect::<Vec<_>>(),
        );
        debug_assert_eq!(states.len(), potentials.len() * m);
        progress(&format!(
            "delay plan: {} knots, makespan {:.3} s ({:.1} ms)",
            path.len(),
            plan.makespan(),
            t_seed.elapsed().as_secs_f64() * 1e3
        ));
    } else if !allow_reverse && budget.seeding_over() {
        progress("no delay plan (out of time); the samples alone");
    } else if !allow_reverse {
        progress("no delay plan (some robot waits on another's path); the samples alone");
    }
    let mut cands = candidates(space, &states, neighbours, allow_reverse, budget);
    if !seed_edges.is_empty() {
        cands.extend(seed_edges.iter().copied());
        cands.sort_unstable();
        cands.dedup();
    }
    progress(&format!(
        "{} candidate edges, checked every {} m when the search reaches them",
        cands.len(),
        space.tables.as_ref().map_or(space.step, |t| t.spacing())
    ));
    let delay_plan = (!seed_edges.is_empty()).then(|| {
        std::iter::once(START)
            .chain(seed_edges.iter().map(|&(_, b)| b as usize))
            .collect()
    });
    let mut rm = Roadmap::unchecked(space.dim(), states, potentials, cands, allow_reverse, stats);
    rm.delay_plan = delay_plan;
    rm
}

/// A line on how many edges were checked and what the pairwise tables hold.
pub fn checked_summary(space: &Space, rm: &Roadmap) -> String {
    let mut line = format!(
        "checked {} of {} candidate edges, {} feasible",
        rm.stats.checked,
        rm.stats.candidates,
        rm.edges.len()
    );
    if let Some(t) = &space.tables {
        let ts = t.stats();
        line += &format!(
            " (pair tables: {} of {} near blocks stored, {} cells computed, {:.1} MB)",
            ts.stored_blocks,
            ts.near_blocks,
            ts.computed_cells,
            ts.bytes as f64 / 1e6
        );
    }
    line
}

#[cfg(test)]
mod tests;
