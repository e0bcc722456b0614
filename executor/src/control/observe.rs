//! What a cycle sees: the robots' estimated states and where each would stand if told to
//! stop now, and the checks of each robot's reports (silent, stale, malformed, lost,
//! relocalised, disobeying).

use paracord_shared::geometry::Pose;
use paracord_shared::msg::{DriverStatus, HoldCause};
use paracord_shared::MAX_ROBOTS;

use super::estimates::stated_or;
use super::monitor::stopping_distance;
use super::{Executor, AT_REST};

/// Reports in a row past its stopping point that make a robot told to stand disobedient.
const DISOBEY_CYCLES: u8 = 3;
/// A position that moves less than this between two reports stands, m.
const STILL: f64 = 0.002;

/// What one cycle sees at the robots' estimated states.
pub(super) struct Seen {
    /// Arc length per robot (0 without feedback).
    pub(super) s: [f64; MAX_ROBOTS],
    /// Signed lateral error per robot, m.
    pub(super) lateral: [f64; MAX_ROBOTS],
    /// Heading error per robot, as reported, rad.
    pub(super) heading: [f64; MAX_ROBOTS],
    /// Standard deviation of the reported heading per robot, rad.
    pub(super) heading_sigma: [f64; MAX_ROBOTS],
    /// Standard deviation of each robot's position estimate (each axis), m.
    pub(super) sigma: [f64; MAX_ROBOTS],
    /// Reported speed per robot, m/s.
    pub(super) v: [f64; MAX_ROBOTS],
    /// Estimated poses.
    pub(super) poses: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Poses after each robot's stopping distance.
    pub(super) stops: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Poses half way there (two robots that pass corner to corner come closest on the
    /// way, not at its ends).
    pub(super) mids: heapless::Vec<Pose, MAX_ROBOTS>,
    /// Path curvature at each robot's s.
    pub(super) curvature: [f64; MAX_ROBOTS],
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
    /// The standard deviation of the estimate it was measured from, m.
    pub(super) sigma: f64,
    /// How much further it may have gone unseen before it was told, m (a robot held
    /// alone for silence, at its last measured speed for the feedback timeout).
    pub(super) unseen: f64,
    pub(super) last_x: f64,
    pub(super) last_y: f64,
}

impl StandOrder {
    pub(super) fn at(
        s: f64,
        p: paracord_shared::geometry::Vec2,
        speed: f64,
        sigma: f64,
    ) -> StandOrder {
        StandOrder {
            s,
            x: p.x,
            y: p.y,
            speed,
            sigma,
            unseen: 0.0,
            last_x: p.x,
            last_y: p.y,
        }
    }
}

impl Executor {
    pub(super) fn feedback_fault(&self, now_ns: u64) -> Option<HoldCause> {
        // A robot that drives while told to stand is named first: it is the one whose
        // motion the others' hold must be about, whatever else is wrong.
        if let Some(i) = (0..self.schedule.dim()).find(|&i| self.robots[i].disobeying) {
            return Some(HoldCause::Disobeying(i));
        }
        // Robots held alone (with passing orders) do not hold the fleet.
        (0..self.schedule.dim())
            .filter(|&i| self.robots[i].isolated.is_none())
            .find_map(|i| self.robot_fault(i, now_ns))
    }

    /// What is wrong with robot `i`'s reports at `now_ns`, if anything (the first of:
    /// none yet, malformed, stale, driver fault, lost, relocalising, replaced).
    pub(super) fn robot_fault(&self, i: usize, now_ns: u64) -> Option<HoldCause> {
        let timeout_ns = (self.config.feedback_timeout * 1e9) as u64;
        let Some(fb) = self.robots[i].latest else {
            return Some(HoldCause::NoFeedback(i));
        };
        if !fb.is_well_formed() || fb.robot as usize != i {
            return Some(HoldCause::Malformed(i));
        }
        if now_ns.saturating_sub(self.robots[i].fresh_ns) > timeout_ns {
            return Some(HoldCause::StaleFeedback(i));
        }
        if DriverStatus::from_code(fb.status) == Some(DriverStatus::Fault) {
            return Some(HoldCause::DriverFault(i));
        }
        if self.estimates.lost(i) {
            return Some(HoldCause::Lost(i));
        }
        if self.estimates.relocalising(i, now_ns) {
            return Some(HoldCause::Relocalised(i));
        }
        if self.robots[i].replaced {
            return Some(HoldCause::Replaced(i));
        }
        None
    }

