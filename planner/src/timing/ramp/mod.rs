//! Acceleration-limited re-timing of a plan: speeds that real robots can follow.
//!
//! A [`Plan`] is a polyline in coordination space, each leg at constant velocities `V(k)`,
//! so a robot's speed jumps at every via point. [`ramp`] keeps the polyline and gives the
//! fleet a speed factor `sigma` along it (robot `i` drives at `sigma V(k)_i`), as CNC and
//! 3D-printer planners do with their junction speeds:
//! - **at each via point** the fleet passes at factor `sigma_k` through a blend of constant
//!   acceleration from `sigma_k V(k-1)` to `sigma_k V(k)`, lasting `sigma_k T_k`, where
//!   `T_k = max_i |V(k)_i - V(k-1)_i| / a_i` (`a_i` is robot `i`'s acceleration limit when
//!   it speeds up, its deceleration limit when it slows down). The blend cuts the corner
//!   by `sigma_k^2 |dV_i| T_k / 8` per robot, so a slower passage cuts less;
//! - **on each leg** between its two blends, `sigma` follows a trapezoid: up at the leg's
//!   acceleration limit (`min_i accel_i / |V_i|`), at most 1 (the plan's speeds), down at
//!   its deceleration limit, like `v^2 = v0^2 + 2 a x`.
//!
//! First the via points of legs too short for their corners are dropped where the straight
//! leg past them is usable (a search's path often turns twice within millimetres, and the
//! fleet would all but stop at each such corner). Then the factors at the via points are
//! chosen in three steps, in the squared factors `x = sigma^2` (in which every condition
//! is linear):
//! 1. each via point on its own: a blend takes at most half of each leg beside it, and
//!    while its cut leaves the usable space (the planner's inflated collision test and the
//!    forbidden region, sampled at a tenth of the planner's step), the factor is divided
//!    by 1.5, at most [`MAX_SLOWDOWNS`] times; then the fleet stops there (no
//!    blend, no cut);
//! 2. forward and backward passes lower the factors until every leg can speed up from
//!    one to the next, and slow down, within its limits;
//! 3. the fleet starts and ends at rest, at the first and last via points.
//!
//! The straight parts lie on the polyline, whose legs the planner checked, and every blend
//! was checked in step 1, so the profile stays usable. Robots without limits
//! (`f64::INFINITY`) set no blend length and no leg limit: a fleet without any limit keeps
//! its plan's jumps, and in a mixed fleet the unlimited robots ride along the ramps the
//! limited ones need.
//!
//! Between two knots of the resulting [`Profile`] every robot's acceleration is constant;
//! at every knot its velocity is continuous when it has a limit.

use crate::space::Space;
use crate::timing::schedule::{Metrics, Plan};

/// Tries of slowing a corner's legs before the fleet stops at it instead.
pub const MAX_SLOWDOWNS: usize = 8;

/// Each try slows a failing corner's two legs by this factor.
const SLOWDOWN: f64 = 1.5;

/// Forward and backward passes over the via points' factors, at most (each pass only
/// lowers them, and they settle in a few; if not, the fleet stops at every via point).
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

/// The polyline of a plan: its via points, each leg's duration at the plan's speeds and
/// velocities, and what the limits make of them.
struct Polyline {
    dim: usize,
    /// Via states, `dim` each.
    points: Vec<f64>,
    /// Leg durations at the plan's speeds, one fewer than the via points.
    legs: Vec<f64>,
    /// Each leg's velocities at the plan's speeds, `dim` each.
    velocities: Vec<f64>,
    /// Each leg's least time to change its speed factor by one while speeding up: the
    /// largest `|V_i| / accel_i` (0 without limits).
    up: Vec<f64>,
    /// The same while slowing down, with the deceleration limits.
    down: Vec<f64>,
    /// Each via point's blend duration at full speed, `max_i |dV_i| / a_i` (zero at the
    /// two ends, where the fleet is at rest).
    blends: Vec<f64>,
}

