//! The control policy in lockstep with simulated robots on a simulated clock.

mod common;

use paracord_executor::control::{Config, Execution, Executor, HoldCause};
use paracord_executor::sim::{SimParams, SimRobot};
use paracord_shared::msg::{DriverStatus, Feedback, Mode};
use paracord_shared::MAX_ROBOTS;

struct Run {
    exec: Executor,
    robots: Vec<SimRobot>,
    now: u64,
    period: u64,
}

impl Run {
    fn new(m: usize, params: &[SimParams]) -> Run {
        Run::with(m, params, Config::default())
    }

    fn with(m: usize, params: &[SimParams], config: Config) -> Run {
        let sch = common::crossing_one_by_one(m, 1.0);
        let robots = (0..m)
            .map(|i| {
                SimRobot::new(
                    i as u32,
                    sch.paths[i].clone(),
                    sch.max_speeds[i],
                    params[i % params.len()],
                )
            })
            .collect();
        let exec = Executor::new(sch, config).unwrap();
        let period = exec.config().period_ns();
        Run {
            exec,
            robots,
            now: 1_000_000_000,
            period,
        }
    }

    /// One lockstep step; `drop_feedback(i)` suppresses robot i's feedback this step.
    fn step(&mut self, drop_feedback: &dyn Fn(usize, f64) -> bool) -> Mode {
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        let t = self.now as f64 * 1e-9;
        for (i, r) in self.robots.iter_mut().enumerate() {
            r.step(self.now);
            if !drop_feedback(i, t) {
                fb[i] = Some(r.feedback(self.now));
            }
        }
        let out = self.exec.cycle(self.now, &fb[..self.robots.len()]).clone();
        for (i, r) in self.robots.iter_mut().enumerate() {
            r.apply(self.now, &out.setpoints[i]);
        }
        self.now += self.period;
        Mode::from_code(out.status.mode).unwrap()
    }

    fn clearance(&self) -> f64 {
        let s: Vec<f64> = self.robots.iter().map(|r| r.s()).collect();
        self.exec.schedule().fleet().closest(&s).clearance
    }
}

#[test]
fn nominal_run_finishes_near_the_planned_makespan_without_contact() {
    let mut run = Run::new(3, &[SimParams::default()]);
    let makespan = run.exec.schedule().makespan();
    let mut steps = 0u64;
    while !run.exec.finished() {
        run.step(&|_, _| false);
        assert!(run.clearance() > 0.0);
        steps += 1;
        assert!(steps < 100_000, "the run never finished");
    }
    let elapsed = steps as f64 * run.period as f64 * 1e-9;
    assert!(
        elapsed >= makespan,
        "finished faster than planned: {elapsed} < {makespan}"
    );
    assert!(
        elapsed < makespan * 1.15 + 1.0,
        "nominal run took {elapsed} s for a {makespan} s plan"
    );
    for (i, r) in run.robots.iter().enumerate() {
        assert!(
            (r.s() - 10.0).abs() <= run.exec.config().goal_tolerance,
            "robot {i} at {}, estimated {:?}, reported {:?}",
            r.s(),
            run.exec.estimate(i, run.now),
            run.exec
                .latest_feedback(i)
                .map(|f| (f.s, f.v, f.time_ns, run.now))
        );
    }
    assert_eq!(run.exec.stats().hold_count, 0, "a nominal run never holds");
}

#[test]
fn with_one_clock_a_stalled_robot_stops_plan_time_and_the_others_wait() {
    // Robot 1 stalls for 3 s just as its turn begins (robot 0 finishes at 10 s).
    let stall = SimParams {
        stall_start: 10.5,
        stall_duration: 3.0,
        ..SimParams::default()
    };
    let one_clock = Config {
        execution: Execution::Clock,
        ..Config::default()
    };
    let mut run = Run::with(
        3,
        &[SimParams::default(), stall, SimParams::default()],
        one_clock,
    );
    let mut max_tau_gap = 0.0f64;
    let mut steps = 0;
    while !run.exec.finished() && steps < 100_000 {
        let before = run.exec.plan_time();
        run.step(&|_, _| false);
        max_tau_gap = max_tau_gap.max(run.exec.plan_time() - before);
        // While robot 1 is stuck before its goal, robot 2 (whose turn comes after it)
        // must not have moved.
        if run.robots[1].s() < 9.0 {
            assert!(
                run.robots[2].s() < 0.05,
                "robot 2 moved while robot 1 was stalled"
            );
        }
        assert!(run.clearance() > 0.0);
        steps += 1;
    }
    assert!(run.exec.finished());
    let elapsed = steps as f64 * run.period as f64 * 1e-9;
    assert!(
        elapsed > run.exec.schedule().makespan() + 2.5,
        "the stall did not delay the run ({elapsed} s)"
    );
    assert!(run.exec.stats().max_error[1] <= 2.0 * run.exec.config().lag_tolerance + 0.1);
}

