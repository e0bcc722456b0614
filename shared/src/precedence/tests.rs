//! The precedence constraints on two-robot schedules whose answer is known: a crossing, a
//! robot following another, and random crossings whose allowed states must all keep the
//! margin.

use super::*;
use crate::check::Name;
use crate::test_rng::uniform;
use crate::wire::{
    encode, WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, MAX_ENCODED, VERSION,
};

extern crate std;
use std::boxed::Box;
use std::vec;
use std::vec::Vec;

const MARGIN: f64 = 0.1;

/// A robot with a rectangular footprint on a straight line, at 1 m/s.
fn robot(name: &str, start: [f64; 2], heading: f64, length: f64, half: [f64; 2]) -> WireRobot {
    let [x, y] = half;
    WireRobot {
        name: Name::try_from(name).unwrap(),
        max_speed: 1.0,
        max_accel: f64::INFINITY,
        max_decel: f64::INFINITY,
        start,
        heading,
        segments: heapless::Vec::from_slice(&[WireSegment::Line(length)]).unwrap(),
        footprint: heapless::Vec::from_slice(&[[-x, -y], [x, -y], [x, y], [-x, y]]).unwrap(),
    }
}

/// The schedule of two robots moving as the piecewise-linear `motion` functions of time
/// say, with knots at `times`.
fn schedule(
    robots: &[WireRobot; 2],
    times: &[f64],
    motion: impl Fn(usize, f64) -> f64,
) -> Box<Schedule> {
    let mut knots: Vec<WireKnot> = times
        .iter()
        .map(|&t| WireKnot {
            t,
            s: heapless::Vec::from_slice(&[motion(0, t), motion(1, t)]).unwrap(),
            v: heapless::Vec::new(),
            a: heapless::Vec::new(),
        })
        .collect();
    crate::wire::jump_velocities(&mut knots);
    let header = WireHeader {
        magic: MAGIC,
        version: VERSION,
        robots: 2,
        knots: knots.len() as u32,
        dt: 0.1,
        eta: 1.0,
        d_star: 1.0,
        u_max: 10.0,
        margin: MARGIN,
        step: 0.05,
        revision: 0,
    };
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = encode(&mut buf, &header, robots, &knots).unwrap();
    let mut s = Schedule::boxed();
    s.decode_from(&buf[..n]).unwrap();
    s
}

/// Robot 0 drives at 1 m/s; robot 1 drives at 1 m/s up to the furthest point from which
/// it never meets robot 0, waits there until it can go on at 1 m/s without meeting it,
/// and goes on, keeping `slack` above the margin: a plan found by brute force, checked by
/// the shared checker.
fn first_come_plan(robots: &[WireRobot; 2], slack: f64) -> Box<Schedule> {
    let lens = [robots[0].segments_length(), robots[1].segments_length()];
    let probe = schedule(robots, &[0.0, 1.0], |i, t| t.min(lens[i]));
    let fleet = probe.fleet();
    let clear = |a: f64, b: f64| fleet.closest(&[a, b]).clearance >= MARGIN + slack;
    let fine = 0.005;
    let samples = |len: f64| (0..=(len / fine) as usize).map(move |k| (k as f64 * fine).min(len));
    // The furthest wait point: robot 1 standing there never meets robot 0.
    let mut wait = 0.0;
    for w in samples(lens[1]) {
        if samples(lens[0]).all(|a| clear(a, w)) {
            wait = w;
        } else {
            break;
        }
    }
    // The earliest departure after reaching it from which robot 1 keeps clear.
    let mut go = wait;
    loop {
        let ok = samples(lens[1] - wait).all(|d| clear((go + d).min(lens[0]), wait + d));
        if ok {
            break;
        }
        go += 0.01;
    }
    let motion = move |i: usize, t: f64| match i {
        0 => t.min(lens[0]),
        _ if t <= wait => t,
        _ if t <= go => wait,
        _ => (wait + t - go).min(lens[1]),
    };
    let mut times = vec![0.0, wait, go, lens[0], go + lens[1] - wait];
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let s = schedule(robots, &times, motion);
    crate::check::check(&s).unwrap();
    s
}

impl WireRobot {
    fn segments_length(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| match s {
                WireSegment::Line(l) => *l,
                _ => 0.0,
            })
            .sum()
    }
}

fn limit(p: &Precedence, s: &Schedule, g: usize, x: [f64; 2]) -> f64 {
    p.limit(s, g, &x).position
}

/// The conflicts at which robot `g` waits as they are passed now.
fn waits(p: &Precedence, g: usize) -> usize {
    (0..p.conflicts().len())
        .filter(|&k| p.order(k).1 == g)
        .count()
}

