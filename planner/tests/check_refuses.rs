//! The schedule checker (`paracord_shared::check`) on tampered variants of a real plan:
//! each is refused with a reason that names the problem, both when the tampered schedule
//! is encoded and decoded again (the decoder refuses some first) and when the checker is
//! given the changed schedule directly.
//!
//! What no check can see: a margin lowered below the clearance the plan keeps (the plan is
//! still collision-free with it; only the range of `limits::MARGIN` bounds it), and a
//! slower timing of the same coordination path (safe, only later).

mod common;

use common::{
    has, last, length_times, rebuilt, refused, refused_by_checker, refused_by_decoder, retime,
    tampered, through_wire, Change,
};
use paracord_shared::check::{check, CheckError, TimeProblem};
use paracord_shared::footprint::Footprint;
use paracord_shared::wire::{Schedule, WireError};

#[test]
fn colliding_knots_are_refused() {
    let s = tampered(|s| {
        // Move A1 at knot 1 onto A2 there, and re-time so that no speed gives it away.
        let fleet_paths = s.paths.clone();
        let fps = s.footprints.clone();
        let fleet = paracord_shared::fleet::Fleet {
            paths: &fleet_paths,
            footprints: &fps,
        };
        let s2 = s.knots[1].s[1];
        let l1 = s.paths[0].length();
        let on_top = (0..=1000)
            .map(|j| l1 * j as f64 / 1000.0)
            .find(|&x| fleet.first_collision(&[x, s2], 0.0, &[]).is_some())
            .expect("A1 meets A2 somewhere on its path");
        s.knots[1].s[0] = on_top;
        retime(s);
    });
    // The walk stops where the margin is first broken, on the way to the overlap.
    let (e, msg) = refused_by_checker("colliding knots", &s);
    assert!(
        matches!(&e, CheckError::Collision { clearance, margin, .. } if *clearance < *margin),
        "{e:?}"
    );
    has(&msg, "robots A1 and A2 come ");
    // Without a margin it stops at the overlap.
    let mut s = s;
    s.margin = 0.0;
    let (e, msg) = refused_by_checker("colliding knots, margin 0", &s);
    assert!(
        matches!(&e, CheckError::Collision { clearance, .. } if *clearance == 0.0),
        "{e:?}"
    );
    has(&msg, "robots A1 and A2 collide at t = ");
}

#[test]
fn a_teleport_is_refused() {
    // One robot jumps 1 m ahead at knot 1.
    let s = tampered(|s| {
        let i = (0..2)
            .find(|&i| s.knots[1].s[i] + 1.0 <= s.paths[i].length())
            .expect("a robot 1 m short of its end at knot 1");
        s.knots[1].s[i] += 1.0;
    });
    let (e, msg) = refused_by_checker("teleport", &s);
    assert!(matches!(&e, CheckError::Speed { knot: 0, .. }), "{e:?}");
    has(&msg, "drives at ");
    has(&msg, "faster than its top speed");
    // Backwards: a negative speed beyond the limit.
    let s = tampered(|s| s.knots[2].s[0] = 0.0);
    let (e, msg) = refused_by_checker("teleport backwards", &s);
    assert!(
        matches!(&e, CheckError::Speed { knot: 1, speed, .. } if *speed < -0.2),
        "{e:?}"
    );
    has(&msg, "drives at -");
    // Times squeezed: the same positions in a hundredth of the time.
    let s = tampered(|s| {
        for k in &mut s.knots {
            k.t /= 100.0;
        }
    });
    let (e, _) = refused_by_checker("squeezed times", &s);
    assert!(matches!(&e, CheckError::Speed { .. }), "{e:?}");
}

