//! Plans by passing orders with each robot timed within its own limits (`planner::pace`),
//! run by the executor on simulated differential-drive bases in lockstep, on seeds of the
//! hard generated layouts used nowhere else. Without faults every property holds at the
//! true poses (no contact, the margin kept, every robot at its goal) and the executor never
//! stops the fleet (a robot braking for a conflict at the last moment makes it do so, for
//! good, because it reckons that stopping the fleet then would bring the pair within the
//! margin); with the second robot stalled for 3 s on its way, the fleet waits for it and
//! every property still holds.

use std::path::{Path, PathBuf};

use paracord_executor::control::Config;
use paracord_executor::faults::{self, FaultScript};
use paracord_executor::lockstep;
use paracord_executor::sim::{Model, SimParams};
use paracord_planner::budget::Budget;
use paracord_planner::export::schedule_wire;
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::orders::{self, Objective, Settings, Shape};
use paracord_planner::pace::pace;
use paracord_planner::scenario::Scenario;
use paracord_planner::space::Space;
use paracord_planner::verify::verify_profile;
use paracord_shared::wire::{Schedule, MAX_KNOTS};

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The paced plan of a fresh scenario, as the executor reads it.
fn paced(layout: Layout, m: usize, seed: u64) -> (Scenario, Box<Schedule>) {
    let text = scenario(layout, m, seed).unwrap();
    let sc = Scenario::parse(&text, Path::new("generated.toml")).unwrap();
    let space = Space::new(&sc).with_tables();
    let limits = sc.accel_limits();
    let (_, _, waits) = orders::plan(
        &space,
        sc.params.safety.u_max,
        Shape::Staircase,
        &Settings::planner(Objective::Makespan, seed),
        &Budget::unlimited(),
    )
    .unwrap();
    let profile = pace(&waits.expect("every side possible"), &limits, MAX_KNOTS)
        .unwrap_or_else(|| panic!("{layout:?}-{m} {seed}: the drives do not settle"));
    verify_profile(&space, &profile, &limits).unwrap();
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let bytes = schedule_wire(&names, &space, &limits, &profile, sc.dt).unwrap();
    let mut sch = Schedule::boxed();
    sch.decode_from(&bytes).unwrap();
    (sc, sch)
}

#[test]
fn paced_plans_run_on_simulated_bases_keeping_every_property() {
    let stall =
        faults::load(&workspace().join("config/faults/a2-stall-before-crossing.toml")).unwrap();
    let mut report = String::new();
    for (layout, m, seed) in [
        (Layout::CrossingCorridors, 8, 211),
        (Layout::CrossingCorridors, 6, 223),
        (Layout::Star, 6, 227),
        (Layout::DenseWarehouse, 12, 229),
    ] {
        let (sc, sch) = paced(layout, m, seed);
        let l = &sc.sim;
        let sim = SimParams::with_limits(Model::Unicycle, l.accel, l.max_turn_rate, l.turn_accel);
        for script in [FaultScript::none(), stall.clone()] {
            let out = lockstep::run(&sch, &script, Config::default(), sim, 1);
            report.push_str(&format!(
                "{layout:?}-{m} {seed} x {}: {} after {:.2} s of {:.2} s planned, {} holds, min clearance {:.4} m\n",
                script.name,
                out.ending,
                out.elapsed,
                out.makespan,
                out.holds.len(),
                out.min_clearance
            ));
            assert!(
                out.violations.is_empty(),
                "{layout:?}-{m} {seed} x {}: {}\n{report}",
                script.name,
                out.violations.join("; ")
            );
            if script.faults.is_empty() {
                assert!(
                    out.holds.is_empty(),
                    "{layout:?}-{m} {seed}: held\n{report}"
                );
            } else {
                assert!(!out.onsets.is_empty(), "the stall struck\n{report}");
            }
        }
    }
    eprintln!("{report}");
}

