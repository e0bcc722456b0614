//! Path shortcutting after the search, as OMPL's path simplifier does: pick two points on
//! the found path (seeded, so the result is reproducible), and when the straight leg
//! between them passes every check of the roadmap's edges and costs less than the path
//! between them, take it. The result is never worse than the search's path and keeps every
//! guarantee of an edge.

use crate::methods::prm::roadmap::Sampler;
use crate::resources::budget::Budget;
use crate::space::Space;

/// Most attempts per shortcutting pass, and the number of attempts in a row that find
/// nothing shorter after which it ends: `(attempts, patience)`. Time-only passes compare
/// motion costs only and can afford many more attempts than passes that must walk the
/// potential along every leg.
pub fn effort(mu: f64) -> (usize, usize) {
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
const MIN_LEG: f64 = 1e-4;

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

/// The fastest ways from `a` to `b`. Moving from `a` to `b` takes at least
/// `T = max_i |b_i - a_i| / v_i`, and every path on which the slowest-to-arrive robot drives
/// at top speed the whole time takes exactly `T`: the other robots are free to go early (at
/// top speed, then wait) or late (wait, then top speed). The straight leg is one such path;
/// `late[i]` picks another, returned as its inner knots (a leg between each, along which
/// every robot moves linearly). Knots closer than [`MIN_LEG`] are merged.
fn fastest_way(space: &Space, a: &[f64], b: &[f64], late: &[bool]) -> Vec<Vec<f64>> {
    let m = a.len();
    let need: Vec<f64> = (0..m)
        .map(|i| (b[i] - a[i]).abs() / space.max_speeds[i])
        .collect();
    let total = need.iter().copied().fold(0.0, f64::max);
    let at = |t: f64| -> Vec<f64> {
        (0..m)
            .map(|i| {
                if need[i] <= 0.0 {
                    return a[i];
                }
                let moved = if late[i] {
                    (t - (total - need[i])).clamp(0.0, need[i])
                } else {
                    t.min(need[i])
                };
                a[i] + (b[i] - a[i]) * (moved / need[i])
            })
            .collect()
    };
    let mut breaks: Vec<f64> = (0..m)
        .map(|i| if late[i] { total - need[i] } else { need[i] })
        .filter(|&t| t > 0.0 && t < total)
        .collect();
    breaks.sort_by(f64::total_cmp);
    let mut knots: Vec<Vec<f64>> = Vec::new();
    let mut last = a.to_vec();
    for t in breaks {
        let x = at(t);
        let far = x.iter().zip(&last).any(|(p, q)| (p - q).abs() >= MIN_LEG)
            && x.iter().zip(b).any(|(p, q)| (p - q).abs() >= MIN_LEG);
        if far {
            last = x.clone();
            knots.push(x);
        }
    }
    knots
}

/// The cost of the legs through `knots` (first and last included) when every leg passes
/// the roadmap's checks, or `None`.
fn checked_cost(space: &Space, knots: &[&[f64]], mu: f64) -> Option<f64> {
    let mut total = 0.0;
    let mut prev: Option<(&[f64], f64)> = None;
    for &x in knots {
        let u = space.usable(x)?;
        if let Some((p, up)) = prev {
            let c = space.check_edge(p, up, x, u)?;
            total += c.motion + mu * c.safety_forward;
        }
        prev = Some((x, u));
    }
    Some(total)
}

/// Shortens `path` (states from start to goal) for the cost `L_m + mu * L_s`: each attempt
/// takes two points on different legs and tries the straight leg between them, and should
/// that be blocked, another fastest way between them, with a random choice of which robots
/// go early and which late.
pub fn shortcut(
    space: &Space,
    mut path: Vec<Vec<f64>>,
    mu: f64,
    seed: u64,
    budget: &Budget,
) -> Vec<Vec<f64>> {
    let m = space.dim();
    let mut rng = Sampler::new(seed ^ 0x5eed_c0de_0000_0001);
    let mut costs: Vec<f64> = path
        .windows(2)
        .map(|w| leg_cost(space, &w[0], &w[1], mu))
        .collect();
    let (attempts, patience) = effort(mu);
    let mut idle = 0;
    for attempt in 0..attempts {
        if idle >= patience {
            break;
        }
        // Leaving time to time and evaluate this plan and the delay plan's alternative.
        if budget.over() || budget.short_of(budget.reserved() * 2) {
            budget.note(format!(
                "shortcutting (mu = {mu}) stopped after {attempt} attempts"
            ));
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
        let late: Vec<bool> = (0..m).map(|_| rng.below(2) == 1).collect();
        let (p1, p2) = (point(&path, k1, f1), point(&path, k2, f2));
        let head = leg_cost(space, &p1, &path[k1 + 1], mu);
        let tail = leg_cost(space, &path[k2], &p2, mu);
        let middle: f64 = costs[k1 + 1..k2].iter().sum();
        let before = head + middle + tail;
        // The motion cost is a lower bound of any way's cost: when even that is no better,
        // there is nothing to check.
        if space.motion_cost(&p1, &p2) >= before - 1e-9 {
            continue;
        }
        let straight = checked_cost(space, &[&p1, &p2], mu).map(|c| (c, Vec::new()));
        let found = straight.or_else(|| {
            let inner = fastest_way(space, &p1, &p2, &late);
            if inner.is_empty() {
                return None;
            }
            let mut knots: Vec<&[f64]> = vec![&p1];
            knots.extend(inner.iter().map(|x| x.as_slice()));
            knots.push(&p2);
            checked_cost(space, &knots, mu).map(|c| (c, inner))
        });
        let Some((cost, inner)) = found else {
            continue;
        };
        if cost >= before - 1e-9 {
            continue;
        }
        idle = 0;
        // path[..=k1], p1, inner..., p2, path[k2 + 1..]
        let mut next: Vec<Vec<f64>> = path[..=k1].to_vec();
        next.push(p1);
        next.extend(inner);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::fixtures;

    /// `L_m + mu * L_s` of a path, leg by leg, by the exact walk.
    fn cost(space: &Space, path: &[Vec<f64>], mu: f64) -> f64 {
        path.windows(2)
            .map(|w| {
                let c = space.edge_cost(&w[0], &w[1]);
                c.motion + mu * c.safety_forward
            })
            .sum()
    }

    /// The footprints keep the margin when the legs are walked ten times finer than the
    /// step, without inflation, and every knot is usable. (A leg need not pass the table
    /// check again: the part of an old leg up to a shortcut's end was checked as part of
    /// that leg, at other check points.)
    fn assert_free(space: &Space, path: &[Vec<f64>]) {
        let fleet = space.fleet();
        for w in path.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            assert!(space.usable(a).is_some() && space.usable(b).is_some());
            let n = space.pieces(a, b, space.step / 10.0);
            for j in 0..=n {
                let f = j as f64 / n as f64;
                let x: Vec<f64> = a.iter().zip(b).map(|(p, q)| p + (q - p) * f).collect();
                assert_eq!(fleet.first_collision(&x, space.margin, &[]), None, "{x:?}");
            }
        }
    }

    #[test]
    fn shortcutting_never_lengthens_the_path_and_keeps_it_free() {
        let space = fixtures::crossing([1.0, 1.0]).with_tables();
        // A all the way, then B: 20 s, when 2 m of A's way is enough before B may go.
        let input = vec![space.start(), vec![10.0, 0.0], space.goal()];
        assert_free(&space, &input);
        for mu in [0.0, 1.0] {
            for seed in 1..=4 {
                let out = shortcut(&space, input.clone(), mu, seed, &Budget::unlimited());
                assert_eq!(out.first(), Some(&space.start()));
                assert_eq!(out.last(), Some(&space.goal()));
                let (before, after) = (cost(&space, &input, mu), cost(&space, &out, mu));
                assert!(
                    after <= before + 1e-9,
                    "mu {mu}, seed {seed}: {after} > {before}"
                );
                if mu == 0.0 {
                    // Time only: far from the 20 s it was given.
                    assert!(after < 15.0, "seed {seed}: {after}");
                    assert!(after >= 10.0 - 1e-9, "faster than a robot drives: {after}");
                }
                assert_free(&space, &out);
                // Shortcuts between points of a path that never backs never back either.
                for w in out.windows(2) {
                    assert!(w[0].iter().zip(&w[1]).all(|(x, y)| x <= y), "{w:?}");
                }
            }
        }
    }

    #[test]
    fn a_path_of_one_leg_is_left_as_it_is() {
        let space = fixtures::apart([1.0, 1.0]);
        let input = vec![space.start(), space.goal()];
        let out = shortcut(&space, input.clone(), 0.0, 1, &Budget::unlimited());
        assert_eq!(out, input);
    }

    #[test]
    fn fastest_ways_take_the_time_of_the_straight_leg() {
        let space = fixtures::crossing([1.0, 0.5]);
        let (a, b) = ([0.0, 0.0], [6.0, 4.0]);
        let straight = space.motion_cost(&a, &b);
        for late in [[false, false], [true, false], [false, true], [true, true]] {
            let inner = fastest_way(&space, &a, &b, &late);
            let mut knots = vec![a.to_vec()];
            knots.extend(inner);
            knots.push(b.to_vec());
            let total: f64 = knots
                .windows(2)
                .map(|w| space.motion_cost(&w[0], &w[1]))
                .sum();
            assert!(
                (total - straight).abs() < 1e-9,
                "{late:?}: {total} vs {straight}"
            );
        }
    }
}
