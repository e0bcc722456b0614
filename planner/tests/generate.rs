//! Generated scenarios: they load as ordinary scenario files, keep every start and goal off
//! the other robots' paths, and plan, up to 32 robots, into plans that pass the independent
//! check at ten times the planner's resolution and the schedule checker of `paracord publish`
//! and `paracord-exec`. The same seed gives the same file. The layouts where coordination
//! is hard (star, crossing corridors, dense warehouse) are checked over seeds 1 to 3 and
//! planned up to 8 robots.

use std::path::Path;

use paracord_planner::export::schedule_wire;
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::scenario::Scenario;
use paracord_planner::space::Space;
use paracord_planner::verify::verify;
use paracord_shared::check::check;
use paracord_shared::wire::Schedule;

fn load(text: &str, name: &str) -> Scenario {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    Scenario::load(Path::new(&file)).unwrap()
}

/// Every robot at its start or its goal is clear of every other robot anywhere on its
/// path, which is what makes the one-at-a-time plan, and so some plan, exist. The states
/// are usable by the planner, too: collision-free under its inflation and not forbidden by
/// the potential (what the delay plan needs).
fn starts_and_goals_are_clear(sc: &Scenario) {
    let space = Space::new(sc);
    let m = space.dim();
    for i in 0..m {
        for j in (0..m).filter(|&j| j != i) {
            let pair = space.pair(i, j);
            let fleet = pair.fleet();
            for end in [0.0, space.lengths[i]] {
                let mut s = 0.0;
                while s <= space.lengths[j] {
                    assert!(
                        fleet
                            .first_collision(&[end, s], space.margin, &[])
                            .is_none(),
                        "{}: robot {j} at s = {s} meets robot {i} at s = {end}",
                        sc.name
                    );
                    assert!(
                        pair.usable(&[end, s]).is_some(),
                        "{}: robot {j} at s = {s} and robot {i} at s = {end}: not usable",
                        sc.name
                    );
                    s += 0.05;
                }
            }
        }
    }
}

/// Plans `sc` and checks both plans: the independent check, the schedule checker of
/// publish and paracord-exec, and no plan faster than the slowest robot alone.
fn plans_and_verifies(sc: &Scenario, what: &str) {
    let out = paracord_planner::plan(sc, &mut |_| {}).unwrap_or_else(|e| panic!("{what}: {e}"));
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    for sol in [&out.time_only, &out.time_safety] {
        verify(&out.space, &sol.plan).unwrap_or_else(|e| panic!("{what}: {e}"));
        // The schedule checker of publish and paracord-exec accepts it too.
        let bytes =
            schedule_wire(&names, &out.space, &sc.accel_limits(), &sol.profile, sc.dt).unwrap();
        let mut s = Schedule::boxed();
        s.decode_from(&bytes).unwrap();
        let checked = check(&s).unwrap_or_else(|e| panic!("{what}: the checker refuses: {e}"));
        eprintln!("{what}: {checked:?}");
    }
    // No plan is faster than the slowest robot driving alone at top speed.
    let lower = out
        .space
        .lengths
        .iter()
        .zip(&out.space.max_speeds)
        .map(|(l, v)| l / v)
        .fold(0.0, f64::max);
    assert!(out.time_only.metrics.makespan >= lower - 1e-9);
}

#[test]
fn generated_scenarios_plan_and_verify_up_to_32_robots() {
    for layout in [Layout::Warehouse, Layout::Intersection] {
        for m in [4, 8, 16, 32] {
            let text = scenario(layout, m, 1).unwrap();
            assert_eq!(
                text,
                scenario(layout, m, 1).unwrap(),
                "same seed, same file"
            );
            assert_ne!(
                text,
                scenario(layout, m, 2).unwrap(),
                "another seed, another file"
            );
            let sc = load(&text, layout.name());
            assert_eq!(sc.robots.len(), m);
            if m <= 8 {
                starts_and_goals_are_clear(&sc);
            }
            plans_and_verifies(&sc, &format!("{} with {m} robots", layout.name()));
        }
    }
}

const HARD: [Layout; 3] = [
    Layout::Star,
    Layout::CrossingCorridors,
    Layout::DenseWarehouse,
];

