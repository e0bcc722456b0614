//! The via points of a plan's legs too short for their corners dropped where the straight
//! leg past them is usable: a search's path often turns twice within millimetres, and a
//! ramp would all but stop at each such corner.

use crate::space::Space;
use crate::timing::schedule::Plan;

use super::polyline::blend_time;
use super::{Limits, CHECK_FRACTION};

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
pub(super) fn simplify(space: &Space, plan: &Plan, limits: &Limits) -> Plan {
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
