//! Each robot's position estimate ([`paracord_shared::estimate`]): fed by its reports,
//! read at every cycle's time. Reports become path coordinates here (their position along
//! the path, extended past the ends, and their lateral offset, both from the reported
//! pose), with their measurement time on the executor's clock and the noise the driver
//! states, or the configured `pose_sigma`. Allocation-free.

use paracord_shared::estimate::{Estimate, Innovations, Motion, Report, Verdict};
use paracord_shared::geometry::{vec2, Pose};
use paracord_shared::msg::Feedback;
use paracord_shared::path::Path;
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use super::monitor::Limits;
use super::noise::Configured;
use super::Config;

/// A report's measurement is taken to be at most this old, s (a driver's clock that is
/// not the executor's cannot make it older).
const MAX_AGE: f64 = 1.0;
/// Largest lateral speed taken from a heading error, as a fraction of the speed along
/// the path (a heading error of 45 degrees).
const MAX_SLOPE: f64 = 1.0;

/// A noise a report states, or `configured` where it states none (0).
pub(super) fn stated_or(stated: f64, configured: f64) -> f64 {
    if stated > 0.0 {
        stated
    } else {
        configured
    }
}

/// How far from a turn on the spot a report is taken as at it, m.
const PIVOT_NEAR: f64 = 0.15;
/// The smallest standard deviation of a report at a turn on the spot, m.
const PIVOT_SIGMA: f64 = 0.03;

/// The estimate of one robot at a cycle's time.
#[derive(Clone, Copy, Debug)]
pub(super) struct Seen {
    /// Position along the path, m, within its ends.
    pub(super) s: f64,
    /// Lateral offset, m.
    pub(super) lateral: f64,
    /// The estimated pose (past an end: on along the end tangent).
    pub(super) pose: Pose,
    /// Standard deviation of the position on each axis, m.
    pub(super) sigma: f64,
}

/// Every robot's estimate.
#[derive(Clone, Copy, Debug)]
pub(super) struct Estimates {
    estimates: [Estimate; MAX_ROBOTS],
    motion: [Motion; MAX_ROBOTS],
    /// Until when (ns) each robot's relocalisation holds the fleet.
    relocalised_until: [u64; MAX_ROBOTS],
    /// Each robot's noise where its reports state none.
    configured: Configured,
}

impl Estimates {
    /// Estimates before any report of `schedule`'s robots, each speeding up at its
    /// schedule's `max_accel` and braking at the monitor's `limits` (the larger of the two
    /// bounds how far its speed can change).
    pub(super) fn new(
        schedule: &Schedule,
        limits: &Limits,
        config: &Config,
        configured: &Configured,
    ) -> Estimates {
        let mut motion = [Motion {
            slip: config.odometry_slip,
            accel: 1.0,
            noise_tau: config.pose_tau,
        }; MAX_ROBOTS];
        for (i, m) in motion.iter_mut().enumerate().take(schedule.dim()) {
            let own = schedule.max_accels.get(i).copied().unwrap_or(f64::INFINITY);
            m.accel = if own.is_finite() {
                own.max(limits.decel[i])
            } else {
                limits.decel[i]
            };
        }
        Estimates {
            estimates: [Estimate::new(); MAX_ROBOTS],
            motion,
            relocalised_until: [0; MAX_ROBOTS],
            configured: *configured,
        }
    }

