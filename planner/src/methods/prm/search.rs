//! Search on the roadmap (section 5): A* with the admissible heuristic
//! `h(x) = max_i |L_i - x_i| / v_i,max`, the time the slowest robot still needs at top speed.
//! Edge costs are `L(e) = L_m(e) + mu * L_s(e)` (eqs. 12 to 14, 17), and `L_s >= 0`, so the
//! heuristic never overestimates.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::methods::prm::roadmap::{Roadmap, GOAL, START};
use crate::resources::budget::Budget;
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

/// True once a search must give up: the budget is spent, or less of it is left than a
/// plan's timing and evaluation took.
fn out_of_time(budget: &Budget) -> bool {
    budget.over() || budget.short_of(budget.reserved())
}

/// [`astar`] within a time budget: gives up (`None`, with a note) once it is spent, or
/// when what is left would not time and evaluate the plan it found.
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
        // reading the clock costs tens of nanoseconds. The search stops early enough to
        // leave the time a plan's timing and evaluation took ([`Budget::reserved`]).
        if out_of_time(budget) {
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
            // And before each edge: with a hundred robots one check can take a second.
            if out_of_time(budget) {
                budget.note(format!(
                    "the search (mu = {mu}) stopped after {expanded} vertices"
                ));
                return None;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::methods::prm::roadmap::build;
    use crate::space::fixtures;

    /// A roadmap of the given vertices (start and goal first) and directed candidate edges.
    fn hand_built(space: &Space, states: &[[f64; 2]], edges: &[(u32, u32)]) -> Roadmap {
        let potentials = states.iter().map(|s| space.potential(s)).collect();
        let mut candidates = edges.to_vec();
        candidates.sort_unstable();
        Roadmap::unchecked(
            2,
            states.concat(),
            potentials,
            candidates,
            false,
            Default::default(),
        )
    }

    #[test]
    fn astar_finds_the_known_shortest_path_around_a_blocked_edge() {
        // A at 1 m/s, B at 2 m/s. The straight edge start -> goal (10 s) meets at the
        // crossing; A to 2 m past it and then both (7 s + max(3 / 1, 10 / 2) s = 12 s) beats
        // A all the way and then B (10 + 5 = 15 s) and B first (5 + 10 = 15 s).
        let space = fixtures::crossing([1.0, 2.0]);
        let states = [
            [0.0, 0.0],
            [10.0, 10.0],
            [7.0, 0.0],
            [0.0, 10.0],
            [10.0, 0.0],
        ];
        let edges = [(0, 1), (0, 2), (2, 1), (0, 3), (3, 1), (0, 4), (4, 1)];
        let rm = hand_built(&space, &states, &edges);
        let found = astar(&space, &rm, &Adjacency::new(&rm), 0.0).expect("a path");
        assert_eq!(found.vertices, vec![START, 2, GOAL]);
        assert!((found.cost - 12.0).abs() < 1e-9, "{}", found.cost);
        // The blocked edge was checked and refused, the others kept.
        assert_eq!(rm.edge(&space, 0), None);
        // With a safety weight the cost only grows.
        let weighted = astar(&space, &rm, &Adjacency::new(&rm), 1.0).expect("a path");
        assert!(weighted.cost >= 12.0 - 1e-9);
    }

    #[test]
    fn no_path_when_the_only_way_is_blocked_and_the_components_say_so() {
        let space = fixtures::crossing([1.0, 1.0]);
        // Start -> goal through the crossing; 2 -> 3 far from it but joined to nothing.
        let states = [[0.0, 0.0], [10.0, 10.0], [0.0, 0.0], [2.0, 0.0]];
        let mut rm = hand_built(&space, &states, &[(0, 1), (2, 3)]);
        assert_eq!(astar(&space, &rm, &Adjacency::new(&rm), 0.0), None);
        rm.check_all(&space);
        let comp = components(&rm);
        assert_ne!(comp[START], comp[GOAL]);
        assert_eq!(comp[2], comp[3]);
        assert_ne!(comp[2], comp[START]);
    }

    /// Dijkstra over every feasible edge of a fully checked roadmap: the cost of the best
    /// path from start to goal.
    fn dijkstra(rm: &Roadmap, mu: f64) -> Option<f64> {
        let mut dist = vec![f64::INFINITY; rm.len()];
        let mut done = vec![false; rm.len()];
        dist[START] = 0.0;
        loop {
            let v = (0..rm.len())
                .filter(|&v| !done[v] && dist[v].is_finite())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))?;
            if v == GOAL {
                return Some(dist[v]);
            }
            done[v] = true;
            for e in &rm.edges {
                let (w, safety) = if e.a as usize == v {
                    (e.b as usize, e.cost.safety_forward)
                } else if rm.undirected && e.b as usize == v {
                    (e.a as usize, e.cost.safety_backward)
                } else {
                    continue;
                };
                dist[w] = dist[w].min(dist[v] + e.cost.motion + mu * safety);
            }
        }
    }

    #[test]
    fn astar_costs_what_dijkstra_finds_on_a_sampled_roadmap() {
        // Time only, and the safety cost weighted up to where it decides the path.
        const MUS: [f64; 3] = [0.0, 1.0, 30.0];
        // Equal speeds: one robot must give way, so no plan takes the 10 s of a drive alone.
        // Reversing allowed: no delay plan, and the edges go both ways.
        let space = fixtures::crossing([1.0, 1.0]).with_tables();
        for seed in 1..=8 {
            let mut rm = build(&space, 150, 8, seed, true, &mut |_| {});
            let adj = Adjacency::new(&rm);
            let found: Vec<Found> = MUS
                .iter()
                .map(|&mu| astar(&space, &rm, &adj, mu).expect("a path"))
                .collect();
            rm.check_all(&space);
            for (mu, f) in MUS.into_iter().zip(&found) {
                let best = dijkstra(&rm, mu).expect("a path");
                assert!(
                    (f.cost - best).abs() < 1e-9,
                    "seed {seed}, mu {mu}: {} vs {best}",
                    f.cost
                );
                // And the cost is that of its vertices' edges, each way as travelled.
                let along: f64 = f
                    .vertices
                    .windows(2)
                    .map(|w| {
                        let (a, b) = (w[0] as u32, w[1] as u32);
                        let e = rm
                            .edges
                            .iter()
                            .find(|e| (e.a, e.b) == (a, b) || (e.b, e.a) == (a, b));
                        let e = e.expect("an edge of the roadmap");
                        let safety = if e.a == a {
                            e.cost.safety_forward
                        } else {
                            e.cost.safety_backward
                        };
                        e.cost.motion + mu * safety
                    })
                    .sum();
                assert!((along - f.cost).abs() < 1e-9, "{along} vs {}", f.cost);
                assert!(f.expanded >= f.vertices.len() && f.expanded <= rm.len());
            }
            assert!(found[0].cost > 10.0 + 0.5, "{}", found[0].cost);
        }
    }
}
