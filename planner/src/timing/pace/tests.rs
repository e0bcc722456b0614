//! The pace's tests: a robot's drive alone against its bounds (passed just at them,
//! waited for short of them, stopped short of them until committed, the goal's), and
//! malformed waits.

use super::drive::{time_to, SHORT};
use super::*;

fn robot(length: f64) -> Robot {
    Robot {
        vmax: 1.0,
        accel: 0.5,
        decel: 0.5,
        length,
    }
}

#[test]
fn a_robot_without_waits_drives_its_trapezoid() {
    for length in [0.5, 2.0, 10.0] {
        let d = robot(length).drive(0.0, &[]).expect("a drive");
        let end = d.last().expect("pieces");
        let t = crate::timing::ramp::alone(length, 1.0, 0.5, 0.5);
        assert!(
            (end.end_time() - t).abs() < 1e-6,
            "{length}: {end:?} vs {t}"
        );
        assert!((end.at(end.dur).0 - length).abs() < 1e-12);
    }
}

/// A bound whose robot commits past its node just as it passes it.
fn entry(p: f64, l: f64) -> Bound {
    Bound { p, l, c: l }
}

/// A bound whose robot was committed past its node from the start: only not passed
/// before `l`.
fn step(p: f64, l: f64) -> Bound {
    Bound { p, l, c: 0.0 }
}

#[test]
fn a_committed_bound_that_binds_while_moving_is_passed_just_at_it() {
    // Alone the robot would pass 6 m at 7 s (2 s up to speed, 1 m, then 5 s); held to
    // 7.5 s by a robot committed past its node already, it brakes late, for sqrt(2) s
    // (half a second lost against cruising, at d / 4 tau^2), and passes just then at
    // 1 - sqrt(2) / 2 m/s.
    let r = robot(20.0);
    let d = r.drive(0.0, &[step(6.0, 7.5)]).expect("a drive");
    within_limits(&d, &r);
    let t = first_reach(&d, 6.0);
    assert!((t - 7.5).abs() < 1e-6, "passes 6 m at {t}");
    let v = d
        .iter()
        .find(|q| (q.end_time() - t).abs() < 1e-6)
        .map(|q| q.at(q.dur).1)
        .expect("a piece ends there");
    assert!(
        (v - (1.0 - 0.5f64.sqrt())).abs() < 1e-6,
        "still moving: {v}"
    );
}

#[test]
fn a_committed_bound_held_long_is_waited_for_just_short_of_it() {
    let r = robot(20.0);
    let d = r.drive(0.0, &[step(6.0, 30.0)]).expect("a drive");
    within_limits(&d, &r);
    let rest = first_wait(&d);
    assert!(rest.s0 < 6.0 && rest.s0 > 6.0 - SHORT, "{rest:?}");
    assert!((rest.end_time() - 30.0).abs() < 1e-9);
}

/// The first piece at rest after the start.
fn first_wait(d: &[Piece]) -> Piece {
    *d.iter()
        .find(|q| q.v0 == 0.0 && q.acc == 0.0 && q.t0 > 0.0)
        .expect("a wait")
}

/// Samples of a drive every millisecond: time, position, speed, acceleration.
fn samples(d: &[Piece]) -> Vec<(f64, f64, f64, f64)> {
    let end = d.last().map_or(0.0, Piece::end_time);
    let mut out = Vec::new();
    let mut k = 0;
    for q in d {
        while (k as f64) * 1e-3 < q.end_time().min(end) {
            let t = k as f64 * 1e-3;
            let (s, v) = q.at(t - q.t0);
            out.push((t, s, v, q.acc));
            k += 1;
        }
    }
    out
}

/// Every limit kept: never faster than its top speed, never reversing, accelerations
/// within the limits, continuous.
fn within_limits(d: &[Piece], r: &Robot) {
    for w in d.windows(2) {
        let (s1, v1) = w[0].at(w[0].dur);
        assert!(
            (s1 - w[1].s0).abs() < 1e-9 && (v1 - w[1].v0).abs() < 1e-9,
            "{w:?}"
        );
        assert!((w[0].end_time() - w[1].t0).abs() < 1e-9, "{w:?}");
    }
    for q in d {
        let (_, v1) = q.at(q.dur);
        assert!(q.v0 >= -1e-12 && v1 >= -1e-9, "{q:?}");
        assert!(q.v0 <= r.vmax + 1e-12 && v1 <= r.vmax + 1e-9, "{q:?}");
        assert!(q.acc <= r.accel * (1.0 + 1e-9) && q.acc >= -r.decel * (1.0 + 1e-6));
    }
}

#[test]
fn until_the_other_commits_a_robot_could_always_stop_short_of_the_node() {
    // Alone the robot would pass 6 m at 7 s (2 s up to speed, 1 m, then 5 s). Held to
    // 7.5 s, until then it must be able to stop short of 6 m as the executor reckons
    // (its reaction at the speed it may reach, then braking, and the reserve): it
    // brakes early, passes 6 m after 7.5 s, and never stops.
    let r = robot(20.0);
    let d = r.drive(0.0, &[entry(6.0, 7.5)]).expect("a drive");
    within_limits(&d, &r);
    let all = samples(&d);
    for &(t, s, v, acc) in &all {
        if t < 7.5 {
            assert!(r.reach(s, v, acc) <= 6.0 + 1e-9, "at {t}: {s} m, {v} m/s");
        }
    }
    let t = first_reach(&d, 6.0);
    assert!(t > 7.5 && t < 9.0, "passes 6 m at {t}");
    assert!(
        all.iter().all(|&(t, _, v, _)| t < 0.1 || v > 0.0),
        "it never stops on the way"
    );
    let end = d.last().expect("pieces");
    assert!((end.at(end.dur).0 - 20.0).abs() < 1e-9);
}

