//! The monitor's paths in lockstep runs with simulated differential-drive robots, judged at
//! their true poses: the stopping-distance hold alone keeps the margin, a robot that starts
//! off its path slows or holds the fleet and creeps back, and every hold cause and mode
//! is reached by name in some lockstep run, each raised by its own situation.

mod common;

use std::collections::BTreeSet;

use paracord_executor::control::{Config, Execution, Executor, HoldCause, HoldKind};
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

/// What one situation raised: every hold cause (the fleet's, and each robot's held alone)
/// and every mode, each once, in the order first seen.
#[derive(Debug, Default)]
struct Seen {
    causes: Vec<HoldCause>,
    modes: Vec<Mode>,
}

impl Seen {
    fn cause(&mut self, c: HoldCause) {
        if !self.causes.contains(&c) {
            self.causes.push(c);
        }
    }

    fn mode(&mut self, m: Mode) {
        if !self.modes.contains(&m) {
            self.modes.push(m);
        }
    }

    /// What a lockstep run raised: its holds' causes and the modes of its trace.
    fn of(out: &lockstep::Outcome) -> Seen {
        let mut seen = Seen::default();
        for h in &out.hold_starts {
            seen.cause(h.cause);
        }
        let names = modes(out);
        for m in [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop] {
            if names.contains(m.name()) {
                seen.mode(m);
            }
        }
        seen
    }
}

/// Drives the executor and lockstep drivers by hand for `steps`, letting `tamper` change
/// what reaches the executor at step k; returns the causes and modes seen.
fn by_hand(
    sch: &Schedule,
    steps: u64,
    mut tamper: impl FnMut(u64, &mut [Option<Feedback>], &mut Executor),
) -> Seen {
    let m = sch.dim();
    let mut exec = Executor::new(sch.boxed_copy(), Config::default()).unwrap();
    let period = exec.config().period_ns();
    let mut drivers: Vec<LockstepDriver> = (0..m)
        .map(|i| LockstepDriver::new(sch, i, &FaultScript::none(), SimParams::unicycle(), 1))
        .collect();
    let mut inflight: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut seen = Seen::default();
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
            seen.cause(c);
        }
        // With passing orders (the default) a malformed report or a driver fault holds
        // its robot alone.
        for i in 0..m {
            if let Some(c) = exec.held_alone(i) {
                seen.cause(c);
            }
        }
        seen.mode(Mode::from_code(exec.output().status.mode).unwrap());
    }
    seen
}