#[test]
fn a_robot_that_crosses_second_waits_for_the_first_at_the_obstacle() {
    let robots = [
        robot("A", [-5.0, 0.0], 0.0, 10.0, [0.1, 0.1]),
        robot(
            "B",
            [0.0, -5.0],
            core::f64::consts::FRAC_PI_2,
            10.0,
            [0.1, 0.1],
        ),
    ];
    // Clear of the band and the grid: no cell is near the plan's curve.
    let s = first_come_plan(&robots, 0.25);
    let p = Precedence::derive(&s, Derivation::default()).unwrap();
    p.check(&s).unwrap();
    assert_eq!(waits(&p, 0), 0, "{:?}", p.conflicts());
    assert_eq!(waits(&p, 1), 1, "{:?}", p.conflicts());
    // A not yet started: B may drive up to the obstacle widened by margin, band and grid:
    // 5 - 0.2 - (0.1 + 0.04 + 0.02) - half a grid step.
    let before = limit(&p, &s, 1, [0.0, 0.0]);
    assert!((4.6..4.66).contains(&before), "{before}");
    // Standing there, B keeps the margin wherever A is.
    for k in 0..=1000 {
        let c = s.fleet().closest(&[k as f64 * 0.01, before]).clearance;
        assert!(c >= MARGIN, "A at {}: {c}", k as f64 * 0.01);
    }
    // A past the crossing by its footprint and the band: B is free.
    assert_eq!(limit(&p, &s, 1, [5.4, 0.0]), f64::INFINITY);
    // A half way through: B still waits.
    assert!(limit(&p, &s, 1, [5.0, 0.0]) < 4.7);
    // Swapped, B goes first: B is free, A waits before the crossing until B is past it.
    let mut p = p;
    p.set_swapped(0, true);
    assert_eq!((waits(&p, 0), waits(&p, 1)), (1, 0));
    assert_eq!(limit(&p, &s, 1, [0.0, 0.0]), f64::INFINITY);
    let a = limit(&p, &s, 0, [0.0, 0.0]);
    assert!((4.6..4.66).contains(&a), "{a}");
    assert_eq!(limit(&p, &s, 0, [0.0, 5.4]), f64::INFINITY);
}

#[test]
fn a_following_robot_trails_up_to_the_obstacle_not_the_plan() {
    // B drives the same line one metre behind A, both at 1 m/s.
    let robots = [
        robot("A", [0.0, 0.0], 0.0, 10.0, [0.1, 0.1]),
        robot("B", [-1.0, 0.0], 0.0, 10.0, [0.1, 0.1]),
    ];
    let s = schedule(&robots, &[0.0, 10.0], |_, t| t.min(10.0));
    crate::check::check(&s).unwrap();
    let p = Precedence::derive(&s, Derivation::default()).unwrap();
    p.check(&s).unwrap();
    assert_eq!(waits(&p, 0), 0, "{:?}", p.conflicts());
    // A stopped at 3 m: the plan had B at 3 m then, the obstacle lets it to within
    // 0.2 + 0.16 m of A (B's 3.64 m is x = 2.64), less half a grid step.
    let trail = limit(&p, &s, 1, [3.0, 0.0]);
    assert!((3.6..3.65).contains(&trail), "{trail}");
    let c = s.fleet().closest(&[3.0, trail]).clearance;
    assert!(c >= MARGIN + 0.04, "{c}");
}

#[test]
fn allowed_states_of_random_crossings_keep_the_margin_and_the_plan_is_allowed() {
    let mut r = uniform(0x5eed_0031);
    for case in 0..12 {
        let turn = 0.3 + 2.5 * r();
        let (la, lb) = (6.0 + 4.0 * r(), 6.0 + 4.0 * r());
        let half = [0.1 + 0.2 * r(), 0.05 + 0.15 * r()];
        let robots = [
            robot("A", [-la / 2.0, 0.0], 0.0, la, half),
            robot(
                "B",
                [
                    -(lb / 2.0) * libm::cos(turn),
                    -(lb / 2.0) * libm::sin(turn) + 0.3 * (r() - 0.5),
                ],
                turn,
                lb,
                [half[1] + 0.1, half[0]],
            ),
        ];
        // Closer than the band: cells on the plan's curve count for both robots.
        let s = first_come_plan(&robots, 0.02);
        let p = Precedence::derive(&s, Derivation::default()).unwrap();
        p.check(&s).unwrap();
        // The plan never waits for itself.
        for k in 0..=2000 {
            let t = s.makespan() * k as f64 / 2000.0;
            let x = [s.position_at(0, t), s.position_at(1, t)];
            for g in 0..2 {
                assert!(
                    limit(&p, &s, g, x) >= x[g] - 1e-9,
                    "case {case} t {t}: robot {g} at {x:?}"
                );
            }
        }
        // Every allowed state keeps the margin, near the limits most of all, in the plan's
        // orders and with random conflicts swapped.
        let fleet = s.fleet();
        let mut p = p;
        for k in 0..8000 {
            if k % 1000 == 0 {
                for c in 0..p.conflicts().len() {
                    p.set_swapped(c, k > 0 && r() < 0.5);
                }
            }
            let a = la * r();
            let lim = limit(&p, &s, 1, [a, 0.0]).min(lb);
            let b = if r() < 0.5 {
                lb * r()
            } else {
                (lim - 0.05 * r()).max(0.0)
            };
            if b > lim || a > limit(&p, &s, 0, [0.0, b]) {
                continue;
            }
            let c = fleet.closest(&[a, b]).clearance;
            assert!(c >= MARGIN - 1e-9, "case {case}: ({a}, {b}) allowed at {c}");
        }
    }
}

#[test]
fn a_schedule_that_reverses_is_refused() {
    let robots = [
        robot("A", [0.0, 0.0], 0.0, 4.0, [0.1, 0.1]),
        robot("B", [0.0, 3.0], 0.0, 4.0, [0.1, 0.1]),
    ];
    let s = schedule(&robots, &[0.0, 2.0, 3.0, 5.0], |i, t| match (i, t) {
        (0, t) if t <= 2.0 => t,
        (0, t) if t <= 3.0 => 2.0 - (t - 2.0),
        (0, t) => (1.0 + (t - 3.0) * 1.5).min(4.0),
        (_, t) => (t * 0.8).min(4.0),
    });
    assert_eq!(
        Precedence::derive(&s, Derivation::default()).unwrap_err(),
        PrecedenceError::Reverses { robot: 0, knot: 1 }
    );
}