#[test]
fn a_robot_held_long_rests_short_of_the_node_and_leaves_at_its_bound() {
    let r = robot(20.0);
    let d = r.drive(0.0, &[entry(6.0, 30.0)]).expect("a drive");
    within_limits(&d, &r);
    let rest = first_wait(&d);
    // Short of 6 m by the reserve and what setting off would take, within 0.2 m.
    assert!(
        r.reach(rest.s0, 0.0, r.accel) <= 6.0 && rest.s0 > 5.8,
        "{rest:?}"
    );
    assert!((rest.end_time() - 30.0).abs() < 1e-9);
    let t = first_reach(&d, 6.0);
    assert!(t > 30.0 && t < 31.0, "{t}");
    // From there on, the robot alone from rest to its goal.
    let end = d.last().expect("pieces").end_time();
    let alone = crate::timing::ramp::alone(20.0 - rest.s0, 1.0, 0.5, 0.5);
    assert!((end - 30.0 - alone).abs() < 1e-3, "{end}");
}

#[test]
fn a_bound_on_the_goal_holds_the_robot_short_of_it_and_it_still_ends_there() {
    // Alone it would be at its goal (6 m) at 8 s; held to 20 s it rests short of it,
    // and ends on it exactly, at rest.
    let r = robot(6.0);
    let d = r.drive(0.0, &[entry(6.0, 20.0)]).expect("a drive");
    within_limits(&d, &r);
    let t = first_reach(&d, 6.0);
    assert!(t > 20.0 && t < 21.5, "reaches its goal at {t}");
    let end = d.last().expect("pieces");
    let (s, v) = end.at(end.dur);
    assert!((s - 6.0).abs() < 1e-12 && v.abs() < 1e-9, "{end:?}");
    // And within a fleet: the wait of robot 1's goal for robot 0's is kept.
    let w = Waits {
        positions: vec![vec![0.0, 10.0], vec![0.0, 2.0]],
        waits: vec![(3, 1)],
        speeds: vec![1.0, 1.0],
        least: vec![0.0, 10.0, 0.0, 2.0],
    };
    let limits = Limits {
        accel: vec![0.5; 2],
        decel: vec![0.5; 2],
    };
    let p = pace(&w, &limits, 100).expect("a profile");
    let alone = crate::timing::ramp::alone(10.0, 1.0, 0.5, 0.5);
    let mut x = [0.0; 2];
    p.state_at(alone - 1e-3, &mut x);
    assert!(
        x[1] < 2.0,
        "robot 1 is on its goal before robot 0 is on its: {x:?}"
    );
    assert!(
        p.makespan() > alone && p.makespan() < alone + 1.5,
        "{}",
        p.makespan()
    );
}

#[test]
fn a_stop_on_a_node_within_rounding_is_read_as_reaching_it() {
    // From 1 m/s braking at 0.5 m/s^2 a robot stops 1 m on: a node there is reached,
    // at rest, after 2 s, however the rounding falls.
    for p in [1.0, 1.0 - 1e-15, 1.0 + 1e-15] {
        let t = time_to(0.0, 1.0, -0.5, p);
        assert!((t - 2.0).abs() < 1e-6, "{p}: {t}");
    }
    assert_eq!(time_to(0.0, 1.0, -0.5, 1.001), f64::INFINITY);
}

#[test]
fn malformed_waits_give_no_profile_and_no_panic() {
    let limits = Limits {
        accel: vec![0.5; 2],
        decel: vec![0.5; 2],
    };
    let good = Waits {
        positions: vec![vec![0.0, 3.0], vec![0.0, 3.0]],
        waits: vec![(3, 1)],
        speeds: vec![1.0, 1.0],
        least: vec![0.0, 3.0, 0.0, 3.0],
    };
    assert!(pace(&good, &limits, 100).is_some());
    let empty = Waits {
        positions: vec![vec![0.0, 3.0], vec![]],
        least: vec![0.0, 3.0],
        waits: vec![],
        ..good.clone()
    };
    assert!(pace(&empty, &limits, 100).is_none());
    for v in [0.0, -1.0, f64::NAN] {
        let slow = Waits {
            speeds: vec![1.0, v],
            ..good.clone()
        };
        assert!(pace(&slow, &limits, 100).is_none(), "{v}");
    }
    let out_of_range = Waits {
        waits: vec![(9, 1)],
        ..good.clone()
    };
    assert!(pace(&out_of_range, &limits, 100).is_none());
}

#[test]
fn a_wait_at_the_start_delays_the_departure() {
    let w = Waits {
        positions: vec![vec![0.0, 3.0, 10.0], vec![0.0, 10.0]],
        waits: vec![(3, 1)],
        speeds: vec![1.0, 1.0],
        least: vec![0.0, 3.0, 10.0, 3.0, 13.0],
    };
    let limits = Limits {
        accel: vec![0.5; 2],
        decel: vec![0.5; 2],
    };
    let p = pace(&w, &limits, 100).expect("a profile");
    // Robot 0 reaches 3 m at 4 s (2 s and 1 m to speed, 2 m at speed), robot 1 leaves
    // then.
    let mut s = [0.0; 2];
    p.state_at(3.999, &mut s);
    assert_eq!(s[1], 0.0);
    p.state_at(4.001, &mut s);
    assert!(s[1] > 0.0);
    let alone = crate::timing::ramp::alone(10.0, 1.0, 0.5, 0.5);
    assert!(
        (p.makespan() - 4.0 - alone).abs() < 1e-6,
        "{}",
        p.makespan()
    );
}
