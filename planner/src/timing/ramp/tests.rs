//! The ramp's tests: a corner cut into the forbidden region repaired, a straight plan's
//! trapezoid, a leg of millimetres dropped.

use super::*;
use crate::space::fixtures;

/// Samples `p` every `dt` and returns the first time it leaves the usable space.
fn first_unusable(space: &Space, p: &Profile, dt: f64) -> Option<f64> {
    let mut s = vec![0.0; p.dim];
    let n = (p.makespan() / dt).ceil() as usize;
    (0..=n).map(|j| j as f64 * dt).find(|&t| {
        p.state_at(t, &mut s);
        space.usable(&s).is_none()
    })
}

/// A plan whose corner hugs the forbidden region: on the crossing, A drives through at
/// 1 m/s while B waits as near as it can, then B follows on the diagonal just clear of
/// the region. A long ramp (5 s to top speed) cuts that corner by about 0.6 m, into the
/// region, so the repairs must act; the result must stay usable everywhere.
#[test]
fn a_corner_cut_into_the_forbidden_region_is_repaired() {
    let space = fixtures::crossing([1.0, 1.0]);
    // The diagonal s1 = s0 + c closest to the crossing that is usable all along.
    let usable_line = |c: f64| {
        (0..=2000).all(|j| {
            let s0 = j as f64 * 0.005;
            let s1 = s0 + c;
            !(0.0..=10.0).contains(&s1) || space.usable(&[s0, s1]).is_some()
        })
    };
    let mut c = -0.1;
    while !usable_line(c) {
        c -= 0.01;
    }
    let c = c - 0.02;
    // B waits as near the crossing as it can while A passes.
    let usable_wait = |w: f64| (0..=2000).all(|j| space.usable(&[j as f64 * 0.005, w]).is_some());
    let mut w = 4.9;
    while !usable_wait(w) {
        w -= 0.01;
    }
    let w = w - 0.02;
    // The corner: where the wait meets the diagonal.
    let a = w - c;
    let b_at_a_end = w + 10.0 - a;
    let plan = Plan {
        dim: 2,
        times: vec![0.0, a, 10.0, 10.0 + 10.0 - b_at_a_end],
        states: vec![0.0, w, a, w, 10.0, b_at_a_end, 10.0, 10.0],
    };
    // The plan itself is usable (finely sampled).
    assert_eq!(
        first_unusable(&space, &Profile::of_plan(&plan), 0.001),
        None
    );
    let limits = Limits {
        accel: vec![0.2, 0.2],
        decel: vec![0.2, 0.2],
    };
    // Without the repairs the corner's blend is not usable: the check must see that.
    let l = Polyline::new(&plan, &limits);
    let fits = (l.legs[0].min(l.legs[1]) / l.blends[1]).min(1.0);
    assert!(
        !l.blend_usable(&space, 1, fits),
        "the corner's blend should cut into the region"
    );
    let p = ramp(&space, &plan, &limits);
    assert_eq!(
        first_unusable(&space, &p, 0.001),
        None,
        "the repaired profile leaves the usable space"
    );
    // Still within the limits and continuous.
    for k in 0..p.len() - 1 {
        let dt = p.times[k + 1] - p.times[k];
        for i in 0..2 {
            let acc = p.acceleration(k, i);
            assert!(
                acc.abs() <= 0.2 + 1e-9,
                "robot {i} accelerates {acc} after knot {k}"
            );
            let arrive = p.velocity(k)[i] + acc * dt;
            assert!(
                (arrive - p.velocity(k + 1)[i]).abs() < 1e-9,
                "robot {i} jumps at knot {}",
                k + 1
            );
        }
    }
}

/// Two robots that never meet, on one leg or two collinear ones: the fleet ramps up
/// once, cruises and ramps down once, so the profile takes exactly as long as the
/// robot whose trapezoid is longest (the lower bound), and passing the via point of the
/// two-leg plan costs nothing since no velocity changes there.
#[test]
fn a_straight_plan_takes_exactly_its_slowest_robots_trapezoid() {
    let space = fixtures::apart([1.0, 0.5]);
    let limits = Limits {
        accel: vec![1.0, 0.25],
        decel: vec![2.0, 0.125],
    };
    // Robot 1 alone: 2 s up (0.5 m), 4 s down (1 m), 8.5 m at 0.5 m/s (17 s): 23 s.
    let bound = lower_bound(&space, &limits);
    assert!((bound - 23.0).abs() < 1e-12, "{bound}");
    for states in [
        vec![&[0.0, 0.0][..], &[10.0, 10.0][..]],
        vec![&[0.0, 0.0][..], &[4.0, 4.0][..], &[10.0, 10.0][..]],
    ] {
        let plan = Plan::timed(&space, &states);
        assert!((plan.makespan() - 20.0).abs() < 1e-12);
        let p = ramp(&space, &plan, &limits);
        assert!(
            (p.makespan() - bound).abs() < 1e-9,
            "{} legs: {} s, not {bound} s",
            states.len() - 1,
            p.makespan()
        );
    }
}

/// A search's path that turns twice within 2 mm (robot 1 stands for 2 ms): ramped as it
/// is, the fleet would all but stop there; the micro-leg is dropped (the straight leg
/// past it is usable), so the profile is the straight plan's, exactly its slowest
/// robot's trapezoid.
#[test]
fn a_leg_of_millimetres_between_two_corners_is_dropped() {
    let space = fixtures::apart([1.0, 0.5]);
    let limits = Limits {
        accel: vec![1.0, 0.25],
        decel: vec![2.0, 0.125],
    };
    let jerky = Plan::timed(
        &space,
        &[&[0.0, 0.0], &[5.0, 5.0], &[5.002, 5.0], &[10.0, 10.0]],
    );
    // One of the two corners goes; the other is (next to) straight then.
    assert_eq!(simplify(&space, &jerky, &limits).len(), 3);
    let p = ramp(&space, &jerky, &limits);
    assert!((p.makespan() - 23.0).abs() < 1e-2, "{}", p.makespan());
    // As it is, the fleet slows to a crawl at the corners: much longer.
    let l = Polyline::new(&jerky, &limits);
    let mut x = l.corner_caps(&space);
    assert!(l.settle(&mut x));
    assert!(profile(&l, &x).makespan() > 25.0);
    // Where the corners are far apart they stay: a leg of 2 s at 0.5 m/s.
    let slow = Plan::timed(
        &space,
        &[&[0.0, 0.0], &[5.0, 5.0], &[7.0, 5.0], &[10.0, 10.0]],
    );
    let kept = simplify(&space, &slow, &Limits::none(2));
    assert_eq!(kept.len(), 4);
}