impl Polyline {
    /// The polyline of `plan`, without legs that do not move.
    fn new(plan: &Plan, limits: &Limits) -> Polyline {
        let dim = plan.dim;
        let mut points = plan.knot(0).to_vec();
        let mut legs = Vec::new();
        let mut velocities = Vec::new();
        for k in 0..plan.len() - 1 {
            let (a, b) = (plan.knot(k), plan.knot(k + 1));
            let dt = plan.times[k + 1] - plan.times[k];
            if a == b || dt <= 0.0 {
                continue;
            }
            points.extend_from_slice(b);
            legs.push(dt);
            velocities.extend(a.iter().zip(b).map(|(x, y)| (y - x) / dt));
        }
        let mut p = Polyline {
            dim,
            points,
            legs,
            velocities,
            up: Vec::new(),
            down: Vec::new(),
            blends: Vec::new(),
        };
        let per_unit = |k: usize, limit: &[f64]| {
            (0..dim)
                .map(|i| p.v(k as isize, i).abs() / limit[i])
                .fold(0.0, f64::max)
        };
        let up: Vec<f64> = (0..p.legs.len())
            .map(|k| per_unit(k, &limits.accel))
            .collect();
        let down: Vec<f64> = (0..p.legs.len())
            .map(|k| per_unit(k, &limits.decel))
            .collect();
        let blends: Vec<f64> = (0..p.n())
            .map(|k| {
                if k == 0 || k + 1 == p.n() {
                    return 0.0;
                }
                let leg = |k: isize| (0..dim).map(|i| p.v(k, i)).collect::<Vec<f64>>();
                blend_time(limits, &leg(k as isize - 1), &leg(k as isize))
            })
            .collect();
        p.up = up;
        p.down = down;
        p.blends = blends;
        p
    }

    /// Number of via points.
    fn n(&self) -> usize {
        self.legs.len() + 1
    }

    fn point(&self, k: usize) -> &[f64] {
        &self.points[k * self.dim..(k + 1) * self.dim]
    }

    /// Robot `i`'s velocity on leg `k` at the plan's speed; at rest before the first leg
    /// and after the last.
    fn v(&self, k: isize, i: usize) -> f64 {
        if k < 0 || k as usize >= self.legs.len() {
            return 0.0;
        }
        self.velocities[k as usize * self.dim + i]
    }

    /// The fraction of leg `k` that the blend at via point `j` (its start or its end) takes
    /// when the fleet passes `j` at speed factor `sqrt(x)`: the blend lasts `sqrt(x) T_j`
    /// at speeds `sqrt(x) V`, so it covers `x T_j / 2` of the leg's time at full speed.
    fn taken(&self, k: usize, j: usize, x: f64) -> f64 {
        0.5 * x * self.blends[j] / self.legs[k]
    }

    /// What is left of leg `k` between its two blends, as a fraction of it.
    fn straight(&self, k: usize, x: &[f64]) -> f64 {
        (1.0 - self.taken(k, k, x[k]) - self.taken(k, k + 1, x[k + 1])).max(0.0)
    }

    /// The largest change of the squared speed factor per unit fraction of leg `k`:
    /// `2 T_leg / (time to change the factor by one)` (as `v^2` grows by `2 a` per unit
    /// of distance), infinite without limits.
    fn slope(&self, k: usize, per_unit: f64) -> f64 {
        if per_unit == 0.0 {
            f64::INFINITY
        } else {
            2.0 * self.legs[k] / per_unit
        }
    }

