//! Properties every plan must have, over random scenarios (proptest): collision-free when
//! re-checked ten times finer than `step`, speed limits kept, a robot at top speed on
//! every leg, no robot moving backwards, from the start state to the goal state; with
//! acceleration limits (on some robots, or none), the same for the ramped profile, which
//! keeps the limits and has a robot at its top speed or at a limit on every piece; and the
//! same seed giving the same bytes. Where every start and goal is clear of the other
//! paths a plan must exist, and a failure to plan fails the test; elsewhere at least half
//! the random scenarios must plan.

#![allow(clippy::needless_range_loop)] // index loops over robots read clearer in checks

use std::path::Path as FsPath;

use paracord_planner::export::{schedule_json, RoadmapSize};
use paracord_planner::ramp::Profile;
use paracord_planner::scenario::Scenario;
use paracord_planner::schedule::Plan;
use paracord_planner::space::Space;
use proptest::prelude::*;

const TOL: f64 = 1e-9;

use paracord_planner::verify::{verify, verify_profile, VerifyError};

fn footprint_toml(kind: u8, a: f64, b: f64) -> String {
    match kind {
        0 => format!("{{ length = {a}, width = {b} }}"),
        1 => format!("{{ radius = {} }}", a / 2.0),
        _ => format!(
            "{{ polygon = [[{}, 0.0], [0.0, {}], [{}, 0.0], [0.0, {}]] }}",
            a / 2.0,
            b / 2.0,
            -a / 2.0,
            -b / 2.0
        ),
    }
}

#[derive(Debug, Clone)]
struct RobotGen {
    start: (f64, f64),
    mid: (f64, f64),
    end: (f64, f64),
    turning: bool,
    speed: f64,
    kind: u8,
    size: (f64, f64),
    /// Seconds to top speed and the braking limit's share of the acceleration limit, or no
    /// limits.
    ramp: Option<(f64, f64)>,
}

fn robot_gen() -> impl Strategy<Value = RobotGen> {
    (
        (-5.0..5.0f64, -5.0..5.0f64),
        (-2.0..2.0f64, -2.0..2.0f64),
        (-5.0..5.0f64, -5.0..5.0f64),
        any::<bool>(),
        0.2..2.0f64,
        0u8..3,
        (0.3..1.0f64, 0.3..1.0f64),
        proptest::option::of((0.1..6.0f64, 0.3..3.0f64)),
    )
        .prop_map(
            |(start, mid, end, turning, speed, kind, size, ramp)| RobotGen {
                start,
                mid,
                end,
                turning,
                speed,
                kind,
                size,
                ramp,
            },
        )
}

fn scenario_toml(robots: &[RobotGen], seed: u64, allow_reverse: bool) -> String {
    let mut t = format!(
        "[planner]\nsamples = 150\nneighbours = 8\nstep = 0.05\neta = 1.0\nd_star = 1.0\nu_max = 20.0\nmu = 1.0\nseed = {seed}\nmargin = 0.02\nallow_reverse = {allow_reverse}\n"
    );
    for (i, r) in robots.iter().enumerate() {
        let path = if r.turning {
            format!(
                "{{ waypoints = [[{}, {}], [{}, {}], [{}, {}]], corner_radius = 0.3 }}",
                r.start.0, r.start.1, r.mid.0, r.mid.1, r.end.0, r.end.1
            )
        } else {
            format!(
                "{{ waypoints = [[{}, {}], [{}, {}]] }}",
                r.start.0, r.start.1, r.end.0, r.end.1
            )
        };
        t.push_str(&format!(
            "\n[[robots]]\nname = \"R{i}\"\nmax_speed = {}\nfootprint = {}\npath = {path}\n",
            r.speed,
            footprint_toml(r.kind, r.size.0, r.size.1)
        ));
        if let Some((seconds, share)) = r.ramp {
            let accel = r.speed / seconds;
            t.push_str(&format!(
                "max_accel = {accel}\nmax_decel = {}\n",
                accel * share
            ));
        }
    }
    t
}

