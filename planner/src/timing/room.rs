//! How much room a timed plan leaves the executor to stop the fleet.
//!
//! The executor holds the fleet whenever the clearance the robots would have while they
//! stop (each moved on along its path by its stopping distance, `v * t_r + v^2 / (2 a)`,
//! checked half way and at the end) falls below the margin. A plan whose robots pass each
//! other at speed, just outside the margin, is collision-free yet makes the executor hold
//! as it runs exactly to plan. [`stop_clearance`] is that clearance along the plan itself,
//! at the planned speeds, so that a planner can prefer plans the executor can follow
//! without a hold.

use crate::space::Space;
use crate::timing::pace::REACTION;
use crate::timing::ramp::{Limits, Profile};
use paracord_shared::geometry::Pose;

/// The smallest clearance, m, between footprints over the plan `p`, now, half way and at
/// the end of the stopping motion every robot would make if told to stop at that moment
/// (its planned speed kept for [`REACTION`] s, then braking at its `limits.decel`; beyond
/// a path's end along its end tangent, as the executor predicts it), sampled every
/// quarter of the space's step of the fastest robot and at every knot. Infinite where a
/// robot has no braking limit: such a plan is not judged.
pub fn stop_clearance(space: &Space, p: &Profile, limits: &Limits) -> f64 {
    scan(space, p, limits, f64::NEG_INFINITY)
}

/// Whether the plan `p` keeps the margin in [`stop_clearance`] (stops scanning at the
/// first moment it does not).
pub fn leaves_room(space: &Space, p: &Profile, limits: &Limits) -> bool {
    scan(space, p, limits, space.margin) >= space.margin
}

/// [`stop_clearance`], returning early once below `floor`.
fn scan(space: &Space, p: &Profile, limits: &Limits, floor: f64) -> f64 {
    let m = space.dim();
    if m < 2 || p.is_empty() || limits.decel.iter().any(|d| !d.is_finite() || *d <= 0.0) {
        return f64::INFINITY;
    }
    let fastest = space.max_speeds.iter().cloned().fold(0.0f64, f64::max);
    if fastest <= 0.0 {
        return f64::INFINITY;
    }
    let step = space.step / (4.0 * fastest);
    let fleet = space.fleet();
    let end = p.makespan();
    // Sample times: the grid and the knots, in order.
    let n = (end / step).ceil() as usize;
    let mut times: Vec<f64> = (0..=n).map(|k| (k as f64 * step).min(end)).collect();
    times.extend_from_slice(&p.times);
    times.sort_by(f64::total_cmp);
    times.dedup();
    let (mut s, mut v) = (vec![0.0; m], vec![0.0; m]);
    let mut poses = [
        Vec::with_capacity(m),
        Vec::with_capacity(m),
        Vec::with_capacity(m),
    ];
    let mut worst = f64::INFINITY;
    for &t in &times {
        p.state_at(t, &mut s);
        p.velocity_at(t, &mut v);
        for q in poses.iter_mut() {
            q.clear();
        }
        for i in 0..m {
            let u = v[i].max(0.0);
            let d = u * REACTION + u * u / (2.0 * limits.decel[i]);
            let path = &space.paths[i];
            for (q, x) in poses.iter_mut().zip([s[i], s[i] + d / 2.0, s[i] + d]) {
                let c = x.clamp(0.0, path.length());
                let at = path.pose(c);
                q.push(Pose::new(at.position + at.tangent * (x - c), at.heading));
            }
        }
        for q in &poses {
            worst = worst.min(fleet.closest_at(q).clearance);
        }
        if worst < floor {
            break;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timing::ramp::min_clearance;
    use paracord_shared::footprint::Footprint;
    use paracord_shared::geometry::vec2;
    use paracord_shared::path::Path;
    use paracord_shared::safety::SafetyParams;

    #[test]
    fn a_robot_braking_toward_a_standing_one_leaves_its_reaction_distance_less() {
        // R0 stands at the end of its path, (4, 0). R1 drives along the same line from
        // (10, 0) toward it at 1 m/s and brakes at 1 m/s^2 from s = 4.5 m to rest at s = 5 m,
        // 1 m from R0: 0.2 m squares keep 0.8 m. Told to stop as it starts braking,
        // R1 would first go on for REACTION s at 1 m/s, then brake 0.5 m: 0.1 m less.
        let line = |a: [f64; 2], b: [f64; 2]| {
            Path::from_waypoints(&[vec2(a[0], a[1]), vec2(b[0], b[1])], 0.0).unwrap()
        };
        let space = Space::from_parts(
            vec![line([0.0, 0.0], [4.0, 0.0]), line([10.0, 0.0], [0.5, 0.0])],
            vec![Footprint::rectangle(0.2, 0.2).unwrap(); 2],
            vec![1.0, 1.0],
            0.05,
            SafetyParams::new(0.01, 1.0, 10.0).unwrap(),
            0.05,
        );
        let p = Profile {
            dim: 2,
            times: vec![0.0, 4.5, 5.5, 8.0],
            states: vec![4.0, 0.0, 4.0, 4.5, 4.0, 5.0, 4.0, 5.0],
            velocities: vec![0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            accelerations: vec![0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        };
        let limits = Limits {
            accel: vec![1.0; 2],
            decel: vec![1.0; 2],
        };
        let planned = min_clearance(&space, &p);
        assert!((planned - 0.8).abs() < 1e-6, "{planned}");
        let c = stop_clearance(&space, &p, &limits);
        let expected = 0.8 - REACTION * 1.0;
        assert!((c - expected).abs() < 1e-6, "{c} against {expected}");
        // The same drive with R1's path ending at its rest: the executor continues the
        // stopping motion along the end tangent, and so does the check.
        let short = Space::from_parts(
            vec![line([0.0, 0.0], [4.0, 0.0]), line([10.0, 0.0], [5.0, 0.0])],
            vec![Footprint::rectangle(0.2, 0.2).unwrap(); 2],
            vec![1.0, 1.0],
            0.05,
            SafetyParams::new(0.01, 1.0, 10.0).unwrap(),
            0.05,
        );
        let c = stop_clearance(&short, &p, &limits);
        assert!((c - expected).abs() < 1e-6, "{c} against {expected}");
        assert!(leaves_room(&short, &p, &limits));
        // Without a braking limit there is nothing to judge.
        assert_eq!(stop_clearance(&space, &p, &Limits::none(2)), f64::INFINITY);
    }
}
