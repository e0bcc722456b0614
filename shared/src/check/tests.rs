//! The collision walk on small hand-made schedules.

use super::*;
use crate::wire::{
    encode, WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, MAX_ENCODED, VERSION,
};
use core::f64::consts::FRAC_PI_2;

extern crate std;
use std::boxed::Box;
use std::string::ToString;
use std::vec;
use std::vec::Vec;

/// A robot with a 0.2 m square footprint on a straight line.
fn robot(name: &str, start: [f64; 2], heading: f64, length: f64) -> WireRobot {
    let h = 0.1;
    WireRobot {
        name: Name::try_from(name).unwrap(),
        max_speed: 1.0,
        max_accel: f64::INFINITY,
        max_decel: f64::INFINITY,
        start,
        heading,
        segments: heapless::Vec::from_slice(&[WireSegment::Line(length)]).unwrap(),
        footprint: heapless::Vec::from_slice(&[[-h, -h], [h, -h], [h, h], [-h, h]]).unwrap(),
    }
}

/// A drives 100 m east through the origin, B 10 m north from the origin.
fn crossing() -> [WireRobot; 2] {
    [
        robot("A", [-50.0, 0.0], 0.0, 100.0),
        robot("B", [0.0, 0.0], FRAC_PI_2, 10.0),
    ]
}

/// A schedule of `robots` with knots `(t, s)` at constant speeds between them (a plan that
/// jumps).
fn schedule(
    robots: &[WireRobot; 2],
    knots: &[(f64, [f64; 2])],
    step: f64,
    margin: f64,
) -> Box<Schedule> {
    let mut knots: Vec<WireKnot> = knots
        .iter()
        .map(|(t, s)| WireKnot {
            t: *t,
            s: heapless::Vec::from_slice(s).unwrap(),
            v: heapless::Vec::new(),
            a: heapless::Vec::new(),
        })
        .collect();
    crate::wire::jump_velocities(&mut knots);
    decoded(robots, &knots, step, margin)
}

/// The schedule of `robots` and `knots`, encoded and decoded again.
fn decoded(robots: &[WireRobot; 2], knots: &[WireKnot], step: f64, margin: f64) -> Box<Schedule> {
    let header = WireHeader {
        magic: MAGIC,
        version: VERSION,
        robots: 2,
        knots: knots.len() as u32,
        dt: 0.1,
        eta: 1.0,
        d_star: 1.0,
        u_max: 10.0,
        margin,
        step,
        revision: 0,
    };
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = encode(&mut buf, &header, robots, knots).unwrap();
    let mut s = Schedule::boxed();
    s.decode_from(&buf[..n]).unwrap();
    s
}

#[test]
fn one_long_leg_through_a_standing_robot_is_found_between_its_knots() {
    // B waits on A's line while A drives through it in a single 100 m leg.
    let knots = [
        (0.0, [0.0, 0.0]),
        (100.0, [100.0, 0.0]),
        (110.0, [100.0, 10.0]),
    ];
    let s = schedule(&crossing(), &knots, 0.05, 0.0);
    match check(&s) {
        Err(CheckError::Collision {
            knot, t, robots, ..
        }) => {
            assert_eq!(knot, 0);
            assert!((49.0..51.0).contains(&t), "t = {t}");
            assert_eq!((robots.0.as_str(), robots.1.as_str()), ("A", "B"));
        }
        other => panic!("expected a collision, got {other:?}"),
    }
    let e = check(&s).unwrap_err().to_string();
    assert!(e.contains("robots A and B collide at t = 4"), "{e}");
    // B leaves first: free, with long strides where the robots are far apart.
    let knots = [
        (0.0, [0.0, 0.0]),
        (10.0, [0.0, 10.0]),
        (110.0, [100.0, 10.0]),
    ];
    let ok = check(&schedule(&crossing(), &knots, 0.05, 0.0)).unwrap();
    assert!(ok.checks < 1000, "{ok:?}");
}

