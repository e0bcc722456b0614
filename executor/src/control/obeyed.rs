//! Each robot's speed as it would be had it obeyed every command since: the commands the
//! executor sent, followed at the robot's acceleration limit (its schedule's `max_accel`,
//! unlimited without one) and braking at the monitor's deceleration, sampled along time.
//!
//! A report's speed was measured some time ago (a localiser that reports at 10 Hz and
//! 0.1 s late: up to 0.2 s). The speed the monitor stops a robot from is that speed moved
//! on by what the commands since have done to it, each taken effect the reaction time
//! after it was sent ([`Obeyed::speed_now`]): a robot that brakes as the plan has it is
//! not judged at its old, higher speed (at which a pair slowing before a crossing as
//! planned would be held with room to spare), nor one that speeds up at its old, lower
//! one (which would stop it short on paper only). Allocation-free after [`Obeyed::new`].

use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use super::monitor::Limits;

/// Samples kept: with [`SPACING_NS`], the last 0.64 s or 64 cycles, whichever is longer.
const HISTORY: usize = 64;
/// Least time between two samples, ns.
const SPACING_NS: u64 = 10_000_000;

/// The obeyed speeds of every robot, now and at the last [`HISTORY`] samples.
pub(super) struct Obeyed {
    accel: [f64; MAX_ROBOTS],
    decel: [f64; MAX_ROBOTS],
    /// The model's speed of each robot at the newest cycle.
    v: [f64; MAX_ROBOTS],
    now_ns: u64,
    /// Sample times (ns), a ring; `len` of them are set, the newest at `head - 1`.
    times: [u64; HISTORY],
    speeds: Box<[[f32; MAX_ROBOTS]; HISTORY]>,
    head: usize,
    len: usize,
}

impl Obeyed {
    /// Every robot of `schedule` standing (allocates the samples; before the loop).
    pub(super) fn new(schedule: &Schedule, limits: &Limits) -> Obeyed {
        let mut accel = [f64::INFINITY; MAX_ROBOTS];
        for (i, a) in accel.iter_mut().enumerate().take(schedule.dim()) {
            *a = schedule.max_accels.get(i).copied().unwrap_or(f64::INFINITY);
        }
        Obeyed::with_limits(accel, limits.decel)
    }

    /// Every robot standing, speeding up at `accel` and braking at `decel` (m/s^2).
    fn with_limits(accel: [f64; MAX_ROBOTS], decel: [f64; MAX_ROBOTS]) -> Obeyed {
        Obeyed {
            accel,
            decel,
            v: [0.0; MAX_ROBOTS],
            now_ns: 0,
            times: [0; HISTORY],
            speeds: Box::new([[0.0; MAX_ROBOTS]; HISTORY]),
            head: 0,
            len: 0,
        }
    }

    /// Moves the model on to `now_ns`: over the `dt` s since the last cycle each of the
    /// first `m` robots followed `commands` (the last cycle's).
    pub(super) fn step(&mut self, now_ns: u64, dt: f64, commands: &[f64], m: usize) {
        for (i, &cmd) in commands.iter().enumerate().take(m) {
            let v = self.v[i];
            let limit = if cmd.abs() > v.abs() && cmd * v >= 0.0 {
                self.accel[i]
            } else {
                self.decel[i]
            };
            let reach = limit * dt;
            self.v[i] = v + (cmd - v).clamp(-reach, reach);
        }
        self.now_ns = now_ns;
        let newest = self.times[(self.head + HISTORY - 1) % HISTORY];
        if self.len == 0 || now_ns >= newest + SPACING_NS {
            self.times[self.head] = now_ns;
            for i in 0..m {
                self.speeds[self.head][i] = self.v[i] as f32;
            }
            self.head = (self.head + 1) % HISTORY;
            self.len = (self.len + 1).min(HISTORY);
        }
    }

    /// Robot `i`'s model speed at `t_ns` (linear between samples; the newest cycle's
    /// speed after the newest sample), `None` before the oldest sample.
    fn at(&self, i: usize, t_ns: u64) -> Option<f64> {
        if t_ns >= self.now_ns {
            return Some(self.v[i]);
        }
        let (mut later_t, mut later_v) = (self.now_ns, self.v[i]);
        for back in 1..=self.len {
            let k = (self.head + HISTORY - back) % HISTORY;
            let (t, v) = (self.times[k], f64::from(self.speeds[k][i]));
            if t <= t_ns {
                if later_t == t {
                    return Some(v);
                }
                let f = (t_ns - t) as f64 / (later_t - t) as f64;
                return Some(v + (later_v - v) * f);
            }
            (later_t, later_v) = (t, v);
        }
        None
    }

