//! What a cycle sees: the robots' reported states and where each would stand if told to
//! stop now, and the checks of each report (silent, stale, malformed, implausible,
//! disobeying).

use paracord_shared::geometry::Pose;
use paracord_shared::msg::{DriverStatus, Feedback, HoldCause};
use paracord_shared::MAX_ROBOTS;

use super::monitor::stopping_distance;
use super::{Executor, AT_REST};

/// Reports in a row past its stopping point that make a robot told to stand disobedient.
const DISOBEY_CYCLES: u8 = 3;
/// A position that moves less than this between two reports stands, m.
const STILL: f64 = 0.002;

/// What one cycle sees at the robots' reported states.
pub(super) struct Seen {
    /// Arc length per robot (0 without feedback).
    pub(super) s: [f64; MAX_ROBOTS],
    /// Signed lateral error per robot, m.
    pub(super) lateral: [f64; MAX_ROBOTS],
    /// Heading error per robot, rad.
    pub(super) heading: [f64; MAX_ROBOTS],
    /// Reported speed per robot, m/s.
    pub(super) v: [f64; MAX_ROBOTS],
    /// Reported poses.
    pub(super) poses: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Poses after each robot's stopping distance.
    pub(super) stops: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Poses half way there (two robots that pass corner to corner come closest on the
    /// way, not at its ends).
    pub(super) mids: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Path curvature at each robot's s.
    pub(super) curvature: [f64; MAX_ROBOTS],
    /// How old each robot's report is, s (0 without one).
    pub(super) age: [f64; MAX_ROBOTS],
}

/// `pose` moved on by the displacement of `path` from `s` to `s + d` (beyond the ends:
/// along the end tangents), and turned as the path turns.
fn displaced(path: &paracord_shared::path::Path, pose: &Pose, s: f64, d: f64) -> Pose {
    let len = path.length();
    let at = |x: f64| {
        let c = x.clamp(0.0, len);
        let p = path.pose(c);
        (p.position + p.tangent * (x - c), p.heading)
    };
    let (a, ha) = at(s);
    let (b, hb) = at(s + d);
    Pose::new(pose.position + (b - a), pose.heading + (hb - ha))
}

/// A robot told to stand: where it was, how fast it went, since when.
#[derive(Clone, Copy, Debug)]
pub(super) struct StandOrder {
    pub(super) s: f64,
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) speed: f64,
    pub(super) last_x: f64,
    pub(super) last_y: f64,
}

impl StandOrder {
    pub(super) fn at(s: f64, p: paracord_shared::geometry::Vec2, speed: f64) -> StandOrder {
        StandOrder {
            s,
            x: p.x,
            y: p.y,
            speed,
            last_x: p.x,
            last_y: p.y,
        }
    }
}

impl Executor {
    pub(super) fn feedback_fault(&self, now_ns: u64) -> Option<HoldCause> {
        let timeout_ns = (self.config.feedback_timeout * 1e9) as u64;
        // A robot that drives while told to stand is named first: it is the one whose
        // motion the others' hold must be about, whatever else is wrong.
        if let Some(i) = (0..self.schedule.dim()).find(|&i| self.disobeying[i]) {
            return Some(HoldCause::Disobeying(i));
        }
        for i in 0..self.schedule.dim() {
            let Some(fb) = self.latest[i] else {
                return Some(HoldCause::NoFeedback(i));
            };
            if !fb.is_well_formed() || fb.robot as usize != i {
                return Some(HoldCause::Malformed(i));
            }
            if now_ns.saturating_sub(self.fresh_ns[i]) > timeout_ns {
                return Some(HoldCause::StaleFeedback(i));
            }
            if DriverStatus::from_code(fb.status) == Some(DriverStatus::Fault) {
                return Some(HoldCause::DriverFault(i));
            }
            if self.implausible[i] {
                return Some(HoldCause::Implausible(i));
            }
            if self.replaced[i] {
                return Some(HoldCause::Replaced(i));
            }
        }
        None
    }

    /// A new report `new` of robot `i` after `old`: implausible when s or the pose moved
    /// further than 1.5 times the top speed allows in the time between them.
    pub(super) fn check_motion(
        &mut self,
        i: usize,
        old: &Feedback,
        old_at: u64,
        new: &Feedback,
        now_ns: u64,
    ) {
        if !(old.is_well_formed() && new.is_well_formed())
            || old.robot as usize != i
            || new.robot as usize != i
        {
            return;
        }
        // The driver's own time between the two, but never more than they arrived apart
        // (plus a second): a driver's clock that jumps cannot excuse a jump.
        let arrived = now_ns.saturating_sub(old_at) as f64 * 1e-9;
        let dt = if new.time_ns > old.time_ns {
            ((new.time_ns - old.time_ns) as f64 * 1e-9).min(arrived + 1.0)
        } else {
            arrived
        };
        let allowed = 1.5 * self.schedule.max_speeds[i] * dt.min(10.0) + self.config.jump_tolerance;
        let moved = ((new.x - old.x).powi(2) + (new.y - old.y).powi(2)).sqrt();
        if (new.s - old.s).abs() > allowed || moved > allowed {
            self.implausible[i] = true;
        }
    }

