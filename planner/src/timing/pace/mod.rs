//! Each robot timed within its own acceleration limits, for a plan by passing orders.
//!
//! [`crate::timing::ramp`] gives the whole fleet one speed factor along the coordination
//! path, so every robot that sets off after a wait slows all the others through its blend.
//! A plan by passing orders needs far less. By the safety argument of
//! [`crate::methods::orders`], *any* motions in which every robot moves forward and passes
//! each of its nodes no earlier than the nodes it waits for keep every conflict on its
//! side: with `T_r(p)` the first time robot `r` reaches position `p` (at its start: the
//! time it leaves), the waits are `T_w >= T_o`. So each robot is timed on its own:
//!
//! - **Latest braking.** A robot speeds up at its acceleration limit to its top speed and
//!   cruises as long as braking at its deceleration limit from there would still keep
//!   every bound ahead (reach the node no earlier than its bound, or stop short of it) and
//!   stop by its goal; else it brakes. Braking from a state that keeps the bounds keeps
//!   them (it is the slowest way on), so a robot never passes a node early: it passes it
//!   just at its bound when the bound binds while it moves, or comes to rest just short of
//!   it and leaves when the bound has passed. The switching instants are bisected to
//!   [`INSTANT`], always on the side that keeps the bounds.
//! - **Room for the executor to stop.** The executor stops the fleet when it reckons
//!   that stopping later would bring a pair within the margin: each robot driving on for
//!   its reaction, then braking. A robot braking at the last moment for a conflict another
//!   is still crossing, or following another's tail closer than it can stop, would have
//!   the executor stop the fleet, ever again, and a follower that brakes more softly than
//!   its leader then closes in on it (crossing corridors on simulated bases: held for good,
//!   or the margin broken by 3 mm). So until the robots it waits for are committed past
//!   their nodes (the midpoint of their stopping, as the executor's half-way check sees
//!   it, beyond them for good), a robot must also be able to stop short of its node as the executor
//!   reckons it ([`REACTION`] at the speed it may reach, then braking); every bound is kept
//!   [`RESERVE`] before its node besides. A robot braked for a node rests about its
//!   reaction distance short of it. This costs 0 to 10% of the makespan within limits,
//!   and the plans then run on simulated bases without the executor stopping them.
//! - **The bounds are the times of the nodes waited for**, which depend on the others'
//!   drives. Starting from the least passing times at top speed (which bound every timing
//!   within limits from below), a robot is driven again whenever a node it waits for moves,
//!   until nothing moves. If that does not settle within [`MAX_DRIVES`] drives per robot
//!   on average (the fleet's total), [`pace`] gives up (and the fleet-wide ramp remains).
//!   (They settle after 1.1 to 4 drives per robot on the shipped and generated scenarios,
//!   29 on star-100.)
//! - **Checked**: every wait is re-read on the final drives (`T_w >= T_o`, to a nanosecond)
//!   before the drives are merged into one [`Profile`], with a knot wherever some robot's
//!   acceleration changes.
//! - **Knots.** A robot that follows another through a staircase of bounds brakes and
//!   speeds up again at every step, two pieces each: 100 robots in crossing corridors
//!   paced without the room to stop give about 21,000 knots, more than a schedule holds.
//!   Then the bounds within a window are held as one (see [`WINDOWS`]), which costs time and can deadlock (a robot then waits for a
//!   node that another reaches only after it): the drives do not settle, and wider
//!   windows, which hold more, are not tried.
//!
//! Every robot is at all times at rest, at its top speed, or speeding up or braking at its
//! limit; a robot waits only for a node another reaches while it moves, so some robot is at
//! a limit on every piece. The policy is not optimal: arriving at a node just at its bound
//! with the most speed can mean braking earlier, and a waiting robot leaves from rest.
//!
//! Robots without limits keep their plan's jumps: a fleet with one is not paced.

mod drive;
#[cfg(test)]
mod tests;

use std::collections::VecDeque;

use crate::timing::ramp::{Limits, Profile};
use drive::{first_commit, first_reach, Bound, Piece, Robot};

