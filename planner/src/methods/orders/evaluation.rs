//! Evaluating orders: the least passing times of a side of each conflict (the longest
//! path in the graph of waits, by Kahn's order; a cycle is a deadlock), whether a side
//! holds and binds at given times, and the counting evaluator of the searches.

use crate::resources::budget::Budget;

use super::problem::{Problem, Times};

/// Buffers reused between evaluations.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    indeg: Vec<u32>,
    start: Vec<u32>,
    edges: Vec<u32>,
    queue: Vec<u32>,
    at: Vec<f64>,
}

impl Problem {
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
    pub(super) fn holds(&self, c: usize, s: usize, times: &Times) -> (bool, bool) {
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
}

/// Evaluates orders, counting.
pub(super) struct Eval<'a> {
    pub(super) problem: &'a Problem,
    scratch: Scratch,
    /// Orders evaluated so far.
    pub(super) count: usize,
    /// Nodes and constraints visited by the evaluations so far.
    work: u64,
    /// The improvement stops once `work` reaches this.
    cap: u64,
}

impl<'a> Eval<'a> {
    /// An evaluator of `problem`'s orders whose improvement stops at `cap` ([`Eval::spent`]).
    pub(super) fn new(problem: &'a Problem, cap: u64) -> Eval<'a> {
        Eval {
            problem,
            scratch: Scratch::default(),
            count: 0,
            work: 0,
            cap,
        }
    }

    /// Whether the improvement must stop: the budget is spent or the cap reached.
    pub(super) fn spent(&self, budget: &Budget) -> bool {
        self.work >= self.cap || budget.over()
    }

    /// The least passing times of `sides` (see [`Problem::times`]), counted.
    pub(super) fn times(&mut self, sides: &[Option<u8>]) -> Option<Times> {
        self.count += 1;
        self.work += (self.problem.nodes() + self.problem.constraints) as u64;
        self.problem.times(sides, &mut self.scratch)
    }
}