    /// Lowers `x` (squared speed factors at the via points) until every leg can change
    /// from one to the next within its limits, forwards and backwards; `false` when the
    /// passes did not settle (the caller then stops at every via point).
    fn settle(&self, x: &mut [f64]) -> bool {
        for _ in 0..MAX_PASSES {
            let mut changed = false;
            // Backwards: slow enough at via k to brake to via k + 1's factor.
            for k in (0..self.legs.len()).rev() {
                let c = self.slope(k, self.down[k]);
                if x[k] - x[k + 1] > c * self.straight(k, x) * (1.0 + 1e-12) + 1e-15 {
                    // x_k - x_{k+1} = c (1 - x_k b_k - x_{k+1} b_{k+1}), solved for x_k.
                    let (bk, bn) = (self.taken(k, k, 1.0), self.taken(k, k + 1, 1.0));
                    x[k] = ((x[k + 1] * (1.0 - c * bn) + c) / (1.0 + c * bk)).clamp(0.0, x[k]);
                    changed = true;
                }
            }
            // Forwards: slow enough at via k + 1 to have got there from via k's factor.
            for k in 0..self.legs.len() {
                let c = self.slope(k, self.up[k]);
                if x[k + 1] - x[k] > c * self.straight(k, x) * (1.0 + 1e-12) + 1e-15 {
                    let (bk, bn) = (self.taken(k, k, 1.0), self.taken(k, k + 1, 1.0));
                    x[k + 1] = ((x[k] * (1.0 - c * bk) + c) / (1.0 + c * bn)).clamp(0.0, x[k + 1]);
                    changed = true;
                }
            }
            if !changed {
                return true;
            }
        }
        false
    }

    /// The state at via point `k` blended at squared speed factor `x`, `tau` into the
    /// blend.
    fn blend_state(&self, k: usize, x: f64, tau: f64, out: &mut [f64]) {
        let sigma = x.sqrt();
        let t = sigma * self.blends[k];
        let q = self.point(k);
        for (i, o) in out.iter_mut().enumerate() {
            let (vin, vout) = (
                sigma * self.v(k as isize - 1, i),
                sigma * self.v(k as isize, i),
            );
            let a = if t > 0.0 { (vout - vin) / t } else { 0.0 };
            *o = q[i] - vin * 0.5 * t + vin * tau + 0.5 * a * tau * tau;
        }
    }

    /// True when the blend at via point `k` with squared speed factor `x` stays in the
    /// usable space (collision-free under the planner's inflated test, not forbidden),
    /// sampled at one tenth of the planner's step moved by the fastest robot.
    fn blend_usable(&self, space: &Space, k: usize, x: f64) -> bool {
        let t = x.sqrt() * self.blends[k];
        if t == 0.0 {
            return true;
        }
        let fastest = (0..self.dim)
            .map(|i| {
                self.v(k as isize - 1, i)
                    .abs()
                    .max(self.v(k as isize, i).abs())
            })
            .fold(0.0, f64::max)
            * x.sqrt();
        let pieces = ((fastest * t) / (CHECK_FRACTION * space.step))
            .ceil()
            .max(1.0) as usize;
        let mut s = vec![0.0; self.dim];
        (0..=pieces).all(|j| {
            self.blend_state(k, x, t * j as f64 / pieces as f64, &mut s);
            space.usable(&s).is_some()
        })
    }

    /// The fastest usable squared speed factor at each via point on its own: the full
    /// speed when the blend fits in half of each leg beside it and stays usable, slowed by
    /// `SLOWDOWN` up to [`MAX_SLOWDOWNS`] times while its cut leaves the usable space,
    /// then a stop (no blend, so no cut).
    fn corner_caps(&self, space: &Space) -> Vec<f64> {
        (0..self.n())
            .map(|k| {
                if k == 0 || k + 1 == self.n() {
                    return 0.0;
                }
                let t = self.blends[k];
                if t == 0.0 {
                    return 1.0;
                }
                let mut x = (self.legs[k - 1].min(self.legs[k]) / t).min(1.0);
                for _ in 0..=MAX_SLOWDOWNS {
                    if self.blend_usable(space, k, x) {
                        return x;
                    }
                    x /= SLOWDOWN * SLOWDOWN;
                }
                0.0
            })
            .collect()
    }
}

