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
//!
//! The modules: `profile` ([`Profile`] and [`Limits`]), `simplify` (the via points of
//! short legs dropped) and `polyline` (the factors at the via points, steps 1 to 3, and the
//! profile they make).

mod polyline;
mod profile;
mod simplify;
#[cfg(test)]
mod tests;

pub use profile::{Limits, Profile};

use crate::space::Space;
use crate::timing::schedule::{Metrics, Plan};
use polyline::{profile, Polyline};
use simplify::simplify;

/// Tries of slowing a corner's legs before the fleet stops at it instead.
pub const MAX_SLOWDOWNS: usize = 8;

/// The samples of a blend the collision check visits: one per this fraction of the
/// planner's step moved by the fastest robot (the independent check's resolution).
const CHECK_FRACTION: f64 = 0.1;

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
        let fastest = p.fastest_after(k, dt);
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
