//! Path shortcutting after the search, as OMPL's path simplifier does: pick two points on
//! the found path (seeded, so the result is reproducible), and when the straight leg
//! between them passes every check of the roadmap's edges and costs less than the path
//! between them, take it. The result is never worse than the search's path and keeps every
//! guarantee of an edge.

use crate::roadmap::Sampler;
use crate::space::Space;

/// Most attempts per shortcutting pass, and the number of attempts in a row that find
/// nothing shorter after which it ends: `(attempts, patience)`. Time-only passes compare
/// motion costs only and can afford many more attempts than passes that must walk the
/// potential along every leg.
pub fn budget(mu: f64) -> (usize, usize) {
    if mu == 0.0 {
        (2000, 400)
    } else {
        (200, 100)
    }
}

/// The cost of a leg of the path, by the same checks as the roadmap's edges (so that a
/// shortcut is compared like with like), or by the exact walk should those reject it.
fn leg_cost(space: &Space, a: &[f64], b: &[f64], mu: f64) -> f64 {
    if mu == 0.0 {
        // Time only: the cost is the motion, no check needed.
        return space.motion_cost(a, b);
    }
    let (ua, ub) = (space.potential(a), space.potential(b));
    let c = space
        .check_edge(a, ua, b, ub)
        .unwrap_or_else(|| space.edge_cost(a, b));
    c.motion + mu * c.safety_forward
}

/// Legs shorter than this (largest robot motion, m) are not made: their durations would be
/// lost in the rounding of the knot times.
const MIN_LEG: f64 = 1e-6;

/// The point at fraction `f` of leg `k`, snapped to an end of the leg when within
/// [`MIN_LEG`] of it.
fn point(path: &[Vec<f64>], k: usize, f: f64) -> Vec<f64> {
    let (a, b) = (&path[k], &path[k + 1]);
    let x: Vec<f64> = a.iter().zip(b).map(|(a, b)| a + (b - a) * f).collect();
    let near = |y: &Vec<f64>| x.iter().zip(y).all(|(p, q)| (p - q).abs() < MIN_LEG);
    if near(a) {
        a.clone()
    } else if near(b) {
        b.clone()
    } else {
        x
    }
}

/// Shortens `path` (states from start to goal) for the cost `L_m + mu * L_s`.
pub fn shortcut(space: &Space, mut path: Vec<Vec<f64>>, mu: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Sampler::new(seed ^ 0x5eed_c0de_0000_0001);
    let mut costs: Vec<f64> = path
        .windows(2)
        .map(|w| leg_cost(space, &w[0], &w[1], mu))
        .collect();
    let (attempts, patience) = budget(mu);
    let mut idle = 0;
    for _ in 0..attempts {
        if idle >= patience {
            break;
        }
        idle += 1;
        let legs = path.len() - 1;
        if legs < 2 {
            break;
        }
        // Two points on different legs: leg k1 at fraction f1, leg k2 > k1 at fraction f2.
        let (mut k1, mut k2) = (rng.below(legs), rng.below(legs));
        if k1 == k2 {
            continue;
        }
        if k1 > k2 {
            std::mem::swap(&mut k1, &mut k2);
        }
        let (f1, f2) = (rng.unit(), rng.unit());
        let (p1, p2) = (point(&path, k1, f1), point(&path, k2, f2));
        let (Some(u1), Some(u2)) = (space.usable(&p1), space.usable(&p2)) else {
            continue;
        };
        let Some(direct) = space.check_edge(&p1, u1, &p2, u2) else {
            continue;
        };
        let direct = direct.motion + mu * direct.safety_forward;
        let head = leg_cost(space, &p1, &path[k1 + 1], mu);
        let tail = leg_cost(space, &path[k2], &p2, mu);
        let middle: f64 = costs[k1 + 1..k2].iter().sum();
        let before = head + middle + tail;
        if direct >= before - 1e-9 {
            continue;
        }
        idle = 0;
        // path[..=k1], p1, p2, path[k2 + 1..]
        let mut next: Vec<Vec<f64>> = path[..=k1].to_vec();
        next.push(p1);
        next.push(p2);
        next.extend_from_slice(&path[k2 + 1..]);
        // Drop zero-length legs (a point taken at a vertex).
        let mut clean: Vec<Vec<f64>> = Vec::with_capacity(next.len());
        for x in next {
            if clean
                .last()
                .is_none_or(|l: &Vec<f64>| l.iter().zip(&x).any(|(a, b)| a != b))
            {
                clean.push(x);
            }
        }
        costs = clean
            .windows(2)
            .map(|w| leg_cost(space, &w[0], &w[1], mu))
            .collect();
        path = clean;
    }
    path
}