/// The layouts where coordination is hard: seeded, they load with the robots asked for,
/// every start and goal is clear (checked up to 16 robots: the check walks every path for
/// every pair), and fleets of up to 8 plan (with at most 100 samples, to keep the test
/// short) into plans that pass every check.
#[test]
fn hard_layouts_are_seeded_clear_and_plan() {
    for layout in HARD {
        for m in [2, 4, 8, 16, 32] {
            for seed in 1..=3 {
                let what = format!("{} with {m} robots, seed {seed}", layout.name());
                let text = scenario(layout, m, seed).unwrap();
                assert_eq!(
                    text,
                    scenario(layout, m, seed).unwrap(),
                    "{what}: same seed"
                );
                assert_ne!(
                    text,
                    scenario(layout, m, seed + 100).unwrap(),
                    "{what}: another seed, another file"
                );
                let mut sc = load(&text, layout.name());
                assert_eq!(sc.robots.len(), m, "{what}");
                assert_eq!(sc.name, format!("{}-{m}", layout.name()));
                if m <= 16 {
                    starts_and_goals_are_clear(&sc);
                }
                if m <= 8 {
                    sc.params.samples = sc.params.samples.min(100);
                    plans_and_verifies(&sc, &what);
                }
            }
        }
    }
}

/// The edge cases of the geometry: two robots and as many as a scenario holds load, and
/// every start and goal is clear.
#[test]
fn hard_layouts_with_two_robots_and_the_most_are_clear() {
    for layout in HARD {
        for m in [2, paracord_shared::MAX_ROBOTS] {
            let sc = load(&scenario(layout, m, 1).unwrap(), layout.name());
            assert_eq!(sc.robots.len(), m);
            starts_and_goals_are_clear(&sc);
        }
    }
}

#[test]
fn robot_counts_outside_2_to_128_are_refused() {
    for m in [0, 1, 129] {
        let e = scenario(Layout::Warehouse, m, 1).unwrap_err();
        assert!(e.to_string().contains("2 to 128"), "{e}");
    }
}

/// A time limit too short for the whole pipeline still gives plans that pass the
/// independent check, and says what it cut short; without one nothing is cut.
#[test]
fn time_limit_keeps_the_best_plan_found_and_says_so() {
    use paracord_planner::budget::Budget;
    let sc = load(&scenario(Layout::Warehouse, 16, 1).unwrap(), "warehouse-16");
    let budget = Budget::of(std::time::Duration::from_millis(1));
    let out = paracord_planner::plan_within(&sc, &budget, &mut |_| {}).unwrap();
    assert!(!out.cut_short.is_empty());
    assert!(
        out.cut_short[0].contains("sampling stopped"),
        "{:?}",
        out.cut_short
    );
    for sol in [&out.time_only, &out.time_safety] {
        verify(&out.space, &sol.plan).unwrap();
    }
    let full = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    assert!(full.cut_short.is_empty());
    assert!(full.time_only.metrics.makespan <= out.time_only.metrics.makespan + 1e-9);
}

/// The generated scenarios shipped in `config/hard/` (every file there) and
/// `tests/scenarios/` (those whose first line says they were generated) are what the
/// generator writes for the command on their first line.
#[test]
fn the_shipped_generated_scenarios_match_the_generator() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut files = Vec::new();
    for (dir, all) in [("config/hard", true), ("tests/scenarios", false)] {
        for entry in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            if all || text.starts_with("# Generated by `paracord gen ") {
                files.push((path, text));
            }
        }
    }
    let mut seen = 0;
    for (path, text) in files {
        let first = text.lines().next().unwrap();
        // "# Generated by `paracord gen LAYOUT --robots M --seed S`: ..."
        let command = first.split('`').nth(1).unwrap();
        let words: Vec<&str> = command.split_whitespace().collect();
        let layout = match words[2] {
            "star" => Layout::Star,
            "crossing-corridors" => Layout::CrossingCorridors,
            "dense-warehouse" => Layout::DenseWarehouse,
            other => panic!("{}: layout {other}", path.display()),
        };
        let (m, seed) = (words[4].parse().unwrap(), words[6].parse().unwrap());
        assert_eq!(
            text,
            scenario(layout, m, seed).unwrap(),
            "{}: regenerate it with `{command} --out {}`",
            path.display(),
            path.display()
        );
        seen += 1;
    }
    assert_eq!(seen, 4, "3 in config/hard/, 1 in tests/scenarios/");
}