/// Switching instants are found to this many seconds, on the side that keeps the bounds.
pub const INSTANT: f64 = 1e-9;

/// The executor's reaction the drives leave room for, s: told to stop, a robot is taken
/// to drive on this long before it brakes (the executor reckons two control periods, its
/// configured reaction of 0.03 s and the age of the report: 0.05 to 0.06 s at 100 Hz,
/// 0.09 s at 50 Hz).
pub const REACTION: f64 = 0.1;

/// Every bound is kept this far before its node, m (at most half the way from the start):
/// room for the robots' tracking on top of the plan's margin (a follower that passes each
/// step of its leader's tail just at its time keeps just the margin, which the robots'
/// few millimetres of tracking error then break).
pub const RESERVE: f64 = 0.01;

/// Drives per robot on average (the fleet has this many times its robots in all) before
/// the bounds must have settled.
pub const MAX_DRIVES: usize = 100;

/// Knot times closer than this are one knot, s.
const MERGE: f64 = 1e-12;

/// A plan by passing orders, as [`pace`] reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Waits {
    /// Per robot, the positions of its nodes on its path, ascending from its start (0) to
    /// its goal (its length), m. Nodes are numbered robot by robot, in this order.
    pub positions: Vec<Vec<f64>>,
    /// The waits `(w, o)`: node `w` may not be passed before node `o`.
    pub waits: Vec<(u32, u32)>,
    /// Top speeds, m/s.
    pub speeds: Vec<f64>,
    /// The least passing time of every node at top speed, s (where the bounds start).
    pub least: Vec<f64>,
}

/// Windows of [`pace`]'s tries, m: each robot's bounds closer than this to the first of
/// their group are held as one, at the group's first node and its latest bound (stricter:
/// a robot reaches the group's nodes after its first). A robot that follows another
/// through a staircase of bounds brakes and speeds up again at every one; held as one,
/// the profile has fewer pieces and the robots wait a little longer.
pub const WINDOWS: [f64; 7] = [0.0, 0.05, 0.2, 0.5, 1.0, 2.0, 5.0];

/// Each robot of `w` timed within its own limits (see the module docs) with at most
/// `max_knots` knots (the bounds held as one within the first of [`WINDOWS`] that fits),
/// or `None` when a robot has no limits, a drive does not reach its goal, the bounds do
/// not settle (in the first window too wide for the knots to be kept down), a wait is not
/// kept, or no window fits.
pub fn pace(w: &Waits, limits: &Limits, max_knots: usize) -> Option<Profile> {
    pace_until(w, limits, max_knots, &|| false)
}

/// [`pace`], giving up (`None`) once `over` says the time is up (asked every few dozen
/// drives).
pub fn pace_until(
    w: &Waits,
    limits: &Limits,
    max_knots: usize,
    over: &dyn Fn() -> bool,
) -> Option<Profile> {
    for window in WINDOWS {
        // A window that does not settle is held as deadlocked: wider ones hold more.
        let p = pace_within(w, limits, window, over)?;
        if p.len() <= max_knots {
            return Some(p);
        }
    }
    None
}

/// [`pace`] with bounds closer than `window` held as one.
fn pace_within(
    w: &Waits,
    limits: &Limits,
    window: f64,
    over: &dyn Fn() -> bool,
) -> Option<Profile> {
    let robots = robots(w, limits)?;
    let graph = Graph::new(w)?;
    let (drives, at) = settle(w, &robots, &graph, window, over)?;
    // (A NaN time fails. The tolerance is the bisection's, a nanosecond: a robot moves a
    // few nanometres in it, against a margin of centimetres.)
    if w.waits.iter().any(|&(wn, o)| {
        let (tw, to) = (at[wn as usize], at[o as usize]);
        tw.is_nan() || to.is_nan() || tw < to - INSTANT
    }) {
        return None;
    }
    Some(merge(&drives, &robots))
}