#[test]
fn with_passing_orders_a_stalled_robot_delays_only_the_robot_that_lets_it_pass() {
    // Robot 1 stalls for 3 s at 0.5 m, before the centre every path crosses; robot 2's
    // plan starts it at 20 s, when robot 1 should have left the centre long ago.
    let stall = SimParams {
        stall_start: 10.5,
        stall_duration: 3.0,
        ..SimParams::default()
    };
    let orders = Config {
        execution: Execution::Orders,
        ..Config::default()
    };
    let mut run = Run::with(
        3,
        &[SimParams::default(), stall, SimParams::default()],
        orders,
    );
    let margin = run.exec.schedule().margin;
    let (mut steps, mut two_started, mut one_passed) = (0u64, None, None);
    let mut waited_for_one = false;
    while !run.exec.finished() && steps < 100_000 {
        run.step(&|_, _| false);
        let t = steps as f64 * run.period as f64 * 1e-9;
        assert!(
            run.clearance() >= margin,
            "clearance {} at {t:.2} s",
            run.clearance()
        );
        if run.robots[2].s() > 0.01 && two_started.is_none() {
            two_started = Some(t);
        }
        if run.robots[1].s() > 6.0 && one_passed.is_none() {
            one_passed = Some(t);
        }
        waited_for_one |= run.exec.waits_for(2) == Some(1);
        steps += 1;
    }
    assert!(run.exec.finished());
    let elapsed = steps as f64 * run.period as f64 * 1e-9;
    let makespan = run.exec.schedule().makespan();
    // Robot 2 starts at its planned 20 s, not 3 s later: robot 1 is 3 s late, but far
    // past the centre by then.
    let started = two_started.unwrap();
    assert!(
        (20.0..20.3).contains(&started),
        "robot 2 started at {started} s"
    );
    assert!(one_passed.unwrap() < started, "{one_passed:?}");
    assert!(
        !waited_for_one,
        "robot 2 never needed to wait for robot 1 here"
    );
    // Robot 1 itself is the one that arrives 3 s late; the run ends with robot 2, on time:
    // as the run without the stall does.
    let mut nominal = Run::with(3, &[SimParams::default()], orders);
    let mut nominal_steps = 0u64;
    while !nominal.exec.finished() && nominal_steps < 100_000 {
        nominal.step(&|_, _| false);
        nominal_steps += 1;
    }
    assert!(
        steps <= nominal_steps + 2,
        "{elapsed} s for a {makespan} s plan, {} s without the stall: the stall delayed robot 2",
        nominal_steps as f64 * run.period as f64 * 1e-9
    );
}

/// Robot 1 stalls 12 s at 0.5 m: robot 2's plan reaches the centre while robot 1 has not
/// crossed it yet. Runs the case under `execution`: the furthest robot 2 got while robot 1
/// was before the centre, whether robot 2 waited for robot 1, the step at which robot 2
/// arrived and the reschedules that changed orders.
/// Three robots crossing one by one, robot 1 stalling 12 s from 10.5 s, before the centre.
fn stalled_run(execution: Execution) -> Run {
    let stall = SimParams {
        stall_start: 10.5,
        stall_duration: 12.0,
        ..SimParams::default()
    };
    let config = Config {
        execution,
        ..Config::default()
    };
    Run::with(
        3,
        &[SimParams::default(), stall, SimParams::default()],
        config,
    )
}

fn long_stall(execution: Execution) -> (f64, bool, u64, u64) {
    let mut run = stalled_run(execution);
    let margin = run.exec.schedule().margin;
    let (mut steps, mut furthest_waiting, mut arrived) = (0u64, 0.0f64, None);
    let mut waited = false;
    while !run.exec.finished() && steps < 100_000 {
        run.step(&|_, _| false);
        assert!(run.clearance() >= margin, "clearance {}", run.clearance());
        if run.robots[2].s() >= 9.98 && arrived.is_none() {
            arrived = Some(steps);
        }
        if run.robots[1].s() < 4.0 {
            furthest_waiting = furthest_waiting.max(run.robots[2].s());
        }
        waited |= run.exec.waits_for(2) == Some(1);
        steps += 1;
    }
    assert!(run.exec.finished());
    let st = run.exec.stats();
    assert_eq!(st.hold_count, 0, "{:?}", st.holds);
    (
        furthest_waiting,
        waited,
        arrived.unwrap(),
        st.reschedule_count,
    )
}