#[test]
fn the_margin_is_kept_along_the_leg() {
    // B waits 1 m north of A's line: A passes it at a clearance of 0.8 m.
    let knots = [
        (0.0, [0.0, 0.0]),
        (1.0, [0.0, 1.0]),
        (101.0, [100.0, 1.0]),
        (110.0, [100.0, 10.0]),
    ];
    let ok = check(&schedule(&crossing(), &knots, 0.05, 0.75)).unwrap();
    // The clearance at the checked states; the strides prove the rest.
    assert!(ok.min_clearance >= 0.8 - 1e-9, "{ok:?}");
    match check(&schedule(&crossing(), &knots, 0.05, 0.85)) {
        Err(CheckError::Collision {
            clearance, margin, ..
        }) => {
            assert!((0.8 - 1e-9..0.85).contains(&clearance), "{clearance}");
            assert_eq!(margin, 0.85);
        }
        other => panic!("expected the margin to fail, got {other:?}"),
    }
    let mut s = schedule(&crossing(), &knots, 0.05, 0.75);
    s.margin = 5.0;
    assert!(matches!(
        check(&s),
        Err(CheckError::Parameter { what: "margin", .. })
    ));
}

#[test]
fn a_walk_that_needs_too_many_checks_is_refused() {
    // A and B drive 1000 m side by side 1e-7 m beyond the margin with the finest step:
    // no stride is proven, so the walk needs 10^7 strides of step / 10 = 0.1 mm, more
    // than the budget allows.
    let robots = [
        robot("A", [0.0, 0.0], 0.0, 1000.0),
        robot("B", [0.0, 0.7 + 1e-7], 0.0, 1000.0),
    ];
    let knots = [(0.0, [0.0, 0.0]), (1000.0, [1000.0, 1000.0])];
    let s = schedule(&robots, &knots, 0.001, 0.5);
    let e = check(&s).unwrap_err();
    assert_eq!(e, CheckError::TooMuchWork { knot: 0 });
    assert!(e.to_string().contains("more than 200000 states"), "{e}");
    // With the margin 0.4 m below the clearance the strides are proven and long.
    let ok = check(&schedule(&robots, &knots, 0.001, 0.1)).unwrap();
    assert!(ok.checks < 10_000, "{ok:?}");
}

/// The smallest clearance along the schedule at points `h` apart for the fastest robot.
fn dense_min(s: &Schedule, h: f64) -> f64 {
    let fleet = s.fleet();
    let mut best = f64::INFINITY;
    for w in s.knots.windows(2) {
        let (a, b) = (&w[0].s, &w[1].s);
        let longest = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
        let n = ((longest / h).ceil() as usize).max(1);
        for j in 0..=n {
            let f = j as f64 / n as f64;
            let x = [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f];
            best = best.min(fleet.closest(&x).clearance);
        }
    }
    best
}

#[test]
fn proven_strides_never_skip_what_dense_sampling_finds() {
    // B crosses A's line while A drives through, at many offsets in time: some pass,
    // some do not. Whatever the checker accepts keeps the margin at points 2 mm apart,
    // but for what the fine strides (step / 10 = 5 mm) may miss between two of them.
    let (step, margin) = (0.05, 0.1);
    let (mut passed, mut refused) = (0, 0);
    for k in 0..60 {
        let wait = 40.0 + 0.25 * k as f64;
        let knots = [
            (0.0, [0.0, 0.0]),
            (wait, [wait, 0.0]),
            (wait + 10.0, [wait + 10.0, 10.0]),
            (110.0, [100.0, 10.0]),
        ];
        let s = schedule(&crossing(), &knots, step, margin);
        let dense = dense_min(&s, 0.002);
        match check(&s) {
            Ok(c) => {
                passed += 1;
                assert!(
                    dense >= margin - step / 10.0,
                    "wait {wait}: {c:?}, dense {dense}"
                );
            }
            Err(CheckError::Collision { clearance, .. }) => {
                refused += 1;
                assert!(dense <= clearance + 1e-12, "wait {wait}: dense {dense}");
            }
            Err(e) => panic!("wait {wait}: {e}"),
        }
    }
    assert!(
        passed > 5 && refused > 5,
        "{passed} passed, {refused} refused"
    );
}

/// A knot of two robots: `(t, s, v, a)`.
type Piece = (f64, [f64; 2], [f64; 2], [f64; 2]);

/// A schedule of `robots` with explicit knots (step 0.05 m, no margin).
fn pieces(robots: &[WireRobot; 2], knots: &[Piece]) -> Box<Schedule> {
    let knots: Vec<WireKnot> = knots
        .iter()
        .map(|(t, s, v, a)| WireKnot {
            t: *t,
            s: heapless::Vec::from_slice(s).unwrap(),
            v: heapless::Vec::from_slice(v).unwrap(),
            a: heapless::Vec::from_slice(a).unwrap(),
        })
        .collect();
    decoded(robots, &knots, 0.05, 0.0)
}

