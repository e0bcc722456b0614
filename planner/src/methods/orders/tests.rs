//! The passing orders' tests: known delays, least times that verify, the search against
//! first come, first served and every combination, deadlocks, more rounds never worse.

use paracord_shared::footprint::CIRCLE_SIDES;

use super::*;
use crate::check::verify::verify;
use crate::methods::prm::roadmap::Sampler;
use crate::space::fixtures::{self, RADIUS, STEP};

/// The collision cells alone (no forbidden region).
const COLLISIONS: f64 = f64::INFINITY;

fn unlimited() -> Budget {
    Budget::unlimited()
}

#[test]
fn two_robots_crossing_at_right_angles_take_the_known_delay() {
    // Both at 1 m/s through the middle of their 10 m paths: the obstacle is a disc of
    // radius R about (5, 5) (R between the discs' and their 16-gons' corner circles',
    // plus the inflated need), and the best plan delays one robot by R * sqrt(2), its
    // line s_b = s_a - delay touching the disc.
    let space = fixtures::crossing([1.0, 1.0]).with_tables();
    let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
    assert_eq!(problem.conflicts.len(), 1);
    let settings = Settings::planner(Objective::Makespan, 1);
    let (plans, report, _) = plan(
        &space,
        COLLISIONS,
        Shape::Staircase,
        &settings,
        &unlimited(),
    )
    .unwrap();
    let need = STEP;
    let corner = RADIUS / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
    let low = 10.0 + (2.0 * RADIUS + need) * 2f64.sqrt();
    let high = 10.0 + (2.0 * corner + need) * 2f64.sqrt();
    let h = STEP / 2.0;
    for plan in &plans {
        let makespan = plan.makespan();
        assert!(
            makespan >= low - 1e-9 && makespan <= high + 2.0 * h,
            "{makespan} not in [{low}, {high} + grid]"
        );
        verify(&space, plan).unwrap();
    }
    // One robot drives through at once: its arrival is its drive alone.
    let first = report
        .arrivals
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!((first - 10.0).abs() < 1e-9, "{:?}", report.arrivals);
}

/// `m` robots on straight 8 to 12 m paths through a 6 m square, starts and goals
/// outside it, random top speeds.
fn random_lines(m: usize, seed: u64) -> Space {
    let mut rng = Sampler::new(seed);
    let ends: Vec<([f64; 2], [f64; 2])> = (0..m)
        .map(|k| {
            let angle = std::f64::consts::PI * (k as f64 + rng.unit()) / m as f64;
            let (c, s) = (angle.cos(), angle.sin());
            let off = 2.0 * rng.unit() - 1.0;
            let (a, b) = (4.0 + 2.0 * rng.unit(), 4.0 + 2.0 * rng.unit());
            let flip = if rng.below(2) == 0 { 1.0 } else { -1.0 };
            (
                [-flip * a * c - off * s, -flip * a * s + off * c],
                [flip * b * c - off * s, flip * b * s + off * c],
            )
        })
        .collect();
    let speeds: Vec<f64> = (0..m).map(|_| 0.5 + rng.unit()).collect();
    fixtures::lines(&ends, &speeds).with_tables()
}

/// The least times: every active wait holds, and every node's time is forced (0 at a
/// start, else the robot's previous node at top speed or an active wait).
fn least(problem: &Problem, sides: &[u8], times: &Times) {
    for (c, &s) in sides.iter().enumerate() {
        assert!(
            problem.holds(c, s as usize, times).0,
            "conflict {c} side {s}"
        );
    }
    let mut forced = vec![false; problem.nodes()];
    for r in 0..problem.robots() {
        let base = problem.offset[r];
        forced[base] |= times.at[base] == 0.0;
        let nodes = base + 1..base + problem.events[r].len();
        for (k, f) in nodes.clone().zip(&mut forced[nodes]) {
            let t = times.at[k - 1] + problem.chain[k - 1];
            assert!(times.at[k] >= t - 1e-9);
            *f |= times.at[k] <= t + 1e-9;
        }
    }
    for (c, &s) in sides.iter().enumerate() {
        for &(w, o) in problem.conflicts[c].sides[s as usize].as_ref().unwrap() {
            forced[w as usize] |= times.at[w as usize] <= times.at[o as usize] + 1e-9;
        }
    }
    assert!(forced.iter().all(|&f| f), "a node later than it must be");
}

#[test]
fn fixed_orders_give_the_least_times_and_plans_that_verify() {
    let (mut checked, mut conflicts) = (0, 0);
    for seed in 1..=12 {
        let m = 2 + (seed as usize % 3);
        let space = random_lines(m, seed);
        // The collision cells alone, so that the check of the margin is tight.
        let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
        let n = problem.conflicts.len();
        let mut rng = Sampler::new(seed + 100);
        let mut scratch = Scratch::default();
        for _ in 0..8 {
            let sides: Vec<u8> = problem
                .conflicts
                .iter()
                .map(|c| match (c.possible(0), c.possible(1)) {
                    (true, true) => rng.below(2) as u8,
                    (a, _) => u8::from(!a),
                })
                .collect();
            let Some(times) = problem.times(
                &sides.iter().map(|&s| Some(s)).collect::<Vec<_>>(),
                &mut scratch,
            ) else {
                continue;
            };
            least(&problem, &sides, &times);
            for r in 0..m {
                let alone = space.lengths[r] / space.max_speeds[r];
                assert!(times.arrivals[r] >= alone - 1e-9);
            }
            for crawl in CRAWL {
                let path = problem.path(&times, crawl);
                let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
                let plan = Plan::timed(&space, &states);
                verify(&space, &plan).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
                // Re-timing never makes a robot later than its least time.
                let arrive = arrivals(&space, &plan);
                for (a, least) in arrive.iter().zip(&times.arrivals) {
                    assert!(a <= &(least + 1e-6), "seed {seed}");
                }
            }
            checked += 1;
        }
        conflicts += n;
    }
    assert!(
        checked >= 40 && conflicts >= 20,
        "{checked} order sets, {conflicts} conflicts"
    );
}

