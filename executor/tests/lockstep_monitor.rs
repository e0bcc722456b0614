//! The monitor's paths in lockstep runs with simulated differential-drive robots, judged at
//! their true poses: the stopping-distance hold alone keeps the margin, a robot that starts
//! off its path slows or holds the fleet and creeps back, and every hold cause and mode
//! is reached by name in some lockstep run.

mod common;

use std::collections::BTreeSet;

use paracord_executor::control::{Config, Execution, Executor, HoldKind};
use paracord_executor::faults::{Fault, FaultScript, Kind, RobotRef, Trigger};
use paracord_executor::lockstep::{self, Ending, LockstepDriver};
use paracord_executor::sim::SimParams;
use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

fn script(name: &str, faults: Vec<(Kind, usize, Trigger)>) -> FaultScript {
    FaultScript {
        name: name.into(),
        description: String::new(),
        faults: faults
            .into_iter()
            .map(|(kind, robot, trigger)| Fault {
                kind,
                robot: Some(RobotRef::Index(robot)),
                trigger,
            })
            .collect(),
    }
}

fn modes(out: &lockstep::Outcome) -> BTreeSet<String> {
    out.trace
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .map(str::to_string)
        .collect()
}

#[test]
fn with_the_lag_rule_off_the_stopping_distance_hold_alone_keeps_the_margin_and_recovers() {
    // R0 stalls for 12 s right in the crossing (s = 5 m); the plan sends R1 through it at
    // t = 10 s. With one plan clock never slowed for lag, nothing but the hold on the
    // clearance after stopping stands between R1 and R0.
    let sch = common::crossing_one_by_one(2, 1.0);
    let faults = script(
        "r0-stall-in-crossing",
        vec![(Kind::Stall { duration: 12.0 }, 0, Trigger::Position(4.9))],
    );
    let config = Config {
        lag_tolerance: 10.0,
        slack_horizon: 0.01,
        execution: Execution::Clock,
        clock_caps: false,
        ..Config::default()
    };
    let out = lockstep::run(&sch, &faults, config, SimParams::unicycle(), 1);
    assert!(out.violations.is_empty(), "{:?}", out.violations);
    assert!(
        out.min_clearance >= sch.margin,
        "true clearance {} below the margin {}",
        out.min_clearance,
        sch.margin
    );
    assert_eq!(out.ending, Ending::Finished);
    let clearance = out
        .hold_starts
        .iter()
        .find(|h| h.cause.kind() == HoldKind::Clearance)
        .expect("no clearance hold");
    assert!(
        clearance.t > 10.0,
        "held at {} s, before R1 set off",
        clearance.t
    );
    assert!(
        out.holds.iter().any(|h| h.recovered_by == Some(0)),
        "{:?}",
        out.holds
    );
    // The same case with the lag rule on waits without a hold, and so does each robot on
    // its own clock with the lag rule off: R1 waits for R0 at the crossing by its passing
    // order, not by a hold.
    let clock = Config {
        execution: Execution::Clock,
        ..Config::default()
    };
    let orders = Config {
        execution: Execution::Orders,
        clock_caps: true,
        ..config
    };
    for c in [clock, orders] {
        let waited = lockstep::run(&sch, &faults, c, SimParams::unicycle(), 1);
        assert!(waited.violations.is_empty(), "{:?}", waited.violations);
        assert!(
            waited.min_clearance >= sch.margin,
            "{}",
            waited.min_clearance
        );
        assert!(
            waited.hold_starts.is_empty(),
            "{:?}: {:?}",
            c.execution,
            waited.hold_starts
        );
    }
}

#[test]
fn a_robot_starting_off_its_path_slows_or_holds_the_fleet_and_creeps_back() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let off = |lateral: f64| SimParams {
        initial_lateral: lateral,
        ..SimParams::unicycle()
    };
    // 0.15 m: beyond the 0.1 m tolerance, within twice it: slow until back on the path.
    let slow = lockstep::run(&sch, &FaultScript::none(), Config::default(), off(0.15), 1);
    assert!(slow.violations.is_empty(), "{:?}", slow.violations);
    assert!(modes(&slow).contains(Mode::Slow.name()), "never slowed");
    assert!(slow
        .hold_starts
        .iter()
        .all(|h| h.cause.kind() != HoldKind::OffPath));
    // 0.3 m: held, and moved alone until it is back.
    let held = lockstep::run(&sch, &FaultScript::none(), Config::default(), off(0.3), 1);
    assert!(held.violations.is_empty(), "{:?}", held.violations);
    assert_eq!(held.ending, Ending::Finished);
    assert_eq!(held.hold_starts[0].cause.kind(), HoldKind::OffPath);
    assert!(
        held.holds
            .iter()
            .any(|h| h.cause.kind() == HoldKind::OffPath && h.recovered_by.is_some()),
        "{:?}",
        held.holds
    );
}

#[test]
fn a_risk_above_u_max_holds_the_fleet_in_a_lockstep_run() {
    // d_star = 12 m and a U_max below U_rep at the start: no state of the plan is safe.
    let sch = common::crossing_with(2, 1.0, 0.02, 1e-9, 12.0);
    let out = lockstep::run(
        &sch,
        &FaultScript::none(),
        Config::default(),
        SimParams::unicycle(),
        1,
    );
    assert_eq!(out.hold_starts[0].cause.kind(), HoldKind::Risk);
    assert_eq!(out.ending, Ending::Held);
    // Nobody moved.
    assert!(out
        .truth
        .lines()
        .all(|l| l.split_whitespace().all(|s| s == "0.000000")));
}

