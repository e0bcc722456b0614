//! The monitor on the pure control step: every hold cause and every mode reached by name,
//! with reports placed where the answer is known. Two robots cross at the origin: R0 along
//! +x from (-5, 0), R1 along +y from (0, -5), footprints 0.4 x 0.3 m; the plan drives R0
//! first (0 to 10 s) while R1 waits, then R1.

mod common;

use std::collections::BTreeSet;

use paracord_executor::control::{Config, Execution, Executor, HoldCause};
use paracord_shared::geometry::{vec2, Pose};
use paracord_shared::msg::{DriverStatus, Feedback, Mode};
use paracord_shared::wire::Schedule;

const PERIOD: u64 = 10_000_000;

/// A report of robot `robot` at `s` moving at `v`, measured at `t_ns`.
fn at(sch: &Schedule, robot: u32, seq: u64, t_ns: u64, s: f64, v: f64) -> Feedback {
    let mut fb = Feedback::at_start(robot, DriverStatus::Ok);
    fb.seq = seq;
    fb.time_ns = t_ns;
    fb.v = v;
    fb.set_path_position(&sch.paths[robot as usize], s);
    fb
}

/// A report of robot `robot` at the measured pose `pose`.
fn posed(sch: &Schedule, robot: u32, seq: u64, t_ns: u64, pose: Pose) -> Feedback {
    let mut fb = at(sch, robot, seq, t_ns, 0.0, 0.0);
    fb.set_pose(&sch.paths[robot as usize], &pose, None);
    fb
}

/// Runs cycles every period from `t0` with both robots reported by `f(k, t)`; returns the
/// executor's hold and mode after the last.
fn run(
    exec: &mut Executor,
    cycles: u64,
    mut f: impl FnMut(u64, u64) -> [Option<Feedback>; 2],
) -> (Option<HoldCause>, Mode) {
    for k in 0..cycles {
        let t = 1_000_000_000 + k * PERIOD;
        let fb = f(k, t);
        exec.cycle(t, &fb);
    }
    (
        exec.hold(),
        Mode::from_code(exec.output().status.mode).unwrap(),
    )
}

fn executor(sch: &Schedule) -> Executor {
    Executor::new(sch.boxed_copy(), Config::default()).unwrap()
}

/// An executor on one plan clock for the fleet.
fn one_clock(sch: &Schedule) -> Executor {
    let config = Config {
        execution: Execution::Clock,
        ..Config::default()
    };
    Executor::new(sch.boxed_copy(), config).unwrap()
}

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

/// What one situation raised: every hold cause (the fleet's, and each robot's held alone)
/// and every mode, each once, in the order first seen.
#[derive(Debug, Default)]
struct Seen {
    causes: Vec<HoldCause>,
    modes: Vec<Mode>,
}

impl Seen {
    fn note(&mut self, exec: &Executor) {
        // (With passing orders, the default, a robot whose reports stop, turn malformed
        // or report a fault is held alone.)
        let alone = (0..2).filter_map(|i| exec.held_alone(i));
        for c in exec.hold().into_iter().chain(alone) {
            if !self.causes.contains(&c) {
                self.causes.push(c);
            }
        }
        let mode = Mode::from_code(exec.output().status.mode).unwrap();
        if !self.modes.contains(&mode) {
            self.modes.push(mode);
        }
    }
}

/// Cycle `k`'s time, ns.
fn tk(k: u64) -> u64 {
    1_000_000_000 + k * PERIOD
}

/// Robot `robot` standing at its start, reported at cycle `k`.
fn standing(sch: &Schedule, robot: u32, k: u64) -> Feedback {
    at(sch, robot, k + 1, tk(k), 0.0, 0.0)
}

/// A fresh executor on the crossing, run over `cycles` cycles with the reports `f(k)`.
fn situation(sch: &Schedule, cycles: u64, mut f: impl FnMut(u64) -> [Option<Feedback>; 2]) -> Seen {
    let mut exec = executor(sch);
    let mut seen = Seen::default();
    for k in 0..cycles {
        exec.cycle(tk(k), &f(k));
        seen.note(&exec);
    }
    seen
}

