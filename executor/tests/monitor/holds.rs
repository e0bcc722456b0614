//! The monitor's holds and slow-downs, each on reports placed where the answer is known:
//! overlap and clearance, the stopping bound, risk, path and heading errors, jumps and lost
//! robots, a robot moving while told to stand or ahead of its plan, lag, a driver replaced
//! mid-run, and the recovery from a clearance hold.

use paracord_executor::control::Execution;
use paracord_shared::geometry::vec2;

use super::*;

#[test]
fn overlap_holds_even_with_a_margin_of_zero() {
    let sch = common::crossing_with(2, 1.0, 0.0, 1e6, 1.0);
    let mut exec = executor(&sch);
    let (hold, mode) = run(&mut exec, 3, |k, t| {
        [
            Some(at(&sch, 0, k + 1, t, 5.0, 0.0)),
            Some(at(&sch, 1, k + 1, t, 5.0, 0.0)),
        ]
    });
    assert_eq!(hold, Some(HoldCause::Clearance(0, 1)));
    assert_eq!(hold.unwrap().name(), "clearance");
    assert_eq!(mode, Mode::Hold);
    assert_eq!(exec.output().status.min_clearance, 0.0);
    assert!(exec.output().setpoints[..2]
        .iter()
        .all(|s| s.velocity == 0.0));
}

#[test]
fn a_robot_that_could_not_stop_before_contact_holds_the_fleet_before_it_gets_close() {
    // R1 stands at the crossing; R0 drives at 1 m/s toward it. Its stopping distance is
    // 1 m/s * (2 periods + 0.03 s) + 1 / (2 * 1 / 0.7) = 0.4 m. At x = -0.6 the clearance is
    // 0.25 m, but after stopping it would be negative: hold. At x = -1.0 (0.65 m, 0.25 m
    // after stopping) it goes on.
    let sch = common::crossing_one_by_one(2, 1.0);
    for (x, held) in [(-1.0, false), (-0.6, true)] {
        let mut exec = executor(&sch);
        let (hold, _) = run(&mut exec, 2, |k, t| {
            [
                Some(at(&sch, 0, k + 1, t, 5.0 + x, 1.0)),
                Some(at(&sch, 1, k + 1, t, 5.0, 0.0)),
            ]
        });
        let c = exec.output().status.min_clearance;
        assert!(c > 0.2, "x = {x}: the clearance now is {c}");
        assert_eq!(hold.is_some(), held, "x = {x}: {hold:?}");
        if held {
            assert_eq!(hold, Some(HoldCause::Clearance(0, 1)));
        }
    }
    // The same state at rest is no reason to hold.
    let mut exec = executor(&sch);
    let (hold, _) = run(&mut exec, 2, |k, t| {
        [
            Some(at(&sch, 0, k + 1, t, 4.4, 0.0)),
            Some(at(&sch, 1, k + 1, t, 5.0, 0.0)),
        ]
    });
    assert_eq!(hold, None);
}

#[test]
fn approaching_the_stopping_bound_slows_the_fleet_before_it_must_hold() {
    // As above, with exact reports (1 mm stated): the clearance after stopping, less the
    // estimates' allowance, is about -x - 0.754 m. Within 3 cm above the margin (0.02 m)
    // the fleet slows; below the margin it holds; above the band it runs.
    let sch = common::crossing_one_by_one(2, 1.0);
    let exact = |mut fb: Feedback| {
        fb.pose_sigma = 0.001;
        fb
    };
    for (x, expected) in [(-0.85, Mode::Run), (-0.79, Mode::Slow), (-0.76, Mode::Hold)] {
        let mut exec = executor(&sch);
        let (hold, mode) = run(&mut exec, 2, |k, t| {
            [
                Some(exact(at(&sch, 0, k + 1, t, 5.0 + x, 1.0))),
                Some(exact(at(&sch, 1, k + 1, t, 5.0, 0.0))),
            ]
        });
        let stop = exec.stats().min_stop_clearance;
        assert_eq!(mode, expected, "x = {x}: clearance after stopping {stop}");
        assert_eq!(hold.is_some(), expected == Mode::Hold, "x = {x}: {hold:?}");
        let band = match expected {
            Mode::Run => 0.05..1.0,
            Mode::Slow => 0.02..0.05,
            _ => -1.0..0.02,
        };
        assert!(
            band.contains(&stop),
            "x = {x}: clearance after stopping {stop}"
        );
    }
}