#[test]
fn with_passing_orders_a_robot_waits_at_the_conflict_for_a_stalled_one() {
    // Robot 2 must wait before the centre, and only there.
    let (furthest, waited, _, reschedules) = long_stall(Execution::Orders);
    assert!(waited, "robot 2 never waited for robot 1");
    assert_eq!(reschedules, 0);
    // It drove on its own plan up to the crossing (its centre at 5 m, the footprints'
    // reach and the margin before it), not stood at its start for robot 1.
    assert!(
        (3.0..5.0).contains(&furthest),
        "robot 2 got to {furthest} m while robot 1 was before the centre"
    );
}

#[test]
fn rescheduling_lets_the_waiting_robot_pass_a_stalled_one_and_finishes_sooner() {
    let (waited_at, _, kept, _) = long_stall(Execution::Orders);
    let (furthest, _, arrived, reschedules) = long_stall(Execution::Reschedule);
    assert!(reschedules >= 1, "the order was never changed");
    // Robot 2 crossed the centre (5 m) while robot 1 stood before it, instead of waiting
    // short of it, and arrived sooner (by seconds: it did not wait for robot 1 at all).
    assert!(
        furthest > 5.5 && furthest > waited_at + 1.0,
        "robot 2 got only to {furthest} m (waiting: {waited_at} m)"
    );
    assert!(
        arrived + 200 < kept,
        "robot 2 arrived at step {arrived}, at {kept} keeping the order"
    );
}

#[test]
fn on_the_real_clock_a_decision_not_taken_within_two_seconds_of_its_snapshot_is_refused() {
    // Robot 1 stalls before the centre, as in `long_stall`; on the real clock the executor
    // asks for a decision once it has stood a second. The next cycle comes 2.5 s later
    // (the loop itself stalled): the decision is refused, ready or not, and no order
    // changes; the run goes on and finishes.
    let mut run = stalled_run(Execution::Reschedule);
    run.exec.reschedule_in_real_time();
    let mut steps = 0;
    while !run.exec.reschedule_pending() {
        run.step(&|_, _| false);
        steps += 1;
        assert!(steps < 5_000, "no decision was asked for");
    }
    assert_eq!(run.exec.stats().reschedules_refused, 0);
    // Long enough in real time for the worker to have answered (a few robots: a few
    // milliseconds), so that the late cycle finds the decision ready.
    std::thread::sleep(std::time::Duration::from_millis(300));
    run.now += 2_500_000_000 - run.period;
    run.step(&|_, _| false);
    let st = run.exec.stats();
    assert!(!run.exec.reschedule_pending());
    assert_eq!(
        st.reschedules_refused, 1,
        "the late decision was not refused"
    );
    assert_eq!(st.reschedule_count, 0, "a late decision changed orders");
    let margin = run.exec.schedule().margin;
    while !run.exec.finished() && steps < 100_000 {
        run.step(&|_, _| false);
        assert!(run.clearance() >= margin, "clearance {}", run.clearance());
        steps += 1;
    }
    assert!(run.exec.finished());
}

/// Robot 1's reports are lost from `from` to `to` s of the run (of three crossing one by
/// one, robot 1's turn from 10 s, robot 2's from 20 s), under `execution`, checking the
/// margin at the true positions every step. Returns the run, the first step at which
/// robot 1 was told to stand with its reports lost, whether the fleet was ever held,
/// whether robot 2 waited for robot 1, and when robot 2 started, s.
fn silent_robot_one(execution: Execution, from: f64, to: f64) -> (Run, f64, bool, bool, f64) {
    let config = Config {
        execution,
        ..Config::default()
    };
    let mut run = Run::with(3, &[SimParams::default()], config);
    let margin = run.exec.schedule().margin;
    let start = run.now as f64 * 1e-9;
    let lost = move |i: usize, t: f64| i == 1 && t - start > from && t - start < to;
    let (mut steps, mut told_at, mut fleet_held) = (0u64, None, false);
    let (mut waited, mut two_started) = (false, None);
    while !run.exec.finished() && steps < 100_000 {
        let mode = run.step(&lost);
        let t = run.now as f64 * 1e-9 - start;
        assert!(
            run.clearance() >= margin,
            "clearance {} at {t:.2} s (true positions)",
            run.clearance()
        );
        let one = run.exec.output().setpoints[1];
        if t > from && t < to && told_at.is_none() && one.velocity == 0.0 {
            assert_eq!(Mode::from_code(one.mode), Some(Mode::Hold));
            told_at = Some(t);
        }
        fleet_held |= mode == Mode::Hold && t > 1.0;
        waited |= run.exec.waits_for(2) == Some(1);
        if run.robots[2].s() > 0.01 && two_started.is_none() {
            two_started = Some(t);
        }
        steps += 1;
    }
    assert!(run.exec.finished(), "the run did not finish");
    let told = told_at.expect("robot 1 was never told to stand while silent");
    let two = two_started.expect("robot 2 never started");
    (run, told, fleet_held, waited, two)
}

