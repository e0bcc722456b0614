//! Acceleration-limited re-timing of a plan: speeds that real robots can follow.
//!
//! A [`Plan`] is a polyline in coordination space, each leg at constant velocities, so a
//! robot's speed jumps at every knot. [`ramp`] keeps the polyline and blends each of its
//! corners with a segment of constant acceleration (linear segments with parabolic blends):
//! at via point `k` the velocity changes from the incoming leg's `V(k-1)` to the outgoing
//! leg's `V(k)` over `T(k) = max_i |V(k)_i - V(k-1)_i| / a_i`, centred on the via point's
//! time, where `a_i` is robot `i`'s acceleration limit when it speeds up and its
//! deceleration limit when it slows down (the smaller of the two when it reverses). Every
//! robot starts and ends at rest, so the first and last blends ramp up from and down to
//! zero along the path.
//!
//! Three repairs keep the result a schedule:
//! - blends must not overlap: a leg too short for the blends at its ends is stretched
//!   (slower on the same segment, so just as free of collisions);
//! - a blend cuts its corner (by `|dV_i| T / 8` per robot) and the cut may reach the
//!   collision or forbidden region: its two legs are slowed (a smaller `dV` cuts less),
//!   and after [`MAX_SLOWDOWNS`] tries the fleet stops at that via point instead (a blend
//!   down to rest and one up from rest, both on the polyline itself);
//! - robots without limits (`f64::INFINITY`) set no length for a blend; in a fleet where
//!   no robot has one every blend has zero length and the plan keeps its jumps, while in a
//!   mixed fleet the unlimited robots ride along the blends the limited ones need.
//!
//! Between two knots of the resulting [`Profile`] every robot's acceleration is constant;
//! at every knot its velocity is continuous when it has a limit.

use crate::schedule::Plan;
use crate::space::Space;

/// Tries of slowing a corner's legs before the fleet stops at it instead.
pub const MAX_SLOWDOWNS: usize = 8;

/// Each try slows a failing corner's two legs by this factor.
const SLOWDOWN: f64 = 1.5;

/// Passes over the legs to make room for the blends, at most (each pass stretches every
/// leg that is too short to what its blends need now; they converge in a few).
const MAX_PASSES: usize = 10_000;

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

    /// The limit robot `i` is held to when its velocity changes from `from` to `to`.
    pub fn of(&self, i: usize, from: f64, to: f64) -> f64 {
        if from * to < 0.0 {
            self.accel[i].min(self.decel[i])
        } else if to.abs() >= from.abs() {
            self.accel[i]
        } else {
            self.decel[i]
        }
    }
}

/// A schedule with piecewise-constant accelerations: knots `(t, s, v)`; between two knots
/// each robot's acceleration is constant, `a = 2 (s1 - s0 - v0 dt) / dt^2`.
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
        let dt = self.times[k + 1] - self.times[k];
        let (s0, s1) = (self.knot(k)[i], self.knot(k + 1)[i]);
        2.0 * (s1 - s0 - self.velocity(k)[i] * dt) / (dt * dt)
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
        }
    }
}

/// The via points of the polyline and the durations of its legs, being repaired.
struct Vias {
    dim: usize,
    /// Via states, `dim` each.
    points: Vec<f64>,
    /// Leg durations, one fewer than the via points.
    legs: Vec<f64>,
}

impl Vias {
    fn n(&self) -> usize {
        self.legs.len() + 1
    }

    fn point(&self, k: usize) -> &[f64] {
        &self.points[k * self.dim..(k + 1) * self.dim]
    }

    /// Robot `i`'s velocity on leg `k`; legs before the first and after the last are at
    /// rest, and so is a leg that does not move.
    fn v(&self, k: isize, i: usize) -> f64 {
        if k < 0 || k as usize >= self.legs.len() {
            return 0.0;
        }
        let k = k as usize;
        let ds = self.point(k + 1)[i] - self.point(k)[i];
        if ds == 0.0 {
            0.0
        } else {
            ds / self.legs[k]
        }
    }

