//! Planning one mission into a running fleet: the robot's path fixed, every other robot's
//! motion committed, find the earliest departure from the station (and, where the way is
//! blocked, the places to wait on the way) that keeps the margin to every robot at every
//! moment.
//!
//! The robot drives rest to rest between the places it stops at: its station (where it
//! turns on the spot first, when it must) and, when a drive to the end would meet another
//! robot, the last candidate point before the meeting, where it waits until the way is
//! clear. Candidates are the end of the turn and points every [`STOP_SPACING`] along the
//! route. Standing at a point is checked as carefully as driving: a robot that would wait
//! in another's way waits further back instead, and at its station at the latest, which
//! is always safe once every committed motion has ended (parked robots block no route and
//! nobody is sent into an occupied station). The work is bounded ([`MAX_DRIVES`] drives
//! checked); past it the robot waits at its station for every committed motion to end.

use paracord_shared::footprint::{collides, Footprint};
use paracord_shared::path::Path;

use super::motion::{Drive, Motion};

/// Candidate stops along the route, m apart.
pub const STOP_SPACING: f64 = 0.5;
/// How much later a departure is tried when one meets another robot, s.
pub const DEPARTURE_STEP: f64 = 0.25;
/// The most drives checked for one mission.
pub const MAX_DRIVES: usize = 600;

/// Another robot as the planner sees it: its path, footprint and committed motion.
pub struct Other<'a> {
    /// Path.
    pub path: &'a Path,
    /// Footprint.
    pub footprint: &'a Footprint,
    /// Committed motion.
    pub motion: &'a Motion,
}

/// The robot being planned.
pub struct Planned<'a> {
    /// Its path (for this mission).
    pub path: &'a Path,
    /// Footprint.
    pub footprint: &'a Footprint,
    /// Limits.
    pub drive: Drive,
    /// Where the turn on the spot at the start ends (0 without one), m.
    pub pivot_end: f64,
}

/// What was planned: the motion and how much work it took.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The robot's motion: at rest at 0 until it leaves, at rest at the path's end after.
    pub motion: Motion,
    /// Drives checked.
    pub drives: usize,
    /// True when the bound on the work was reached and the robot waits for every committed
    /// motion to end.
    pub fell_back: bool,
}

struct Search<'a> {
    me: &'a Planned<'a>,
    others: &'a [Other<'a>],
    margin: f64,
    step: f64,
    stops: Vec<f64>,
    drives: usize,
    /// When every committed motion has ended, s.
    settled: f64,
}