#[test]
fn safety_parameters_out_of_range_are_refused() {
    for (what, change, name) in [
        (
            "u_max = 1e308",
            Box::new(|s: &mut Schedule| s.safety.u_max = 1e308) as Change,
            "u_max",
        ),
        ("eta = 1e300", Box::new(|s| s.safety.eta = 1e300), "eta"),
        (
            "d_star = 1e9",
            Box::new(|s| s.safety.d_star = 1e9),
            "d_star",
        ),
        ("margin = 2", Box::new(|s| s.margin = 2.0), "margin"),
        ("step = 1e-308", Box::new(|s| s.step = 1e-308), "step"),
        ("step = 5", Box::new(|s| s.step = 5.0), "step"),
        ("dt = 1e-308", Box::new(|s| s.dt = 1e-308), "dt"),
        ("dt = 1e6", Box::new(|s| s.dt = 1e6), "dt"),
    ] {
        let s = tampered(|s| change(s));
        let (e, msg) = refused_by_checker(what, &s);
        assert!(
            matches!(&e, CheckError::Parameter { what, .. } if *what == name),
            "{what}: {e:?}"
        );
        has(&msg, &format!("{name} = "));
        has(&msg, "is outside");
    }
    has(
        &refused_by_checker("u_max", &tampered(|s| s.safety.u_max = 1e308)).1,
        "u_max = 1e308 is outside (0, 1000000]",
    );
    // Not finite or not positive: the decoder refuses these already; so does the checker.
    for (what, change) in [
        (
            "u_max = inf",
            Box::new(|s: &mut Schedule| s.safety.u_max = f64::INFINITY) as Change,
        ),
        ("eta = NaN", Box::new(|s| s.safety.eta = f64::NAN)),
        ("margin = -0.1", Box::new(|s| s.margin = -0.1)),
        ("step = 0", Box::new(|s| s.step = 0.0)),
    ] {
        let s = tampered(|s| change(s));
        refused_by_decoder(what, &s);
        let (e, _) = refused(what, &s);
        assert!(matches!(e, CheckError::Parameter { .. }), "{what}: {e:?}");
    }
}

#[test]
fn a_margin_above_the_kept_clearance_is_refused_and_a_lower_one_is_not_detectable() {
    let good = tampered(|_| {});
    let kept = check(&good).unwrap().min_clearance;
    assert!(
        kept > good.margin + 0.1,
        "kept {kept}, margin {}",
        good.margin
    );
    // Raised above what the plan keeps: refused where the robots come closer.
    let s = tampered(|s| s.margin = kept + 0.05);
    let (e, msg) = refused_by_checker("margin raised", &s);
    assert!(
        matches!(&e, CheckError::Collision { clearance, margin, .. }
            if *clearance > 0.0 && *clearance < *margin),
        "{e:?}"
    );
    has(&msg, "less than the margin");
    // Lowered (to 0): the plan is still collision-free with it, so nothing in the
    // schedule shows it; the monitor then holds only closer in. Only the range bounds it.
    let s = tampered(|s| s.margin = 0.0);
    assert!(through_wire(&s).is_ok());
}

#[test]
fn knot_times_that_do_not_increase_or_are_not_finite_are_refused() {
    let cases: [(&str, Change, TimeProblem); 5] = [
        (
            "time repeated",
            Box::new(|s| s.knots[2].t = s.knots[1].t),
            TimeProblem::NotIncreasing,
        ),
        (
            "times swapped",
            Box::new(|s| {
                let (a, b) = (s.knots[1].t, s.knots[2].t);
                s.knots[1].t = b;
                s.knots[2].t = a;
            }),
            TimeProblem::NotIncreasing,
        ),
        (
            "time NaN",
            Box::new(|s| s.knots[1].t = f64::NAN),
            TimeProblem::NotFinite,
        ),
        (
            "time inf",
            Box::new(|s| {
                let n = last(s);
                s.knots[n].t = f64::INFINITY
            }),
            TimeProblem::NotFinite,
        ),
        (
            "first time not 0",
            Box::new(|s| s.knots[0].t = -1.0),
            TimeProblem::NotZero,
        ),
    ];
    for (what, change, problem) in cases {
        let s = tampered(|s| change(s));
        refused_by_decoder(what, &s);
        let (e, msg) = refused(what, &s);
        assert!(
            matches!(&e, CheckError::Time { problem: p, .. } if *p == problem),
            "{what}: {e:?}"
        );
        has(&msg, "knot ");
    }
    // A makespan beyond the range: the same plan a million times slower.
    let s = tampered(|s| {
        for k in &mut s.knots {
            k.t *= 1e6;
        }
    });
    let (e, msg) = refused_by_checker("makespan 1e6 times longer", &s);
    assert!(
        matches!(
            e,
            CheckError::Time {
                problem: TimeProblem::TooLate,
                ..
            }
        ),
        "{e:?}"
    );
    has(&msg, "beyond the largest makespan");
}