/// The schedule checker of `paracord publish` and `paracord-exec` on the plan's bytes.
fn checked(sc: &Scenario, space: &Space, profile: &Profile) -> Result<(), String> {
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let limits = sc.accel_limits();
    let bytes = paracord_planner::export::schedule_wire(&names, space, &limits, profile, sc.dt)
        .map_err(|e| e.to_string())?;
    let mut s = paracord_shared::wire::Schedule::boxed();
    s.decode_from(&bytes).map_err(|e| e.to_string())?;
    paracord_shared::check::check(&s)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Whether a plan must exist: every robot at its start and at its goal is clear of every
/// other robot anywhere on its path (which makes the one-at-a-time delay plan, and so some
/// plan, exist; `paracord_planner::seed`), with room to spare: the pairs checked `step / 4`
/// apart with 0.1 m more than the margin and a quarter of `u_max`, so that no borderline
/// case counts.
fn must_plan(sc: &Scenario) -> bool {
    let space = Space::new(sc);
    let m = space.dim();
    let h = space.step / 4.0;
    for i in 0..m {
        for j in (0..m).filter(|&j| j != i) {
            let mut pair = space.pair(i, j);
            pair.margin += 0.1;
            pair.safety.u_max /= 4.0;
            let n = (space.lengths[j] / h).ceil() as usize;
            for end in [0.0, space.lengths[i]] {
                for k in 0..=n {
                    let s = (k as f64 * h).min(space.lengths[j]);
                    if pair.usable(&[end, s]).is_none() {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// The properties of both plans of `sc` (planned as `outcome`).
fn plans_keep_the_properties(
    sc: &Scenario,
    text: &str,
    outcome: &paracord_planner::Outcome,
) -> Result<(), TestCaseError> {
    for sol in [&outcome.time_only, &outcome.time_safety] {
        if let Err(e) = verify(&outcome.space, &sol.plan) {
            return Err(TestCaseError::fail(format!("{e}\nscenario:\n{text}")));
        }
        if let Err(e) = verify_profile(&outcome.space, &sol.profile, &sc.accel_limits()) {
            return Err(TestCaseError::fail(format!(
                "profile: {e}\nscenario:\n{text}"
            )));
        }
        if let Err(e) = checked(sc, &outcome.space, &sol.profile) {
            return Err(TestCaseError::fail(format!(
                "the checker refuses: {e}\nscenario:\n{text}"
            )));
        }
        prop_assert!(sol.metrics.min_clearance >= sc.params.margin - TOL);
        prop_assert!(sol.metrics.max_potential <= sc.params.safety.u_max);
        prop_assert!((sol.metrics.makespan - sol.profile.makespan()).abs() < TOL);
        prop_assert!((sol.metrics.jump_makespan - sol.plan.makespan()).abs() < TOL);
        // Never faster than each robot alone on its trapezoid. (It may beat the plan
        // that jumps: the ramp first drops the via points of millimetre legs, and the
        // straight leg past one can be quicker than the two it replaces.)
        let bound = paracord_planner::ramp::lower_bound(&outcome.space, &sc.accel_limits());
        prop_assert!(sol.metrics.makespan >= bound - TOL);
    }
    // Lower bound: no robot can finish faster than on its trapezoid alone.
    let lower = paracord_planner::ramp::lower_bound(&outcome.space, &sc.accel_limits());
    prop_assert!(outcome.time_only.metrics.makespan >= lower - TOL);
    // The time-only plan is never slower than the time + safety plan.
    prop_assert!(outcome.time_only.metrics.makespan <= outcome.time_safety.metrics.makespan + TOL);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// Scenarios where a plan must exist (`must_plan`; random paths that are invalid, a
    /// corner that does not fit, are refused by the parser, which other tests cover): every
    /// one plans, and both plans keep every property.
    #[test]
    fn every_plan_is_collision_free_and_pareto_timed(
        robots in proptest::collection::vec(robot_gen(), 2..4),
        seed in 0u64..1000,
    ) {
        let text = scenario_toml(&robots, seed, false);
        let parsed = Scenario::parse(&text, FsPath::new("random.toml"));
        prop_assume!(matches!(&parsed, Ok(sc) if must_plan(sc)));
        let sc = parsed.unwrap();
        let outcome = match paracord_planner::plan(&sc, &mut |_| {}) {
            Ok(outcome) => outcome,
            Err(e) => {
                return Err(TestCaseError::fail(format!(
                    "every start and goal is clear of the other paths, so a plan exists, \
                     but planning failed: {e}\nscenario:\n{text}"
                )))
            }
        };
        plans_keep_the_properties(&sc, &text, &outcome)?;
    }
}

/// Scenarios where some robot's start or goal lies on (or close to) another's path: a plan
/// may not exist, but most do (about nine in ten here), and every plan keeps every
/// property. At least half of the 40 cases must plan, so a planner that gave up on such
/// scenarios fails (with nine in ten planning, fewer than 20 of 40 has a chance below
/// 1e-12).
#[test]
fn plans_with_robots_waiting_near_other_paths_keep_the_properties() {
    use proptest::test_runner::{Config, TestRunner};
    use std::cell::Cell;
    const CASES: u32 = 40;
    let mut config = Config {
        cases: CASES,
        ..Config::default()
    };
    config.source_file = Some(file!());
    config.test_name = Some(concat!(
        module_path!(),
        "::plans_with_robots_waiting_near_other_paths_keep_the_properties"
    ));
    let mut runner = TestRunner::new(config);
    let (cases, planned) = (Cell::new(0u32), Cell::new(0u32));
    let strategy = (proptest::collection::vec(robot_gen(), 2..4), 0u64..1000);
    let result = runner.run(&strategy, |(robots, seed)| {
        let text = scenario_toml(&robots, seed, false);
        let parsed = Scenario::parse(&text, FsPath::new("random.toml"));
        prop_assume!(matches!(&parsed, Ok(sc) if !must_plan(sc)));
        let sc = parsed.unwrap();
        cases.set(cases.get() + 1);
        if let Ok(outcome) = paracord_planner::plan(&sc, &mut |_| {}) {
            planned.set(planned.get() + 1);
            plans_keep_the_properties(&sc, &text, &outcome)?;
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}\n{runner}");
    }
    let (cases, planned) = (cases.get(), planned.get());
    assert!(cases >= CASES, "only {cases} cases ran");
    assert!(
        2 * planned >= cases,
        "only {planned} of {cases} scenarios planned (about nine in ten do)"
    );
}

#[test]
fn verifier_catches_a_collision_and_a_speeding_robot() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/paper-experiment.toml"
    );
    let sc = Scenario::load(FsPath::new(file)).unwrap();
    let space = Space::new(&sc);
    let (l1, l2) = (space.lengths[0], space.lengths[1]);
    // Both robots driving through the crossing together at their own top speeds collide.
    let t = (l1 / 0.2f64).max(l2 / 0.1);
    let straight = Plan {
        dim: 2,
        times: vec![0.0, t],
        states: vec![0.0, 0.0, l1, l2],
    };
    let e = verify(&space, &straight).unwrap_err();
    assert!(matches!(e, VerifyError::Clearance { .. }), "{e}");
    assert!(e.to_string().contains("clearance"), "{e}");
    // The same path in half the time breaks the speed limit.
    let fast = Plan {
        dim: 2,
        times: vec![0.0, t / 2.0],
        states: vec![0.0, 0.0, l1, l2],
    };
    let e = verify(&space, &fast).unwrap_err();
    assert!(matches!(e, VerifyError::TooFast { .. }), "{e}");
    assert!(e.to_string().contains("top speed"), "{e}");
}

#[test]
fn crossing_pair_yields_a_plan_with_the_known_lower_bound() {
    // Two robots crossing at right angles; A is fast and far, B slow: B at top speed all the
    // way is possible (A passes first), so the time-only optimum is B's L/v = 10 s and a
    // plan cannot beat it.
    let text = r#"
        [planner]
        samples = 400
        step = 0.02
        [[robots]]
        name = "A"
        max_speed = 2.0
        footprint = { length = 0.4, width = 0.4 }
        path = { waypoints = [[-3.0, 0.0], [3.0, 0.0]] }
        [[robots]]
        name = "B"
        max_speed = 0.5
        footprint = { radius = 0.2 }
        path = { waypoints = [[0.0, -2.5], [0.0, 2.5]] }
    "#;
    let sc = Scenario::parse(text, FsPath::new("cross.toml")).unwrap();
    let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    verify(&out.space, &out.time_only.plan).unwrap();
    verify(&out.space, &out.time_safety.plan).unwrap();
    let makespan = out.time_only.metrics.makespan;
    assert!(makespan >= 10.0 - TOL);
    assert!(
        makespan < 10.0 * 1.05,
        "time-only makespan {makespan} is more than 5% above the optimum 10 s"
    );
}

#[test]
fn same_seed_same_bytes_other_seed_other_roadmap() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/paper-experiment.toml"
    );
    let sc = Scenario::load(FsPath::new(file)).unwrap();
    let json = |sc: &Scenario| {
        let o = paracord_planner::plan(sc, &mut |_| {}).unwrap();
        let size = RoadmapSize {
            vertices: o.roadmap.len(),
            edges: o.roadmap.edges.len(),
        };
        (
            schedule_json(
                sc,
                &o.time_safety.profile,
                &o.time_safety.metrics,
                "time+safety",
                o.time_safety.mu,
                size,
            ),
            o.roadmap.states.clone(),
        )
    };
    let (a, ra) = json(&sc);
    let (b, rb) = json(&sc);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    let mut other = sc.clone();
    other.params.seed += 1;
    let (_, rc) = json(&other);
    assert_ne!(ra, rc, "a different seed must sample a different roadmap");
}

#[test]
fn reversing_allowed_still_keeps_every_property_but_direction() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/paper-experiment.toml"
    );
    let mut sc = Scenario::load(FsPath::new(file)).unwrap();
    sc.params.allow_reverse = true;
    sc.params.samples = 400;
    let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    let plan = &out.time_safety.plan;
    for k in 0..plan.len() - 1 {
        let v = plan.leg_velocity(k);
        let top = v
            .iter()
            .zip(&out.space.max_speeds)
            .map(|(v, m)| v.abs() / m)
            .fold(0.0, f64::max);
        assert!((top - 1.0).abs() < 1e-9);
    }
    assert!(out.time_safety.metrics.min_clearance >= sc.params.margin - TOL);
    // Backwards legs within the top speeds are legitimate: the checker accepts them.
    for sol in [&out.time_only, &out.time_safety] {
        checked(&sc, &out.space, &sol.profile).unwrap();
    }
}

/// Every plan of the shipped paper scenarios over several sample counts and seeds passes
/// the independent check (this found legs so short that the rounding of their knot times
/// put a robot a few parts in 10^9 over its top speed).
#[test]
fn paper_scenarios_verify_over_samples_and_seeds() {
    for name in ["paper-experiment", "paper-two-robots", "paper-three-robots"] {
        let file = format!("{}/../config/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let base = Scenario::load(FsPath::new(&file)).unwrap();
        for samples in [250, 500] {
            for seed in 1..=5 {
                let mut sc = base.clone();
                sc.params.samples = samples;
                sc.params.seed = seed;
                let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
                for sol in [&out.time_only, &out.time_safety] {
                    verify(&out.space, &sol.plan)
                        .unwrap_or_else(|e| panic!("{name}, n = {samples}, seed {seed}: {e}"));
                    checked(&sc, &out.space, &sol.profile).unwrap_or_else(|e| {
                        panic!("{name}, n = {samples}, seed {seed}: the checker refuses: {e}")
                    });
                }
            }
        }
    }
}