#[test]
fn with_passing_orders_a_silent_robot_is_held_alone_and_the_others_keep_their_timing() {
    // Lost for 3 s at the start of its turn, before the centre: robot 1 is held within
    // the timeout, the fleet is not, and robot 2 starts at its planned 20 s.
    let (run, told, fleet_held, waited, two) = silent_robot_one(Execution::Orders, 10.5, 13.5);
    let timeout = run.exec.config().feedback_timeout;
    assert!(
        told <= 10.5 + timeout + 2.0 * run.period as f64 * 1e-9 + 1e-9,
        "robot 1 told to stand only at {told} s"
    );
    assert!(!fleet_held, "{:?}", run.exec.stats().holds);
    let st = run.exec.stats();
    assert!(
        st.holds
            .iter()
            .any(|h| h.alone && h.cause == HoldCause::StaleFeedback(1)),
        "{:?}",
        st.holds
    );
    assert!(!waited, "robot 2 never needed to wait for robot 1 here");
    assert!((20.0..20.3).contains(&two), "robot 2 started at {two} s");
    // With one clock the same silence holds everyone, and robot 2 starts late.
    let (_, _, clock_held, _, late) = silent_robot_one(Execution::Clock, 10.5, 13.5);
    assert!(clock_held);
    assert!(late > 22.5, "with one clock robot 2 started at {late} s");
}

#[test]
fn a_robot_silent_inside_a_conflict_is_waited_for_where_it_stands() {
    // Lost for 10 s from 14.5 s, at 4.5 m, in the centre robot 2 crosses from 20 s: robot
    // 2 drives up to the conflict and waits there, never within the margin of robot 1's
    // true position, until robot 1 is heard again and has passed.
    for execution in [Execution::Orders, Execution::Reschedule] {
        let (run, _, fleet_held, waited, two) = silent_robot_one(execution, 14.5, 24.5);
        assert!(!fleet_held, "{execution:?}: {:?}", run.exec.stats().holds);
        assert!(waited, "{execution:?}: robot 2 never waited for robot 1");
        assert!(
            (20.0..20.3).contains(&two),
            "{execution:?}: robot 2 started at {two} s"
        );
    }
}

#[test]
fn stale_feedback_holds_the_fleet_naming_the_robot_and_resumes() {
    // With one clock: a silent robot holds everyone.
    let one_clock = Config {
        execution: Execution::Clock,
        ..Config::default()
    };
    let mut run = Run::with(2, &[SimParams::default()], one_clock);
    // Robot 1's feedback is lost between 3 s and 4 s of the run.
    let start = run.now as f64 * 1e-9;
    let lost = move |i: usize, t: f64| i == 1 && t - start > 3.0 && t - start < 4.0;
    let mut held_at = None;
    let mut steps = 0;
    while !run.exec.finished() && steps < 100_000 {
        let mode = run.step(&lost);
        let t = run.now as f64 * 1e-9 - start;
        if mode == Mode::Hold && t > 2.0 && held_at.is_none() {
            held_at = Some(t);
            assert_eq!(run.exec.hold(), Some(HoldCause::StaleFeedback(1)));
            assert!(run.exec.output().setpoints[..2]
                .iter()
                .all(|s| s.velocity == 0.0));
        }
        steps += 1;
    }
    let held_at = held_at.expect("no hold on lost feedback");
    let timeout = run.exec.config().feedback_timeout;
    // Lost after 3 s; stale after the timeout; held within one more cycle.
    assert!(
        held_at <= 3.0 + timeout + 2.0 * run.period as f64 * 1e-9 + 1e-9,
        "held at {held_at} s"
    );
    assert!(
        run.exec.finished(),
        "the run did not resume after the feedback returned"
    );
}

/// A well-formed report of robot `robot` (of two crossing one by one) at rest at the
/// start of its path.
fn good(robot: u32, seq: u64) -> Feedback {
    common::report_on(
        &common::crossing_one_by_one(2, 1.0),
        robot,
        seq,
        DriverStatus::Ok,
    )
}

