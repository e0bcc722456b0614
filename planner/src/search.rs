//! Search on the roadmap (section 5): A* with the admissible heuristic
//! `h(x) = max_i |L_i - x_i| / v_i,max`, the time the slowest robot still needs at top speed.
//! Edge costs are `L(e) = L_m(e) + mu * L_s(e)` (eqs. 12 to 14, 17), and `L_s >= 0`, so the
//! heuristic never overestimates.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::budget::Budget;
use crate::roadmap::{Roadmap, GOAL, START};
use crate::space::Space;

/// A path through the roadmap from start to goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// Vertices from start to goal.
    pub vertices: Vec<usize>,
    /// Total cost `sum L(e)`.
    pub cost: f64,
    /// Vertices taken off the open list.
    pub expanded: usize,
}

/// Outgoing adjacency over the candidate edges: for each vertex, (neighbour, candidate
/// index, forward?).
pub struct Adjacency {
    out: Vec<Vec<(u32, u32, bool)>>,
}

impl Adjacency {
    /// Builds the adjacency of a roadmap's candidate edges.
    pub fn new(rm: &Roadmap) -> Adjacency {
        let mut out = vec![Vec::new(); rm.len()];
        for (k, &(a, b)) in rm.candidates.iter().enumerate() {
            out[a as usize].push((b, k as u32, true));
            if rm.undirected {
                out[b as usize].push((a, k as u32, false));
            }
        }
        Adjacency { out }
    }
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    v: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: invert. Ties go to the larger g (deeper), then the
        // smaller index, so the order is fully determined.
        other
            .f
            .total_cmp(&self.f)
            .then(self.g.total_cmp(&other.g))
            .then(other.v.cmp(&self.v))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A* from the start vertex to the goal vertex with safety weight `mu`.
pub fn astar(space: &Space, rm: &Roadmap, adj: &Adjacency, mu: f64) -> Option<Found> {
    astar_within(space, rm, adj, mu, &Budget::unlimited())
}

/// [`astar`] within a time budget: gives up (`None`, with a note) once it is spent.
pub fn astar_within(
    space: &Space,
    rm: &Roadmap,
    adj: &Adjacency,
    mu: f64,
    budget: &Budget,
) -> Option<Found> {
    let n = rm.len();
    let goal = rm.state(GOAL).to_vec();
    let h = |v: usize| {
        rm.state(v)
            .iter()
            .zip(&goal)
            .zip(&space.max_speeds)
            .map(|((x, g), s)| (g - x).abs() / s)
            .fold(0.0, f64::max)
    };
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[START] = 0.0;
    open.push(Open {
        f: h(START),
        g: 0.0,
        v: START,
    });
    let mut expanded = 0;
    while let Some(Open { g: gv, v, .. }) = open.pop() {
        if closed[v] {
            continue;
        }
        closed[v] = true;
        expanded += 1;
        if v == GOAL {
            let mut vertices = vec![GOAL];
            let mut c = GOAL;
            while c != START {
                c = parent[c];
                vertices.push(c);
            }
            vertices.reverse();
            return Some(Found {
                vertices,
                cost: gv,
                expanded,
            });
        }
        // A path found at the deadline is kept (the goal is tested first). Checked at every
        // vertex: one expansion can check a dozen edges, each costly with many robots, and
        // reading the clock costs tens of nanoseconds.
        if budget.over() {
            budget.note(format!(
                "the search (mu = {mu}) stopped after {expanded} vertices"
            ));
            return None;
        }
        // Edges are checked here, on first use, and the result kept for other searches.
        for &(w, k, forward) in &adj.out[v] {
            let w = w as usize;
            if closed[w] {
                continue;
            }
            let Some(c) = rm.edge(space, k as usize) else {
                continue;
            };
            let safety = if forward {
                c.safety_forward
            } else {
                c.safety_backward
            };
            let ng = gv + c.motion + mu * safety;
            if ng < g[w] {
                g[w] = ng;
                parent[w] = v;
                open.push(Open {
                    f: ng + h(w),
                    g: ng,
                    v: w,
                });
            }
        }
    }
    None
}

/// Connected components of the roadmap's feasible edges (as settled), ignoring edge
/// direction: a label per vertex.
pub fn components(rm: &Roadmap) -> Vec<usize> {
    let n = rm.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for e in &rm.edges {
        let (a, b) = (
            find(&mut parent, e.a as usize),
            find(&mut parent, e.b as usize),
        );
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    (0..n).map(|v| find(&mut parent, v)).collect()
}