#[test]
fn risk_above_u_max_holds_and_above_the_warning_level_slows() {
    // R0 0.4 m before the crossing, R1 0.9 m before it: d_e = 1.3 m, inside d_star = 3 m,
    // footprints 0.55 m apart.
    let probe = common::crossing_with(2, 1.0, 0.02, 1e6, 3.0);
    let fb = |sch: &Schedule, k: u64, t: u64| {
        [
            Some(at(sch, 0, k + 1, t, 4.6, 0.0)),
            Some(at(sch, 1, k + 1, t, 4.1, 0.0)),
        ]
    };
    let mut exec = executor(&probe);
    run(&mut exec, 2, |k, t| fb(&probe, k, t));
    let u = exec.output().status.u_rep;
    let expected = 0.5 * 0.01 * (1.0 / 1.3 - 1.0 / 3.0f64).powi(2);
    assert!(
        (u - expected).abs() < 1e-9,
        "U_rep {u}, expected {expected}"
    );
    let risky = common::crossing_with(2, 1.0, 0.02, 0.9 * u, 3.0);
    let mut exec = executor(&risky);
    let (hold, mode) = run(&mut exec, 2, |k, t| fb(&risky, k, t));
    assert_eq!(hold, Some(HoldCause::Risk(0, 1)));
    assert_eq!(hold.unwrap().name(), "risk");
    assert_eq!(mode, Mode::Hold);
    let warned = common::crossing_with(2, 1.0, 0.02, u / 0.85, 3.0);
    let mut exec = executor(&warned);
    let (hold, mode) = run(&mut exec, 2, |k, t| fb(&warned, k, t));
    assert_eq!((hold, mode), (None, Mode::Slow));
}

#[test]
fn lateral_or_heading_error_slows_and_twice_the_tolerance_holds() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let r1 = |k: u64, t: u64| Some(at(&sch, 1, k + 1, t, 0.0, 0.0));
    let cases = [
        (vec2(-5.0, 0.15), 0.0, None, Mode::Slow),
        (
            vec2(-5.0, -0.25),
            0.0,
            Some(HoldCause::OffPath(0)),
            Mode::Hold,
        ),
        // The heading tolerance (0.5 rad) plus uncertainty_k heading_sigma (3 x 0.05).
        (vec2(-5.0, 0.0), 0.6, None, Mode::Run),
        (vec2(-5.0, 0.0), 0.7, None, Mode::Slow),
        (vec2(-5.0, 0.0), -1.1, None, Mode::Slow),
        (
            vec2(-5.0, 0.0),
            -1.2,
            Some(HoldCause::OffPath(0)),
            Mode::Hold,
        ),
        (vec2(-5.0, 0.05), 0.2, None, Mode::Run),
    ];
    for (p, heading, hold, mode) in cases {
        let mut exec = executor(&sch);
        let got = run(&mut exec, 2, |k, t| {
            [
                Some(posed(&sch, 0, k + 1, t, Pose::new(p, heading))),
                r1(k, t),
            ]
        });
        assert_eq!(got, (hold, mode), "pose {p:?} heading {heading}");
        let lateral = exec.latest_feedback(0).unwrap().lateral;
        assert!((lateral - p.y).abs() < 1e-12);
    }
}