/// The samples of a blend the collision check visits: one per this fraction of the
/// planner's step moved by the fastest robot (the independent check's resolution).
const CHECK_FRACTION: f64 = 0.1;

/// Knots closer in time than this are one (a piece of floating-point noise).
const MERGE: f64 = 1e-12;

/// A profile being built: knots appended in time.
struct Builder {
    p: Profile,
    t: f64,
}

impl Builder {
    /// Appends a knot `dt` after the last one, with the velocities and accelerations of
    /// the piece that leaves it; a piece of no time before it only replaces the last knot's
    /// (a jump, for robots without limits).
    fn push(&mut self, dt: f64, s: &[f64], v: &[f64], a: &[f64]) {
        let m = self.p.dim;
        if !self.p.is_empty() && dt <= MERGE {
            let at = self.p.len() - 1;
            self.p.velocities[at * m..(at + 1) * m].copy_from_slice(v);
            self.p.accelerations[at * m..(at + 1) * m].copy_from_slice(a);
            return;
        }
        self.t += dt.max(0.0);
        self.p.times.push(self.t);
        self.p.states.extend_from_slice(s);
        self.p.velocities.extend_from_slice(v);
        self.p.accelerations.extend_from_slice(a);
    }
}

/// The profile of the polyline with squared speed factors `x` at its via points: at each
/// via a blend, on each leg between the blends a trapezoid of the speed factor (up at the
/// leg's acceleration limit, at most full speed, down at its deceleration limit).
fn profile(l: &Polyline, x: &[f64]) -> Profile {
    let m = l.dim;
    let mut b = Builder {
        p: Profile {
            dim: m,
            times: Vec::new(),
            states: Vec::new(),
            velocities: Vec::new(),
            accelerations: Vec::new(),
        },
        t: 0.0,
    };
    let mut s = vec![0.0; m];
    let mut v = vec![0.0; m];
    let mut a = vec![0.0; m];
    let at = |k: usize, u: f64, s: &mut [f64]| {
        let (p, q) = (l.point(k), l.point(k + 1));
        for i in 0..m {
            s[i] = p[i] + (q[i] - p[i]) * u;
        }
    };
    // Robot i's velocity on leg k at factor `sigma`, and its acceleration when the factor
    // changes by `rate` per second.
    let on_leg = |k: usize, sigma: f64, rate: f64, v: &mut [f64], a: &mut [f64]| {
        for i in 0..m {
            v[i] = sigma * l.v(k as isize, i);
            a[i] = rate * l.v(k as isize, i);
        }
    };
    let per_second = |per_unit: f64| if per_unit == 0.0 { 0.0 } else { 1.0 / per_unit };
    // The time since the last knot.
    let mut pending = 0.0;
    for k in 0..l.legs.len() {
        let (x0, x1) = (x[k], x[k + 1]);
        let (s0, s1) = (x0.sqrt(), x1.sqrt());
        // The blend at via k: from its start (the last knot) to its end on leg k.
        let blend = s0 * l.blends[k];
        if blend > 0.0 {
            l.blend_state(k, x0, 0.0, &mut s);
            for i in 0..m {
                let (vin, vout) = (l.v(k as isize - 1, i), l.v(k as isize, i));
                v[i] = s0 * vin;
                a[i] = (vout - vin) / l.blends[k];
            }
            b.push(pending, &s, &v, &a);
            pending = blend;
        }
        // The trapezoid of the speed factor on what is left of leg k.
        let u0 = l.taken(k, k, x0);
        let straight = l.straight(k, x);
        let inv = |c: f64| if c.is_infinite() { 0.0 } else { 1.0 / c };
        let (iu, id) = (inv(l.slope(k, l.up[k])), inv(l.slope(k, l.down[k])));
        let peak = if iu + id == 0.0 {
            1.0
        } else {
            ((straight + x0 * iu + x1 * id) / (iu + id)).min(1.0)
        };
        let (ua, ud) = ((peak - x0).max(0.0) * iu, (peak - x1).max(0.0) * id);
        let cruise = (straight - ua - ud).max(0.0);
        let sp = peak.sqrt();
        // Up to the peak, at the leg's acceleration limit.
        at(k, u0, &mut s);
        on_leg(k, s0, per_second(l.up[k]), &mut v, &mut a);
        b.push(pending, &s, &v, &a);
        pending = (sp - s0) * l.up[k];
        // At the peak.
        at(k, u0 + ua, &mut s);
        on_leg(k, sp, 0.0, &mut v, &mut a);
        b.push(pending, &s, &v, &a);
        pending = if sp > 0.0 {
            cruise * l.legs[k] / sp
        } else {
            0.0
        };
        // Down to the next via point's factor, at the leg's deceleration limit.
        at(k, u0 + ua + cruise, &mut s);
        on_leg(k, sp, -per_second(l.down[k]), &mut v, &mut a);
        b.push(pending, &s, &v, &a);
        pending = (sp - s1) * l.down[k];
        // At the start of the next blend (or the next via point), whose piece the next
        // leg's first knot sets.
        at(k, 1.0 - l.taken(k, k + 1, x1), &mut s);
        on_leg(k, s1, 0.0, &mut v, &mut a);
        b.push(pending, &s, &v, &a);
        pending = 0.0;
    }
    // The last knot is the goal, at rest (no blend at the last via point).
    let last = b.p.len() - 1;
    b.p.states[last * m..(last + 1) * m].copy_from_slice(l.point(l.n() - 1));
    b.p.velocities[last * m..(last + 1) * m]
        .iter_mut()
        .for_each(|o| *o = 0.0);
    b.p.accelerations[last * m..(last + 1) * m]
        .iter_mut()
        .for_each(|o| *o = 0.0);
    b.p
}

