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

fn schedule(
    robots: &[WireRobot; 2],
    knots: &[(f64, [f64; 2])],
    step: f64,
    margin: f64,
) -> Box<Schedule> {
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
    };
    let knots: Vec<WireKnot> = knots
        .iter()
        .map(|(t, s)| WireKnot {
            t: *t,
            s: heapless::Vec::from_slice(s).unwrap(),
        })
        .collect();
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = encode(&mut buf, &header, robots, &knots).unwrap();
    let mut s = Box::new(Schedule::new());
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
    assert!(
        e.to_string().contains("more than 2000000 pair checks"),
        "{e}"
    );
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
