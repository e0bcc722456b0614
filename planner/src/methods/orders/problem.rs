//! The order problem of a space: its conflicts, and the graph of passing times whose
//! nodes are the grid points of each robot that some constraint names (its start and goal
//! always), each linked to its robot's next at top speed; the coordination path of given
//! passing times, and the waits that [`crate::timing::pace`] keeps.

use crate::space::Space;
use crate::timing::pace::Waits;

use super::conflicts::{corners, grids, meeting_pairs, pieces, runs, Conflict, Run};
use super::search::Found;
use super::Shape;

/// A conflict as found: its robots `i < j`, its runs, and the corners of its two sides.
type Piece = (usize, usize, Vec<Run>, [Vec<(i64, i64)>; 2]);

/// The order problem of a space: its conflicts and the graph of passing times.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The conflicts, pair by pair.
    pub conflicts: Vec<Conflict>,
    /// Per robot, the grid indices that are nodes, ascending (the start and the goal
    /// always).
    pub(super) events: Vec<Vec<usize>>,
    /// Node id of each robot's first event.
    pub(super) offset: Vec<usize>,
    /// Per node, the time from it to the robot's next node at top speed (0 at a goal).
    pub(super) chain: Vec<f64>,
    /// Per node, whether it is its robot's goal.
    pub(super) goal: Vec<bool>,
    /// Per node, its robot and grid index.
    pub(super) owner: Vec<(u32, u32)>,
    /// Per robot, the positions of its nodes on its path, m.
    pub(super) positions: Vec<Vec<f64>>,
    /// Constraints of both sides of every conflict.
    pub(super) constraints: usize,
    pub(super) speeds: Vec<f64>,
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
    pub fn waits(&self, found: &Found) -> Option<Waits> {
        let mut waits = Vec::with_capacity(self.constraints);
        for (c, &s) in self.conflicts.iter().zip(&found.sides) {
            waits.extend_from_slice(c.sides[s as usize].as_deref()?);
        }
        Some(Waits {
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