    /// The blend's length at via point `k`.
    fn blend(&self, k: usize, limits: &Limits) -> f64 {
        (0..self.dim)
            .map(|i| {
                let (from, to) = (self.v(k as isize - 1, i), self.v(k as isize, i));
                let dv = (to - from).abs();
                if dv == 0.0 {
                    0.0
                } else {
                    dv / limits.of(i, from, to)
                }
            })
            .fold(0.0, f64::max)
    }

    /// Stretches every leg too short for its two blends; true when none was.
    fn make_room(&mut self, limits: &Limits) -> bool {
        for _ in 0..MAX_PASSES {
            let mut fits = true;
            for k in 0..self.legs.len() {
                let need = 0.5 * (self.blend(k, limits) + self.blend(k + 1, limits));
                if self.legs[k] < need * (1.0 - 1e-12) {
                    // Slower on this leg also shortens its blends: aim a little beyond.
                    self.legs[k] = need.max(self.legs[k] * 1.01);
                    fits = false;
                }
            }
            if fits {
                return true;
            }
        }
        false
    }

    /// Makes via point `k` a stop: a leg of no motion inserted there, so the fleet comes to
    /// rest on the polyline and sets off along it again.
    fn stop_at(&mut self, k: usize) {
        let p = self.point(k).to_vec();
        let at = k * self.dim;
        self.points.splice(at..at, p);
        self.legs.insert(k, 0.0);
    }
}

/// The samples of a blend the collision check visits: one per this fraction of the
/// planner's step moved by the fastest robot (the independent check's resolution).
const CHECK_FRACTION: f64 = 0.1;

/// Knots closer in time than this are one (a leg just long enough for its blends).
const MERGE: f64 = 1e-9;

/// The profile of `vias`: knots where blends begin and end.
fn profile(v: &Vias, limits: &Limits) -> Profile {
    let (m, n) = (v.dim, v.n());
    let blends: Vec<f64> = (0..n).map(|k| v.blend(k, limits)).collect();
    let mut p = Profile {
        dim: m,
        times: Vec::new(),
        states: Vec::new(),
        velocities: Vec::new(),
    };
    let mut centre = 0.5 * blends[0];
    for (k, blend) in blends.iter().enumerate() {
        if k > 0 {
            centre += v.legs[k - 1];
        }
        let half = 0.5 * blend;
        let vin: Vec<f64> = (0..m).map(|i| v.v(k as isize - 1, i)).collect();
        let vout: Vec<f64> = (0..m).map(|i| v.v(k as isize, i)).collect();
        let q = v.point(k);
        let mut push = |t: f64, s: Vec<f64>, vel: &[f64]| {
            // A blend of zero length, or a leg of (next to) no time: one knot.
            if let Some(&last) = p.times.last() {
                if t <= last + MERGE {
                    let at = p.times.len() - 1;
                    p.velocities[at * m..(at + 1) * m].copy_from_slice(vel);
                    return;
                }
            }
            p.times.push(t);
            p.states.extend(s);
            p.velocities.extend_from_slice(vel);
        };
        let enter: Vec<f64> = (0..m).map(|i| q[i] - vin[i] * half).collect();
        let leave: Vec<f64> = (0..m).map(|i| q[i] + vout[i] * half).collect();
        if half > 0.0 {
            push(centre - half, enter, &vin);
            push(centre + half, leave, &vout);
        } else {
            // No blend: the velocity jumps here (robots without limits, or none changes).
            push(centre, enter, &vout);
        }
    }
    p
}