#[test]
fn the_search_beats_first_come_first_served_and_is_repeatable() {
    for seed in 1..=6 {
        let space = random_lines(5, seed);
        let problem = Problem::new(&space, space.safety.u_max, Shape::Staircase);
        for objective in [Objective::Makespan, Objective::Total] {
            let best = search(&problem, &Settings::planner(objective, 7), &unlimited()).unwrap();
            let again = search(&problem, &Settings::planner(objective, 7), &unlimited()).unwrap();
            assert_eq!(best.sides, again.sides, "same seed, same orders");
            let fcfs = search(&problem, &Settings::fcfs(), &unlimited()).unwrap();
            let key = |f: &Found| objective.key(&f.times.arrivals);
            assert!(!better(key(&fcfs), key(&best)), "seed {seed}");
            // Local search alone against every combination, on few conflicts.
            let mut local = Settings::planner(objective, 7);
            local.exhaustive = 0;
            let local = search(&problem, &local, &unlimited()).unwrap();
            let mut all = Settings::planner(objective, 7);
            all.exhaustive = 20;
            if let Ok(exact) = search(&problem, &all, &unlimited()) {
                if exact.how == "every combination of orders" {
                    assert!(!better(key(&local), key(&exact)), "seed {seed}");
                }
            }
        }
    }
}

#[test]
fn robots_that_swap_ends_on_one_line_have_no_plan() {
    // Each robot's goal is the other's start: the one conflict holds both goals, so
    // neither can go first. Every search must refuse, the exhaustive one included.
    let space = fixtures::lines(
        &[([0.0, 0.0], [10.0, 0.0]), ([10.0, 0.0], [0.0, 0.0])],
        &[1.0, 1.0],
    )
    .with_tables();
    let problem = Problem::new(&space, COLLISIONS, Shape::Staircase);
    assert!(problem
        .conflicts
        .iter()
        .any(|c| !c.possible(0) && !c.possible(1)));
    for settings in [Settings::planner(Objective::Makespan, 1), Settings::fcfs()] {
        let err = search(&problem, &settings, &unlimited()).unwrap_err();
        assert_eq!(err.robots, vec![0, 1]);
    }
    // Nor is an impossible side ever read as no wait.
    let mut scratch = Scratch::default();
    for s in [0, 1] {
        let sides = vec![Some(s); problem.conflicts.len()];
        assert_eq!(problem.times(&sides, &mut scratch), None);
    }
}

#[test]
fn more_rounds_never_give_worse_orders() {
    // What a longer --time-limit buys: more rounds of the same seeded sequence, the best
    // kept, so the objective never grows.
    let mut searched = 0;
    for seed in 1..=5 {
        let space = random_lines(7, seed);
        let problem = Problem::new(&space, space.safety.u_max, Shape::Staircase);
        for objective in [Objective::Makespan, Objective::Total] {
            let mut last: Option<(f64, f64)> = None;
            for rounds in [0, 5, 20, 80] {
                let mut s = Settings::planner(objective, seed);
                (s.rounds, s.exhaustive) = (rounds, 0);
                let Ok(found) = search(&problem, &s, &unlimited()) else {
                    // Random lines may overlap from a start to a goal: no plan at all.
                    let stuck = problem
                        .conflicts
                        .iter()
                        .any(|c| !c.possible(0) && !c.possible(1));
                    assert!(
                        stuck,
                        "seed {seed}: a deadlock with every conflict passable"
                    );
                    continue;
                };
                let key = objective.key(&found.times.arrivals);
                if let Some(prev) = last {
                    assert!(!better(prev, key), "seed {seed}: {rounds} rounds worse");
                }
                last = Some(key);
                searched += 1;
            }
        }
    }
    assert!(searched >= 24, "{searched} searches");
}

#[test]
fn a_zone_reserved_as_a_whole_waits_at_least_as_long() {
    for seed in 1..=6 {
        let space = random_lines(4, seed);
        let stair = Problem::new(&space, space.safety.u_max, Shape::Staircase);
        let zone = Problem::new(&space, space.safety.u_max, Shape::Box);
        assert_eq!(stair.conflicts.len(), zone.conflicts.len());
        let mut scratch = Scratch::default();
        let sides: Vec<Option<u8>> = search(&zone, &Settings::fcfs(), &unlimited())
            .unwrap()
            .sides
            .into_iter()
            .map(Some)
            .collect();
        let z = zone.times(&sides, &mut scratch).unwrap();
        let s = stair.times(&sides, &mut scratch).unwrap();
        for r in 0..4 {
            assert!(
                s.arrivals[r] <= z.arrivals[r] + 1e-9,
                "seed {seed} robot {r}"
            );
        }
    }
}