#[test]
fn a_lone_jump_is_skipped_a_jump_that_stays_relocalises_and_the_fleet_resumes() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let r1 = |k: u64, t: u64| Some(at(&sch, 1, k + 1, t, 0.0, 0.0));
    // One report 0.3 m off (six sigma of the default 5 cm) among reports at rest: skipped,
    // no hold, the estimate stays where the robot is.
    let mut exec = executor(&sch);
    let (hold, _) = run(&mut exec, 20, |k, t| {
        let s = if k == 10 { 0.3 } else { 0.0 };
        [Some(at(&sch, 0, k + 1, t, s, 0.0)), r1(k, t)]
    });
    assert_eq!(hold, None);
    let seen = exec.innovations(0);
    assert_eq!((seen.outliers, seen.relocalisations), (1, 0), "{seen:?}");
    // (The first report starts the estimate.)
    assert_eq!(seen.accepted, 18);
    // The robot's position jumps 0.3 m and stays there: after a run of agreeing outliers
    // the estimate re-initialises and the fleet holds, naming it, for relocalisation_hold.
    let mut exec = executor(&sch);
    let mut relocalised_at = None;
    let mut resumed_at = None;
    for k in 0..200u64 {
        let t = 1_000_000_000 + k * PERIOD;
        let s = if k >= 10 { 0.3 } else { 0.0 };
        exec.cycle(t, &[Some(at(&sch, 0, k + 1, t, s, 0.0)), r1(k, t)]);
        match exec.hold() {
            Some(HoldCause::Relocalised(0)) => {
                relocalised_at.get_or_insert(k);
                assert!(exec.output().setpoints[..2]
                    .iter()
                    .all(|s| s.velocity == 0.0));
            }
            None if relocalised_at.is_some() => {
                resumed_at.get_or_insert(k);
            }
            other => assert_eq!(other, None, "cycle {k}"),
        }
    }
    let relocalised_at = relocalised_at.expect("the jump was never taken as a relocalisation");
    assert!(
        (15..=20).contains(&relocalised_at),
        "at cycle {relocalised_at}"
    );
    assert_eq!(HoldCause::Relocalised(0).name(), "relocalised");
    // relocalisation_hold is 1 s: 100 cycles.
    let resumed_at = resumed_at.expect("the fleet never resumed after the relocalisation");
    assert_eq!(resumed_at - relocalised_at, 100);
    let seen = exec.innovations(0);
    assert_eq!(seen.relocalisations, 1, "{seen:?}");
    let (s, _) = exec.estimate(0, 1_000_000_000 + 200 * PERIOD).unwrap();
    assert!((s - 0.3).abs() < 0.02, "estimated at {s}");
    // A robot driving fast but within its speed relocalises nothing.
    let mut exec = executor(&sch);
    let (hold, _) = run(&mut exec, 100, |k, t| {
        let s = k as f64 * 0.01;
        [Some(at(&sch, 0, k + 1, t, s, 1.0)), r1(k, t)]
    });
    assert!(
        !matches!(hold, Some(HoldCause::Relocalised(_) | HoldCause::Lost(_))),
        "{hold:?}"
    );
    assert_eq!(exec.innovations(0).outliers, 0);
}

#[test]
fn reports_that_agree_with_no_motion_hold_the_fleet_as_lost_until_they_agree_again() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let r1 = |k: u64, t: u64| Some(at(&sch, 1, k + 1, t, 0.0, 0.0));
    let mut exec = executor(&sch);
    // Reports alternating between 0.8 and 1.6 m after ten good ones at 0: each is an outlier of the
    // estimate and none agrees with the one before.
    let (hold, mode) = run(&mut exec, 40, |k, t| {
        let s = match k {
            0..10 => 0.0,
            _ if k % 2 == 0 => 0.8,
            _ => 1.6,
        };
        [Some(at(&sch, 0, k + 1, t, s, 0.0)), r1(k, t)]
    });
    assert_eq!(hold, Some(HoldCause::Lost(0)));
    assert_eq!(hold.unwrap().name(), "lost");
    assert_eq!(mode, Mode::Hold);
    assert_eq!(exec.output().status.hold_robot, 0);
    assert!(exec.innovations(0).lost >= 1);
    // Consistent reports again: found, and the fleet resumes once the relocalisation
    // hold is over.
    let (hold, _) = run(&mut exec, 300, |k, t| {
        [
            Some(at(&sch, 0, k + 100, t + 100 * PERIOD, 0.0, 0.0)),
            r1(k + 100, t + 100 * PERIOD),
        ]
    });
    assert_eq!(hold, None);
}

