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
//!   speeds up again at every step, two pieces each: 100 robots in crossing corridors give
//!   (session 12, before the room to stop) 21,093 knots, more than a schedule holds. Then the bounds within a window are held as
//!   one (see [`WINDOWS`]), which costs time and can deadlock (a robot then waits for a
//!   node that another reaches only after it): the drives do not settle, and wider
//!   windows, which hold more, are not tried.
//!
//! Every robot is at all times at rest, at its top speed, or speeding up or braking at its
//! limit; a robot waits only for a node another reaches while it moves, so some robot is at
//! a limit on every piece. The policy is not optimal: arriving at a node just at its bound
//! with the most speed can mean braking earlier, and a waiting robot leaves from rest.
//!
//! Robots without limits keep their plan's jumps: a fleet with one is not paced.

use std::collections::VecDeque;

use crate::timing::ramp::{Limits, Profile};

/// Switching instants are found to this many seconds, on the side that keeps the bounds.
pub const INSTANT: f64 = 1e-9;

/// A robot at rest this close short of a node whose bound has not passed waits for it, m.
const SHORT: f64 = 1e-6;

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

/// A piece of one robot's drive: from `(t0, s0, v0)` at constant acceleration `acc` for
/// `dur`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Piece {
    t0: f64,
    s0: f64,
    v0: f64,
    acc: f64,
    dur: f64,
}

impl Piece {
    /// Position and velocity `tau` into the piece.
    fn at(&self, tau: f64) -> (f64, f64) {
        (
            self.s0 + self.v0 * tau + 0.5 * self.acc * tau * tau,
            self.v0 + self.acc * tau,
        )
    }

    fn end_time(&self) -> f64 {
        self.t0 + self.dur
    }
}

/// Time from `s0` at speed `v0` and constant acceleration `acc` until position `p`
/// (`p > s0`), or infinity if it never gets there. Braking to rest within a rounding error
/// of `p` counts as getting there (at rest), so that a stop on a node is never read as
/// stopping short of it.
fn time_to(s0: f64, v0: f64, acc: f64, p: f64) -> f64 {
    let d = p - s0;
    let mut disc = v0 * v0 + 2.0 * acc * d;
    if disc < 0.0 && disc > -ROUNDING * v0 * v0 {
        disc = 0.0;
    }
    if disc < 0.0 || (v0 <= 0.0 && acc <= 0.0) {
        return f64::INFINITY;
    }
    // The stable root of s0 + v0 tau + acc tau^2 / 2 = p.
    2.0 * d / (v0 + disc.sqrt())
}

/// Relative rounding of `v^2 + 2 a d` within which a braking robot stops on a node.
const ROUNDING: f64 = 1e-12;

/// One robot and its limits.
#[derive(Clone, Copy, Debug)]
struct Robot {
    vmax: f64,
    accel: f64,
    decel: f64,
    length: f64,
}

/// A node of a robot's path it may not pass before time `l` (when the nodes it waits for
/// are passed), and must be able to stop short of, as the executor reckons
/// ([`Robot::reach`]), until `c` (when the robots it waits for are committed past their
/// nodes: the midpoint of their stopping beyond them for good, so that an executor that stops the
/// fleet finds the pair clear now, half way and stopped).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bound {
    p: f64,
    l: f64,
    c: f64,
}

impl Robot {
    /// Where braking from `(s, v)` comes to rest.
    fn stop(&self, s: f64, v: f64) -> f64 {
        s + v * v / (2.0 * self.decel)
    }

    /// Where the executor reckons the robot at `(s, v)`, accelerating at `acc`, would
    /// stand if it were told to stop now ([`REACTION`] at the speed it may reach by then,
    /// then braking at its limit).
    fn reach(&self, s: f64, v: f64, acc: f64) -> f64 {
        let peak = if acc > 0.0 {
            (v + acc * REACTION).min(self.vmax)
        } else {
            v
        };
        s + peak * REACTION + peak * peak / (2.0 * self.decel)
    }