/// The blend duration at full speed of the corner between legs `a -> b` and `b -> c`, each
/// at the plan's speeds (the slowest robot to arrive at top speed).
fn corner_blend(space: &Space, limits: &Limits, a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let velocity = |p: &[f64], q: &[f64]| {
        let d = space.motion_cost(p, q);
        p.iter()
            .zip(q)
            .map(|(x, y)| if d > 0.0 { (y - x) / d } else { 0.0 })
            .collect::<Vec<f64>>()
    };
    blend_time(limits, &velocity(a, b), &velocity(b, c))
}

/// How long a change of velocities from `from` to `to` takes within the limits: the
/// largest `|dV_i| / a_i` (the robot that needs longest sets the blend).
fn blend_time(limits: &Limits, from: &[f64], to: &[f64]) -> f64 {
    from.iter()
        .zip(to)
        .enumerate()
        .map(|(i, (&from, &to))| {
            let dv = (to - from).abs();
            if dv == 0.0 {
                0.0
            } else {
                dv / limits.of(i, from, to)
            }
        })
        .fold(0.0, f64::max)
}

/// True when the straight leg from `a` to `b` is usable (as a blend's samples are checked).
fn chord_usable(space: &Space, a: &[f64], b: &[f64]) -> bool {
    let longest = a
        .iter()
        .zip(b)
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max);
    let pieces = (longest / (CHECK_FRACTION * space.step)).ceil().max(1.0) as usize;
    let mut s = vec![0.0; a.len()];
    (0..=pieces).all(|j| {
        let f = j as f64 / pieces as f64;
        for (o, (x, y)) in s.iter_mut().zip(a.iter().zip(b)) {
            *o = x + (y - x) * f;
        }
        space.usable(&s).is_some()
    })
}

/// Most via points [`simplify`] looks at: a longer plan is ramped as it is.
const MAX_SIMPLIFY: usize = 2_000;