/// Where robot `i`'s plan has it at rest mid-path for at least `min` s: (start, end of the
/// rest, position).
fn rests(sch: &Schedule, i: usize, min: f64) -> Vec<(f64, f64, f64)> {
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    let (mut s, mut v) = (vec![0.0; sch.dim()], vec![0.0; sch.dim()]);
    let (step, end) = (0.01, sch.makespan());
    let mut open: Option<(f64, f64)> = None;
    let mut t = 0.0;
    while t <= end {
        sch.state_at(t, &mut s);
        sch.velocity_at(t, &mut v);
        let resting = v[i].abs() <= 1e-6 && s[i] > 0.5 && s[i] < sch.paths[i].length() - 0.5;
        match (open, resting) {
            (None, true) => open = Some((t, s[i])),
            (Some((t0, at)), false) => {
                if t - t0 >= min {
                    out.push((t0, t, at));
                }
                open = None;
            }
            _ => {}
        }
        t += step;
    }
    out
}

#[test]
fn a_robot_catching_up_as_its_plan_brakes_it_into_a_wait_stops_at_the_wait() {
    // A stall of its own puts a robot behind its plan; released just before the plan brakes
    // it into a wait for another robot, it is told to catch up (the correction on top of
    // the planned speed) while the plan already brakes at the robot's own limit. Unless
    // every command is capped at the speed from which it can still stop at the wait, it
    // arrives too fast and runs on into the crossing the wait keeps clear (0.38 m in the
    // 100-robot corridor run that made the executor hold for good). Judged on the true
    // positions at every cycle in which the plan has the robot at rest: never more than
    // TOLERANCE past it.
    const TOLERANCE: f64 = 0.01;
    let mut report = String::new();
    let mut tried = 0;
    for (layout, m, seed) in [
        (Layout::CrossingCorridors, 6, 233),
        (Layout::DenseWarehouse, 8, 239),
    ] {
        let (sc, sch) = paced(layout, m, seed);
        let l = &sc.sim;
        let sim = SimParams::with_limits(Model::Unicycle, l.accel, l.max_turn_rate, l.turn_accel);
        let Some((robot, (t0, t1, at))) = (0..m)
            .flat_map(|i| rests(&sch, i, 0.5).into_iter().map(move |r| (i, r)))
            .next()
        else {
            panic!("{layout:?}-{m} {seed}: no robot waits mid-path");
        };
        for (before, duration) in [(0.4, 0.5), (0.8, 0.8), (1.2, 1.0), (1.8, 1.5), (2.5, 2.0)] {
            let trigger = (at - before).max(0.1);
            let script = FaultScript {
                name: format!("stall {duration} s at {trigger:.2} m"),
                description: String::new(),
                faults: vec![faults::Fault {
                    kind: faults::Kind::Stall { duration },
                    robot: Some(faults::RobotRef::Index(robot)),
                    trigger: faults::Trigger::Position(trigger),
                }],
            };
            let out = lockstep::run(&sch, &script, Config::default(), sim, 1);
            assert!(
                !out.onsets.is_empty(),
                "{}: the stall did not strike",
                script.name
            );
            tried += 1;
            // Plan time per executor cycle, and the true tracking errors of the same cycles.
            let taus: Vec<f64> = out
                .trace
                .lines()
                .filter_map(|l| l.split_whitespace().nth(1)?.parse().ok())
                .collect();
            let mut v = vec![0.0; m];
            let mut worst = f64::NEG_INFINITY;
            for (tau, errors) in taus.iter().zip(out.tracking_errors.chunks(m)) {
                sch.velocity_at(*tau, &mut v);
                for k in 0..m {
                    if v[k].abs() <= 1e-6 {
                        worst = worst.max(-errors[k]);
                    }
                }
            }
            report.push_str(&format!(
                "{layout:?}-{m} {seed}, {} waits at {at:.2} m from {t0:.2} to {t1:.2} s, {}: {} after {:.2} s, at most {worst:.4} m past a planned rest\n",
                sc.robots[robot].name, script.name, out.ending, out.elapsed
            ));
            assert!(
                worst <= TOLERANCE,
                "a robot stood {worst:.4} m past where its plan rests it\n{report}"
            );
            assert!(
                out.violations.is_empty(),
                "{}\n{report}",
                out.violations.join("; ")
            );
        }
    }
    assert_eq!(tried, 10);
    eprintln!("{report}");
}
