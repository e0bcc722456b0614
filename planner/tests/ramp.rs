//! Acceleration-limited profiles (`ramp`) of real plans: every shipped scenario planned,
//! then re-timed with limits, and checked where the answer is known. Speeds are continuous
//! and accelerations within the limits; the robots start and end at rest where the plan
//! starts and ends; every state of the curve, sampled finer than the independent check
//! does, is usable (collision-free and not forbidden); the profile takes at least as long
//! as each robot alone on its trapezoid, and without limits it is the plan that jumps.

use paracord_planner::ramp::{alone, ramp, Limits, Profile};
use paracord_planner::scenario::Scenario;

mod common;
use common::config_files;

/// A shipped scenario with fewer samples, planned.
fn planned(file: &std::path::Path) -> (Scenario, paracord_planner::Outcome) {
    let mut sc = Scenario::load(file).unwrap();
    sc.params.samples = 300;
    let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    (sc, out)
}

/// Limits that take each robot `ramp_s` seconds to reach its top speed (and `2 * ramp_s`
/// to stop, for robot 1 and every other).
fn limits(sc: &Scenario, ramp_s: f64) -> Limits {
    let accel: Vec<f64> = sc.robots.iter().map(|r| r.max_speed / ramp_s).collect();
    let decel = accel
        .iter()
        .enumerate()
        .map(|(i, a)| if i % 2 == 1 { a / 2.0 } else { *a })
        .collect();
    Limits { accel, decel }
}

fn check(
    name: &str,
    sc: &Scenario,
    space: &paracord_planner::space::Space,
    p: &Profile,
    l: &Limits,
) {
    let m = p.dim;
    let tol = 1e-6;
    for k in 0..p.len() - 1 {
        let dt = p.times[k + 1] - p.times[k];
        assert!(dt > 0.0, "{name}: knot times not increasing at {k}");
        for i in 0..m {
            let a = p.acceleration(k, i);
            let (v0, v1) = (p.velocity(k)[i], p.velocity(k)[i] + a * dt);
            let limit = l.of(i, v0, v1);
            assert!(
                a.abs() <= limit * (1.0 + tol) + tol,
                "{name}: robot {i} accelerates {a} > {limit} after knot {k} (for {dt} s)"
            );
            // The piece arrives at the next knot's state, at the speed that leaves it.
            let s1 = p.knot(k)[i] + v0 * dt + 0.5 * a * dt * dt;
            assert!(
                (s1 - p.knot(k + 1)[i]).abs() <= 1e-9,
                "{name}: robot {i} does not arrive at knot {}: {s1} vs {}",
                k + 1,
                p.knot(k + 1)[i]
            );
            // The speed arriving at the next knot is the one leaving it.
            assert!(
                (v1 - p.velocity(k + 1)[i]).abs() <= tol,
                "{name}: robot {i}'s speed jumps at knot {}: {v1} to {}",
                k + 1,
                p.velocity(k + 1)[i]
            );
            assert!(
                v0.abs() <= sc.robots[i].max_speed * (1.0 + tol),
                "{name}: robot {i} above top speed"
            );
        }
    }
    let last = p.len() - 1;
    assert!(
        p.velocity(0).iter().all(|&v| v == 0.0),
        "{name}: not from rest"
    );
    assert!(
        p.velocity(last).iter().all(|&v| v == 0.0),
        "{name}: not at rest at the end"
    );
    for i in 0..m {
        assert!(
            (p.knot(last)[i] - space.lengths[i]).abs() <= 1e-9,
            "{name}: robot {i} does not end at its goal"
        );
        assert!(
            p.knot(0)[i].abs() <= 1e-12,
            "{name}: robot {i} does not start at its start"
        );
    }
    // Every state of the curve, finer than the independent check's step / 10: the exact
    // footprints with the margin, and U_rep within U_max.
    let vmax = sc.robots.iter().map(|r| r.max_speed).fold(0.0, f64::max);
    let dt = space.step / 20.0 / vmax;
    let n = (p.makespan() / dt).ceil() as usize;
    let mut s = vec![0.0; m];
    let exact = vec![0.0; m];
    for j in 0..=n {
        let t = j as f64 * dt;
        p.state_at(t, &mut s);
        let hit = space.fleet().first_collision(&s, space.margin, &exact);
        assert!(hit.is_none(), "{name}: robots {hit:?} collide at t = {t}");
        let u = space.potential(&s);
        assert!(
            u <= space.safety.u_max,
            "{name}: U_rep {u} > U_max at t = {t}"
        );
    }
}

