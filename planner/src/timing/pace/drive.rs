//! One robot's drive within its limits: latest braking, bound by bound (see the module
//! docs of [`super`]), and when a drive reaches and is committed past a position.

use super::{INSTANT, REACTION};

/// A robot at rest this close short of a node whose bound has not passed waits for it, m.
pub(super) const SHORT: f64 = 1e-6;

/// A piece of one robot's drive: from `(t0, s0, v0)` at constant acceleration `acc` for
/// `dur`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Piece {
    pub(super) t0: f64,
    pub(super) s0: f64,
    pub(super) v0: f64,
    pub(super) acc: f64,
    pub(super) dur: f64,
}

impl Piece {
    /// Position and velocity `tau` into the piece.
    pub(super) fn at(&self, tau: f64) -> (f64, f64) {
        (
            self.s0 + self.v0 * tau + 0.5 * self.acc * tau * tau,
            self.v0 + self.acc * tau,
        )
    }

    /// When the piece ends, s.
    pub(super) fn end_time(&self) -> f64 {
        self.t0 + self.dur
    }
}

/// Time from `s0` at speed `v0` and constant acceleration `acc` until position `p`
/// (`p > s0`), or infinity if it never gets there. Braking to rest within a rounding error
/// of `p` counts as getting there (at rest), so that a stop on a node is never read as
/// stopping short of it.
pub(super) fn time_to(s0: f64, v0: f64, acc: f64, p: f64) -> f64 {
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
pub(super) struct Robot {
    /// Top speed, m/s.
    pub(super) vmax: f64,
    /// Acceleration limit, m/s^2.
    pub(super) accel: f64,
    /// Deceleration limit, m/s^2.
    pub(super) decel: f64,
    /// Path length, m.
    pub(super) length: f64,
}

/// A node of a robot's path it may not pass before time `l` (when the nodes it waits for
/// are passed), and must be able to stop short of, as the executor reckons
/// ([`Robot::reach`]), until `c` (when the robots it waits for are committed past their
/// nodes: the midpoint of their stopping beyond them for good, so that an executor that stops the
/// fleet finds the pair clear now, half way and stopped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Bound {
    /// The node, m along the path.
    pub(super) p: f64,
    /// When it may be passed, s.
    pub(super) l: f64,
    /// Until when the robot must be able to stop short of it, s.
    pub(super) c: f64,
}

impl Robot {
    /// Where braking from `(s, v)` comes to rest.
    fn stop(&self, s: f64, v: f64) -> f64 {
        s + v * v / (2.0 * self.decel)
    }

    /// Where the executor reckons the robot at `(s, v)`, accelerating at `acc`, would
    /// stand if it were told to stop now ([`REACTION`] at the speed it may reach by then,
    /// then braking at its limit).
    pub(super) fn reach(&self, s: f64, v: f64, acc: f64) -> f64 {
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
    /// get there in a bounded number of pieces. Each round waits at rest while setting off
    /// would break a bound ([`Robot::hold`]), speeds up or cruises while the bounds are kept
    /// ([`Robot::speed_up`]), and else brakes ([`Robot::brake`]).
    pub(super) fn drive(&self, depart: f64, bounds: &[Bound]) -> Option<Vec<Piece>> {
        let mut out = Vec::new();
        let mut now = Now {
            t: 0.0,
            s: 0.0,
            v: 0.0,
        };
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
            now.t = depart;
        }
        for _ in 0..16 * (bounds.len() + 4) {
            if now.v <= 0.0 && self.hold(&mut now, bounds, &mut out) {
                return Some(out);
            }
            if self.speed_up(&mut now, bounds, &mut out) {
                continue;
            }
            self.brake(&mut now, bounds, &mut out)?;
        }
        None
    }

    /// At rest where setting off would soon break a bound that has not passed (the goal's
    /// too): waits for it. (A robot that braked for a bound rests about its reaction
    /// distance short of where it may reach; it does not set off again for less than
    /// that.) True when the robot is then at its goal, crept onto it ([`Robot::creep`]):
    /// the drive ends.
    fn hold(&self, now: &mut Now, bounds: &[Bound], out: &mut Vec<Piece>) -> bool {
        let Now { mut t, s, .. } = *now;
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
        now.t = t;
        if s >= self.length - SHORT {
            self.creep(t, s, out);
            return true;
        }
        false
    }

    /// Speeds up, or cruises, for as long as the bounds are kept (the switching instant
    /// bisected to [`INSTANT`]); true when the whole phase is kept (to top speed, or
    /// cruising to the goal), false when the robot must brake next.
    fn speed_up(&self, now: &mut Now, bounds: &[Bound], out: &mut Vec<Piece>) -> bool {
        let Now {
            mut t,
            mut s,
            mut v,
        } = *now;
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
        *now = Now { t, s, v };
        whole
    }

    /// Brakes (which only shrinks the reach): to rest; or to the first node ahead whose
    /// bound has not passed (and looks again there); or until the next commitment within
    /// reach of a robot at top speed (and looks again then). At rest and unable to set
    /// off, waits until the next bound passes; `None` when none will.
    fn brake(&self, now: &mut Now, bounds: &[Bound], out: &mut Vec<Piece>) -> Option<()> {
        let Now {
            mut t,
            mut s,
            mut v,
        } = *now;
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
            now.t = next;
            return Some(());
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
        *now = Now { t, s, v };
        Some(())
    }
}

/// Where a drive has got to: time, position and speed.
#[derive(Clone, Copy, Debug)]
struct Now {
    t: f64,
    s: f64,
    v: f64,
}

/// When a drive first reaches `p` (its start: when it leaves; a drive without pieces never
/// leaves), s.
pub(super) fn first_reach(drive: &[Piece], p: f64) -> f64 {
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
pub(super) fn first_commit(drive: &[Piece], robot: &Robot, p: f64) -> f64 {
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
