//! What the robots follow: a [`Profile`] of knots `(t, s, v, a)`, every robot at constant
//! acceleration between two knots, and the robots' acceleration [`Limits`].

use crate::timing::schedule::Plan;

/// The acceleration limits of the robots, m/s^2; `f64::INFINITY` for none.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Speeding up.
    pub accel: Vec<f64>,
    /// Slowing down.
    pub decel: Vec<f64>,
}

impl Limits {
    /// No limits for `m` robots: every blend has zero length.
    pub fn none(m: usize) -> Limits {
        Limits {
            accel: vec![f64::INFINITY; m],
            decel: vec![f64::INFINITY; m],
        }
    }

    /// True when no robot has a limit.
    pub fn is_none(&self) -> bool {
        self.accel
            .iter()
            .chain(&self.decel)
            .all(|a| a.is_infinite())
    }

    /// The limit robot `i` is held to when its velocity changes from `from` to `to` (as
    /// the schedule checker has it, [`paracord_shared::check::limit_of`]).
    pub fn of(&self, i: usize, from: f64, to: f64) -> f64 {
        paracord_shared::check::limit_of(self.accel[i], self.decel[i], from, to)
    }
}

/// A schedule with piecewise-constant accelerations: knots `(t, s, v, a)`, where `v` and `a`
/// are each robot's velocity and (constant) acceleration on the piece that leaves the knot,
/// so that `s1 = s0 + v dt + a dt^2 / 2` at the next knot. The acceleration is kept, not
/// derived from the states, since a piece can last microseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Number of robots.
    pub dim: usize,
    /// Knot times, s, strictly increasing from 0.
    pub times: Vec<f64>,
    /// Knot states, `dim` values each, m.
    pub states: Vec<f64>,
    /// Velocities leaving each knot, `dim` values each, m/s.
    pub velocities: Vec<f64>,
    /// Accelerations on the piece leaving each knot (zero at the last), `dim` values each,
    /// m/s^2.
    pub accelerations: Vec<f64>,
}

impl Profile {
    /// Number of knots.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True without knots.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Knot `k`'s state.
    pub fn knot(&self, k: usize) -> &[f64] {
        &self.states[k * self.dim..(k + 1) * self.dim]
    }

    /// The velocities leaving knot `k`.
    pub fn velocity(&self, k: usize) -> &[f64] {
        &self.velocities[k * self.dim..(k + 1) * self.dim]
    }

    /// Time of the last knot: when the last robot has come to rest at its goal.
    pub fn makespan(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Robot `i`'s constant acceleration between knots `k` and `k + 1`, m/s^2.
    pub fn acceleration(&self, k: usize, i: usize) -> f64 {
        self.accelerations[k * self.dim + i]
    }

    /// The fastest any robot goes on the `dt` s after knot `k` (speeds change linearly
    /// there, so the fastest is at one of its ends), m/s: how finely to sample the leg.
    pub fn fastest_after(&self, k: usize, dt: f64) -> f64 {
        (0..self.dim)
            .map(|i| {
                let v = self.velocity(k)[i];
                v.abs().max((v + self.acceleration(k, i) * dt).abs())
            })
            .fold(0.0, f64::max)
    }

    /// The interval holding `t` (the last knot at or before it) and the time into it.
    fn interval(&self, t: f64) -> Option<(usize, f64)> {
        let n = self.len();
        if n < 2 || t >= self.makespan() {
            return None;
        }
        let k = self.times.partition_point(|&tk| tk <= t).clamp(1, n - 1) - 1;
        Some((k, (t - self.times[k]).max(0.0)))
    }

    /// The state at time `t` (clamped to the profile), written into `out`.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        match self.interval(t) {
            None if self.is_empty() => {}
            None => out.copy_from_slice(self.knot(self.len() - 1)),
            Some((k, tau)) => {
                for (i, o) in out.iter_mut().enumerate().take(self.dim) {
                    let a = self.acceleration(k, i);
                    *o = self.knot(k)[i] + self.velocity(k)[i] * tau + 0.5 * a * tau * tau;
                }
            }
        }
    }

    /// The velocities at time `t` (zero after the end), written into `out`.
    pub fn velocity_at(&self, t: f64, out: &mut [f64]) {
        match self.interval(t) {
            None => out.iter_mut().for_each(|o| *o = 0.0),
            Some((k, tau)) => {
                for (i, o) in out.iter_mut().enumerate().take(self.dim) {
                    *o = self.velocity(k)[i] + self.acceleration(k, i) * tau;
                }
            }
        }
    }

    /// The accelerations at time `t` (zero after the end), written into `out`.
    pub fn acceleration_at(&self, t: f64, out: &mut [f64]) {
        match self.interval(t) {
            None => out.iter_mut().for_each(|o| *o = 0.0),
            Some((k, _)) => {
                for (i, o) in out.iter_mut().enumerate().take(self.dim) {
                    *o = self.acceleration(k, i);
                }
            }
        }
    }

    /// The profile of a plan that jumps: its knots with each leg's velocity leaving them
    /// (zero acceleration everywhere, rest after the last knot).
    pub fn of_plan(plan: &Plan) -> Profile {
        let n = plan.len();
        let mut velocities = Vec::with_capacity(n * plan.dim);
        for k in 0..n {
            if k + 1 < n {
                velocities.extend(plan.leg_velocity(k));
            } else {
                velocities.extend(std::iter::repeat_n(0.0, plan.dim));
            }
        }
        Profile {
            dim: plan.dim,
            times: plan.times.clone(),
            states: plan.states.clone(),
            velocities,
            accelerations: vec![0.0; n * plan.dim],
        }
    }
}
