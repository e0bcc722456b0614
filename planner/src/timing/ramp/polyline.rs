//! The polyline of a plan and the speed factors at its via points: each corner's blend
//! checked in the usable space and slowed while it is not, the factors lowered until every
//! leg can change between them within its limits, and the profile they make.

use crate::space::Space;
use crate::timing::schedule::Plan;

use super::{Limits, Profile, CHECK_FRACTION, MAX_SLOWDOWNS};

/// Each try slows a failing corner's two legs by this factor.
const SLOWDOWN: f64 = 1.5;

/// Forward and backward passes over the via points' factors, at most (each pass only
/// lowers them, and they settle in a few; if not, the fleet stops at every via point).
const MAX_PASSES: usize = 10_000;

/// The polyline of a plan: its via points, each leg's duration at the plan's speeds and
/// velocities, and what the limits make of them.
pub(super) struct Polyline {
    dim: usize,
    /// Via states, `dim` each.
    points: Vec<f64>,
    /// Leg durations at the plan's speeds, one fewer than the via points.
    pub(super) legs: Vec<f64>,
    /// Each leg's velocities at the plan's speeds, `dim` each.
    velocities: Vec<f64>,
    /// Each leg's least time to change its speed factor by one while speeding up: the
    /// largest `|V_i| / accel_i` (0 without limits).
    up: Vec<f64>,
    /// The same while slowing down, with the deceleration limits.
    down: Vec<f64>,
    /// Each via point's blend duration at full speed, `max_i |dV_i| / a_i` (zero at the
    /// two ends, where the fleet is at rest).
    pub(super) blends: Vec<f64>,
}

impl Polyline {
    /// The polyline of `plan`, without legs that do not move.
    pub(super) fn new(plan: &Plan, limits: &Limits) -> Polyline {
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
    pub(super) fn settle(&self, x: &mut [f64]) -> bool {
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
    pub(super) fn blend_usable(&self, space: &Space, k: usize, x: f64) -> bool {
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
    pub(super) fn corner_caps(&self, space: &Space) -> Vec<f64> {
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
pub(super) fn profile(l: &Polyline, x: &[f64]) -> Profile {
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

/// How long a change of velocities from `from` to `to` takes within the limits: the
/// largest `|dV_i| / a_i` (the robot that needs longest sets the blend).
pub(super) fn blend_time(limits: &Limits, from: &[f64], to: &[f64]) -> f64 {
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