/// The plan without the via points of its legs too short for their corners: a search's
/// path often turns twice within millimetres (a leg of a few milliseconds between two
/// large changes of velocity), and a ramp must all but stop at each such corner. A via
/// point whose shorter leg is shorter than its corner's blend at full speed is dropped
/// when the straight leg between its neighbours is usable, shortest legs first; the legs
/// are timed as the plan's are (the slowest robot to arrive at top speed).
fn simplify(space: &Space, plan: &Plan, limits: &Limits) -> Plan {
    // Knots by their index in the plan, so that a chord is known by its two ends.
    let mut pts: Vec<usize> = (0..plan.len()).collect();
    if pts.len() > MAX_SIMPLIFY {
        return plan.clone();
    }
    let at = |k: usize| plan.knot(k);
    // Chords found unusable: they stay so (same ends, same test), so each is checked once
    // rather than on every round (which made long plans quadratic in checks).
    let mut unusable: std::collections::HashSet<(usize, usize)> = Default::default();
    loop {
        let mut candidates: Vec<(f64, usize)> = (1..pts.len().saturating_sub(1))
            .filter_map(|k| {
                let (a, b, c) = (at(pts[k - 1]), at(pts[k]), at(pts[k + 1]));
                let shorter = space.motion_cost(a, b).min(space.motion_cost(b, c));
                (shorter < corner_blend(space, limits, a, b, c)).then_some((shorter, k))
            })
            .collect();
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let Some(&(_, k)) = candidates.iter().find(|&&(_, k)| {
            let ends = (pts[k - 1], pts[k + 1]);
            if unusable.contains(&ends) {
                return false;
            }
            let ok = chord_usable(space, at(ends.0), at(ends.1));
            if !ok {
                unusable.insert(ends);
            }
            ok
        }) else {
            break;
        };
        pts.remove(k);
    }
    let pts: Vec<&[f64]> = pts.into_iter().map(at).collect();
    Plan::timed(space, &pts)
}

/// The acceleration-limited profile of `plan` in `space` (see the module docs).
pub fn ramp(space: &Space, plan: &Plan, limits: &Limits) -> Profile {
    if limits.is_none() {
        return Profile::of_plan(plan);
    }
    let plan = &simplify(space, plan, limits);
    let l = Polyline::new(plan, limits);
    if l.legs.is_empty() {
        return Profile::of_plan(plan);
    }
    let mut x = l.corner_caps(space);
    if !l.settle(&mut x) {
        // Stopping at every via point always fits: each leg a trapezoid from rest to rest.
        x.iter_mut().for_each(|x| *x = 0.0);
    }
    profile(&l, &x)
}

/// The profile that the robots follow for `plan` (the plan itself, as a profile, without
/// limits) and the plan's metrics for it: the makespan and the clearance of the profile,
/// the jump plan's makespan kept beside them.
pub fn timed(space: &Space, plan: &Plan, limits: &Limits, metrics: Metrics) -> (Profile, Metrics) {
    if limits.is_none() {
        return (Profile::of_plan(plan), metrics);
    }
    let p = ramp(space, plan, limits);
    let m = Metrics {
        makespan: p.makespan(),
        jump_makespan: plan.makespan(),
        min_clearance: min_clearance(space, &p),
        ..metrics
    };
    (p, m)
}