#[test]
fn ramped_profiles_of_every_shipped_plan_keep_every_limit_and_the_free_space() {
    for file in config_files() {
        let (sc, out) = planned(&file);
        for ramp_s in [0.5, 3.0] {
            let l = limits(&sc, ramp_s);
            for sol in [&out.time_only, &out.time_safety] {
                let name = format!("{} (ramps of {ramp_s} s, mu = {})", sc.name, sol.mu);
                let p = ramp(&out.space, &sol.plan, &l);
                check(&name, &sc, &out.space, &p, &l);
                let lb = (0..sc.robots.len())
                    .map(|i| {
                        alone(
                            out.space.lengths[i],
                            sc.robots[i].max_speed,
                            l.accel[i],
                            l.decel[i],
                        )
                    })
                    .fold(0.0, f64::max);
                eprintln!(
                    "{name}: jumps {:.3} s, ramped {:.3} s, alone on trapezoids {lb:.3} s, {} knots",
                    sol.plan.makespan(),
                    p.makespan(),
                    p.len()
                );
                // Not faster than any robot alone on its trapezoid. (It may beat the plan
                // that jumps, where a dropped millimetre leg shortens the path.)
                for (i, r) in sc.robots.iter().enumerate() {
                    let lb = alone(out.space.lengths[i], r.max_speed, l.accel[i], l.decel[i]);
                    assert!(
                        p.makespan() >= lb - 1e-9,
                        "{name}: faster than robot {i} alone ({lb} s)"
                    );
                }
            }
        }
    }
}

#[test]
fn without_limits_the_profile_is_the_plan() {
    let (sc, out) = planned(&config_files()[0]);
    let p = ramp(
        &out.space,
        &out.time_safety.plan,
        &Limits::none(sc.robots.len()),
    );
    let jump = Profile::of_plan(&out.time_safety.plan);
    assert_eq!(p.times.len(), jump.times.len());
    for k in 0..p.len() {
        assert!((p.times[k] - jump.times[k]).abs() < 1e-9);
        for i in 0..p.dim {
            assert!((p.knot(k)[i] - jump.knot(k)[i]).abs() < 1e-9);
            assert!((p.velocity(k)[i] - jump.velocity(k)[i]).abs() < 1e-9);
        }
    }
}

#[test]
fn a_lone_robot_needs_its_trapezoid_or_triangle() {
    // 10 m at 1 m/s, 0.5 m/s^2 both ways: 2 s up (1 m), 8 s cruise, 2 s down.
    assert!((alone(10.0, 1.0, 0.5, 0.5) - 12.0).abs() < 1e-12);
    // 1 m never reaches 1 m/s: a triangle to sqrt(0.5) m/s and back, 2 x 1.414 s.
    assert!((alone(1.0, 1.0, 0.5, 0.5) - 2.0 * 0.5f64.sqrt() / 0.5).abs() < 1e-12);
    // Without limits, length over speed.
    assert!((alone(3.0, 2.0, f64::INFINITY, f64::INFINITY) - 1.5).abs() < 1e-12);
    // Slower braking: 0.5 s up (0.25 m), 1 s down (0.5 m), 9.25 m at 1 m/s.
    assert!((alone(10.0, 1.0, 2.0, 1.0) - (9.25 + 1.5)).abs() < 1e-12);
}

/// Fresh generated fleets (seeds and sizes the ramps were not tuned on): the same checks.
#[test]
fn ramped_profiles_of_generated_fleets_keep_every_limit_and_the_free_space() {
    use paracord_planner::generate::{scenario, Layout};
    for (layout, robots, seed) in [
        (Layout::Warehouse, 4, 11),
        (Layout::Warehouse, 6, 12345),
        (Layout::Intersection, 4, 7),
        (Layout::Intersection, 8, 99),
    ] {
        let text = scenario(layout, robots, seed).unwrap();
        let name = format!("{}-{robots}-seed{seed}", layout.name());
        let mut sc = Scenario::parse(&text, std::path::Path::new(&name)).unwrap();
        sc.params.samples = 200;
        let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
        // Limits from the seed: 0.3 s to 4 s to top speed.
        let ramp_s = 0.3 + (seed % 10) as f64 * 0.4;
        let l = limits(&sc, ramp_s);
        let p = ramp(&out.space, &out.time_safety.plan, &l);
        check(&name, &sc, &out.space, &p, &l);
        let lb = paracord_planner::ramp::lower_bound(&out.space, &l);
        assert!(p.makespan() >= lb - 1e-9, "{name}: faster than the bound");
        eprintln!(
            "{name} (ramps of {ramp_s:.1} s): jumps {:.3} s, ramped {:.3} s, bound {lb:.3} s",
            out.time_safety.plan.makespan(),
            p.makespan()
        );
    }
}
