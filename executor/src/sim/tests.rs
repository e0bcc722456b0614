//! The simulated robots: the unicycle follows its path within bounds, respects its limits
//! and stops at its end; faults and errors of the report act as documented.

use paracord_shared::msg::{Mode, Setpoint};
use paracord_shared::path::{point, Path};

use super::{Model, SimParams, SimRobot};

const PERIOD: u64 = 10_000_000;
const DT: f64 = 0.01;

fn setpoint(seq: u64, velocity: f64, mode: Mode) -> Setpoint {
    Setpoint {
        seq,
        plan_time: 0.0,
        send_time_ns: 0,
        velocity,
        reference_s: 0.0,
        mode: mode as u32,
        robot: 0,
        run_id: 1,
        schedule_id: 1,
    }
}

/// One step of 10 ms at `now`: a setpoint (when given), then the robot steps.
struct Drive {
    robot: SimRobot,
    now: u64,
    seq: u64,
}

impl Drive {
    fn new(path: Path, max_speed: f64, params: SimParams) -> Drive {
        let mut robot = SimRobot::new(0, path, max_speed, params);
        robot.step(0);
        Drive {
            robot,
            now: 0,
            seq: 0,
        }
    }

    fn step(&mut self, command: Option<(f64, Mode)>) {
        self.now += PERIOD;
        if let Some((v, mode)) = command {
            self.seq += 1;
            self.robot.apply(self.now, &setpoint(self.seq, v, mode));
        }
        self.robot.step(self.now);
    }

    /// Runs at `speed` for `seconds`, calling `each` after every step.
    fn run(&mut self, speed: f64, seconds: f64, mut each: impl FnMut(&SimRobot)) {
        for _ in 0..(seconds / DT).round() as u64 {
            self.step(Some((speed, Mode::Run)));
            each(&self.robot);
        }
    }
}

fn straight() -> Path {
    Path::from_waypoints(&[point(0.0, 0.0), point(6.0, 0.0)], 0.0).unwrap()
}

/// An L with a rounded corner of `radius`.
fn l_shape(radius: f64) -> Path {
    Path::from_waypoints(&[point(0.0, 0.0), point(5.0, 0.0), point(5.0, 5.0)], radius).unwrap()
}

fn uni() -> SimParams {
    SimParams::unicycle()
}

#[test]
fn on_a_straight_line_it_drives_at_the_commanded_speed_and_stops_at_the_end() {
    let mut d = Drive::new(straight(), 1.0, uni());
    let mut worst = 0.0f64;
    d.run(0.8, 3.0, |r| {
        worst = worst.max(r.true_projection().lateral.abs())
    });
    assert!(worst < 1e-9, "lateral error {worst} on a straight line");
    assert!((d.robot.v() - 0.8).abs() < 1e-3, "speed {}", d.robot.v());
    // Top speed 1 m/s over 0.5 s, 50 ms lag: within 0.5 m of 0.8 m/s * 3 s.
    assert!((d.robot.s() - 2.4).abs() < 0.5, "s {}", d.robot.s());
    // Commanded on past the end: it stops there and stays.
    d.run(0.8, 8.0, |_| {});
    let end = d.robot.path.pose(6.0).position;
    assert_eq!(d.robot.v(), 0.0);
    assert!((d.robot.s() - 6.0).abs() < 0.01, "s {}", d.robot.s());
    assert!((d.robot.true_pose().position - end).norm() < 0.01);
}

/// The largest |lateral| driving the L of corner radius `radius` at `speed` with `params`,
/// and the final s.
fn l_run(radius: f64, speed: f64, max_speed: f64, params: SimParams) -> (f64, f64) {
    let path = l_shape(radius);
    let seconds = path.length() / speed + 5.0;
    let mut d = Drive::new(path, max_speed, params);
    let mut worst = 0.0f64;
    d.run(speed, seconds, |r| {
        worst = worst.max(r.true_projection().lateral.abs())
    });
    (worst, d.robot.s())
}