/// The first blend that leaves the usable space (collision-free under the planner's
/// inflated test, not forbidden), as the index of the via point it blends. Blends at stops
/// (`on_path`) lie on the polyline, whose legs the planner checked, and are skipped.
fn first_unusable_blend(
    space: &Space,
    v: &Vias,
    limits: &Limits,
    on_path: &[bool],
) -> Option<usize> {
    let m = v.dim;
    let mut s = vec![0.0; m];
    for (k, &stop) in on_path.iter().enumerate().take(v.n()) {
        let t_blend = v.blend(k, limits);
        if t_blend == 0.0 || stop {
            continue;
        }
        let vin: Vec<f64> = (0..m).map(|i| v.v(k as isize - 1, i)).collect();
        let vout: Vec<f64> = (0..m).map(|i| v.v(k as isize, i)).collect();
        let fastest = vin.iter().chain(&vout).fold(0.0f64, |a, x| a.max(x.abs()));
        let pieces = ((fastest * t_blend) / (CHECK_FRACTION * space.step))
            .ceil()
            .max(1.0) as usize;
        let q = v.point(k);
        for j in 0..=pieces {
            let tau = t_blend * j as f64 / pieces as f64;
            for i in 0..m {
                let a = (vout[i] - vin[i]) / t_blend;
                s[i] = q[i] - vin[i] * 0.5 * t_blend + vin[i] * tau + 0.5 * a * tau * tau;
            }
            if space.usable(&s).is_none() {
                return Some(k);
            }
        }
    }
    None
}

/// Why no ramped profile was made.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum RampError {
    /// The legs could not be stretched to fit their blends.
    NoRoom,
}

impl std::fmt::Display for RampError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RampError::NoRoom => {
                write!(f, "the plan's legs could not be stretched to fit its ramps")
            }
        }
    }
}

impl std::error::Error for RampError {}

/// The acceleration-limited profile of `plan` in `space` (see the module docs).
pub fn ramp(space: &Space, plan: &Plan, limits: &Limits) -> Result<Profile, RampError> {
    let dim = plan.dim;
    let mut v = Vias {
        dim,
        points: plan.states.clone(),
        legs: plan.times.windows(2).map(|w| w[1] - w[0]).collect(),
    };
    // Tries per original via point; a stop is made once they are used up.
    let mut tries = vec![0usize; v.n()];
    let mut stopped = vec![false; v.n()];
    // Bounded: each round slows a corner or turns it into a stop, at most
    // (MAX_SLOWDOWNS + 1) times per via point.
    for _ in 0..(MAX_SLOWDOWNS + 2) * (plan.len() + 1) * 2 {
        if !v.make_room(limits) {
            return Err(RampError::NoRoom);
        }
        let Some(k) = first_unusable_blend(space, &v, limits, &stopped) else {
            return Ok(profile(&v, limits));
        };
        if tries[k] < MAX_SLOWDOWNS && k > 0 && k + 1 < v.n() {
            tries[k] += 1;
            v.legs[k - 1] *= SLOWDOWN;
            v.legs[k] *= SLOWDOWN;
        } else {
            v.stop_at(k);
            tries.insert(k, MAX_SLOWDOWNS);
            stopped.insert(k, true);
            stopped[k + 1] = true;
        }
    }
    Err(RampError::NoRoom)
}

/// The least time robot `i` alone needs to drive `length` from rest to rest at top speed
/// `v` with limits `accel` and `decel`: the trapezoidal profile, or the triangular one when
/// it never reaches `v`.
pub fn alone(length: f64, v: f64, accel: f64, decel: f64) -> f64 {
    if length <= 0.0 {
        return 0.0;
    }
    let inv = |a: f64| if a.is_finite() { 1.0 / a } else { 0.0 };
    // Distance to reach v and stop again.
    let ramps = 0.5 * v * v * (inv(accel) + inv(decel));
    if length >= ramps {
        length / v + 0.5 * v * (inv(accel) + inv(decel))
    } else {
        // Peak speed w with w^2 / 2 (1/a + 1/d) = length.
        let w = (2.0 * length / (inv(accel) + inv(decel))).sqrt();
        w * (inv(accel) + inv(decel))
    }
}

