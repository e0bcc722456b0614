//! What the executor learns and predicts of each robot: the fraction of its commands it
//! achieves, an estimate that skips malformed reports, its stopping distance past the end
//! of its path, and a lagging robot's speed kept within what stops it at its planned wait.

use super::*;

#[test]
fn the_fraction_of_its_commands_a_robot_achieves_is_learnt_and_a_stalled_robot_teaches_nothing() {
    // Two robots on parallel lines far apart, planned together at 0.5 m/s (top 1 m/s).
    let knots = [(0.0, vec![0.0, 0.0]), (20.0, vec![10.0, 10.0])];
    let limits = common::Limits {
        margin: 0.02,
        u_max: 1e6,
        d_star: 1.0,
    };
    let starts = [([0.0, 0.0], 0.0), ([0.0, 5.0], 0.0)];
    let sch = common::lines(&starts, 1.0, &knots, limits);
    // R0 makes 80% of each command at once; R1 does exactly what it is told (first run)
    // or stands still, stalled (second run).
    let drive = |stalled: bool| {
        let mut exec = executor(&sch);
        let (mut s, mut v) = ([0.0f64; 2], [0.0f64; 2]);
        for k in 0..600u64 {
            let t = 1_000_000_000 + k * PERIOD;
            exec.cycle(
                t,
                &[
                    Some(at(&sch, 0, k + 1, t, s[0], v[0])),
                    Some(at(&sch, 1, k + 1, t, s[1], v[1])),
                ],
            );
            v[0] = 0.8 * exec.output().setpoints[0].velocity;
            v[1] = if stalled {
                0.0
            } else {
                exec.output().setpoints[1].velocity
            };
            for i in 0..2 {
                s[i] += v[i] * 0.01;
            }
        }
        exec
    };
    let exec = drive(false);
    assert!(
        (exec.achieved(0) - 0.8).abs() < 0.02,
        "learnt {}",
        exec.achieved(0)
    );
    assert!((exec.achieved(1) - 1.0).abs() < 1e-9);
    // Asked for 125% of the plan's 0.5 m/s, it tracks without a standing lag.
    assert!(exec.output().setpoints[0].velocity > 0.6);
    let lag = exec.output().status.tracking_error[0];
    assert!(lag.abs() < 0.02, "standing lag {lag}");
    let stalled = drive(true);
    assert_eq!(
        stalled.achieved(1),
        1.0,
        "a stalled robot is not a slow one"
    );
}

#[test]
fn a_malformed_report_is_not_fused_into_the_estimate() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = executor(&sch);
    let t = |k: u64| 1_000_000_000 + k * PERIOD;
    let r1 = |k: u64| Some(at(&sch, 1, k + 1, t(k), 0.0, 0.0));
    exec.cycle(t(0), &[Some(at(&sch, 0, 1, t(0), 1.0, 0.0)), r1(0)]);
    let mut bad = at(&sch, 0, 2, t(1), 1.0, 0.0);
    bad.x = f64::NAN;
    exec.cycle(t(1), &[Some(bad), r1(1)]);
    assert_eq!(exec.held_alone(0), Some(HoldCause::Malformed(0)));
    // 3 m further 20 ms later: an outlier of the last good report, skipped.
    exec.cycle(t(2), &[Some(at(&sch, 0, 3, t(2), 4.0, 0.0)), r1(2)]);
    let seen = exec.innovations(0);
    assert_eq!(seen.outliers, 1, "{seen:?}");
    let (s, _) = exec.estimate(0, t(2)).unwrap();
    assert!((s - 1.0).abs() < 0.05, "estimated at {s}");
}

#[test]
fn a_robot_at_the_end_of_its_path_still_moves_on_in_the_stopping_prediction() {
    // R0 ends its path at (5, 0) (front at x = 5.2); R1 stands at the start of its own,
    // at (5.6, 0) (rear at x = 5.4). R0 reports its end pose but still 1 m/s: its
    // stopping distance (0.4 m) runs past the end of its path, into R1.
    let knots = [
        (0.0, vec![0.0, 0.0]),
        (10.0, vec![10.0, 0.0]),
        (20.0, vec![10.0, 10.0]),
    ];
    let limits = common::Limits {
        margin: 0.02,
        u_max: 1e6,
        d_star: 1.0,
    };
    let starts = [([-5.0, 0.0], 0.0), ([5.6, 0.0], 0.0)];
    let sch = common::lines(&starts, 1.0, &knots, limits);
    for (v, held) in [(1.0, true), (0.0, false)] {
        let mut exec = executor(&sch);
        let (hold, _) = run(&mut exec, 2, |k, t| {
            [
                Some(at(&sch, 0, k + 1, t, 10.0, v)),
                Some(at(&sch, 1, k + 1, t, 0.0, 0.0)),
            ]
        });
        assert!(exec.output().status.min_clearance > 0.15);
        assert_eq!(
            hold == Some(HoldCause::Clearance(0, 1)),
            held,
            "v = {v}: {hold:?}"
        );
    }
}

#[test]
fn a_lagging_robot_is_never_told_to_go_faster_than_it_can_stop_at_its_planned_wait() {
    // R0 drives to the centre (s = 5 m), waits there 3 s, drives on; R1 waits at its start
    // until R0 has gone. R0 is reported 0.1 m behind its plan all the way: the correction
    // would have it catch up at top speed as it reaches the wait, from which it cannot stop
    // there.
    let starts = [
        ([-5.0, 0.0], 0.0),
        ([0.0, -5.0], std::f64::consts::FRAC_PI_2),
    ];
    let knots = [
        (0.0, vec![0.0, 0.0]),
        (5.0, vec![5.0, 0.0]),
        (8.0, vec![5.0, 0.0]),
        (13.0, vec![10.0, 0.0]),
        (23.0, vec![10.0, 10.0]),
    ];
    let limits = common::Limits {
        margin: 0.02,
        u_max: 1e6,
        d_star: 1.0,
    };
    let sch = common::lines(&starts, 1.0, &knots, limits);
    let mut exec = executor(&sch);
    let config = Config::default();
    let decel = 1.0 / config.stop_time;
    let mut checked = 0;
    for k in 0..490u64 {
        let t = 1_000_000_000 + k * PERIOD;
        let s0 = (k as f64 * 0.01 - 0.1).max(0.0);
        let fb = [
            Some(at(&sch, 0, k + 1, t, s0, if s0 > 0.0 { 1.0 } else { 0.0 })),
            Some(at(&sch, 1, k + 1, t, 0.0, 0.0)),
        ];
        exec.cycle(t, &fb);
        assert_eq!(exec.hold(), None, "cycle {k}");
        let v = exec.output().setpoints[0].velocity;
        let room = 5.0 - s0;
        // It stops within the room left: reacting, then braking at its limit.
        let stopping = v * config.reaction() + v * v / (2.0 * decel);
        assert!(
            stopping <= room + 1e-9,
            "cycle {k}: told {v:.3} m/s at {s0:.3} m needs {stopping:.3} m to stop, {room:.3} m left"
        );
        if room < 0.5 {
            assert!(
                v > 0.3,
                "cycle {k}: still told to go on to the wait, {v:.3} m/s"
            );
            checked += 1;
        }
    }
    assert!(checked > 0);
    assert!(exec.stats().braked_cycles > 0);
}