#[test]
fn a_robot_moving_while_told_to_stand_holds_every_other_robot_and_is_named() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = executor(&sch);
    // R1 waits in the plan (commanded 0 from the first cycle, when it stood) but then
    // drives at 0.5 m/s.
    let mut s1 = 0.0;
    let mut named_at = None;
    let mut told_sigma = 0.0;
    for k in 0..100u64 {
        let t = 1_000_000_000 + k * PERIOD;
        let s0 = (k as f64 * 0.01).min(0.5);
        exec.cycle(
            t,
            &[
                Some(at(&sch, 0, k + 1, t, s0, 1.0)),
                Some(at(&sch, 1, k + 1, t, s1, if k == 0 { 0.0 } else { 0.5 })),
            ],
        );
        assert_eq!(exec.output().setpoints[1].velocity, 0.0);
        if k == 0 {
            told_sigma = exec.output().status.position_sigma[1];
        }
        if exec.hold() == Some(HoldCause::Disobeying(1)) {
            named_at.get_or_insert((s1, exec.output().status.position_sigma[1]));
            assert!(exec.output().setpoints[..2]
                .iter()
                .all(|s| s.velocity == 0.0));
            assert_eq!(exec.output().status.hold_robot, 1);
        }
        s1 += 0.005;
    }
    // Told to stand at rest (no stopping distance): disobeying once past the 0.05 m
    // tolerance plus uncertainty_k (3) standard deviations of the difference of two
    // estimates, where it stood when told (its first report: 5 cm, the configured
    // pose_sigma) and where it is.
    let (at_s, sigma) = named_at.expect("the disobedient robot was never named");
    let bound = 0.05 + 3.0 * sigma.hypot(told_sigma);
    assert!(sigma > 0.0 && sigma < 0.03, "sigma {sigma}");
    assert!(
        (told_sigma - 0.05).abs() < 1e-9,
        "sigma when told {told_sigma}"
    );
    assert!(
        (bound..bound + 0.02).contains(&at_s),
        "named at s = {at_s}, past {bound}"
    );
    assert_eq!(HoldCause::Disobeying(1).name(), "disobeying");
    // Once it stands still it is forgiven.
    let (hold, _) = run(&mut exec, 3, |k, t| {
        [
            Some(at(&sch, 0, k + 200, t + 200 * PERIOD, 0.5, 0.0)),
            Some(at(&sch, 1, k + 200, t + 200 * PERIOD, s1, 0.0)),
        ]
    });
    assert_ne!(hold, Some(HoldCause::Disobeying(1)));
}

#[test]
fn a_robot_ahead_of_its_plan_is_told_to_wait() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = executor(&sch);
    let (hold, mode) = run(&mut exec, 2, |k, t| {
        [
            Some(at(&sch, 0, k + 1, t, 1.0, 1.0)),
            Some(at(&sch, 1, k + 1, t, 0.0, 0.0)),
        ]
    });
    assert_eq!((hold, mode), (None, Mode::Run));
    assert_eq!(exec.output().setpoints[0].velocity, 0.0);
    assert!(exec.stats().ahead_cycles >= 1);
    // Within the tolerance it is driven at the plan's speed.
    let mut exec = executor(&sch);
    run(&mut exec, 2, |k, t| {
        [
            Some(at(&sch, 0, k + 1, t, 0.03, 1.0)),
            Some(at(&sch, 1, k + 1, t, 0.0, 0.0)),
        ]
    });
    assert!(exec.output().setpoints[0].velocity > 0.5);
}

#[test]
fn lag_slows_plan_time_only_when_it_would_bring_the_plan_within_the_margin() {
    // R0 drives through the crossing first, R1 follows 0.75 s behind at the same speed: the
    // plan passes close (slack of a few cm). R0 lagging 0.08 m would bring R1 onto it: plan
    // time must slow. R1 lagging as much only opens the gap: plan time keeps real time.
    let knots = [
        (0.0, vec![0.0, 0.0]),
        (0.75, vec![0.75, 0.0]),
        (10.0, vec![10.0, 9.25]),
        (10.75, vec![10.0, 10.0]),
    ];
    let limits = common::Limits {
        margin: 0.02,
        u_max: 1e6,
        d_star: 1.0,
    };
    let starts = [
        ([-5.0, 0.0], 0.0),
        ([0.0, -5.0], std::f64::consts::FRAC_PI_2),
    ];
    let sch = common::lines(&starts, 1.0, &knots, limits);
    let slack = (0..1075)
        .map(|k| executor(&sch).plan_slack(k as f64 * 0.01))
        .fold(f64::INFINITY, f64::min)
        - sch.margin;
    assert!((0.0..0.1).contains(&slack), "the plan's slack is {slack}");
    // The reports are exact and the driver says so (5 mm): the monitor's allowance for
    // their noise stays below the plan's slack.
    let config = Config {
        pose_sigma: 0.005,
        execution: Execution::Clock,
        ..Config::default()
    };
    let tau_after = |lagging: usize| {
        let mut exec = Executor::new(sch.boxed_copy(), config).unwrap();
        let mut p = [0.0; 2];
        let mut before: [Option<f64>; 2] = [None; 2];
        for k in 0..500u64 {
            let t = 1_000_000_000 + k * PERIOD;
            sch.state_at(exec.plan_time(), &mut p);
            // Both on the plan until 3.5 s of plan time, then one falls behind at half its
            // speed until it lags 0.08 m; each reports the speed it moved at.
            let lag = ((exec.plan_time() - 3.5) * 0.5).clamp(0.0, 0.08);
            let s = |i: usize| (p[i] - if i == lagging { lag } else { 0.0 }).max(0.0);
            let fb = [0, 1].map(|i| {
                let v = before[i].map_or(0.0, |b| (s(i) - b) / 0.01);
                Some(at(&sch, i as u32, k + 1, t, s(i), v))
            });
            before = [Some(s(0)), Some(s(1))];
            exec.cycle(t, &fb);
        }
        assert_eq!(exec.stats().hold_count, 0, "{:?}", exec.stats().holds);
        (exec.plan_time(), exec.stats().lag_cycles)
    };
    let (tau0, slowed0) = tau_after(0);
    let (tau1, slowed1) = tau_after(1);
    assert!(
        tau0 < 4.5,
        "plan time ran on to {tau0} with the first robot lagging"
    );
    assert!(slowed0 > 0);
    assert!(
        (tau1 - 4.99).abs() < 1e-6,
        "plan time {tau1}: slowed for a harmless lag"
    );
    assert_eq!(slowed1, 0);
}