/// Both robots reported standing at their starts for `k < 10`, then as `f(k)`.
fn then(sch: &Schedule, cycles: u64, f: impl Fn(u64) -> [Option<Feedback>; 2]) -> Seen {
    situation(sch, cycles, |k| {
        if k < 10 {
            [Some(standing(sch, 0, k)), Some(standing(sch, 1, k))]
        } else {
            f(k)
        }
    })
}

/// R0 reported at `s` from cycle 10 on (a jump from its start), R1 standing.
fn jumping(sch: &Schedule, s: [f64; 2]) -> Seen {
    then(sch, 40, |k| {
        [
            Some(at(sch, 0, k + 1, tk(k), s[k as usize % 2], 0.0)),
            Some(standing(sch, 1, k)),
        ]
    })
}

/// Both robots reported standing at `s` on the crossing with the plan's `u_max`.
fn near(u_max: f64) -> Seen {
    let sch = common::crossing_with(2, 1.0, 0.02, u_max, 3.0);
    situation(&sch, 1, |k| {
        [
            Some(at(&sch, 0, k + 1, tk(k), 4.6, 0.0)),
            Some(at(&sch, 1, k + 1, tk(k), 4.1, 0.0)),
        ]
    })
}

/// Every hold cause and every mode, each raised by its own situation on a fresh executor:
/// a table of situation -> the cause (with the robots it names) and the mode it must
/// raise, checked row by row, and the table covers every cause and mode.
#[test]
fn every_hold_cause_and_every_mode_is_reached_by_name() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let sch = &sch;
    let ok = |k: u64| [Some(standing(sch, 0, k)), Some(standing(sch, 1, k))];
    // U_rep of the `near` state, to place u_max below and above it.
    let u = {
        let probe = common::crossing_with(2, 1.0, 0.02, 1e6, 3.0);
        let mut exec = executor(&probe);
        exec.cycle(
            tk(0),
            &[
                Some(at(&probe, 0, 1, tk(0), 4.6, 0.0)),
                Some(at(&probe, 1, 1, tk(0), 4.1, 0.0)),
            ],
        );
        exec.output().status.u_rep
    };
    assert!(u > 0.0 && u.is_finite(), "U_rep {u}");
    type Row<'a> = (&'a str, Option<HoldCause>, Mode, Box<dyn Fn() -> Seen + 'a>);
    let table: Vec<Row> = vec![
        (
            "both robots report at their starts",
            None,
            Mode::Run,
            Box::new(|| situation(sch, 5, ok)),
        ),
        (
            "R1 has not reported yet",
            Some(HoldCause::NoFeedback(1)),
            Mode::Hold,
            Box::new(|| situation(sch, 1, |k| [Some(standing(sch, 0, k)), None])),
        ),
        // (With passing orders, the default, R1 is held alone on stale or malformed
        // reports and on a driver fault: the fleet runs on.)
        (
            "R1's reports stop for 0.3 s",
            Some(HoldCause::StaleFeedback(1)),
            Mode::Run,
            Box::new(|| then(sch, 40, |k| [Some(standing(sch, 0, k)), None])),
        ),
        (
            "R1 reports an infinite speed",
            Some(HoldCause::Malformed(1)),
            Mode::Run,
            Box::new(|| {
                then(sch, 11, |k| {
                    let mut bad = standing(sch, 1, k);
                    bad.v = f64::INFINITY;
                    [Some(standing(sch, 0, k)), Some(bad)]
                })
            }),
        ),
        (
            "R1's driver reports a fault",
            Some(HoldCause::DriverFault(1)),
            Mode::Run,
            Box::new(|| {
                then(sch, 11, |k| {
                    let mut fault = standing(sch, 1, k);
                    fault.status = DriverStatus::Fault as u32;
                    [Some(standing(sch, 0, k)), Some(fault)]
                })
            }),
        ),
        (
            "R0 starts 0.5 m beside its path",
            Some(HoldCause::OffPath(0)),
            Mode::Hold,
            Box::new(|| {
                situation(sch, 1, |k| {
                    let pose = Pose::new(vec2(-5.0, 0.5), 0.0);
                    [
                        Some(posed(sch, 0, k + 1, tk(k), pose)),
                        Some(standing(sch, 1, k)),
                    ]
                })
            }),
        ),
        (
            "R0's reports jump 0.3 m and stay",
            Some(HoldCause::Relocalised(0)),
            Mode::Hold,
            Box::new(|| jumping(sch, [0.3, 0.3])),
        ),
        (
            "R0's reports agree with nothing (0.8 m, 1.6 m, 0.8 m, ...)",
            Some(HoldCause::Lost(0)),
            Mode::Hold,
            Box::new(|| jumping(sch, [0.8, 1.6])),
        ),
        (
            "R1 drives at 0.5 m/s while told to stand",
            Some(HoldCause::Disobeying(1)),
            Mode::Hold,
            Box::new(|| {
                situation(sch, 60, |k| {
                    let v = if k == 0 { 0.0 } else { 0.5 };
                    [
                        Some(standing(sch, 0, k)),
                        Some(at(sch, 1, k + 1, tk(k), k as f64 * 0.005, v)),
                    ]
                })
            }),
        ),
        (
            "both robots reported in the middle of the crossing",
            Some(HoldCause::Clearance(0, 1)),
            Mode::Hold,
            Box::new(|| {
                situation(sch, 1, |k| {
                    [
                        Some(at(sch, 0, k + 1, tk(k), 5.0, 0.0)),
                        Some(at(sch, 1, k + 1, tk(k), 5.0, 0.0)),
                    ]
                })
            }),
        ),
        (
            "U_rep above u_max",
            Some(HoldCause::Risk(0, 1)),
            Mode::Hold,
            Box::new(move || near(0.9 * u)),
        ),
        (
            "U_rep at 85 % of u_max",
            None,
            Mode::Slow,
            Box::new(move || near(u / 0.85)),
        ),
        (
            "a second driver process reports for R1 (the link marks it)",
            Some(HoldCause::Replaced(1)),
            Mode::Hold,
            Box::new(|| {
                situation(sch, 1, |k| {
                    let mut second = standing(sch, 1, k);
                    second.status = DriverStatus::Replaced as u32;
                    [Some(standing(sch, 0, k)), Some(second)]
                })
            }),
        ),
        (
            "a stop is requested",
            Some(HoldCause::Stopped),
            Mode::Stop,
            Box::new(|| {
                let mut exec = executor(sch);
                exec.stop();
                exec.cycle(tk(0), &ok(0));
                let mut seen = Seen::default();
                seen.note(&exec);
                seen
            }),
        ),
        (
            "the executor waits for its drivers before the run",
            Some(HoldCause::Starting),
            Mode::Hold,
            Box::new(|| {
                let mut exec = executor(sch);
                exec.hold_until_start();
                exec.cycle(tk(0), &ok(0));
                let mut seen = Seen::default();
                seen.note(&exec);
                seen
            }),
        ),
    ];
    for (what, cause, mode, run) in &table {
        let seen = run();
        // The situation's own cause (with the robots it names) and no other.
        assert_eq!(
            seen.causes,
            Vec::from_iter(*cause),
            "{what}: expected {cause:?}, saw {seen:?}"
        );
        assert!(
            seen.modes.contains(mode),
            "{what}: expected mode {mode:?}, saw {seen:?}"
        );
    }
    let causes: BTreeSet<&str> = table
        .iter()
        .filter_map(|(_, c, _, _)| c.map(|c| c.name()))
        .collect();
    let all: BTreeSet<&str> = HoldCause::NAMES.into_iter().collect();
    assert_eq!(causes, all, "the table leaves a cause out");
    let modes: BTreeSet<&str> = table.iter().map(|(_, _, m, _)| m.name()).collect();
    let all_modes: BTreeSet<&str> = [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop]
        .map(|m| m.name())
        .into_iter()
        .collect();
    assert_eq!(modes, all_modes, "the table leaves a mode out");
}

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