#[test]
fn it_follows_an_l_with_a_rounded_corner_closely() {
    // The fleets' cases: 1 m/s into a 1.5 m corner (omega 0.67 rad/s) and 2 m/s into a
    // 2 m one (1 rad/s). Entering and leaving the arc the turn rate ramps at 3 rad/s^2
    // (0.2 to 0.33 s) and the curvature preview starts it early; the heading error of the
    // ramp left over is a few hundredths of a radian over 0.1 to 0.3 m, about 7 mm at
    // 1 m/s and 1 cm at 2 m/s (measured 6.7 and 9.9 mm).
    let (worst, s) = l_run(1.5, 1.0, 1.0, uni());
    assert!(worst < 0.01, "largest lateral error {worst} m");
    assert!((s - l_shape(1.5).length()).abs() < 0.01, "ended at {s}");
    let (worst, s) = l_run(2.0, 2.0, 2.0, uni());
    assert!(worst < 0.015, "largest lateral error {worst} m");
    assert!((s - l_shape(2.0).length()).abs() < 0.01, "ended at {s}");
    // Pioneer 3-DX-like: 0.2 m/s, 0.3 m/s^2, 100 deg/s and 100 deg/s^2, 0.5 m corner.
    let pioneer = SimParams {
        accel: Some(0.3),
        max_turn_rate: 100f64.to_radians(),
        turn_accel: 100f64.to_radians(),
        ..uni()
    };
    // Measured 0.8 mm.
    let (worst, s) = l_run(0.5, 0.2, 0.2, pioneer);
    assert!(worst < 0.002, "largest lateral error {worst} m");
    assert!((s - l_shape(0.5).length()).abs() < 0.01, "ended at {s}");
}

#[test]
fn every_limit_holds() {
    // A 0.3 m corner at 1 m/s asks for 3.3 rad/s: the turn rate saturates.
    let params = SimParams {
        accel: Some(0.8),
        ..uni()
    };
    let path = l_shape(0.3);
    let mut d = Drive::new(path, 1.0, params);
    let (mut v0, mut w0) = (0.0, 0.0);
    let (mut top_v, mut top_w, mut top_dv, mut top_dw) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    d.run(1.0, 15.0, |r| {
        let (v, w) = (
            r.v(),
            match &r.body {
                super::Body::Unicycle(u) => u.omega(),
                super::Body::Path { .. } => unreachable!(),
            },
        );
        top_v = top_v.max(v.abs());
        top_w = top_w.max(w.abs());
        // Stopping at the end of the path is immediate: leave it out.
        if v != 0.0 {
            top_dv = top_dv.max((v - v0).abs() / DT);
            top_dw = top_dw.max((w - w0).abs() / DT);
        }
        (v0, w0) = (v, w);
    });
    assert!(top_v <= 1.0 + 1e-12, "speed {top_v}");
    assert!(top_dv <= 0.8 + 1e-9, "acceleration {top_dv}");
    assert!(top_w <= 1.5 + 1e-12, "turn rate {top_w}");
    assert!(top_w > 1.5 - 1e-6, "the turn rate should saturate: {top_w}");
    assert!(top_dw <= 3.0 + 1e-9, "turn acceleration {top_dw}");
}

#[test]
fn an_initial_offset_converges() {
    let params = SimParams {
        initial_lateral: 0.3,
        initial_heading: 0.2,
        ..uni()
    };
    let mut d = Drive::new(straight(), 1.0, params);
    assert!((d.robot.true_projection().lateral - 0.3).abs() < 1e-9);
    let mut lateral = Vec::new();
    d.run(0.5, 8.0, |r| lateral.push(r.true_projection().lateral));
    // Damped (about 0.75 at 0.5 m/s): little overshoot, settled within the 4 m.
    let overshoot = lateral.iter().fold(0.0f64, |m, e| m.max(-e));
    assert!(overshoot < 0.05, "overshoot {overshoot}");
    assert!(
        lateral[lateral.len() - 1].abs() < 0.002,
        "{:?}",
        lateral.last()
    );
}

#[test]
fn drift_is_fought_to_a_bounded_steady_state_error() {
    // Steady state: the heading error cancels the drift, v sin(he) = -drift, and the
    // lateral error that asks for it is e = (V_s + v) tan(he) / K_e:
    // (0.1 + 0.2) * 0.1005 / 2 = 0.0151 m at 0.02 m/s drift and 0.2 m/s.
    let params = SimParams {
        drift: 0.02,
        ..uni()
    };
    let path = Path::from_waypoints(&[point(0.0, 0.0), point(10.0, 0.0)], 0.0).unwrap();
    let mut d = Drive::new(path, 0.2, params);
    let mut lateral = Vec::new();
    d.run(0.2, 40.0, |r| lateral.push(r.true_projection().lateral));
    let tail = &lateral[lateral.len() - 500..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), e| (a.min(*e), b.max(*e)));
    let expected = (0.1 + 0.2) * (0.02f64 / 0.2).asin().tan() / 2.0;
    assert!(hi - lo < 1e-4, "not steady: {lo} to {hi}");
    assert!(
        (hi - expected).abs() < 1e-3,
        "steady error {hi}, expected {expected}"
    );
    assert!(lateral.iter().all(|e| e.abs() < 0.02));
}