/// The least makespan any schedule of `space` with `limits` can have: the longest time a
/// robot alone needs on its trapezoid (see [`alone`]).
pub fn lower_bound(space: &Space, limits: &Limits) -> f64 {
    (0..space.dim())
        .map(|i| {
            alone(
                space.lengths[i],
                space.max_speeds[i],
                limits.accel[i],
                limits.decel[i],
            )
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::fixtures;

    /// Samples `p` every `dt` and returns the first time it leaves the usable space.
    fn first_unusable(space: &Space, p: &Profile, dt: f64) -> Option<f64> {
        let mut s = vec![0.0; p.dim];
        let n = (p.makespan() / dt).ceil() as usize;
        (0..=n).map(|j| j as f64 * dt).find(|&t| {
            p.state_at(t, &mut s);
            space.usable(&s).is_none()
        })
    }

    /// A plan whose corner hugs the forbidden region: on the crossing, A drives through at
    /// 1 m/s while B waits as near as it can, then B follows on the diagonal just clear of
    /// the region. A long ramp (5 s to top speed) cuts that corner by about 0.6 m, into the
    /// region, so the repairs must act; the result must stay usable everywhere.
    #[test]
    fn a_corner_cut_into_the_forbidden_region_is_repaired() {
        let space = fixtures::crossing([1.0, 1.0]);
        // The diagonal s1 = s0 + c closest to the crossing that is usable all along.
        let usable_line = |c: f64| {
            (0..=2000).all(|j| {
                let s0 = j as f64 * 0.005;
                let s1 = s0 + c;
                !(0.0..=10.0).contains(&s1) || space.usable(&[s0, s1]).is_some()
            })
        };
        let mut c = -0.1;
        while !usable_line(c) {
            c -= 0.01;
        }
        let c = c - 0.02;
        // B waits as near the crossing as it can while A passes.
        let usable_wait =
            |w: f64| (0..=2000).all(|j| space.usable(&[j as f64 * 0.005, w]).is_some());
        let mut w = 4.9;
        while !usable_wait(w) {
            w -= 0.01;
        }
        let w = w - 0.02;
        // The corner: where the wait meets the diagonal.
        let a = w - c;
        let b_at_a_end = w + 10.0 - a;
        let plan = Plan {
            dim: 2,
            times: vec![0.0, a, 10.0, 10.0 + 10.0 - b_at_a_end],
            states: vec![0.0, w, a, w, 10.0, b_at_a_end, 10.0, 10.0],
        };
        // The plan itself is usable (finely sampled).
        assert_eq!(
            first_unusable(&space, &Profile::of_plan(&plan), 0.001),
            None
        );
        let limits = Limits {
            accel: vec![0.2, 0.2],
            decel: vec![0.2, 0.2],
        };
        // Without the repairs the corner's blend is not usable: the check must see that.
        let v = Vias {
            dim: 2,
            points: plan.states.clone(),
            legs: plan.times.windows(2).map(|w| w[1] - w[0]).collect(),
        };
        let mut unrepaired = v;
        assert!(unrepaired.make_room(&limits));
        assert_eq!(
            first_unusable_blend(&space, &unrepaired, &limits, &[false; 4]),
            Some(1),
            "the corner's blend should cut into the region"
        );
        let p = ramp(&space, &plan, &limits).unwrap();
        assert_eq!(
            first_unusable(&space, &p, 0.001),
            None,
            "the repaired profile leaves the usable space"
        );
        // Still within the limits and continuous.
        for k in 0..p.len() - 1 {
            let dt = p.times[k + 1] - p.times[k];
            for i in 0..2 {
                let acc = p.acceleration(k, i);
                assert!(
                    acc.abs() <= 0.2 + 1e-9,
                    "robot {i} accelerates {acc} after knot {k}"
                );
                let arrive = p.velocity(k)[i] + acc * dt;
                assert!(
                    (arrive - p.velocity(k + 1)[i]).abs() < 1e-9,
                    "robot {i} jumps at knot {}",
                    k + 1
                );
            }
        }
    }
}