#[test]
fn positions_off_the_path_or_not_from_start_to_end_are_refused() {
    // Beyond the end, before the start, not finite: the decoder refuses these already.
    for (what, change) in [
        (
            "beyond the end",
            Box::new(|s: &mut Schedule| {
                let n = last(s);
                s.knots[n].s[0] = s.paths[0].length() + 0.5;
            }) as Change,
        ),
        ("negative", Box::new(|s| s.knots[1].s[1] = -0.5)),
        ("NaN", Box::new(|s| s.knots[1].s[0] = f64::NAN)),
        ("inf", Box::new(|s| s.knots[2].s[1] = f64::INFINITY)),
    ] {
        let s = tampered(|s| change(s));
        refused_by_decoder(what, &s);
        let (e, msg) = refused(what, &s);
        assert!(matches!(e, CheckError::OffPath { .. }), "{what}: {e:?}");
        has(&msg, "off its path");
    }
    // Short of the end, or not from the start: only the checker sees these.
    let s = tampered(|s| {
        let n = last(s);
        s.knots[n].s[1] -= 0.5;
    });
    let (e, msg) = refused_by_checker("short of the end", &s);
    assert!(matches!(e, CheckError::End { .. }), "{e:?}");
    has(&msg, "robot A2 ends at s = ");
    let s = tampered(|s| s.knots[0].s[0] = 0.3);
    let (e, msg) = refused_by_checker("not from the start", &s);
    assert!(matches!(e, CheckError::Start { .. }), "{e:?}");
    has(&msg, "robot A1 starts at s = 0.3 m");
}

#[test]
fn robots_with_changed_paths_or_speeds_are_refused() {
    // A1's path starts where A2's does: they overlap at t = 0.
    let s = tampered(|s| {
        let b = s.paths[1].pose(0.0).position;
        s.paths[0] = rebuilt(&s.paths[0], [b.x, b.y], |_, seg| seg);
    });
    let (e, msg) = refused_by_checker("A1's path moved onto A2's start", &s);
    assert!(
        matches!(&e, CheckError::Collision { knot: 0, t, .. } if *t == 0.0),
        "{e:?}"
    );
    has(&msg, "robots A1 and A2 collide at t = 0 s");
    // Longer: the plan ends short of the new end.
    let s = tampered(|s| s.paths[0] = length_times(&s.paths[0], 1.0, 1.0));
    let (e, _) = refused_by_checker("A1's path 1 m longer", &s);
    assert!(matches!(e, CheckError::End { .. }), "{e:?}");
    // Shorter: the plan drives beyond the new end (the decoder sees it).
    let s = tampered(|s| s.paths[0] = length_times(&s.paths[0], 0.5, 0.0));
    refused_by_decoder("A1's path half as long", &s);
    assert!(matches!(refused("half", &s).0, CheckError::OffPath { .. }));
    // Far beyond the range of a path.
    let s = tampered(|s| s.paths[1] = length_times(&s.paths[1], 1.0, 5000.0));
    let (e, msg) = refused_by_checker("A2's path 5 km longer", &s);
    assert!(
        matches!(
            &e,
            CheckError::Robot {
                what: "path length",
                ..
            }
        ),
        "{e:?}"
    );
    has(&msg, "robot A2: path length = ");
    // A footprint beyond the range of a footprint.
    let s = tampered(|s| {
        s.footprints[1] = Footprint::rectangle(100.0, 0.4).unwrap();
    });
    let (e, msg) = refused_by_checker("A2 100 m long", &s);
    assert!(
        matches!(
            &e,
            CheckError::Robot {
                what: "coordinate of footprint vertex",
                ..
            }
        ),
        "{e:?}"
    );
    has(&msg, "robot A2: coordinate of footprint vertex 0 = ");
    // Top speeds: 1000 m/s is beyond the range; a negative one the decoder refuses.
    let s = tampered(|s| s.max_speeds[0] = 1000.0);
    let (e, msg) = refused_by_checker("top speed 1000", &s);
    assert!(
        matches!(
            &e,
            CheckError::Robot {
                what: "top speed",
                ..
            }
        ),
        "{e:?}"
    );
    has(&msg, "robot A1: top speed = 1000 is outside (0, 10]");
    let s = tampered(|s| s.max_speeds[1] = -0.1);
    refused_by_decoder("negative top speed", &s);
    assert!(matches!(
        refused("negative top speed", &s).0,
        CheckError::Robot {
            what: "top speed",
            ..
        }
    ));
    // A top speed lowered below what the plan drives.
    let s = tampered(|s| s.max_speeds[0] = 0.1);
    let (e, _) = refused_by_checker("top speed halved", &s);
    assert!(matches!(e, CheckError::Speed { .. }), "{e:?}");
}