/// A drives 100 m east through the origin at 1 m/s (at the origin at t = 50 s); B drives
/// 10 m north from (0, -2.5), through the origin when it has driven 2.5 m.
fn late_crossing() -> [WireRobot; 2] {
    [
        robot("A", [-50.0, 0.0], 0.0, 100.0),
        robot("B", [0.0, -2.5], FRAC_PI_2, 10.0),
    ]
}

/// On the straight chord between the two knots B passes the origin at t = 25 s, long
/// before A; along the schedule's curve (B from rest at constant acceleration) it is at the
/// origin at t = 50 s, with A. The walk must follow the curve.
#[test]
fn a_piece_of_constant_acceleration_is_walked_along_its_curve() {
    let knots = [
        (0.0, [0.0, 0.0], [1.0, 0.0], [0.0, 0.002]),
        (100.0, [100.0, 10.0], [0.0, 0.0], [0.0, 0.0]),
    ];
    let curve = pieces(&late_crossing(), &knots);
    match check(&curve) {
        Err(CheckError::Collision { knot: 0, t, .. }) => {
            assert!((t - 50.0).abs() < 1.0, "found at t = {t}");
        }
        other => panic!("expected the collision at t = 50 s, got {other:?}"),
    }
    drop(curve);
    let mut chord = pieces(&late_crossing(), &knots);
    chord.jump_velocities();
    check(&chord).expect("the chord is clear");
}

#[test]
fn a_piece_that_does_not_arrive_at_the_next_knot_is_refused() {
    // A at 0.9 m/s for 100 s ends at 90 m, not at the next knot's 100 m.
    let s = pieces(
        &late_crossing(),
        &[
            (0.0, [0.0, 0.0], [0.9, 0.1], [0.0, 0.0]),
            (100.0, [100.0, 10.0], [0.0, 0.0], [0.0, 0.0]),
        ],
    );
    match check(&s) {
        Err(e @ CheckError::Discontinuous { knot: 0, .. }) => {
            assert!(e.to_string().contains("ends at s = 90 m"), "{e}");
        }
        other => panic!("expected a discontinuity, got {other:?}"),
    }
}

#[test]
fn a_limited_robot_must_keep_its_limits_and_never_jump() {
    // B speeds up at 0.002 m/s² and arrives at 0.2 m/s, where the last knot has it at rest.
    let knots = [
        (0.0, [0.0, 0.0], [0.1, 0.0], [0.0, 0.002]),
        (100.0, [10.0, 10.0], [0.0, 0.0], [0.0, 0.0]),
    ];
    let [a, mut b] = [
        robot("A", [-50.0, 5.0], 0.0, 10.0),
        robot("B", [0.0, -2.5], FRAC_PI_2, 10.0),
    ];
    b.max_accel = 0.001;
    b.max_decel = 0.001;
    match check(&pieces(&[a.clone(), b.clone()], &knots)) {
        Err(e @ CheckError::Acceleration { knot: 0, .. }) => {
            assert!(e.to_string().contains("beyond its limit 0.001 m/s²"), "{e}");
        }
        other => panic!("expected the acceleration limit, got {other:?}"),
    }
    b.max_accel = 1.0;
    b.max_decel = 1.0;
    match check(&pieces(&[a.clone(), b.clone()], &knots)) {
        Err(CheckError::SpeedJump {
            knot: 1, from, to, ..
        }) => {
            assert!((from - 0.2).abs() < 1e-12 && to == 0.0, "{from} -> {to}");
        }
        other => panic!("expected a jump at the last knot, got {other:?}"),
    }
    // A (without limits) may jump: from 0.1 m/s to rest at the end.
    b.max_accel = f64::INFINITY;
    b.max_decel = f64::INFINITY;
    check(&pieces(&[a, b], &knots)).expect("robots without limits may jump");
}

