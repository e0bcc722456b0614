//! Starting and resuming: an executor started with robots part way resumes where they are
//! (on one clock and with passing orders), before the run starts every robot is told to
//! stand, and a feedback timeout below two control periods is refused.

use paracord_executor::control::Execution;

use super::*;

/// An executor on one plan clock for the fleet.
fn one_clock(sch: &Schedule) -> Executor {
    let config = Config {
        execution: Execution::Clock,
        ..Config::default()
    };
    Executor::new(sch.boxed_copy(), config).unwrap()
}

#[test]
fn on_one_clock_an_executor_started_with_robots_part_way_resumes_where_the_least_advanced_one_is() {
    // R0 drives 0 to 10 s while R1 waits; R1 then drives.
    let sch = common::crossing_one_by_one(2, 1.0);
    let t0 = 1_000_000_000;
    // At the start: plan time 0.
    let mut waiting = one_clock(&sch);
    waiting.cycle(
        t0,
        &[
            Some(at(&sch, 0, 1, t0, 0.0, 0.0)),
            Some(at(&sch, 1, 1, t0, 0.0, 0.0)),
        ],
    );
    let mut exec = one_clock(&sch);
    exec.adopt_feedback(&waiting);
    exec.start_where_robots_are();
    assert_eq!(exec.plan_time(), 0.0);
    // Its setpoints go on numbering from the waiting one's (drivers order them by number).
    let waited = waiting.output().setpoints[0].seq;
    let first = exec.cycle(t0 + PERIOD, &[None, None]).setpoints[0].seq;
    assert_eq!(first, waited + 1);
    // R0 at 4 m (the plan has it there at 4 s), R1 still at its start: R1 has waited
    // there since 0 s, so the plan resumes at 0 and R0 waits for it to catch up.
    let mut waiting = one_clock(&sch);
    waiting.cycle(
        t0,
        &[
            Some(at(&sch, 0, 1, t0, 4.0, 0.0)),
            Some(at(&sch, 1, 1, t0, 0.0, 0.0)),
        ],
    );
    let mut exec = one_clock(&sch);
    exec.adopt_feedback(&waiting);
    exec.start_where_robots_are();
    assert_eq!(exec.plan_time(), 0.0);
    // R0 at its goal and R1 2 m along: the plan has R0 there first (at about 10 s), so it
    // resumes then and R1, ahead of the plan, waits for it.
    let tol = Config::default().goal_tolerance;
    let length0 = sch.paths[0].length();
    let expected = sch.time_reaching(0, length0 - tol);
    assert!(expected < sch.time_reaching(1, 2.0 - tol));
    assert!((9.9..10.0).contains(&expected), "{expected}");
    let mut waiting = one_clock(&sch);
    waiting.cycle(
        t0,
        &[
            Some(at(&sch, 0, 1, t0, length0, 0.0)),
            Some(at(&sch, 1, 1, t0, 2.0, 0.0)),
        ],
    );
    let mut exec = one_clock(&sch);
    exec.adopt_feedback(&waiting);
    exec.start_where_robots_are();
    assert!(
        (exec.plan_time() - expected).abs() < 1e-9,
        "{} vs {expected}",
        exec.plan_time()
    );
    let out = exec.cycle(
        t0 + PERIOD,
        &[
            Some(at(&sch, 0, 2, t0 + PERIOD, length0, 0.0)),
            Some(at(&sch, 1, 2, t0 + PERIOD, 2.0, 0.0)),
        ],
    );
    assert_eq!(
        out.setpoints[1].velocity, 0.0,
        "R1 ahead of the plan must wait"
    );
}