/// The robots of `w` with their `limits`, or `None` unless every robot has a node at its
/// start and at its goal, a top speed and limits.
fn robots(w: &Waits, limits: &Limits) -> Option<Vec<Robot>> {
    let m = w.positions.len();
    let shaped = w.speeds.len() == m
        && limits.accel.len() >= m
        && limits.decel.len() >= m
        && w.positions.iter().all(|p| !p.is_empty())
        && w.speeds.iter().all(|v| v.is_finite() && *v > 0.0);
    let limited = || {
        (0..m).all(|i| {
            let (a, d) = (limits.accel[i], limits.decel[i]);
            a.is_finite() && d.is_finite() && a > 0.0 && d > 0.0
        })
    };
    if m == 0 || !shaped || !limited() {
        return None;
    }
    Some(
        (0..m)
            .map(|i| Robot {
                vmax: w.speeds[i],
                accel: limits.accel[i],
                decel: limits.decel[i],
                length: *w.positions[i].last().unwrap_or(&0.0),
            })
            .collect(),
    )
}

/// The nodes of [`Waits`] and who waits for whom.
struct Graph {
    /// Node id of each robot's first node, and the number of nodes last.
    offset: Vec<usize>,
    /// Per node, the nodes it waits for.
    waits_for: Vec<Vec<u32>>,
    /// Per node, the robots waiting for it (ascending, each once).
    waited_by: Vec<Vec<usize>>,
}

impl Graph {
    /// The graph of `w`, or `None` when its least times or its waits name nodes it does
    /// not have.
    fn new(w: &Waits) -> Option<Graph> {
        let m = w.positions.len();
        let mut offset = Vec::with_capacity(m + 1);
        offset.push(0);
        for p in &w.positions {
            offset.push(offset.last().copied().unwrap_or(0) + p.len());
        }
        let nodes = offset[m];
        let owner: Vec<usize> = (0..m)
            .flat_map(|r| std::iter::repeat_n(r, w.positions[r].len()))
            .collect();
        if w.least.len() != nodes || w.waits.iter().any(|&(a, b)| a.max(b) as usize >= nodes) {
            return None;
        }
        let mut waits_for: Vec<Vec<u32>> = vec![Vec::new(); nodes];
        let mut waited_by: Vec<Vec<usize>> = vec![Vec::new(); nodes];
        for &(wn, o) in &w.waits {
            waits_for[wn as usize].push(o);
            waited_by[o as usize].push(owner[wn as usize]);
        }
        for by in &mut waited_by {
            by.sort_unstable();
            by.dedup();
        }
        Some(Graph {
            offset,
            waits_for,
            waited_by,
        })
    }

    /// The latest of `at` over the nodes that node `n` waits for (`None`: it waits for
    /// none).
    fn bound(&self, n: usize, at: &[f64]) -> Option<f64> {
        self.waits_for[n]
            .iter()
            .map(|&o| at[o as usize])
            .reduce(f64::max)
    }

    /// Robot `r`'s bounds in `out`: each of its nodes past the start that waits for
    /// another, [`RESERVE`] before it, passed no earlier than the nodes it waits for (at
    /// `at`) and stopped short of until they are committed (at `commit`); bounds closer
    /// than `window` to the first of their group held as one.
    fn bounds(
        &self,
        w: &Waits,
        r: usize,
        window: f64,
        (at, commit): (&[f64], &[f64]),
        out: &mut Vec<Bound>,
    ) {
        out.clear();
        for (k, &node) in w.positions[r].iter().enumerate().skip(1) {
            let n = self.offset[r] + k;
            let p = node - RESERVE.min(0.5 * node);
            if let Some(l) = self.bound(n, at) {
                let c = self.bound(n, commit).unwrap_or(l);
                match out.last_mut() {
                    Some(b) if p - b.p < window => {
                        b.l = b.l.max(l);
                        b.c = b.c.max(c);
                    }
                    _ => out.push(Bound { p, l, c }),
                }
            }
        }
    }
}