    /// Robot `i`'s speed now, from `measured` (m/s) measured at `measured_ns`: moved on by
    /// what its commands did to the model's speed between the two instants, each shifted
    /// back by `reaction` s (a command takes effect that long after it is sent). Not moved
    /// across standstill; unchanged when the measurement is older than the samples.
    pub(super) fn speed_now(
        &self,
        i: usize,
        measured: f64,
        measured_ns: u64,
        reaction: f64,
    ) -> f64 {
        let shift = (reaction.max(0.0) * 1e9) as u64;
        let (then, now) = (
            measured_ns.saturating_sub(shift),
            self.now_ns.saturating_sub(shift),
        );
        let change = match (self.at(i, then), self.at(i, now)) {
            (Some(a), Some(b)) if then < now => b - a,
            _ => return measured,
        };
        let v = measured + change;
        if measured > 0.0 && v < 0.0 || measured < 0.0 && v > 0.0 {
            0.0
        } else {
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(accel: f64, decel: f64) -> Obeyed {
        Obeyed::with_limits([accel; MAX_ROBOTS], [decel; MAX_ROBOTS])
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn a_braking_robot_is_seen_at_the_speed_its_commands_brought_it_to() {
        // Cruising at 1 m/s, then told 0.5 m/s at 1 s, braking at 0.5 m/s^2.
        let mut o = model(0.5, 0.5);
        o.v[0] = 1.0;
        for k in 0..=150u64 {
            let cmd = if k < 100 { 1.0 } else { 0.5 };
            o.step(k * 10 * MS, 0.01, &[cmd], 1);
        }
        // Measured at 1 m/s at 1.0 s; now 1.5 s, a command takes effect after 0.05 s:
        // 0.45 s of braking at 0.5 m/s^2 since.
        let v = o.speed_now(0, 1.0, 1000 * MS, 0.05);
        assert!((v - (1.0 - 0.5 * 0.45)).abs() < 0.011, "{v}");
        // Measured later: only the braking since then.
        let v = o.speed_now(0, 0.79, 1450 * MS, 0.05);
        assert!((v - (0.79 - 0.5 * 0.05)).abs() < 0.011, "{v}");
    }

    #[test]
    fn a_robot_speeding_up_is_seen_faster_and_a_steady_one_as_measured() {
        let mut o = model(1.0, 2.0);
        for k in 0..=60u64 {
            o.step(k * 10 * MS, 0.01, &[0.5], 1);
        }
        // 0.5 m/s reached after 0.5 s; measured at 0.2 m/s at 0.2 s, reaction 0: 0.3 m/s
        // more since.
        let v = o.speed_now(0, 0.2, 200 * MS, 0.0);
        assert!((v - 0.5).abs() < 0.011, "{v}");
        // Steady commands change nothing.
        let v = o.speed_now(0, 0.47, 550 * MS, 0.05);
        assert!((v - 0.47).abs() < 1e-9, "{v}");
    }

    #[test]
    fn a_measurement_older_than_the_samples_or_a_stop_are_not_extrapolated() {
        let mut o = model(1.0, 1.0);
        o.v[0] = 1.0;
        for k in 0..=200u64 {
            o.step(k * 10 * MS, 0.01, &[0.0], 1);
        }
        // 64 samples 10 ms apart: 0.5 s back is older than them.
        assert_eq!(o.speed_now(0, 0.7, 500 * MS, 0.0), 0.7);
        // Braked to 0 by the model; a robot measured slower is not seen going backwards.
        let v = o.speed_now(0, 0.3, 1500 * MS, 0.0);
        assert_eq!(v, 0.3, "no change over the last 0.5 s: the model stood");
        let mut o = model(1.0, 1.0);
        o.v[0] = 1.0;
        for k in 0..=40u64 {
            o.step(k * 10 * MS, 0.01, &[0.0], 1);
        }
        let v = o.speed_now(0, 0.2, 0, 0.0);
        assert_eq!(v, 0.0, "{v}");
    }
}