    /// Disobedience: a robot told to stand that has gone further than it can take to stop
    /// (plus the tolerance). It is forgiven once it stands still.
    pub(super) fn check_stand(&mut self, i: usize, seen: &Seen) {
        // A jump of the report is not a drive (and is held for already).
        let Some(order) = self.stand[i].filter(|_| !self.implausible[i]) else {
            return;
        };
        // One look per report, not per cycle.
        if self.beyond_report[i] == self.reports[i] {
            return;
        }
        self.beyond_report[i] = self.reports[i];
        let vmax = self.schedule.max_speeds[i];
        // How far it went: along the path, or straight (past an end of the path s stops).
        let p = seen.poses[i].position;
        let went = (seen.s[i] - order.s)
            .abs()
            .max(((p.x - order.x).powi(2) + (p.y - order.y).powi(2)).sqrt());
        if self.disobeying[i] {
            // Forgiven once it reports standing and its position stands too.
            let still = (p.x - order.last_x).hypot(p.y - order.last_y) < STILL;
            if seen.v[i].abs() < AT_REST * vmax && still {
                self.disobeying[i] = false;
                self.beyond[i] = 0;
                self.stand[i] = Some(StandOrder::at(seen.s[i], p, 0.0));
            } else if let Some(o) = self.stand[i].as_mut() {
                o.last_x = p.x;
                o.last_y = p.y;
            }
            return;
        }
        let allowed = stopping_distance(
            order.speed,
            order.speed,
            self.limits.decel[i],
            self.config.reaction(),
        )
        .abs()
            + self.config.disobey_tolerance;
        // Past it in DISOBEY_CYCLES reports in a row: one noisy report is no drive.
        if went > allowed {
            self.beyond[i] = self.beyond[i].saturating_add(1);
        } else {
            self.beyond[i] = 0;
        }
        if self.beyond[i] >= DISOBEY_CYCLES {
            self.disobeying[i] = true;
        }
        if let Some(o) = self.stand[i].as_mut() {
            o.last_x = p.x;
            o.last_y = p.y;
        }
    }

    /// The robots' reported states, and where each would stand if told to stop now.
    pub(super) fn see(&self, now_ns: u64) -> Seen {
        let m = self.schedule.dim();
        let mut seen = Seen {
            s: [0.0; MAX_ROBOTS],
            lateral: [0.0; MAX_ROBOTS],
            heading: [0.0; MAX_ROBOTS],
            v: [0.0; MAX_ROBOTS],
            poses: heapless::Vec::new(),
            stops: heapless::Vec::new(),
            mids: heapless::Vec::new(),
            curvature: [0.0; MAX_ROBOTS],
            age: [0.0; MAX_ROBOTS],
        };
        let reaction = self.config.reaction();
        for i in 0..m {
            let path = &self.schedule.paths[i];
            let fb = self.latest[i].filter(|f| f.is_well_formed());
            let (pose, age) = match fb {
                Some(f) => {
                    seen.s[i] = f.s.clamp(0.0, path.length());
                    seen.lateral[i] = f.lateral;
                    seen.heading[i] = f.heading_error;
                    seen.v[i] = f.v;
                    // How old the measurement is: since it arrived, or since it was taken
                    // when the driver's clock is the executor's (one machine).
                    let arrived = now_ns.saturating_sub(self.fresh_ns[i]);
                    let taken = now_ns.saturating_sub(f.time_ns);
                    (f.pose(), (arrived.max(taken) as f64 * 1e-9).min(1.0))
                }
                None => (path.pose(0.0), 0.0),
            };
            seen.curvature[i] = path.curvature(seen.s[i]);
            seen.age[i] = age;
            let d = stopping_distance(
                seen.v[i],
                self.last_cmd[i],
                self.limits.decel[i],
                reaction + age,
            );
            // Moved on from the reported pose by the path's own displacement, extended
            // along the end tangents, so that a robot at or past an end of its path still
            // moves on in the prediction.
            let stop = displaced(path, &pose, seen.s[i], d);
            let _ = seen.mids.push(displaced(path, &pose, seen.s[i], d / 2.0));
            let _ = seen.poses.push(pose);
            let _ = seen.stops.push(stop);
        }
        seen
    }
}
