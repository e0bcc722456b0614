//! The exact lattice reference: never worse than the roadmap on time, collision-free when
//! re-checked at 1 cm, at top speed on every leg, and refusing what it cannot hold.

#![allow(clippy::needless_range_loop)] // index loops over robots read clearer in checks

use std::path::Path;

use paracord_planner::grid::GridError;
use paracord_planner::scenario::Scenario;

fn load(name: &str) -> Scenario {
    Scenario::load(Path::new(&format!(
        "{}/../config/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )))
    .unwrap()
}

#[test]
fn grid_optimum_bounds_the_roadmap_and_is_a_valid_plan() {
    for name in ["paper-experiment", "paper-two-robots"] {
        let sc = load(name);
        let prm = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
        let (grid, points) = paracord_planner::plan_grid(&sc, sc.dt, &mut |_| {}).unwrap();
        assert!(points > 1000);
        let (g, p) = (
            grid.time_only.metrics.makespan,
            prm.time_only.metrics.makespan,
        );
        // The lattice holds the time-optimal plans of these scenarios exactly (top speed
        // all the way for the slowest robot), so no roadmap plan can beat it.
        assert!(g <= p + 1e-6, "{name}: grid {g} > prm {p}");
        let lower = grid
            .space
            .lengths
            .iter()
            .zip(&grid.space.max_speeds)
            .map(|(l, v)| l / v)
            .fold(0.0, f64::max);
        assert!(g >= lower - 1e-9, "{name}: faster than physically possible");
        let plan = &grid.time_only.plan;
        let fleet = grid.space.fleet();
        let mut x = vec![0.0; plan.dim];
        for k in 0..plan.len() - 1 {
            let v = plan.leg_velocity(k);
            let top = v
                .iter()
                .zip(&grid.space.max_speeds)
                .map(|(v, m)| v.abs() / m)
                .fold(0.0, f64::max);
            assert!(
                (top - 1.0).abs() < 1e-9,
                "{name}: leg {k} has no robot at top speed"
            );
            let (a, b) = (plan.knot(k), plan.knot(k + 1));
            let n = ((0..plan.dim)
                .map(|i| (b[i] - a[i]).abs())
                .fold(0.0, f64::max)
                / 0.01)
                .ceil()
                .max(1.0) as usize;
            for j in 0..=n {
                for i in 0..plan.dim {
                    x[i] = a[i] + (b[i] - a[i]) * j as f64 / n as f64;
                }
                assert!(
                    fleet.closest(&x).clearance >= grid.space.margin - 1e-9,
                    "{name}: contact at {x:?}"
                );
            }
        }
    }
}

#[test]
fn grid_refuses_large_problems_with_a_clear_message() {
    let sc = load("warehouse-eight");
    let Err(e) = paracord_planner::plan_grid(&sc, sc.dt, &mut |_| {}) else {
        panic!("eight robots must be refused")
    };
    assert!(matches!(e, GridError::TooLarge { robots: 8, .. }));
    let text = e.to_string();
    assert!(
        text.contains("--method prm") && text.contains("8 robots"),
        "{text}"
    );
}

/// The three-robot scenario, where robots must really wait for each other: the roadmap's
/// time-only plan comes within 1% of the lattice optimum (the lattice at dt = 0.1 s is
/// itself coarse, so the roadmap may beat it) for three seeds.
#[test]
fn three_robot_roadmap_plan_is_within_one_percent_of_the_lattice() {
    let sc = load("paper-three-robots");
    let (grid, _) = paracord_planner::plan_grid(&sc, sc.dt, &mut |_| {}).unwrap();
    let g = grid.time_only.metrics.makespan;
    for seed in 1..=3 {
        let mut sc = sc.clone();
        sc.params.seed = seed;
        let p = paracord_planner::plan(&sc, &mut |_| {})
            .unwrap()
            .time_only
            .metrics
            .makespan;
        assert!(p <= g * 1.01, "seed {seed}: roadmap {p} s, lattice {g} s");
    }
}