    /// Whether the phase from `(t, s, v)` at `acc` for `tau` keeps every bound ahead and
    /// braking from its end stops by the goal. Every bound: not passed before its time in
    /// the phase, and braking from the end passes it no earlier; and until `c` ([`Bound`])
    /// the robot could still stop short of it ([`Robot::reach`]; in a phase of
    /// speeding up or cruising the reach only grows, so it is checked at the end of the
    /// phase or at `c`, whichever is first).
    fn fits(&self, (t, s, v): (f64, f64, f64), acc: f64, tau: f64, bounds: &[Bound]) -> bool {
        let at = |dt: f64| {
            let (s1, v1) = Piece {
                t0: t,
                s0: s,
                v0: v,
                acc,
                dur: dt,
            }
            .at(dt);
            (s1, v1.min(self.vmax))
        };
        let (s1, v1) = at(tau);
        let (t1, stop) = (t + tau, self.stop(s1, v1));
        if stop > self.length {
            return false;
        }
        let furthest = self.reach(s1, v1, acc);
        let from = bounds.partition_point(|b| b.p <= s);
        for b in &bounds[from..] {
            if b.p > furthest {
                break;
            }
            if b.c > t {
                let (sc, vc) = if b.c < t1 { at(b.c - t) } else { (s1, v1) };
                if self.reach(sc, vc, acc) > b.p {
                    return false;
                }
            }
            if b.l <= t {
                continue;
            }
            let kept = if b.p <= s1 {
                t + time_to(s, v, acc, b.p) >= b.l
            } else {
                b.l <= t1 || b.p > stop || t1 + time_to(s1, v1, -self.decel, b.p) >= b.l
            };
            if !kept {
                return false;
            }
        }
        true
    }

    /// From rest at `s`, at most [`SHORT`] short of the goal, from time `t` to rest on
    /// the goal (speeding up and braking at the limits, a few milliseconds): a robot's
    /// drive always ends exactly at its goal.
    fn creep(&self, t: f64, s: f64, out: &mut Vec<Piece>) {
        let d = self.length - s;
        if d <= 0.0 {
            return;
        }
        // v^2 / 2 accel + v^2 / 2 decel = d.
        let v = (2.0 * d / (1.0 / self.accel + 1.0 / self.decel)).sqrt();
        let up = v / self.accel;
        out.push(Piece {
            t0: t,
            s0: s,
            v0: 0.0,
            acc: self.accel,
            dur: up,
        });
        let mid = s + 0.5 * v * up;
        out.push(Piece {
            t0: t + up,
            s0: mid,
            v0: v,
            // Lands on the goal exactly (the limit, to rounding).
            acc: -v * v / (2.0 * (self.length - mid)),
            dur: 2.0 * (self.length - mid) / v,
        });
    }