    /// Takes robot `i`'s well-formed report `fb` on `path`, arrived at `now_ns`.
    pub(super) fn take(
        &mut self,
        i: usize,
        fb: &Feedback,
        path: &Path,
        now_ns: u64,
        config: &Config,
    ) -> Verdict {
        let len = path.length();
        let at = fb.s.clamp(0.0, len);
        let on = path.pose(at);
        let u = fb.pose().position - on.position;
        let normal = vec2(-on.tangent.y, on.tangent.x);
        // How old the measurement is: since it was taken, when the driver's clock is the
        // executor's (one machine); a later stamp is taken as now.
        let age = (now_ns.saturating_sub(fb.time_ns) as f64 * 1e-9).min(MAX_AGE);
        let mut sigma = stated_or(fb.pose_sigma, self.configured.pose_sigma[i]);
        // On a turn on the spot and just off its ends, the position along the path is
        // the heading's (times the turn's radius), and where the turn hands over to a line
        // it is the position's: a robot a little off its turning point, or a little turned,
        // jumps by that much. The report counts for what it is there.
        if (-1..=1).any(|k| path.pivots_at(at + f64::from(k) * PIVOT_NEAR)) {
            sigma = sigma.max(PIVOT_SIGMA);
        }
        let slope = fb.heading_error.tan().clamp(-MAX_SLOPE, MAX_SLOPE);
        let report = Report {
            s: at + u.dot(&on.tangent),
            d: u.dot(&normal),
            v: fb.v,
            w: fb.v * slope,
            sigma,
            t: now_ns as f64 * 1e-9 - age,
        };
        let verdict = self.estimates[i].update(&report, &self.motion[i]);
        if verdict == Verdict::Relocalised {
            self.relocalised_until[i] = now_ns + (config.relocalisation_hold * 1e9) as u64;
        }
        verdict
    }

    /// Robot `i`'s estimate started afresh from its next report: its path was replaced
    /// (what was along the old path may be across the new one).
    pub(super) fn restart(&mut self, i: usize) {
        if let Some(e) = self.estimates.get_mut(i) {
            *e = paracord_shared::estimate::Estimate::new();
        }
    }

    /// Robot `i`'s estimate at `now_ns` on `path`, with the heading error `heading_error`
    /// reported; `None` before its first report.
    pub(super) fn at(
        &self,
        i: usize,
        path: &Path,
        now_ns: u64,
        heading_error: f64,
    ) -> Option<Seen> {
        let e = &self.estimates[i];
        if !e.started() {
            return None;
        }
        let p = e.at(now_ns as f64 * 1e-9, &self.motion[i]);
        let len = path.length();
        let c = p.s.clamp(0.0, len);
        let on = path.pose(c);
        let normal = vec2(-on.tangent.y, on.tangent.x);
        let position = on.position + on.tangent * (p.s - c) + normal * p.d;
        Some(Seen {
            s: c,
            lateral: p.d,
            pose: Pose::new(position, on.heading + heading_error),
            sigma: p.sigma,
        })
    }

    /// Robot `i`'s estimate at its newest report's measurement time (not moved on to
    /// now), as [`Estimates::at`].
    pub(super) fn measured(&self, i: usize, path: &Path, heading_error: f64) -> Option<Seen> {
        let t = self.estimates[i].measured_at();
        self.at(i, path, (t.max(0.0) * 1e9) as u64, heading_error)
    }

    /// When robot `i`'s newest report was measured, ns on the executor's clock (0 before
    /// its first report).
    pub(super) fn measured_ns(&self, i: usize) -> u64 {
        (self.estimates[i].measured_at().max(0.0) * 1e9) as u64
    }

    /// The standard deviation of robot `i`'s reported heading where its reports state
    /// none, rad.
    pub(super) fn configured_heading_sigma(&self, i: usize) -> f64 {
        self.configured.heading_sigma[i]
    }

    /// Robot `i`'s standard deviation once its newest report is twice as old as at
    /// `now_ns` (about when the next one is due), m; 0 before its first report.
    pub(super) fn sigma_ahead(&self, i: usize, now_ns: u64) -> f64 {
        let e = &self.estimates[i];
        if !e.started() {
            return 0.0;
        }
        let now = now_ns as f64 * 1e-9;
        let later = now + (now - e.measured_at()).max(0.0);
        e.at(later, &self.motion[i]).sigma
    }

    /// True while robot `i` is lost.
    pub(super) fn lost(&self, i: usize) -> bool {
        self.estimates[i].is_lost()
    }

    /// True while robot `i`'s relocalisation holds the fleet at `now_ns`.
    pub(super) fn relocalising(&self, i: usize, now_ns: u64) -> bool {
        now_ns < self.relocalised_until[i]
    }

    /// Robot `i`'s innovation statistics.
    pub(super) fn innovations(&self, i: usize) -> &Innovations {
        self.estimates[i].innovations()
    }
}