impl Search<'_> {
    /// True when the robot at `s` at time `t` keeps the margin to every other robot.
    fn free(&self, s: f64, t: f64) -> bool {
        let pose = self.me.path.pose(s);
        let mine = self.me.footprint.place(&pose);
        let r = self.me.footprint.radius();
        self.others.iter().all(|o| {
            let q = o.path.pose(o.motion.at(t).0);
            if (q.position - pose.position).norm() > r + o.footprint.radius() + self.margin {
                return true;
            }
            !collides(&mine, &o.footprint.place(&q), self.margin)
        })
    }

    /// The first position at which the motion meets another robot between `t0` and `t1`
    /// (sampled where the robot moves at most `step`, and every 0.05 s standing), or
    /// `None`.
    fn first_meeting(&self, m: &Motion, t0: f64, t1: f64) -> Option<f64> {
        let dt = (self.step / self.me.drive.max_speed).min(0.05);
        let n = ((t1 - t0) / dt).ceil().max(1.0) as usize;
        (0..=n)
            .map(|k| t0 + (t1 - t0) * k as f64 / n as f64)
            .find_map(|t| {
                let s = m.at(t).0;
                (!self.free(s, t)).then_some(s)
            })
    }

    /// The motion leaving the station at `dep` through `legs` (each a stop and the wait
    /// there).
    fn build(&self, dep: f64, legs: &[(f64, f64)]) -> Motion {
        Motion::drives(0.0, dep, legs, &self.me.drive)
    }

    /// The robot at stop `from`, at rest there since `since`, reached by leaving the
    /// station at `dep` through `legs` (the last one's wait still open): the motion that
    /// reaches the end, or `None` when waiting at `from` stops being safe before one is
    /// found (or the work runs out).
    fn onward(&mut self, from: usize, dep: f64, legs: &[(f64, f64)], since: f64) -> Option<Motion> {
        let last = self.stops.len() - 1;
        let mut leave = since;
        while leave <= self.settled + DEPARTURE_STEP && self.drives < MAX_DRIVES {
            // Leaving `from` at `leave`: from the station, that is the departure.
            let (d, mut l) = if legs.is_empty() {
                (leave, Vec::new())
            } else {
                let mut l = legs.to_vec();
                if let Some(w) = l.last_mut() {
                    w.1 = leave - since;
                }
                (dep, l)
            };
            // Waiting must be safe, at the station too (a robot bound for it may come).
            if leave > since
                && self
                    .first_meeting(&self.build(d, &l), since, leave)
                    .is_some()
            {
                return None;
            }
            // A turn on the spot ends at rest: from the station it is the only way on.
            let mut target = if from == 0 && self.me.pivot_end > 0.0 {
                1
            } else {
                last
            };
            while target > from && self.drives < MAX_DRIVES {
                self.drives += 1;
                l.push((self.stops[target], 0.0));
                let candidate = self.build(d, &l);
                let arrive = candidate.end_time;
                // At the end it stays: safe while every committed motion goes on.
                let horizon = if target == last {
                    self.settled.max(arrive) + 1.0
                } else {
                    arrive
                };
                let meeting = self.first_meeting(&candidate, leave, horizon);
                match meeting {
                    None if target == last => return Some(candidate),
                    None => {
                        if let Some(m) = self.onward(target, d, &l, arrive) {
                            return Some(m);
                        }
                        // Waiting there is not safe: stop short of it.
                        target -= 1;
                    }
                    Some(hit) => {
                        // The last stop well before the meeting point, or none.
                        let back = 2.0 * self.me.footprint.radius() + self.margin;
                        target = (from + 1..target)
                            .rev()
                            .find(|&k| self.stops[k] <= hit - back)
                            .unwrap_or(from);
                    }
                }
                l.pop();
            }
            leave += DEPARTURE_STEP;
        }
        None
    }
}

/// Plans robot `me`'s drive along its path, leaving its station no earlier than `ready`,
/// around the committed motions of `others`, keeping `margin`, checked every `step` of
/// motion.
pub fn plan(me: &Planned, others: &[Other], ready: f64, margin: f64, step: f64) -> Plan {
    let length = me.path.length();
    let mut stops = vec![0.0];
    if me.pivot_end > 0.0 {
        stops.push(me.pivot_end);
    }
    let mut s = me.pivot_end + STOP_SPACING;
    while s < length - STOP_SPACING / 2.0 {
        stops.push(s);
        s += STOP_SPACING;
    }
    stops.push(length);
    let settled = others
        .iter()
        .map(|o| o.motion.end_time)
        .fold(ready, f64::max);
    let mut search = Search {
        me,
        others,
        margin,
        step,
        stops,
        drives: 0,
        settled,
    };
    if let Some(motion) = search.onward(0, ready, &[], ready) {
        return Plan {
            motion,
            drives: search.drives,
            fell_back: false,
        };
    }
    // Past the bound: wait for every committed motion to end, then drive.
    let mut legs = Vec::new();
    if me.pivot_end > 0.0 {
        legs.push((me.pivot_end, 0.0));
    }
    legs.push((length, 0.0));
    Plan {
        motion: Motion::drives(0.0, settled + DEPARTURE_STEP, &legs, &me.drive),
        drives: search.drives,
        fell_back: true,
    }
}
