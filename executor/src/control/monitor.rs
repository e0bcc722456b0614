//! What the monitor derives from the schedule once, before the loop: each robot's
//! deceleration and how far its footprint can move per metre of path, and the plan's own
//! clearance slack along plan time. Also the stopping distance, the one formula behind
//! "the clearance the fleet will have after it stops".

use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use super::Config;

/// Per-robot constants of the monitor.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Deceleration limit, m/s^2: the schedule's (`max_decel`), or `max_speed / stop_time`
    /// for a robot without one.
    pub decel: [f64; MAX_ROBOTS],
    /// Largest distance any point of the footprint moves per metre along the path:
    /// `1 + max |curvature| * footprint radius`.
    pub lipschitz: [f64; MAX_ROBOTS],
}

impl Limits {
    /// The constants of `schedule`'s robots under `config`.
    pub fn new(schedule: &Schedule, config: &Config) -> Limits {
        let mut l = Limits {
            decel: [1.0; MAX_ROBOTS],
            lipschitz: [1.0; MAX_ROBOTS],
        };
        for i in 0..schedule.dim() {
            let own = schedule.max_decels.get(i).copied().unwrap_or(f64::INFINITY);
            l.decel[i] = if own.is_finite() {
                own
            } else {
                (schedule.max_speeds[i] / config.stop_time).max(1e-6)
            };
            let radius = schedule.footprints[i].radius();
            l.lipschitz[i] = 1.0 + schedule.paths[i].max_abs_curvature() * radius;
        }
        l
    }
}

/// How far a robot moving at `v` (reported) and commanded `v_cmd` travels before it
/// stands still if it is told to stop now: during `reaction` s it keeps accelerating
/// toward `v_cmd` at up to `decel`, then it brakes at `decel`. Signed like `v`.
pub fn stopping_distance(v: f64, v_cmd: f64, decel: f64, reaction: f64) -> f64 {
    let reach = decel * reaction;
    let peak = if v_cmd.abs() > v.abs() && v_cmd * v >= 0.0 {
        v.abs() + (v_cmd.abs() - v.abs()).min(reach)
    } else {
        v.abs()
    };
    let d = peak * reaction + peak * peak / (2.0 * decel);
    let sign = if v != 0.0 { v.signum() } else { v_cmd.signum() };
    sign * d
}

/// The plan's clearance slack along plan time: at tau, the smallest footprint clearance
/// the plan has over `[tau, tau + horizon]`, sampled every `step` s of plan time.
#[derive(Clone, Debug)]
pub struct SlackTable {
    step: f64,
    horizon: usize,
    clearance: Vec<f64>,
    ahead: Vec<f64>,
}

impl SlackTable {
    /// Samples `schedule` (allocates; built before the loop).
    pub fn new(schedule: &Schedule, horizon: f64) -> SlackTable {
        let makespan = schedule.makespan();
        let step = (makespan / 20_000.0).max(0.01);
        let n = (makespan / step).ceil() as usize + 1;
        let m = schedule.dim();
        let fleet = schedule.fleet();
        let mut s = [0.0f64; MAX_ROBOTS];
        let mut clearance = Vec::with_capacity(n);
        for k in 0..n {
            schedule.state_at(k as f64 * step, &mut s[..m]);
            clearance.push(fleet.closest(&s[..m]).clearance);
        }
        // Each sample also stands for the half step on either side of it.
        let w = (horizon / step).ceil() as usize + 1;
        let mut ahead = vec![f64::INFINITY; n];
        for (k, a) in ahead.iter_mut().enumerate() {
            let lo = k.saturating_sub(1);
            let hi = (k + w).min(n - 1);
            *a = clearance[lo..=hi]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
        }
        SlackTable {
            step,
            horizon: w,
            clearance,
            ahead,
        }
    }

    /// The samples over the horizon from `tau`: (plan time, planned clearance).
    pub fn window(&self, tau: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = self.clearance.len();
        let k = ((tau.max(0.0) / self.step).floor() as usize).min(n.saturating_sub(1));
        let hi = (k + self.horizon).min(n.saturating_sub(1));
        (k..=hi).map(move |j| (j as f64 * self.step, self.clearance[j]))
    }

    /// The plan's smallest clearance over the horizon from `tau`, m.
    pub fn at(&self, tau: f64) -> f64 {
        let k = (tau.max(0.0) / self.step).floor() as usize;
        self.ahead
            .get(k.min(self.ahead.len().saturating_sub(1)))
            .copied()
            .unwrap_or(f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stopping_distance_from_rest_is_the_reaction_ramp_and_from_speed_the_braking() {
        // At rest and commanded nothing: no motion.
        assert_eq!(stopping_distance(0.0, 0.0, 1.0, 0.1), 0.0);
        // 1 m/s, braking at 1 m/s^2 after 0.1 s: 0.1 + 0.5 m.
        assert!((stopping_distance(1.0, 1.0, 1.0, 0.1) - 0.6).abs() < 1e-12);
        // At rest commanded 1 m/s: it gains 0.1 m/s during the reaction.
        let d = stopping_distance(0.0, 1.0, 1.0, 0.1);
        assert!((d - (0.1 * 0.1 + 0.01 / 2.0)).abs() < 1e-12);
        // Reversing is signed.
        assert!((stopping_distance(-1.0, -1.0, 1.0, 0.1) + 0.6).abs() < 1e-12);
    }
}