/// Every robot driven within its bounds until the bounds settle: starting from the least
/// passing times at top speed, a robot is driven again whenever a node it waits for moves
/// (its passing time or its commitment). The drives and every node's passing time; `None`
/// when [`MAX_DRIVES`] per robot run out, `over` says the time is up, a drive does not
/// reach its goal, or a node comes so late that the drives must be deadlocked.
fn settle(
    w: &Waits,
    robots: &[Robot],
    g: &Graph,
    window: f64,
    over: &dyn Fn() -> bool,
) -> Option<(Vec<Vec<Piece>>, Vec<f64>)> {
    let m = robots.len();
    // Drives that wait ever longer for each other are deadlocked (a window that holds too
    // much, or waits for each other's commitments): a node this late means so.
    let alone = robots
        .iter()
        .map(|r| crate::timing::ramp::alone(r.length, r.vmax, r.accel, r.decel))
        .fold(0.0, f64::max);
    let late = 4.0 * (w.least.iter().copied().fold(0.0, f64::max) + alone) + 100.0;
    let mut at = w.least.clone();
    // When each node's robot is committed past it (how long the robots waiting for it
    // must be able to stop short of theirs); the least passing times to start with.
    let mut commit = w.least.clone();
    let mut drives: Vec<Vec<Piece>> = vec![Vec::new(); m];
    let mut queue: VecDeque<usize> = (0..m).collect();
    let mut queued = vec![true; m];
    let mut left = MAX_DRIVES * m;
    let mut bounds: Vec<Bound> = Vec::new();
    while let Some(r) = queue.pop_front() {
        queued[r] = false;
        left = left.checked_sub(1)?;
        if left.is_multiple_of(64) && over() {
            return None;
        }
        let depart = g.bound(g.offset[r], &at).unwrap_or(0.0);
        g.bounds(w, r, window, (&at, &commit), &mut bounds);
        let drive = robots[r].drive(depart, &bounds)?;
        for (k, &p) in w.positions[r].iter().enumerate() {
            let n = g.offset[r] + k;
            let t = first_reach(&drive, p);
            let c = if g.waited_by[n].is_empty() {
                t
            } else {
                first_commit(&drive, &robots[r], p)
            };
            if t > late {
                return None;
            }
            if t != at[n] || c != commit[n] {
                at[n] = t;
                commit[n] = c;
                for &q in &g.waited_by[n] {
                    if !queued[q] {
                        queued[q] = true;
                        queue.push_back(q);
                    }
                }
            }
        }
        drives[r] = drive;
    }
    Some((drives, at))
}

/// One profile of the robots' drives: a knot wherever a piece of some robot starts.
fn merge(drives: &[Vec<Piece>], robots: &[Robot]) -> Profile {
    let m = drives.len();
    let mut times: Vec<f64> = drives
        .iter()
        .flat_map(|d| d.iter().flat_map(|q| [q.t0, q.end_time()]))
        .chain([0.0])
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup_by(|b, a| *b - *a < MERGE);
    let n = times.len().max(2);
    if times.len() < 2 {
        times.push(MERGE.max(1e-9));
    }
    let mut p = Profile {
        dim: m,
        times: times.clone(),
        states: Vec::with_capacity(n * m),
        velocities: Vec::with_capacity(n * m),
        accelerations: Vec::with_capacity(n * m),
    };
    let mut next = vec![0usize; m];
    for k in 0..n {
        for r in 0..m {
            let (s, v, a) = if k + 1 == n {
                (robots[r].length, 0.0, 0.0)
            } else {
                // The piece holding the middle of this knot's interval.
                let mid = 0.5 * (times[k] + times[k + 1]);
                let d = &drives[r];
                while next[r] < d.len() && d[next[r]].end_time() <= mid {
                    next[r] += 1;
                }
                match d.get(next[r]) {
                    Some(q) => {
                        let (s, v) = q.at(times[k] - q.t0);
                        (s, v.max(0.0), q.acc)
                    }
                    None => (robots[r].length, 0.0, 0.0),
                }
            };
            p.states.push(s);
            p.velocities.push(v);
            p.accelerations.push(a);
        }
    }
    p
}