/// The schedule's queries follow its pieces: B from rest at 0.002 m/s² has driven
/// 0.001 t² m, so it reaches 2.5 m at t = 50 s at 0.1 m/s; A at 1 m/s reaches 50 m then.
#[test]
fn positions_speeds_and_times_follow_the_quadratic_pieces() {
    let s = pieces(
        &late_crossing(),
        &[
            (0.0, [0.0, 0.0], [1.0, 0.0], [0.0, 0.002]),
            (100.0, [100.0, 10.0], [0.0, 0.0], [0.0, 0.0]),
        ],
    );
    let (mut x, mut v, mut a) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    s.state_at(50.0, &mut x);
    s.velocity_at(50.0, &mut v);
    s.acceleration_at(50.0, &mut a);
    assert!(
        (x[0] - 50.0).abs() < 1e-12 && (x[1] - 2.5).abs() < 1e-12,
        "{x:?}"
    );
    assert!(
        (v[0] - 1.0).abs() < 1e-12 && (v[1] - 0.1).abs() < 1e-12,
        "{v:?}"
    );
    assert_eq!(a, [0.0, 0.002]);
    assert!((s.time_reaching(1, 2.5) - 50.0).abs() < 1e-9);
    assert!((s.time_reaching(0, 50.0) - 50.0).abs() < 1e-9);
    // At and after the end: at the goal, at rest.
    s.state_at(200.0, &mut x);
    s.velocity_at(100.0, &mut v);
    assert_eq!((x, v), ([100.0, 10.0], [0.0, 0.0]));
    assert_eq!(s.time_reaching(1, 11.0), 100.0);
}

#[test]
fn a_turn_on_the_spot_travels_the_wire_and_its_sweep_is_checked() {
    // A long thin robot (1 x 0.2 m) turns a quarter on the spot at the origin (radius 0.5 m,
    // 0.785 m long) and drives 1 m north; B stands 0.3 m east of the origin's y axis,
    // 0.45 m north of it: A's nose sweeps through B while it turns, not before or after.
    let a = WireRobot {
        segments: heapless::Vec::from_slice(&[
            WireSegment::Pivot(0.5, FRAC_PI_2),
            WireSegment::Line(1.0),
        ])
        .unwrap(),
        footprint: heapless::Vec::from_slice(&[[-0.5, -0.1], [0.5, -0.1], [0.5, 0.1], [-0.5, 0.1]])
            .unwrap(),
        ..robot("A", [0.0, 0.0], 0.0, 1.0)
    };
    let b = robot("B", [0.3, 0.45], 0.0, 0.5);
    let pivot = 0.5 * FRAC_PI_2;
    let knots = [
        (0.0, [0.0, 0.0]),
        (10.0, [pivot + 1.0, 0.0]),
        (20.0, [pivot + 1.0, 0.5]),
    ];
    let s = schedule(&[a.clone(), b.clone()], &knots, 0.01, 0.0);
    // The path came through the wire as built: the turn, then the line north.
    assert!(s.paths[0].has_pivots() && s.paths[0].pivots_at(0.1));
    let end = s.paths[0].pose(pivot + 1.0);
    assert!((end.position - crate::geometry::vec2(0.0, 1.0)).norm() < 1e-9);
    match check(&s) {
        Err(CheckError::Collision { t, .. }) => {
            assert!(t < 10.0 * pivot / (pivot + 1.0), "t = {t}")
        }
        other => panic!("expected a collision while A turns, got {other:?}"),
    }
    // B away first (0.5 m east) and A's turn sweeps past it.
    let b = robot("B", [0.3, 0.45], 0.0, 0.5);
    let knots = [
        (0.0, [0.0, 0.0]),
        (5.0, [0.0, 0.5]),
        (15.0, [pivot + 1.0, 0.5]),
    ];
    check(&schedule(&[a, b], &knots, 0.01, 0.0)).unwrap();
}

#[test]
fn a_revision_starts_where_the_robots_are() {
    // B is done waiting; A is 60 m along (past the crossing) when the revision takes over.
    let knots = [
        (0.0, [60.0, 0.0]),
        (40.0, [100.0, 0.0]),
        (50.0, [100.0, 10.0]),
    ];
    let mut s = schedule(&crossing(), &knots, 0.05, 0.0);
    let e = check(&s).unwrap_err();
    assert!(matches!(e, CheckError::Start { .. }), "{e:?}");
    s.revision = 1;
    check(&s).unwrap();
    // Still on the path and still at rest at the end.
    s.knots[0].s[0] = 101.0;
    assert!(check(&s).is_err());
}