    /// Disobedience: a robot told to stand that has gone further than it can take to stop
    /// (plus the tolerance). It is forgiven once it stands still.
    pub(super) fn check_stand(&mut self, i: usize, seen: &Seen) {
        // A jump of the report is not a drive (and is held for already).
        let Some(order) = self.robots[i].stand.filter(|_| !self.estimates.lost(i)) else {
            return;
        };
        // One look per report, not per cycle.
        if self.robots[i].beyond_report == self.robots[i].reports {
            return;
        }
        self.robots[i].beyond_report = self.robots[i].reports;
        let vmax = self.schedule.max_speeds[i];
        // How far it went: along the path, or straight (past an end of the path s stops).
        let p = seen.poses[i].position;
        let went = (seen.s[i] - order.s)
            .abs()
            .max(((p.x - order.x).powi(2) + (p.y - order.y).powi(2)).sqrt());
        if self.robots[i].disobeying {
            // Forgiven once it reports standing and its position stands too.
            let still = (p.x - order.last_x).hypot(p.y - order.last_y) < STILL;
            if seen.v[i].abs() < AT_REST * vmax && still {
                self.robots[i].disobeying = false;
                self.robots[i].beyond = 0;
                self.robots[i].stand = Some(StandOrder::at(seen.s[i], p, 0.0, seen.sigma[i]));
            } else if let Some(o) = self.robots[i].stand.as_mut() {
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
            + order.unseen
            + self.config.disobey_tolerance
            // Both ends are estimates: where it stood when told (at the start one report's
            // noise) and where it is now.
            + self.config.uncertainty_k * order.sigma.hypot(seen.sigma[i]);
        // Past it in DISOBEY_CYCLES reports in a row: one noisy report is no drive.
        if went > allowed {
            self.robots[i].beyond = self.robots[i].beyond.saturating_add(1);
        } else {
            self.robots[i].beyond = 0;
        }
        if self.robots[i].beyond >= DISOBEY_CYCLES {
            self.robots[i].disobeying = true;
        }
        if let Some(o) = self.robots[i].stand.as_mut() {
            o.last_x = p.x;
            o.last_y = p.y;
        }
    }

    /// The robots' estimated states, and where each would stand if told to stop now.
    pub(super) fn see(&self, now_ns: u64) -> Seen {
        let m = self.schedule.dim();
        let mut seen = Seen {
            s: [0.0; MAX_ROBOTS],
            lateral: [0.0; MAX_ROBOTS],
            heading: [0.0; MAX_ROBOTS],
            heading_sigma: [0.0; MAX_ROBOTS],
            sigma: [0.0; MAX_ROBOTS],
            v: [0.0; MAX_ROBOTS],
            poses: heapless::Vec::new(),
            stops: heapless::Vec::new(),
            mids: heapless::Vec::new(),
            curvature: [0.0; MAX_ROBOTS],
        };
        let reaction = self.config.reaction();
        for i in 0..m {
            let path = &self.schedule.paths[i];
            let fb = self.robots[i].latest.filter(|f| f.is_well_formed());
            // The estimate, moved on to now (so the measurement's age is in it), at the
            // newest report's heading and speed.
            // A robot held alone for silence stands where it was last measured (it was
            // told to stand): not moved on with its speed.
            let frozen = super::isolate::frozen(self.robots[i].isolated);
            let est = fb.and_then(|f| {
                if frozen {
                    self.estimates.measured(i, path, f.heading_error)
                } else {
                    self.estimates.at(i, path, now_ns, f.heading_error)
                }
            });
            let pose = match (fb, est) {
                (Some(f), Some(e)) => {
                    seen.s[i] = e.s;
                    seen.lateral[i] = e.lateral;
                    seen.heading[i] = f.heading_error;
                    seen.heading_sigma[i] =
                        stated_or(f.heading_sigma, self.estimates.configured_heading_sigma(i));
                    seen.sigma[i] = e.sigma;
                    seen.v[i] = f.v;
                    e.pose
                }
                _ => path.pose(0.0),
            };
            seen.curvature[i] = path.curvature(seen.s[i]);
            let d = if frozen {
                // As far on as it could have gone since: at its measured speed until it
                // was found silent and for the reaction time, then braking.
                let v = seen.v[i];
                stopping_distance(v, v, self.limits.decel[i], reaction)
                    + v * self.config.feedback_timeout
            } else {
                // From its speed now, had it obeyed the commands since it was measured.
                let measured_ns = self.estimates.measured_ns(i);
                let v = self.obeyed.speed_now(i, seen.v[i], measured_ns, reaction);
                stopping_distance(v, self.robots[i].last_cmd, self.limits.decel[i], reaction)
            };
            // Moved on from the estimated pose by the path's own displacement, extended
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
