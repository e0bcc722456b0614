//! A first plan for large fleets: the delay plan. Robots are taken one at a time, longest
//! drive first,
//! and each gets the shortest wait at its start (in steps of [`DELAY_STEP`]) after which it
//! can drive to its goal at top speed without meeting a robot already planned. Its knots
//! (every robot's start and arrival) join the roadmap as vertices and its legs as candidate
//! edges, so the search can always fall back on it, and shortcutting then improves on it.
//!
//! Random samples alone stop finding a way through once dozens of robots cross (in 32
//! dimensions almost every sample collides somewhere); the delay plan exists whenever each
//! robot's start and goal are clear of the others' paths, as in every generated scenario.
//! When some robot finds no wait that works (a robot waits on another's path, say), there is
//! no delay plan and the roadmap is the samples alone.

use crate::resources::budget::Budget;
use crate::space::pairs::PairTables;
use crate::space::Space;

/// Resolution of the waits, s.
pub const DELAY_STEP: f64 = 0.1;

/// Where robot `i` is at time `time` with start delay `delay`, m.
fn at(space: &Space, i: usize, delay: f64, time: f64) -> f64 {
    (space.max_speeds[i] * (time - delay)).clamp(0.0, space.lengths[i])
}

/// The grid indices robot `i` can snap to between times `t0` and `t1` (it moves less than
/// `h / 2` in between): the grid points around where it is at either end.
fn span(space: &Space, t: &PairTables, i: usize, delay: f64, t0: f64, t1: f64) -> (usize, usize) {
    let (a, _) = t.around(i, at(space, i, delay, t0));
    let (_, b) = t.around(i, at(space, i, delay, t1));
    (a, b)
}

/// The delay of each robot, or `None` when some robot has no wait that works, or when the
/// budget runs out first ([`Budget::seeding_over`], with a note).
pub fn delays(space: &Space, budget: &Budget) -> Option<Vec<f64>> {
    let t = space.tables.as_ref()?;
    let m = space.dim();
    let travel: Vec<f64> = (0..m)
        .map(|i| space.lengths[i] / space.max_speeds[i])
        .collect();
    let v_max = space.max_speeds.iter().copied().fold(0.0, f64::max);
    // Sample times close enough that no robot moves more than half a grid step between.
    let tau = t.spacing() / (2.0 * v_max);
    let limit: f64 = travel.iter().sum::<f64>() + DELAY_STEP;
    // The robot with the longest drive goes first (it sets the makespan, so it should not
    // wait), then the others by decreasing drive; ties by index.
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| travel[b].total_cmp(&travel[a]).then(a.cmp(&b)));
    let mut planned = vec![false; m];
    let mut delay = vec![0.0; m];
    // Sample intervals looked at, to ask the clock only every so often.
    let mut looked = 0u64;
    let out_of_time = |looked: &mut u64| {
        *looked += 1;
        // The first look asks too, so that even a small fleet stops on a spent budget.
        if *looked % 4096 == 1 && budget.seeding_over() {
            budget.note("the delay plan was not finished in time");
            true
        } else {
            false
        }
    };
    for &i in &order {
        planned[i] = true;
        let others: Vec<usize> = t
            .meets(i)
            .iter()
            .copied()
            .filter(|&j| planned[j] && j != i)
            .collect();
        if others.is_empty() {
            continue;
        }
        // Every scheduled robot is at its goal for good after `settled`.
        let settled = others
            .iter()
            .map(|&j| delay[j] + travel[j])
            .fold(0.0, f64::max);
        let mut d = 0.0;
        // The sample index of the last conflict: checked first on the next try.
        let mut hot = 0usize;
        loop {
            if d > limit {
                return None;
            }
            let end = settled.max(d + travel[i]);
            let samples = (end / tau).ceil() as usize + 1;
            // A conflict in the interval after sample n: any pair of grid points the two
            // robots may snap to in it is bad, so that every check of the plan's legs, which
            // snap their own check points, finds the same pairs free.
            let conflict = |n: usize| {
                let (t0, t1) = ((n as f64 * tau).min(end), ((n + 1) as f64 * tau).min(end));
                let (i0, i1) = span(space, t, i, d, t0, t1);
                others.iter().any(|&j| {
                    let (j0, j1) = span(space, t, j, delay[j], t0, t1);
                    (i0..=i1).any(|ki| (j0..=j1).any(|kj| !t.pair_ok(i, j, ki, kj)))
                })
            };
            let hot_start = hot.min(samples - 1);
            let mut stopped = false;
            let found = (hot_start..samples).chain(0..hot_start).find(|&n| {
                if out_of_time(&mut looked) {
                    stopped = true;
                    return true;
                }
                conflict(n)
            });
            if stopped {
                return None;
            }
            match found {
                Some(n) => {
                    hot = n;
                    d += DELAY_STEP;
                }
                None => break,
            }
        }
        delay[i] = d;
    }
    Some(delay)
}

/// The delay plan as coordination states from start to goal: a knot wherever some robot
/// sets off or arrives, every robot moving linearly in between.
pub fn delay_plan(space: &Space, budget: &Budget) -> Option<Vec<Vec<f64>>> {
    let delay = delays(space, budget)?;
    let m = space.dim();
    let travel: Vec<f64> = (0..m)
        .map(|i| space.lengths[i] / space.max_speeds[i])
        .collect();
    let mut events: Vec<f64> = delay
        .iter()
        .zip(&travel)
        .flat_map(|(d, t)| [*d, d + t])
        .collect();
    events.push(0.0);
    events.sort_by(f64::total_cmp);
    // Events closer than a millisecond become one knot: a leg that short would have its
    // speeds lost in the rounding of the knot times (the merged legs are checked below).
    events.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
    let tables = space.tables.as_ref()?;
    // Knots on grid points, where the exact test and the tables agree.
    let state = |time: f64| -> Vec<f64> {
        (0..m)
            .map(|i| tables.at(i, tables.snap(i, at(space, i, delay[i], time))))
            .collect()
    };
    let mut path: Vec<Vec<f64>> = events.into_iter().map(state).collect();
    path.dedup();
    // The roadmap's checks decide; a plan they reject is no plan.
    let mut prev = (path[0].clone(), space.usable(&path[0])?);
    for x in &path[1..] {
        let u = space.usable(x)?;
        space.check_edge(&prev.0, prev.1, x, u)?;
        prev = (x.clone(), u);
    }
    Some(path)
}
