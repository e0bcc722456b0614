//! The pace of plan time and of each robot: what fraction of its commands a robot achieves,
//! and how fast plan time may go with the robots lagging as they do.

use paracord_shared::geometry::Pose;
use paracord_shared::MAX_ROBOTS;

use super::observe::Seen;
use super::{Executor, LAG_BAND};

/// Lags below this (noise) are not looked at by the lag check, m.
const LAG_FLOOR: f64 = 1e-3;
/// Most plan-time samples the lag check looks at in one cycle.
const MAX_LAG_CHECKS: usize = 32;
/// Only commands above this fraction of top speed teach the achieved fraction.
const ACHIEVED_MIN_COMMAND: f64 = 0.2;
/// Time constant of the achieved-fraction filter, s.
const ACHIEVED_TAU: f64 = 1.0;
/// The achieved fraction is kept within this range.
const ACHIEVED_RANGE: (f64, f64) = (0.5, 1.5);

impl Executor {
    /// Learns what fraction of its commanded speed each robot achieves (a slow or an
    /// overspeeding drive), from reports taken while its command has been steady for
    /// longer than it takes to reach it, on a piece of the plan at constant speed (not on
    /// a ramp): a first-order filter with a time constant of
    /// ACHIEVED_TAU, kept within ACHIEVED_RANGE. The feed-forward is divided by it, so a
    /// robot that makes 80% of its commands is asked for 125% (up to its top speed) and
    /// tracks without a standing lag.
    pub(super) fn learn_achieved(&mut self, now_ns: u64, dt: f64, seen: &Seen) {
        // A robot on a ramp of the plan lags its changing command (first-order lag) and
        // would teach a bias: only pieces of constant planned speed teach.
        for i in 0..self.schedule.dim() {
            if self.schedule.acceleration_of(i, self.clocks.tau[i]) != 0.0 {
                continue;
            }
            let vmax = self.schedule.max_speeds[i];
            let cmd = self.robots[i].last_cmd;
            let steady = now_ns.saturating_sub(self.robots[i].steady_since_ns) as f64 * 1e-9
                > self.config.stop_time + self.config.reaction();
            // A robot that stands (stalled, blocked) teaches nothing: it is not slow.
            let moving = seen.v[i] > 0.5 * ACHIEVED_MIN_COMMAND * vmax;
            if !(steady
                && moving
                && cmd > ACHIEVED_MIN_COMMAND * vmax
                && self.robots[i].latest.is_some())
            {
                continue;
            }
            let ratio = (seen.v[i] / cmd).clamp(ACHIEVED_RANGE.0, ACHIEVED_RANGE.1);
            let k = (dt / ACHIEVED_TAU).min(1.0);
            self.robots[i].achieved += k * (ratio - self.robots[i].achieved);
        }
    }

    /// The fraction of its commanded speed robot `i` has been seen to achieve (1 until
    /// learnt).
    pub fn achieved(&self, i: usize) -> f64 {
        self.robots.get(i).map_or(1.0, |r| r.achieved)
    }

    /// The pace plan time may keep with the robots lagging by `lag` (m, >= 0): 1 when
    /// the plan stays clear by LAG_BAND over the slack horizon with every robot kept that
    /// far behind its planned position, falling to 0 at the margin. `deviation` (the two
    /// largest lags in metres of footprint motion) skips the check where the plan's own
    /// slack exceeds it by LAG_BAND, and at samples where the planned clearance alone
    /// rules it out. At the samples it looks at (up to MAX_LAG_CHECKS) only the pairs of
    /// a lagging robot within LAG_BAND of the margin are measured
    /// ([`paracord_shared::fleet::Fleet::closest_among`]), so its cost grows with the close
    /// pairs, not with the square of the fleet.
    pub(super) fn lag_rate(&self, lag: &[f64; MAX_ROBOTS], deviation: f64) -> f64 {
        let margin = self.schedule.margin;
        if deviation <= 0.0 || self.slack.at(self.tau) - margin >= deviation + LAG_BAND {
            return 1.0;
        }
        let m = self.schedule.dim();
        let fleet = self.schedule.fleet();
        let tight = |c: f64| c - margin < deviation + LAG_BAND;
        let count = self
            .slack
            .window(self.tau)
            .filter(|&(_, c)| tight(c))
            .count();
        let stride = count.div_ceil(MAX_LAG_CHECKS).max(1);
        // Only the pairs of a lagging robot leave the plan.
        let mut lagging = [false; MAX_ROBOTS];
        for (l, &d) in lagging.iter_mut().zip(&lag[..m]) {
            *l = d > LAG_FLOOR;
        }
        if !lagging[..m].contains(&true) {
            return 1.0;
        }
        // A clearance of margin + LAG_BAND or more leaves the pace at 1: only closer
        // pairs are measured (the work grows with the close pairs, not with the fleet).
        let enough = margin + LAG_BAND;
        let mut worst = enough;
        let mut s = [0.0f64; MAX_ROBOTS];
        let mut poses: heapless::Vec<Pose, MAX_ROBOTS> = heapless::Vec::new();
        for (tau, _) in self
            .slack
            .window(self.tau)
            .filter(|&(_, c)| tight(c))
            .step_by(stride)
        {
            self.schedule.state_at(tau, &mut s[..m]);
            poses.clear();
            for i in 0..m {
                let _ = poses.push(self.schedule.paths[i].pose((s[i] - lag[i]).max(0.0)));
            }
            worst = fleet.closest_among(&poses, &lagging[..m], worst);
            if worst <= margin {
                // Plan time stops: nothing closer can lower it further.
                return 0.0;
            }
        }
        if worst >= enough {
            return 1.0;
        }
        ((worst - margin) / LAG_BAND).clamp(0.0, 1.0)
    }
}
