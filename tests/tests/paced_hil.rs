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