#[test]
fn a_clearance_hold_with_every_robot_at_rest_recovers_by_moving_the_robot_that_opens_the_gap() {
    // R0 (x in [0.16, 0.56]) has just crossed in front of R1 (y in [-0.56, -0.16]): their
    // corners are 0.014 m apart, below the 0.02 m margin, and both stand. Moving R0 on
    // opens the gap; moving R1 on would close it.
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = executor(&sch);
    let s0 = 5.0 + 0.36;
    let s1 = 5.0 - 0.36;
    let mut s = [s0, s1];
    let mut recovered = false;
    for k in 0..200u64 {
        let t = 1_000_000_000 + k * PERIOD;
        exec.cycle(
            t,
            &[
                Some(at(&sch, 0, k + 1, t, s[0], 0.0)),
                Some(at(&sch, 1, k + 1, t, s[1], 0.0)),
            ],
        );
        let out = exec.output();
        if exec.hold().is_some() {
            assert_eq!(exec.hold(), Some(HoldCause::Clearance(0, 1)));
            assert_eq!(out.setpoints[1].velocity, 0.0, "R1 must not move toward R0");
            if out.setpoints[0].velocity > 0.0 {
                assert_eq!(exec.recovering(), Some(0));
                assert_eq!(out.setpoints[0].mode, Mode::Slow as u32);
                recovered = true;
            }
        }
        // The robots do what they are told (at rest between cycles).
        for (si, sp) in s.iter_mut().zip(&out.setpoints) {
            *si += sp.velocity * 0.01;
        }
    }
    assert!(recovered, "no robot was moved to recover");
    assert_eq!(exec.hold(), None, "the hold never ended");
    let rec = exec
        .stats()
        .holds
        .iter()
        .find(|h| h.recovered_by.is_some())
        .unwrap();
    assert_eq!(rec.recovered_by, Some(0));
}

#[test]
fn a_robot_whose_reports_came_from_another_driver_holds_the_fleet_for_the_rest_of_the_run() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = executor(&sch);
    let (hold, _) = run(&mut exec, 5, |k, t| {
        let mut b = at(&sch, 1, k + 1, t, 0.0, 0.0);
        if k == 2 {
            b.status = DriverStatus::Replaced as u32;
        }
        [Some(at(&sch, 0, k + 1, t, 0.0, 0.0)), Some(b)]
    });
    assert_eq!(hold, Some(HoldCause::Replaced(1)));
    // Good reports afterwards do not end it.
    let (hold, mode) = run(&mut exec, 50, |k, t| {
        [
            Some(at(&sch, 0, k + 10, t, 0.0, 0.0)),
            Some(at(&sch, 1, k + 10, t, 0.0, 0.0)),
        ]
    });
    assert_eq!((hold, mode), (Some(HoldCause::Replaced(1)), Mode::Hold));
}