#[test]
fn malformed_and_missing_feedback_hold_and_never_move_robots() {
    for execution in [Execution::Clock, Execution::Orders, Execution::Reschedule] {
        let sch = common::crossing_one_by_one(2, 1.0);
        let config = Config {
            execution,
            ..Config::default()
        };
        let mut exec = Executor::new(sch, config).unwrap();
        // Nothing received yet (before the run every fault holds the fleet).
        let out = exec.cycle(0, &[None, None]);
        assert!(out.setpoints[..2]
            .iter()
            .all(|s| s.velocity == 0.0 && s.mode == Mode::Hold as u32));
        assert_eq!(exec.hold(), Some(HoldCause::NoFeedback(0)));
        // Robot 1's reports malformed three ways: with one clock the fleet holds; with
        // passing orders robot 1 is held alone and robot 0 goes on.
        let mut bad = good(1, 1);
        bad.s = f64::NAN;
        let mut unknown = good(1, 2);
        unknown.status = 77;
        let wrong_robot = good(0, 3);
        for (k, one) in [bad, unknown, wrong_robot].into_iter().enumerate() {
            let k = k as u64 + 1;
            let out = exec
                .cycle(10_000_000 * k, &[Some(good(0, k)), Some(one)])
                .clone();
            assert_eq!(out.setpoints[1].velocity, 0.0, "{execution:?}");
            assert_eq!(out.setpoints[1].mode, Mode::Hold as u32, "{execution:?}");
            if execution == Execution::Clock {
                assert_eq!(exec.hold(), Some(HoldCause::Malformed(1)));
                assert_eq!(out.setpoints[0].velocity, 0.0);
            } else {
                assert_eq!(exec.hold(), None, "{execution:?}");
                assert_eq!(exec.held_alone(1), Some(HoldCause::Malformed(1)));
                assert_eq!(exec.held_alone(0), None);
                assert!(out.setpoints[0].velocity > 0.0, "{execution:?}");
            }
        }
        let out = exec.cycle(40_000_000, &[Some(good(0, 4)), Some(good(1, 4))]);
        assert_eq!(out.status.mode, Mode::Run as u32);
        assert!(out.setpoints[0].velocity > 0.0);
        assert_eq!(exec.held_alone(1), None);
    }
}

#[test]
fn same_inputs_same_outputs() {
    let trace = || {
        let noisy = SimParams {
            noise: 0.01,
            seed: 7,
            ..SimParams::default()
        };
        let mut run = Run::new(3, &[noisy]);
        let mut out = Vec::new();
        for _ in 0..3000 {
            run.step(&|_, _| false);
            let st = run.exec.output().status;
            out.push((
                st.plan_time.to_bits(),
                st.tracking_error.map(f64::to_bits),
                run.exec.output().setpoints[0].velocity.to_bits(),
            ));
        }
        out
    };
    assert_eq!(trace(), trace());
}

/// The binary waits with one executor until every driver reports, then runs a fresh one.
/// A driver reports every 10 ms, so the fresh executor's first cycle often has nothing new
/// from some robot: it must start from the waiting executor's feedback, not hold for it.
#[test]
fn an_executor_taking_over_from_the_waiting_one_starts_without_a_hold() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let fb = |robot: u32| good(robot, 1);
    let mut waiting = Executor::new(sch.boxed_copy(), Config::default()).unwrap();
    waiting.cycle(0, &[Some(fb(0)), Some(fb(1))]);
    assert_eq!(waiting.hold(), None);
    // Robot 1's next report has not arrived when the run starts, 10 ms later.
    let mut fresh = Executor::new(sch.boxed_copy(), Config::default()).unwrap();
    fresh.cycle(10_000_000, &[Some(fb(0)), None]);
    assert_eq!(fresh.hold(), Some(HoldCause::NoFeedback(1)));
    let mut adopted = Executor::new(sch, Config::default()).unwrap();
    adopted.adopt_feedback(&waiting);
    let mode = adopted.cycle(10_000_000, &[Some(fb(0)), None]).status.mode;
    assert_eq!(adopted.hold(), None);
    assert_eq!(mode, Mode::Run as u32);
    // The adopted reports still age: without new ones every robot is held after the
    // timeout (each alone, with passing orders, the default).
    let late = (Config::default().feedback_timeout * 1e9) as u64 + 20_000_000;
    let out = adopted.cycle(late, &[None, None]).clone();
    for i in 0..2 {
        assert_eq!(adopted.held_alone(i), Some(HoldCause::StaleFeedback(i)));
        assert_eq!(out.setpoints[i].velocity, 0.0);
        assert_eq!(out.setpoints[i].mode, Mode::Hold as u32);
    }
}