#[test]
fn with_passing_orders_an_executor_started_with_robots_part_way_resumes_each_where_it_is() {
    // R0 at its goal and R1 2 m along: each robot's plan time resumes where the plan has
    // it (R0's at about 10 s, R1's at about 12 s), and R1 drives on: R0, which it lets
    // pass first at the crossing, is long past it.
    let sch = common::crossing_one_by_one(2, 1.0);
    let t0 = 1_000_000_000;
    let tol = Config::default().goal_tolerance;
    let length0 = sch.paths[0].length();
    let orders = Config {
        execution: Execution::Orders,
        ..Config::default()
    };
    let mut waiting = Executor::new(sch.boxed_copy(), orders).unwrap();
    waiting.cycle(
        t0,
        &[
            Some(at(&sch, 0, 1, t0, length0, 0.0)),
            Some(at(&sch, 1, 1, t0, 2.0, 0.0)),
        ],
    );
    let mut exec = Executor::new(sch.boxed_copy(), orders).unwrap();
    exec.adopt_feedback(&waiting);
    exec.start_where_robots_are();
    let own = |i: usize, s: f64| sch.time_reaching(i, s - tol);
    assert!((exec.plan_time_of(0) - own(0, length0)).abs() < 1e-9);
    assert!((exec.plan_time_of(1) - own(1, 2.0)).abs() < 1e-9);
    let mut v = 0.0;
    for k in 0..20u64 {
        let t = t0 + (k + 1) * PERIOD;
        let out = exec.cycle(
            t,
            &[
                Some(at(&sch, 0, k + 2, t, length0, 0.0)),
                Some(at(&sch, 1, k + 2, t, 2.0, v)),
            ],
        );
        v = out.setpoints[1].velocity;
    }
    assert_eq!(exec.hold(), None);
    assert!(v > 0.5, "R1 told {v} m/s: it should drive on");
}

#[test]
fn before_the_run_starts_every_robot_is_told_to_stand_even_when_all_report() {
    // Both robots report fresh every cycle, ready to go: an executor waiting for its
    // drivers still holds them (cause starting), never moves plan time and never moves
    // a robot to recover, however long the wait. Without the start gate the same cycles
    // drive R0 down its path.
    let sch = common::crossing_with(2, 1.0, 0.05, 1e6, 1.0);
    let report = |k: u64, t: u64| {
        [
            Some(at(&sch, 0, k + 1, t, 0.0, 0.0)),
            Some(at(&sch, 1, k + 1, t, 0.0, 0.0)),
        ]
    };
    let mut free = executor(&sch);
    run(&mut free, 50, report);
    assert!(free.plan_time() > 0.0 && free.output().setpoints[0].velocity > 0.0);
    let mut waiting = executor(&sch);
    waiting.hold_until_start();
    for k in 0..500 {
        let t = 1_000_000_000 + k * PERIOD;
        waiting.cycle(t, &report(k, t));
        assert!(
            waiting.ready(),
            "cycle {k}: every robot reported this cycle"
        );
        assert_eq!(waiting.hold(), Some(HoldCause::Starting), "cycle {k}");
        assert_eq!(
            Mode::from_code(waiting.output().status.mode),
            Some(Mode::Hold)
        );
        assert!(waiting.output().setpoints[..2]
            .iter()
            .all(|s| s.velocity == 0.0));
    }
    assert_eq!(waiting.plan_time(), 0.0);
    assert_eq!(HoldCause::Starting.name(), "starting");
    // A robot that has not reported is named instead, and the gate is not ready.
    let mut waiting = executor(&sch);
    waiting.hold_until_start();
    waiting.cycle(
        1_000_000_000,
        &[Some(at(&sch, 0, 1, 1_000_000_000, 0.0, 0.0)), None],
    );
    assert_eq!(waiting.hold(), Some(HoldCause::NoFeedback(1)));
    assert!(!waiting.ready());
}

#[test]
fn a_feedback_timeout_below_two_control_periods_is_refused_with_the_reason() {
    let mut config = Config {
        feedback_timeout: 0.01,
        ..Config::default()
    };
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.contains(
            "feedback_timeout = 0.01 s is below 2 control periods at rate_hz = 100 Hz (0.02 s)"
        ),
        "{e}"
    );
    config.feedback_timeout = 0.02;
    config.validate().unwrap();
    // Below any rate's two periods: out of the key's range.
    config.feedback_timeout = 1e-6;
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.contains("feedback_timeout = 1e-6 is out of range [0.002, 10] s"),
        "{e}"
    );
    // At a lower rate the default grows to two periods; a timeout given stays as given.
    let mut config = Config::default();
    config.set_rate(1.0);
    assert_eq!(config.feedback_timeout, 2.0);
    config.validate().unwrap();
    let mut config = Config {
        feedback_timeout: 0.5,
        ..Config::default()
    };
    config.set_rate(1.0);
    assert!(config.validate().is_err());
}