/// The smallest clearance between two exact footprints along `p`, sampled where the
/// fastest robot has moved a tenth of the planner's step (as the plan's metrics are).
pub fn min_clearance(space: &Space, p: &Profile) -> f64 {
    let fleet = space.fleet();
    let mut s = vec![0.0; p.dim];
    let mut best = f64::INFINITY;
    for k in 0..p.len() {
        let Some(&next) = p.times.get(k + 1) else {
            best = best.min(fleet.closest(p.knot(k)).clearance);
            break;
        };
        let dt = next - p.times[k];
        let fastest = (0..p.dim)
            .map(|i| {
                let v = p.velocity(k)[i];
                v.abs().max((v + p.acceleration(k, i) * dt).abs())
            })
            .fold(0.0, f64::max);
        let n = ((fastest * dt) / (CHECK_FRACTION * space.step))
            .ceil()
            .max(1.0) as usize;
        for j in 0..n {
            p.state_at(p.times[k] + dt * j as f64 / n as f64, &mut s);
            best = best.min(fleet.closest(&s).clearance);
        }
    }
    best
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
        let l = Polyline::new(&plan, &limits);
        let fits = (l.legs[0].min(l.legs[1]) / l.blends[1]).min(1.0);
        assert!(
            !l.blend_usable(&space, 1, fits),
            "the corner's blend should cut into the region"
        );
        let p = ramp(&space, &plan, &limits);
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

    /// Two robots that never meet, on one leg or two collinear ones: the fleet ramps up
    /// once, cruises and ramps down once, so the profile takes exactly as long as the
    /// robot whose trapezoid is longest (the lower bound), and passing the via point of the
    /// two-leg plan costs nothing since no velocity changes there.
    #[test]
    fn a_straight_plan_takes_exactly_its_slowest_robots_trapezoid() {
        let space = fixtures::apart([1.0, 0.5]);
        let limits = Limits {
            accel: vec![1.0, 0.25],
            decel: vec![2.0, 0.125],
        };
        // Robot 1 alone: 2 s up (0.5 m), 4 s down (1 m), 8.5 m at 0.5 m/s (17 s): 23 s.
        let bound = lower_bound(&space, &limits);
        assert!((bound - 23.0).abs() < 1e-12, "{bound}");
        for states in [
            vec![&[0.0, 0.0][..], &[10.0, 10.0][..]],
            vec![&[0.0, 0.0][..], &[4.0, 4.0][..], &[10.0, 10.0][..]],
        ] {
            let plan = Plan::timed(&space, &states);
            assert!((plan.makespan() - 20.0).abs() < 1e-12);
            let p = ramp(&space, &plan, &limits);
            assert!(
                (p.makespan() - bound).abs() < 1e-9,
                "{} legs: {} s, not {bound} s",
                states.len() - 1,
                p.makespan()
            );
        }
    }

    /// A search's path that turns twice within 2 mm (robot 1 stands for 2 ms): ramped as it
    /// is, the fleet would all but stop there; the micro-leg is dropped (the straight leg
    /// past it is usable), so the profile is the straight plan's, exactly its slowest
    /// robot's trapezoid.
    #[test]
    fn a_leg_of_millimetres_between_two_corners_is_dropped() {
        let space = fixtures::apart([1.0, 0.5]);
        let limits = Limits {
            accel: vec![1.0, 0.25],
            decel: vec![2.0, 0.125],
        };
        let jerky = Plan::timed(
            &space,
            &[&[0.0, 0.0], &[5.0, 5.0], &[5.002, 5.0], &[10.0, 10.0]],
        );
        // One of the two corners goes; the other is (next to) straight then.
        assert_eq!(simplify(&space, &jerky, &limits).len(), 3);
        let p = ramp(&space, &jerky, &limits);
        assert!((p.makespan() - 23.0).abs() < 1e-2, "{}", p.makespan());
        // As it is, the fleet slows to a crawl at the corners: much longer.
        let l = Polyline::new(&jerky, &limits);
        let mut x = l.corner_caps(&space);
        assert!(l.settle(&mut x));
        assert!(profile(&l, &x).makespan() > 25.0);
        // Where the corners are far apart they stay: a leg of 2 s at 0.5 m/s.
        let slow = Plan::timed(
            &space,
            &[&[0.0, 0.0], &[5.0, 5.0], &[7.0, 5.0], &[10.0, 10.0]],
        );
        let kept = simplify(&space, &slow, &Limits::none(2));
        assert_eq!(kept.len(), 4);
    }
}