#[test]
fn the_watchdog_stops_a_robot_without_setpoints() {
    let mut d = Drive::new(straight(), 1.0, uni());
    d.run(0.8, 1.0, |_| {});
    assert!(!d.robot.watchdog_tripped());
    let mut stopped_after = None;
    for k in 1..=200 {
        d.step(None);
        if stopped_after.is_none() && d.robot.v() < 1e-3 {
            stopped_after = Some(k as f64 * DT);
        }
    }
    assert!(d.robot.watchdog_tripped());
    // 0.5 s of watchdog, 0.35 s to ramp 0.8 m/s down to 0.11 m/s at 2 m/s^2, then the
    // 50 ms lag (5 time constants to 1 mm/s): 1.1 s of simulated time.
    let t = stopped_after.expect("the robot never stopped");
    assert!(t > 0.5 && t < 1.2, "below 1 mm/s after {t} s");
    let fb = d.robot.feedback(d.now);
    assert_eq!(
        fb.status,
        paracord_shared::msg::DriverStatus::Watchdog as u32
    );
}

fn noisy_trace(seed: u64) -> Vec<u64> {
    let params = SimParams {
        noise: 0.01,
        heading_noise: 0.01,
        drift: 0.01,
        seed,
        ..uni()
    };
    let mut d = Drive::new(l_shape(1.5), 1.0, params);
    let mut out = Vec::new();
    for _ in 0..500 {
        d.step(Some((0.7, Mode::Run)));
        let fb = d.robot.feedback(d.now);
        out.extend([fb.x, fb.y, fb.theta, fb.s, d.robot.s()].map(f64::to_bits));
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_output() {
    assert_eq!(noisy_trace(3), noisy_trace(3));
    assert_ne!(noisy_trace(3), noisy_trace(4));
}

#[test]
fn holds_stop_the_unicycle_and_it_does_not_turn_on_the_spot() {
    let params = SimParams {
        initial_lateral: 0.1,
        ..uni()
    };
    let mut d = Drive::new(straight(), 1.0, params);
    for _ in 0..300 {
        d.step(Some((0.0, Mode::Hold)));
    }
    assert_eq!(d.robot.v(), 0.0);
    assert_eq!(d.robot.true_pose().heading, 0.0);
    assert_eq!(d.robot.s(), 0.0);
}

#[test]
fn overspeed_and_slip_scale_the_achieved_speed() {
    for factor in [0.8, 1.3] {
        let params = SimParams {
            speed_factor: factor,
            ..uni()
        };
        let mut d = Drive::new(straight(), 1.0, params);
        d.run(0.5, 2.0, |_| {});
        assert!(
            (d.robot.v() - 0.5 * factor).abs() < 1e-3,
            "{factor}: {}",
            d.robot.v()
        );
    }
}

#[test]
fn a_disobeying_robot_keeps_its_speed_through_a_hold() {
    for model in [Model::Path, Model::Unicycle] {
        let mut d = Drive::new(straight(), 1.0, SimParams::with_model(model));
        d.run(0.5, 1.5, |_| {});
        d.robot.set_ignore_slowdown(true);
        for _ in 0..100 {
            d.step(Some((0.0, Mode::Hold)));
        }
        assert!((d.robot.v() - 0.5).abs() < 1e-3, "{model}: {}", d.robot.v());
        d.robot.set_ignore_slowdown(false);
        for _ in 0..100 {
            d.step(Some((0.0, Mode::Hold)));
        }
        assert!(d.robot.v() < 1e-6, "{model}: {}", d.robot.v());
    }
}

#[test]
fn a_pose_jump_moves_the_report_not_the_robot() {
    for model in [Model::Path, Model::Unicycle] {
        let mut d = Drive::new(straight(), 1.0, SimParams::with_model(model));
        d.run(0.5, 2.0, |_| {});
        let before = d.robot.feedback(d.now);
        let truth = d.robot.true_pose();
        d.robot.set_pose_offset(0.3, 0.1);
        let after = d.robot.feedback(d.now);
        assert_eq!(d.robot.true_pose(), truth);
        assert!((after.x - before.x - 0.3).abs() < 1e-9, "{model}");
        assert!((after.s - before.s - 0.3).abs() < 1e-9, "{model}");
        assert!((after.lateral - 0.1).abs() < 1e-9, "{model}: {after:?}");
    }
}

#[test]
fn an_odometry_bias_grows_with_the_distance_driven() {
    for model in [Model::Path, Model::Unicycle] {
        let params = SimParams {
            odometry_bias: 0.02,
            ..SimParams::with_model(model)
        };
        let mut d = Drive::new(straight(), 1.0, params);
        d.run(0.5, 6.0, |_| {});
        let fb = d.robot.feedback(d.now);
        let s = d.robot.s();
        assert!(s > 2.5, "{model}: {s}");
        assert!(
            (fb.s - s - 0.02 * s).abs() < 1e-9,
            "{model}: {} vs {s}",
            fb.s
        );
    }
}

#[test]
fn the_path_model_is_on_its_path_and_reports_its_s() {
    let mut d = Drive::new(l_shape(1.5), 1.0, SimParams::default());
    d.run(0.8, 6.0, |_| {});
    let fb = d.robot.feedback(d.now);
    assert_eq!(fb.s, d.robot.s());
    assert_eq!(d.robot.true_pose(), d.robot.path.pose(d.robot.s()));
    assert_eq!(fb.lateral, 0.0);
}

#[test]
fn validate_names_the_bad_parameter() {
    assert_eq!(SimParams::unicycle().validate(), Ok(()));
    let bad = SimParams {
        turn_accel: 0.0,
        ..uni()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("turn_accel = 0"));
    let bad = SimParams {
        speed_factor: 2.5,
        ..uni()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("speed_factor"));
    let bad = SimParams {
        accel: Some(f64::NAN),
        ..uni()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("accel = NaN"));
}

#[test]
fn a_new_run_numbers_its_setpoints_afresh_and_the_robot_follows_them() {
    let mut d = Drive::new(straight(), 1.0, uni());
    d.run(0.5, 1.0, |_| {});
    assert!(d.robot.v() > 0.45, "v = {}", d.robot.v());
    // A stale setpoint of the same run is ignored...
    let stale = setpoint(d.seq - 1, 0.0, Mode::Hold);
    d.robot.apply(d.now, &stale);
    for _ in 0..10 {
        d.step(None);
    }
    assert!(
        d.robot.v() > 0.45,
        "a stale setpoint was applied: v = {}",
        d.robot.v()
    );
    // ...but the next executor's run starts again at 1, and is followed.
    let mut hold = setpoint(1, 0.0, Mode::Hold);
    hold.run_id = 2;
    d.robot.apply(d.now, &hold);
    // (35 steps: within the watchdog of the last setpoint of the first run.)
    for _ in 0..35 {
        d.step(None);
    }
    assert!(
        d.robot.v().abs() < 0.05,
        "the new run's hold was ignored: v = {}",
        d.robot.v()
    );
}

/// A robot given its schedule's limits (0.25 m/s² up, 0.5 m/s² braking) speeds up and
/// brakes no faster than they allow, in both models: from rest to 1 m/s takes 4 s, from
/// 1 m/s to rest 2 s; an acceleration set for the simulator stays over the schedule's.
#[test]
fn the_schedules_acceleration_limits_bound_the_simulated_robot() {
    for model in [Model::Path, Model::Unicycle] {
        let params = SimParams {
            lag: 0.001,
            ..SimParams::with_model(model)
        }
        .with_schedule_limits(0.25, 0.5);
        assert_eq!((params.accel, params.decel), (Some(0.25), Some(0.5)));
        let mut d = Drive::new(straight(), 1.0, params);
        let mut prev = 0.0;
        let mut steepest = 0.0f64;
        d.run(1.0, 2.0, |r| {
            steepest = steepest.max((r.v() - prev) / DT);
            prev = r.v();
        });
        assert!(steepest <= 0.25 + 1e-9, "{model}: speeds up at {steepest}");
        // Half-way to top speed after 2 s.
        assert!((d.robot.v() - 0.5).abs() < 0.02, "{model}: {}", d.robot.v());
        d.run(1.0, 2.5, |_| {});
        assert!(d.robot.v() > 0.97, "{model}: {}", d.robot.v());
        let mut braking = 0.0f64;
        let mut stood = None;
        for k in 0..400 {
            let before = d.robot.v();
            d.step(Some((0.0, Mode::Hold)));
            braking = braking.max((before - d.robot.v()) / DT);
            if stood.is_none() && d.robot.v() < 1e-6 {
                stood = Some(k as f64 * DT);
            }
        }
        assert!(braking <= 0.5 + 1e-9, "{model}: brakes at {braking}");
        let stood = stood.expect("stops");
        assert!((stood - 2.0).abs() < 0.1, "{model}: stood after {stood} s");
        assert!((d.robot.stop_time() - 2.0).abs() < 1e-12);
    }
    // A simulator acceleration stays; no schedule limits change nothing.
    let own = SimParams {
        accel: Some(2.0),
        ..SimParams::default()
    };
    assert_eq!(own.with_schedule_limits(0.25, 0.5), own);
    let plain = SimParams::default();
    assert_eq!(
        plain.with_schedule_limits(f64::INFINITY, f64::INFINITY),
        plain
    );
}

/// Braking through zero: the deceleration limit down to rest, then the acceleration limit
/// the other way, within one step.
#[test]
fn a_change_through_zero_brakes_then_speeds_up() {
    use super::unicycle::limited_change;
    // 0.1 m/s forward, asked for -1 m/s, 0.1 s at 2 m/s² braking and 1 m/s² accelerating:
    // 0.05 s to rest, then 0.05 s at 1 m/s²: -0.05 m/s.
    let dv = limited_change(0.1, -1.1, 1.0, 2.0, 0.1);
    assert!((0.1 + dv + 0.05).abs() < 1e-12, "{dv}");
    // Within the braking: only braking.
    assert!((limited_change(1.0, -0.5, 1.0, 2.0, 0.1) + 0.2).abs() < 1e-12);
    assert!((limited_change(1.0, -0.1, 1.0, 2.0, 0.1) + 0.1).abs() < 1e-12);
    // Speeding up at the acceleration limit.
    assert!((limited_change(0.0, 1.0, 1.0, 2.0, 0.1) - 0.1).abs() < 1e-12);
}

/// A path that turns on the spot by 180 degrees (radius 0.5 m, 1.571 m long), then drives
/// 2 m straight back the way the robot faced.
fn about_turn() -> Path {
    paracord_shared::path::PathBuilder::new(point(0.0, 0.0), 0.0)
        .pivot(0.5, std::f64::consts::PI)
        .and_then(|b| b.line(2.0))
        .and_then(|b| b.build())
        .unwrap()
}

#[test]
fn the_unicycle_turns_on_the_spot_where_its_path_pivots() {
    let path = about_turn();
    let pivot = 0.5 * std::f64::consts::PI;
    let mut d = Drive::new(path.clone(), 1.0, uni());
    // Along the turn at 0.4 m/s (0.8 rad/s), slowing to stop at its end (0.5 m/s² along
    // the path, 1 rad/s², within the base's turn acceleration): it stands where it is, its
    // report's speed is the turn's, and the report's position along the path follows its
    // heading.
    let mut reported = Vec::new();
    for _ in 0..600 {
        let s = d.robot.s();
        let v = (2.0 * 0.5 * (pivot - s).max(0.0)).sqrt().min(0.4);
        d.step(Some((v, Mode::Run)));
        let fb = d.robot.feedback(d.now);
        reported.push((fb.s, fb.v));
        let at = d.robot.true_pose().position;
        assert!(at.norm() < 1e-9, "it moved off the spot to {at:?}");
    }
    assert!(
        (d.robot.s() - pivot).abs() < 0.03,
        "s {} of {pivot}",
        d.robot.s()
    );
    assert!(reported.windows(2).all(|w| w[1].0 >= w[0].0 - 1e-9));
    let fastest = reported.iter().map(|r| r.1).fold(0.0, f64::max);
    assert!((fastest - 0.4).abs() < 0.02, "turn speed {fastest}");
    let heading = d.robot.true_pose().heading;
    assert!(
        paracord_shared::geometry::wrap_angle(heading - std::f64::consts::PI).abs() < 0.06,
        "heading {heading}"
    );
    // Then it drives the line and stops at its end, on the path.
    d.run(0.5, 6.0, |_| {});
    let end = d.robot.true_pose().position;
    assert!((end - point(-2.0, 0.0)).norm() < 0.05, "ended at {end:?}");
    assert!(d.robot.true_projection().lateral.abs() < 0.03);
}

#[test]
fn a_pivot_projects_by_heading_at_its_point() {
    let path = about_turn();
    // (At the end of the turn a point ahead of it lies on the line that follows.)
    for k in 0..20 {
        let s = 0.5 * std::f64::consts::PI * k as f64 / 20.0;
        // A centimetre off the turning point, behind it or to the side.
        for off in [point(-0.01, 0.0), point(0.0, 0.01), point(0.007, -0.007)] {
            let pose = paracord_shared::geometry::Pose::new(off, path.pose(s).heading);
            let p = path.project(&pose, None);
            assert!((p.s - s).abs() < 1e-6, "s {s} off {off:?}: {p:?}");
            assert!(p.heading_error.abs() < 1e-6);
        }
    }
}