#[test]
fn duplicate_and_unprintable_names_are_refused() {
    let s = tampered(|s| s.names[1] = s.names[0].clone());
    let (e, msg) = refused_by_checker("duplicate names", &s);
    assert!(
        matches!(
            e,
            CheckError::DuplicateName {
                first: 0,
                second: 1,
                ..
            }
        ),
        "{e:?}"
    );
    has(&msg, "robots 0 and 1 are both named \"A1\"");
    for bad in ["A\n2", "A2\t", "\u{7f}", "\u{1b}[2J"] {
        let s = tampered(|s| s.names[1] = bad.try_into().unwrap());
        let (e, msg) = refused_by_checker(bad, &s);
        assert!(matches!(e, CheckError::BadName { robot: 1, .. }), "{e:?}");
        has(&msg, "no control characters");
        assert!(!msg.contains('\n') && !msg.contains('\u{1b}'), "{msg:?}");
    }
    let s = tampered(|s| s.names[1].clear());
    refused_by_decoder("empty name", &s);
    assert!(matches!(
        refused("empty name", &s).0,
        CheckError::BadName { robot: 1, .. }
    ));
}

#[test]
fn extra_knots_and_robots_are_refused() {
    // A knot after the end that drives A1 back to its start.
    let s = tampered(|s| {
        let mut k = s.knots[last(s)];
        k.t += 100.0;
        k.s[0] = 0.0;
        s.knots.push(k).unwrap();
    });
    let (e, msg) = refused_by_checker("a knot driving back", &s);
    assert!(matches!(e, CheckError::End { .. }), "{e:?}");
    has(&msg, "robot A1 ends at s = 0 m");
    // A knot repeated: its time does not increase.
    let s = tampered(|s| {
        let k = s.knots[1];
        s.knots.insert(1, k).unwrap();
    });
    refused_by_decoder("a knot repeated", &s);
    assert!(matches!(
        refused("repeated", &s).0,
        CheckError::Time {
            knot: 2,
            problem: TimeProblem::NotIncreasing,
            ..
        }
    ));
    // A colliding detour inserted between two knots, at legal speeds.
    let s = tampered(|s| {
        let mut k = s.knots[1];
        let b = s.paths[1].pose(s.knots[1].s[1]).position;
        // The point of A1's path nearest to A2 there.
        let l = s.paths[0].length();
        let nearest = (0..=1000)
            .map(|j| l * j as f64 / 1000.0)
            .min_by(|x, y| {
                let d = |u: f64| (s.paths[0].pose(u).position - b).norm();
                d(*x).total_cmp(&d(*y))
            })
            .unwrap();
        k.s[0] = nearest;
        s.knots.insert(2, k).unwrap();
        s.knots[2].t = s.knots[1].t + 0.5;
        retime(s);
    });
    let (e, _) = refused_by_checker("a colliding knot inserted", &s);
    assert!(matches!(e, CheckError::Collision { .. }), "{e:?}");
    // Fewer than two knots.
    let s = tampered(|s| s.knots.truncate(1));
    assert!(matches!(
        refused_by_decoder("one knot", &s),
        WireError::KnotCount { found: 1 }
    ));
    assert!(matches!(
        refused("one knot", &s).0,
        CheckError::KnotCount { found: 1 }
    ));
    // An extra name without the rest of a robot.
    let s = tampered(|s| s.names.push("A3".try_into().unwrap()).unwrap());
    let (e, msg) = refused("a name without a robot", &s);
    assert!(
        matches!(e, CheckError::Inconsistent { names: 3, .. }),
        "{e:?}"
    );
    has(&msg, "3 names, 2 top speeds");
}