/// Drives the executor and lockstep drivers by hand for `steps`, letting `tamper` change
/// what reaches the executor at step k; returns the names of the causes and modes seen.
fn by_hand(
    sch: &Schedule,
    steps: u64,
    mut tamper: impl FnMut(u64, &mut [Option<Feedback>], &mut Executor),
) -> (BTreeSet<HoldKind>, BTreeSet<&'static str>) {
    let m = sch.dim();
    let mut exec = Executor::new(sch.boxed_copy(), Config::default()).unwrap();
    let period = exec.config().period_ns();
    let mut drivers: Vec<LockstepDriver> = (0..m)
        .map(|i| LockstepDriver::new(sch, i, &FaultScript::none(), SimParams::unicycle(), 1))
        .collect();
    let mut inflight: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let (mut causes, mut modes) = (BTreeSet::new(), BTreeSet::new());
    for k in 0..steps {
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for (i, d) in drivers.iter_mut().enumerate() {
            fb[i] = d.step(k, period, exec.plan_time(), inflight[i].take());
        }
        tamper(k, &mut fb[..m], &mut exec);
        exec.cycle(lockstep::START_NS + k * period, &fb[..m]);
        for (i, slot) in inflight.iter_mut().enumerate().take(m) {
            *slot = Some(exec.output().setpoints[i]);
        }
        if let Some(c) = exec.hold() {
            causes.insert(c.kind());
        }
        // With passing orders (the default) a malformed report or a driver fault holds
        // its robot alone.
        for i in 0..m {
            if let Some(c) = exec.held_alone(i) {
                causes.insert(c.kind());
            }
        }
        modes.insert(Mode::from_code(exec.output().status.mode).unwrap().name());
    }
    (causes, modes)
}

#[test]
fn every_hold_cause_and_mode_is_reached_in_lockstep_runs() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut causes = BTreeSet::new();
    let mut modes = BTreeSet::new();
    // Feedback corrupted, then a driver fault, then a stop request, by hand.
    let (c, m) = by_hand(&sch, 400, |k, fb, exec| {
        if let Some(f) = fb[1].as_mut() {
            if (100..110).contains(&k) {
                f.theta = f64::NAN;
            }
            if (200..210).contains(&k) {
                f.status = DriverStatus::Fault as u32;
            }
        }
        if k == 300 {
            exec.stop();
        }
    });
    causes.extend(c);
    modes.extend(m);
    // The lockstep runs of the tests above and the fault scripts' kinds.
    let config = Config::default();
    let uni = SimParams::unicycle();
    let cases: Vec<(Box<Schedule>, FaultScript, Config, SimParams)> = vec![
        (
            sch.boxed_copy(),
            script(
                "stall",
                vec![(Kind::Stall { duration: 12.0 }, 0, Trigger::Position(4.9))],
            ),
            Config {
                lag_tolerance: 10.0,
                slack_horizon: 0.01,
                execution: Execution::Clock,
                clock_caps: false,
                ..config
            },
            uni,
        ),
        (
            sch.boxed_copy(),
            FaultScript::none(),
            config,
            SimParams {
                initial_lateral: 0.3,
                ..uni
            },
        ),
        (
            common::crossing_with(2, 1.0, 0.02, 1e-9, 12.0),
            FaultScript::none(),
            config,
            uni,
        ),
        (
            sch.boxed_copy(),
            script(
                "delay",
                vec![(Kind::Delay { seconds: 0.05 }, 0, Trigger::Time(0.0))],
            ),
            config,
            uni,
        ),
        (
            sch.boxed_copy(),
            script(
                "dropout",
                vec![(Kind::Dropout { duration: 0.5 }, 0, Trigger::Time(1.0))],
            ),
            config,
            uni,
        ),
        (
            sch.boxed_copy(),
            script(
                "jump",
                vec![(
                    Kind::PoseJump {
                        dx: 0.5,
                        dy: 0.0,
                        duration: None,
                    },
                    0,
                    Trigger::Time(1.0),
                )],
            ),
            config,
            uni,
        ),
        (
            sch.boxed_copy(),
            script(
                "lost",
                vec![(
                    Kind::Noise {
                        sigma: 0.3,
                        tau: 0.0,
                        stated: Some(0.02),
                    },
                    0,
                    Trigger::Time(1.0),
                )],
            ),
            config,
            uni,
        ),
        (
            sch.boxed_copy(),
            script(
                "disobey",
                vec![
                    (Kind::Overspeed { factor: 1.3 }, 0, Trigger::Time(0.5)),
                    (Kind::IgnoreHold { duration: 3.0 }, 0, Trigger::Time(0.5)),
                ],
            ),
            config,
            uni,
        ),
    ];
    for (s, f, c, p) in &cases {
        let out = lockstep::run(s, f, *c, *p, 1);
        causes.extend(out.hold_starts.iter().map(|h| h.cause.kind()));
        modes.extend(modes_of(&out));
    }
    // `replaced` is the link's verdict on a second driver process; lockstep runs have one
    // in-process driver per robot. It is reached in tests/monitor.rs and tests/roles.rs.
    // `starting` is paracord-exec's wait for drivers on the real clock; lockstep drivers
    // report in step from the first cycle (tests/monitor.rs and tests/executor.rs).
    let all: BTreeSet<HoldKind> = HoldKind::ALL
        .into_iter()
        .filter(|k| !matches!(k, HoldKind::Replaced | HoldKind::Starting))
        .collect();
    assert_eq!(causes, all);
    let all_modes: BTreeSet<&str> = [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop]
        .map(Mode::name)
        .into_iter()
        .collect();
    assert_eq!(modes, all_modes);
}

fn modes_of(out: &lockstep::Outcome) -> Vec<&'static str> {
    let seen = modes(out);
    [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop]
        .into_iter()
        .map(Mode::name)
        .filter(|n| seen.contains(*n))
        .collect()
}