    /// The latest-braking drive from rest at the start, leaving at `depart`, keeping every
    /// bound of `bounds` (ascending, `p > 0`), to rest at the goal; or `None` if it does not
    /// get there in a bounded number of pieces.
    fn drive(&self, depart: f64, bounds: &[Bound]) -> Option<Vec<Piece>> {
        let mut out = Vec::new();
        let (mut t, mut s, mut v) = (0.0, 0.0, 0.0);
        if self.length <= 0.0 {
            return Some(out);
        }
        if depart > 0.0 {
            out.push(Piece {
                t0: 0.0,
                s0: 0.0,
                v0: 0.0,
                acc: 0.0,
                dur: depart,
            });
            t = depart;
        }
        for _ in 0..16 * (bounds.len() + 4) {
            if v <= 0.0 {
                // At rest where setting off would soon break a bound that has not passed
                // (the goal's too): wait for it. (A robot that braked for a bound rests
                // about its reaction distance short of where it may reach; it does not
                // set off again for less than that.)
                let from = bounds.partition_point(|b| b.p <= s);
                let start = self.reach(s, 0.0, self.accel) + self.vmax * REACTION;
                let hold = bounds[from..]
                    .iter()
                    .take_while(|b| b.p <= start + SHORT)
                    .map(|b| if b.p <= s + SHORT { b.l.max(b.c) } else { b.c })
                    .fold(t, f64::max);
                if hold > t {
                    out.push(Piece {
                        t0: t,
                        s0: s,
                        v0: 0.0,
                        acc: 0.0,
                        dur: hold - t,
                    });
                    t = hold;
                }
                if s >= self.length - SHORT {
                    self.creep(t, s, &mut out);
                    return Some(out);
                }
            }
            // Speed up, or cruise, for as long as the bounds are kept.
            let (acc, end) = if v < self.vmax {
                (self.accel, (self.vmax - v) / self.accel)
            } else {
                (0.0, (self.length - s) / v)
            };
            let fits = |tau: f64| self.fits((t, s, v), acc, tau, bounds);
            let whole = fits(end);
            let tau = if whole {
                end
            } else {
                let (mut lo, mut hi) = (0.0, end);
                while hi - lo > INSTANT {
                    let mid = 0.5 * (lo + hi);
                    if fits(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            };
            if tau > 0.0 {
                let q = Piece {
                    t0: t,
                    s0: s,
                    v0: v,
                    acc,
                    dur: tau,
                };
                out.push(q);
                let (s1, v1) = q.at(tau);
                (t, s, v) = (t + tau, s1, v1.min(self.vmax));
                if whole && acc > 0.0 {
                    v = self.vmax;
                }
            }
            if whole {
                continue;
            }
            // Brake (which only shrinks the reach): to rest; or to the first node ahead
            // whose bound has not passed (and look again there); or until the next
            // commitment within reach of a robot at top speed (and look again then).
            let stop = self.stop(s, v);
            let from = bounds.partition_point(|b| b.p <= s);
            let horizon = self.reach(s, self.vmax, 0.0);
            let next = bounds[from..]
                .iter()
                .take_while(|b| b.p <= horizon)
                .flat_map(|b| {
                    let c = (b.c > t).then_some(b.c);
                    let l = (v <= 0.0 && b.l > t).then_some(b.l);
                    c.into_iter().chain(l)
                })
                .fold(f64::INFINITY, f64::min);
            if v <= 0.0 {
                // At rest and unable to set off: until the next bound passes.
                if !next.is_finite() {
                    return None;
                }
                out.push(Piece {
                    t0: t,
                    s0: s,
                    v0: 0.0,
                    acc: 0.0,
                    dur: next - t,
                });
                t = next;
                continue;
            }
            let land = bounds[from..]
                .iter()
                .take_while(|b| b.p < stop)
                .find(|b| b.l > t)
                .map(|b| (b.p, time_to(s, v, -self.decel, b.p)))
                .filter(|&(_, dur)| dur.is_finite());
            let piece = |dur: f64| Piece {
                t0: t,
                s0: s,
                v0: v,
                acc: -self.decel,
                dur,
            };
            let rest = v / self.decel;
            match land {
                _ if next < t + rest && land.is_none_or(|(_, dur)| next < t + dur) => {
                    let q = piece(next - t);
                    out.push(q);
                    let (s1, v1) = q.at(q.dur);
                    (t, s, v) = (next, s1, v1.max(0.0));
                }
                Some((p, dur)) => {
                    if dur > 0.0 {
                        out.push(piece(dur));
                        v = piece(dur).at(dur).1.max(0.0);
                        t += dur;
                    }
                    s = p;
                }
                None if stop >= self.length - SHORT
                    && v > 0.0
                    && !bounds[from..]
                        .iter()
                        .any(|b| b.c > t || (b.l > t && b.p >= stop)) =>
                {
                    // The last stop lands on the goal exactly (a hair softer than the
                    // limit: the stop was kept within the goal).
                    let dur = 2.0 * (self.length - s) / v;
                    out.push(Piece {
                        acc: -v / dur,
                        ..piece(dur)
                    });
                    (t, s, v) = (t + dur, self.length, 0.0);
                }
                None => {
                    if rest > 0.0 {
                        out.push(piece(rest));
                    }
                    (t, s, v) = (t + rest, stop.min(self.length), 0.0);
                }
            }
        }
        None
    }
}

/// When a drive first reaches `p` (its start: when it leaves; a drive without pieces never
/// leaves), s.
fn first_reach(drive: &[Piece], p: f64) -> f64 {
    if p <= 0.0 {
        return drive
            .iter()
            .find(|q| q.v0 > 0.0 || q.acc > 0.0)
            .map_or(0.0, |q| q.t0);
    }
    // (A drive only moves forward: the pieces' ends ascend.)
    let k = drive.partition_point(|q| q.at(q.dur).0 < p);
    match drive.get(k) {
        Some(q) => q.t0 + time_to(q.s0, q.v0, q.acc, p).clamp(0.0, q.dur),
        None => drive.last().map_or(0.0, Piece::end_time),
    }
}

/// When the robot of `drive` is committed past `p` for good: from then on it is at least
/// half its stopping distance (as [`Robot::reach`] reckons it) beyond
/// `p`, s. No later than [`first_reach`]; each piece is sampled, and the crossing bisected
/// to a microsecond.
fn first_commit(drive: &[Piece], robot: &Robot, p: f64) -> f64 {
    let reached = first_reach(drive, p);
    if p <= 0.0 {
        return reached;
    }
    let mid = |q: &Piece, tau: f64| {
        let (s, v) = q.at(tau);
        s + 0.5 * (robot.reach(s, v.max(0.0), q.acc) - s)
    };
    const SAMPLES: usize = 8;
    let mut t = reached;
    let before = drive.partition_point(|q| q.t0 < reached);
    for q in drive[..before].iter().rev() {
        let end = (reached - q.t0).min(q.dur);
        // From the end of the piece back: the last sample short of `p`.
        let mut hi = end;
        let mut found = None;
        for k in (0..=SAMPLES).rev() {
            let tau = end * k as f64 / SAMPLES as f64;
            if mid(q, tau) < p {
                found = Some(tau);
                break;
            }
            hi = tau;
        }
        match found {
            Some(mut lo) => {
                // (A microsecond: the commitment only makes room for the executor.)
                while hi - lo > 1e-6 {
                    let m = 0.5 * (lo + hi);
                    if mid(q, m) < p {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                return q.t0 + hi;
            }
            None => t = q.t0,
        }
    }
    t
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
    let m = w.positions.len();
    // Every robot has a node at its start and at its goal, a top speed and limits.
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
    let robots: Vec<Robot> = (0..m)
        .map(|i| Robot {
            vmax: w.speeds[i],
            accel: limits.accel[i],
            decel: limits.decel[i],
            length: *w.positions[i].last().unwrap_or(&0.0),
        })
        .collect();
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
    // Per node, the nodes it waits for; per node, the robots waiting for it.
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
    // Drives that wait ever longer for each other are deadlocked (a window that holds too
    // much, or waits for each other's commitments): a node this late means so.
    let alone = (0..m)
        .map(|i| {
            crate::timing::ramp::alone(
                robots[i].length,
                robots[i].vmax,
                robots[i].accel,
                robots[i].decel,
            )
        })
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
        let bound = |n: usize, at: &[f64]| -> Option<f64> {
            waits_for[n]
                .iter()
                .map(|&o| at[o as usize])
                .reduce(f64::max)
        };
        let depart = bound(offset[r], &at).unwrap_or(0.0);
        bounds.clear();
        for (k, &node) in w.positions[r].iter().enumerate().skip(1) {
            let n = offset[r] + k;
            let p = node - RESERVE.min(0.5 * node);
            if let Some(l) = bound(n, &at) {
                let c = bound(n, &commit).unwrap_or(l);
                match bounds.last_mut() {
                    Some(b) if p - b.p < window => {
                        b.l = b.l.max(l);
                        b.c = b.c.max(c);
                    }
                    _ => bounds.push(Bound { p, l, c }),
                }
            }
        }
        let drive = robots[r].drive(depart, &bounds)?;
        for (k, &p) in w.positions[r].iter().enumerate() {
            let n = offset[r] + k;
            let t = first_reach(&drive, p);
            let c = if waited_by[n].is_empty() {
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
                for &q in &waited_by[n] {
                    if !queued[q] {
                        queued[q] = true;
                        queue.push_back(q);
                    }
                }
            }
        }
        drives[r] = drive;
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(length: f64) -> Robot {
        Robot {
            vmax: 1.0,
            accel: 0.5,
            decel: 0.5,
            length,
        }
    }

    #[test]
    fn a_robot_without_waits_drives_its_trapezoid() {
        for length in [0.5, 2.0, 10.0] {
            let d = robot(length).drive(0.0, &[]).expect("a drive");
            let end = d.last().expect("pieces");
            let t = crate::timing::ramp::alone(length, 1.0, 0.5, 0.5);
            assert!(
                (end.end_time() - t).abs() < 1e-6,
                "{length}: {end:?} vs {t}"
            );
            assert!((end.at(end.dur).0 - length).abs() < 1e-12);
        }
    }

    /// A bound whose robot commits past its node just as it passes it.
    fn entry(p: f64, l: f64) -> Bound {
        Bound { p, l, c: l }
    }

    /// A bound whose robot was committed past its node from the start: only not passed
    /// before `l`.
    fn step(p: f64, l: f64) -> Bound {
        Bound { p, l, c: 0.0 }
    }

    #[test]
    fn a_committed_bound_that_binds_while_moving_is_passed_just_at_it() {
        // Alone the robot would pass 6 m at 7 s (2 s up to speed, 1 m, then 5 s); held to
        // 7.5 s by a robot committed past its node already, it brakes late, for sqrt(2) s
        // (half a second lost against cruising, at d / 4 tau^2), and passes just then at
        // 1 - sqrt(2) / 2 m/s.
        let r = robot(20.0);
        let d = r.drive(0.0, &[step(6.0, 7.5)]).expect("a drive");
        within_limits(&d, &r);
        let t = first_reach(&d, 6.0);
        assert!((t - 7.5).abs() < 1e-6, "passes 6 m at {t}");
        let v = d
            .iter()
            .find(|q| (q.end_time() - t).abs() < 1e-6)
            .map(|q| q.at(q.dur).1)
            .expect("a piece ends there");
        assert!(
            (v - (1.0 - 0.5f64.sqrt())).abs() < 1e-6,
            "still moving: {v}"
        );
    }

    #[test]
    fn a_committed_bound_held_long_is_waited_for_just_short_of_it() {
        let r = robot(20.0);
        let d = r.drive(0.0, &[step(6.0, 30.0)]).expect("a drive");
        within_limits(&d, &r);
        let rest = first_wait(&d);
        assert!(rest.s0 < 6.0 && rest.s0 > 6.0 - SHORT, "{rest:?}");
        assert!((rest.end_time() - 30.0).abs() < 1e-9);
    }

    /// The first piece at rest after the start.
    fn first_wait(d: &[Piece]) -> Piece {
        *d.iter()
            .find(|q| q.v0 == 0.0 && q.acc == 0.0 && q.t0 > 0.0)
            .expect("a wait")
    }

    /// Samples of a drive every millisecond: time, position, speed, acceleration.
    fn samples(d: &[Piece]) -> Vec<(f64, f64, f64, f64)> {
        let end = d.last().map_or(0.0, Piece::end_time);
        let mut out = Vec::new();
        let mut k = 0;
        for q in d {
            while (k as f64) * 1e-3 < q.end_time().min(end) {
                let t = k as f64 * 1e-3;
                let (s, v) = q.at(t - q.t0);
                out.push((t, s, v, q.acc));
                k += 1;
            }
        }
        out
    }

    /// Every limit kept: never faster than its top speed, never reversing, accelerations
    /// within the limits, continuous.
    fn within_limits(d: &[Piece], r: &Robot) {
        for w in d.windows(2) {
            let (s1, v1) = w[0].at(w[0].dur);
            assert!(
                (s1 - w[1].s0).abs() < 1e-9 && (v1 - w[1].v0).abs() < 1e-9,
                "{w:?}"
            );
            assert!((w[0].end_time() - w[1].t0).abs() < 1e-9, "{w:?}");
        }
        for q in d {
            let (_, v1) = q.at(q.dur);
            assert!(q.v0 >= -1e-12 && v1 >= -1e-9, "{q:?}");
            assert!(q.v0 <= r.vmax + 1e-12 && v1 <= r.vmax + 1e-9, "{q:?}");
            assert!(q.acc <= r.accel * (1.0 + 1e-9) && q.acc >= -r.decel * (1.0 + 1e-6));
        }
    }

    #[test]
    fn until_the_other_commits_a_robot_could_always_stop_short_of_the_node() {
        // Alone the robot would pass 6 m at 7 s (2 s up to speed, 1 m, then 5 s). Held to
        // 7.5 s, until then it must be able to stop short of 6 m as the executor reckons
        // (its reaction at the speed it may reach, then braking, and the reserve): it
        // brakes early, passes 6 m after 7.5 s, and never stops.
        let r = robot(20.0);
        let d = r.drive(0.0, &[entry(6.0, 7.5)]).expect("a drive");
        within_limits(&d, &r);
        let all = samples(&d);
        for &(t, s, v, acc) in &all {
            if t < 7.5 {
                assert!(r.reach(s, v, acc) <= 6.0 + 1e-9, "at {t}: {s} m, {v} m/s");
            }
        }
        let t = first_reach(&d, 6.0);
        assert!(t > 7.5 && t < 9.0, "passes 6 m at {t}");
        assert!(
            all.iter().all(|&(t, _, v, _)| t < 0.1 || v > 0.0),
            "it never stops on the way"
        );
        let end = d.last().expect("pieces");
        assert!((end.at(end.dur).0 - 20.0).abs() < 1e-9);
    }

    #[test]
    fn a_robot_held_long_rests_short_of_the_node_and_leaves_at_its_bound() {
        let r = robot(20.0);
        let d = r.drive(0.0, &[entry(6.0, 30.0)]).expect("a drive");
        within_limits(&d, &r);
        let rest = first_wait(&d);
        // Short of 6 m by the reserve and what setting off would take, within 0.2 m.
        assert!(
            r.reach(rest.s0, 0.0, r.accel) <= 6.0 && rest.s0 > 5.8,
            "{rest:?}"
        );
        assert!((rest.end_time() - 30.0).abs() < 1e-9);
        let t = first_reach(&d, 6.0);
        assert!(t > 30.0 && t < 31.0, "{t}");
        // From there on, the robot alone from rest to its goal.
        let end = d.last().expect("pieces").end_time();
        let alone = crate::timing::ramp::alone(20.0 - rest.s0, 1.0, 0.5, 0.5);
        assert!((end - 30.0 - alone).abs() < 1e-3, "{end}");
    }

    #[test]
    fn a_bound_on_the_goal_holds_the_robot_short_of_it_and_it_still_ends_there() {
        // Alone it would be at its goal (6 m) at 8 s; held to 20 s it rests short of it,
        // and ends on it exactly, at rest.
        let r = robot(6.0);
        let d = r.drive(0.0, &[entry(6.0, 20.0)]).expect("a drive");
        within_limits(&d, &r);
        let t = first_reach(&d, 6.0);
        assert!(t > 20.0 && t < 21.5, "reaches its goal at {t}");
        let end = d.last().expect("pieces");
        let (s, v) = end.at(end.dur);
        assert!((s - 6.0).abs() < 1e-12 && v.abs() < 1e-9, "{end:?}");
        // And within a fleet: the wait of robot 1's goal for robot 0's is kept.
        let w = Waits {
            positions: vec![vec![0.0, 10.0], vec![0.0, 2.0]],
            waits: vec![(3, 1)],
            speeds: vec![1.0, 1.0],
            least: vec![0.0, 10.0, 0.0, 2.0],
        };
        let limits = Limits {
            accel: vec![0.5; 2],
            decel: vec![0.5; 2],
        };
        let p = pace(&w, &limits, 100).expect("a profile");
        let alone = crate::timing::ramp::alone(10.0, 1.0, 0.5, 0.5);
        let mut x = [0.0; 2];
        p.state_at(alone - 1e-3, &mut x);
        assert!(
            x[1] < 2.0,
            "robot 1 is on its goal before robot 0 is on its: {x:?}"
        );
        assert!(
            p.makespan() > alone && p.makespan() < alone + 1.5,
            "{}",
            p.makespan()
        );
    }

    #[test]
    fn a_stop_on_a_node_within_rounding_is_read_as_reaching_it() {
        // From 1 m/s braking at 0.5 m/s^2 a robot stops 1 m on: a node there is reached,
        // at rest, after 2 s, however the rounding falls.
        for p in [1.0, 1.0 - 1e-15, 1.0 + 1e-15] {
            let t = time_to(0.0, 1.0, -0.5, p);
            assert!((t - 2.0).abs() < 1e-6, "{p}: {t}");
        }
        assert_eq!(time_to(0.0, 1.0, -0.5, 1.001), f64::INFINITY);
    }

    #[test]
    fn malformed_waits_give_no_profile_and_no_panic() {
        let limits = Limits {
            accel: vec![0.5; 2],
            decel: vec![0.5; 2],
        };
        let good = Waits {
            positions: vec![vec![0.0, 3.0], vec![0.0, 3.0]],
            waits: vec![(3, 1)],
            speeds: vec![1.0, 1.0],
            least: vec![0.0, 3.0, 0.0, 3.0],
        };
        assert!(pace(&good, &limits, 100).is_some());
        let empty = Waits {
            positions: vec![vec![0.0, 3.0], vec![]],
            least: vec![0.0, 3.0],
            waits: vec![],
            ..good.clone()
        };
        assert!(pace(&empty, &limits, 100).is_none());
        for v in [0.0, -1.0, f64::NAN] {
            let slow = Waits {
                speeds: vec![1.0, v],
                ..good.clone()
            };
            assert!(pace(&slow, &limits, 100).is_none(), "{v}");
        }
        let out_of_range = Waits {
            waits: vec![(9, 1)],
            ..good.clone()
        };
        assert!(pace(&out_of_range, &limits, 100).is_none());
    }

    #[test]
    fn a_wait_at_the_start_delays_the_departure() {
        let w = Waits {
            positions: vec![vec![0.0, 3.0, 10.0], vec![0.0, 10.0]],
            waits: vec![(3, 1)],
            speeds: vec![1.0, 1.0],
            least: vec![0.0, 3.0, 10.0, 3.0, 13.0],
        };
        let limits = Limits {
            accel: vec![0.5; 2],
            decel: vec![0.5; 2],
        };
        let p = pace(&w, &limits, 100).expect("a profile");
        // Robot 0 reaches 3 m at 4 s (2 s and 1 m to speed, 2 m at speed), robot 1 leaves
        // then.
        let mut s = [0.0; 2];
        p.state_at(3.999, &mut s);
        assert_eq!(s[1], 0.0);
        p.state_at(4.001, &mut s);
        assert!(s[1] > 0.0);
        let alone = crate::timing::ramp::alone(10.0, 1.0, 0.5, 0.5);
        assert!(
            (p.makespan() - 4.0 - alone).abs() < 1e-6,
            "{}",
            p.makespan()
        );
    }
}
