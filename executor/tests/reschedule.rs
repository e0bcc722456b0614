//! The rescheduler's prediction: a robot that has stood is taken to stand as long again, a
//! slow one to stay slow, one at rest to speed up at its limit, and the robots that wait
//! for it to wait as long; a decision flips a conflict only where that gains.

mod common;

use paracord_executor::reschedule::{decide, predict, Snapshot, MAX_CONFLICTS};
use paracord_shared::precedence::{first_time_at_or_beyond, Derivation, Precedence};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

/// Two robots crossing one by one (robot 0 from 0 to 10 s, robot 1 from 10 to 20 s, at
/// 1 m/s through the same centre), their passing orders, and when each plan arrives.
fn fleet() -> (Box<Schedule>, Precedence, Vec<f64>) {
    let sch = common::crossing_one_by_one(2, 1.0);
    let p = Precedence::derive(&sch, Derivation::default()).unwrap();
    let done: Vec<f64> = (0..2)
        .map(|i| first_time_at_or_beyond(&sch, i, sch.paths[i].length()))
        .collect();
    (sch, p, done)
}

/// Robot 0 at 2 m of its path at plan time 2 s, moving at 1 m/s; robot 1 at its start, its
/// plan time 2 s (its plan keeps it there until 10 s).
fn snapshot() -> Snapshot {
    let mut at = Snapshot {
        seq: 1,
        s: [0.0; MAX_ROBOTS],
        stop: [0.0; MAX_ROBOTS],
        tau: [0.0; MAX_ROBOTS],
        v: [0.0; MAX_ROBOTS],
        accel: [2.0; MAX_ROBOTS],
        waits_at: [u32::MAX; MAX_ROBOTS],
        pace: [1.0; MAX_ROBOTS],
        stood: [0.0; MAX_ROBOTS],
        swapped: [0; MAX_CONFLICTS / 64],
    };
    at.s[0] = 2.0;
    at.stop[0] = 2.5;
    at.tau[..2].fill(2.0);
    at.v[0] = 1.0;
    at
}

fn arrivals(at: &Snapshot) -> [f64; 2] {
    let (sch, p, done) = fleet();
    let out = predict(&sch, &p, &done, at, 200.0).expect("a prediction");
    [out.arrivals[0], out.arrivals[1]]
}

#[test]
fn a_robot_that_has_stood_is_taken_to_stand_as_long_again_and_its_follower_waits() {
    let moving = arrivals(&snapshot());
    // 8 m left at 1 m/s.
    assert!((moving[0] - 8.0).abs() < 0.3, "{moving:?}");
    let mut stalled = snapshot();
    stalled.v[0] = 0.0;
    stalled.pace[0] = 0.0;
    stalled.stood[0] = 10.0;
    let late = arrivals(&stalled);
    // Stands 10 s more, then speeds up from rest (0.25 s lost at 2 m/s^2) and drives on.
    let lost = late[0] - moving[0];
    assert!(
        (10.0..10.6).contains(&lost),
        "robot 0 {lost} s later: {late:?}"
    );
    // Robot 1, whose plan starts it 8 s from now, reaches the centre (its bound 4.57 m)
    // about 12.8 s from now, before robot 0 has crossed it (about 13.7 s): it waits, and
    // arrives later, by less than robot 0.
    let follower = late[1] - moving[1];
    assert!(
        follower > 0.5 && follower <= lost,
        "robot 1 {follower} s later (robot 0 {lost})"
    );
    // A stand of 1 s is over before robot 1 starts: robot 1 keeps its timing.
    let mut short = stalled;
    short.stood[0] = 1.0;
    let on_time = arrivals(&short);
    assert!(
        (on_time[1] - moving[1]).abs() < 0.05,
        "{on_time:?} {moving:?}"
    );
}

#[test]
fn a_slow_robot_is_taken_to_stay_slow() {
    let mut slow = snapshot();
    slow.pace[0] = 0.5;
    slow.v[0] = 0.5;
    let out = arrivals(&slow);
    // 8 m left at half its plan's pace.
    assert!((out[0] - 16.0).abs() < 0.5, "{out:?}");
}

#[test]
fn a_flip_is_decided_only_where_it_gains() {
    let (sch, mut p, done) = fleet();
    // Robot 1 stands at its start; robot 0 has stood for 8 s at 2 m, before the centre:
    // robot 1 going first gains (it need not wait for robot 0 at all), and robot 1 can
    // stop short of the centre, so the conflict may change order.
    let mut at = snapshot();
    at.v[0] = 0.0;
    at.pace[0] = 0.0;
    at.stood[0] = 8.0;
    at.tau[1] = 10.0;
    let d = decide(&sch, &mut p, &done, &at, 200.0);
    assert!(!d.flips.is_empty(), "no flip: {d:?}");
    assert!(d.gain() >= 1.0, "{d:?}");
    // Moving at its plan's pace, robot 0 passing first is what the plan does best: no flip.
    let (sch, mut p, done) = fleet();
    let d = decide(&sch, &mut p, &done, &snapshot(), 200.0);
    assert!(d.flips.is_empty(), "a flip with nobody delayed: {d:?}");
}