/// Every hold cause and mode a lockstep run can raise, each by its own situation: a table
/// of situation -> the causes (with the robots they name) and a mode it must raise,
/// checked row by row, and the table covers every cause and mode.
#[test]
fn every_hold_cause_and_mode_is_reached_in_lockstep_runs() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let sch = &*sch;
    let config = Config::default();
    let uni = SimParams::unicycle();
    let lateral = |initial_lateral: f64| SimParams {
        initial_lateral,
        ..uni
    };
    let run = |s: &Schedule, f: FaultScript, c: Config, p: SimParams| {
        Seen::of(&lockstep::run(s, &f, c, p, 1))
    };
    let stall = Config {
        lag_tolerance: 10.0,
        slack_horizon: 0.01,
        execution: Execution::Clock,
        clock_caps: false,
        ..config
    };
    type Row<'a> = (&'a str, Vec<HoldCause>, Mode, Box<dyn Fn() -> Seen + 'a>);
    let table: Vec<Row> = vec![
        (
            "R1's heading reported NaN for 10 cycles (held alone: the fleet runs on)",
            vec![HoldCause::Malformed(1)],
            Mode::Run,
            Box::new(|| {
                by_hand(sch, 150, |k, fb, _| {
                    if let (true, Some(f)) = ((100..110).contains(&k), fb[1].as_mut()) {
                        f.theta = f64::NAN;
                    }
                })
            }),
        ),
        (
            "R1's driver reports a fault for 10 cycles (held alone: the fleet runs on)",
            vec![HoldCause::DriverFault(1)],
            Mode::Run,
            Box::new(|| {
                by_hand(sch, 150, |k, fb, _| {
                    if let (true, Some(f)) = ((100..110).contains(&k), fb[1].as_mut()) {
                        f.status = DriverStatus::Fault as u32;
                    }
                })
            }),
        ),
        (
            "a stop is requested",
            vec![HoldCause::Stopped],
            Mode::Stop,
            Box::new(|| {
                by_hand(sch, 150, |k, _, exec| {
                    if k == 100 {
                        exec.stop();
                    }
                })
            }),
        ),
        (
            "R0 stalls 12 s in the crossing, one plan clock, the lag rule off",
            vec![HoldCause::Clearance(0, 1)],
            Mode::Hold,
            Box::new(move || {
                let faults = script(
                    "stall",
                    vec![(Kind::Stall { duration: 12.0 }, 0, Trigger::Position(4.9))],
                );
                run(sch, faults, stall, uni)
            }),
        ),
        (
            "both robots start 0.3 m beside their paths",
            vec![HoldCause::OffPath(0), HoldCause::OffPath(1)],
            Mode::Hold,
            Box::new(move || run(sch, FaultScript::none(), config, lateral(0.3))),
        ),
        (
            "both robots start 0.15 m beside their paths (slowed, not held)",
            vec![],
            Mode::Slow,
            Box::new(move || run(sch, FaultScript::none(), config, lateral(0.15))),
        ),
        (
            "U_rep above u_max at the start",
            vec![HoldCause::Risk(0, 1)],
            Mode::Hold,
            Box::new(move || {
                let risky = common::crossing_with(2, 1.0, 0.02, 1e-9, 12.0);
                run(&risky, FaultScript::none(), config, uni)
            }),
        ),
        (
            "R0's reports delayed 50 ms from the start",
            vec![HoldCause::NoFeedback(0)],
            Mode::Hold,
            Box::new(move || {
                let faults = script(
                    "delay",
                    vec![(Kind::Delay { seconds: 0.05 }, 0, Trigger::Time(0.0))],
                );
                run(sch, faults, config, uni)
            }),
        ),
        (
            "R0's reports drop out for 0.5 s (held alone: the fleet runs on)",
            vec![HoldCause::StaleFeedback(0)],
            Mode::Run,
            Box::new(move || {
                let faults = script(
                    "dropout",
                    vec![(Kind::Dropout { duration: 0.5 }, 0, Trigger::Time(1.0))],
                );
                run(sch, faults, config, uni)
            }),
        ),
        (
            "R0's reports jump 0.5 m and stay",
            vec![HoldCause::Relocalised(0)],
            Mode::Hold,
            Box::new(move || {
                let jump = Kind::PoseJump {
                    dx: 0.5,
                    dy: 0.0,
                    duration: None,
                };
                run(
                    sch,
                    script("jump", vec![(jump, 0, Trigger::Time(1.0))]),
                    config,
                    uni,
                )
            }),
        ),
        (
            "R0's reports noisy by 0.3 m, stated as 2 cm",
            vec![HoldCause::Lost(0)],
            Mode::Hold,
            Box::new(move || {
                let noise = Kind::Noise {
                    sigma: 0.3,
                    tau: 0.0,
                    stated: Some(0.02),
                };
                run(
                    sch,
                    script("lost", vec![(noise, 0, Trigger::Time(1.0))]),
                    config,
                    uni,
                )
            }),
        ),
        (
            "R0 drives 30 % too fast and ignores holds for 3 s",
            vec![HoldCause::Disobeying(0)],
            Mode::Hold,
            Box::new(move || {
                let faults = script(
                    "disobey",
                    vec![
                        (Kind::Overspeed { factor: 1.3 }, 0, Trigger::Time(0.5)),
                        (Kind::IgnoreHold { duration: 3.0 }, 0, Trigger::Time(0.5)),
                    ],
                );
                run(sch, faults, config, uni)
            }),
        ),
    ];
    for (what, causes, mode, run) in &table {
        let seen = run();
        // The situation's own causes (with the robots they name) and no other.
        assert_eq!(&seen.causes, causes, "{what}: saw {seen:?}");
        assert!(
            seen.modes.contains(mode),
            "{what}: expected mode {mode:?}, saw {seen:?}"
        );
    }
    // `replaced` is the link's verdict on a second driver process; lockstep runs have one
    // in-process driver per robot. It is reached in tests/monitor.rs and tests/roles.rs.
    // `starting` is paracord-exec's wait for drivers on the real clock; lockstep drivers
    // report in step from the first cycle (tests/monitor.rs and tests/executor.rs).
    let all: BTreeSet<HoldKind> = HoldKind::ALL
        .into_iter()
        .filter(|k| !matches!(k, HoldKind::Replaced | HoldKind::Starting))
        .collect();
    let covered: BTreeSet<HoldKind> = table
        .iter()
        .flat_map(|(_, c, _, _)| c.iter().map(HoldCause::kind))
        .collect();
    assert_eq!(covered, all, "the table leaves a cause out");
    let modes: BTreeSet<&str> = table.iter().map(|(_, _, m, _)| m.name()).collect();
    let all_modes: BTreeSet<&str> = [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop]
        .map(Mode::name)
        .into_iter()
        .collect();
    assert_eq!(modes, all_modes, "the table leaves a mode out");
}
