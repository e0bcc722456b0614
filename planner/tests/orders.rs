//! Passing orders and the lower bound on scenarios they were not tuned to: fresh seeds of
//! the hard generated layouts. Every plan of every method passes the independent check,
//! and none beats the lower bound (a plan below it would prove the bound wrong); plans by
//! passing orders are the same for the same seed.

use std::path::Path;

use paracord_planner::budget::Budget;
use paracord_planner::compare::{compare, BenchMethod};
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::orders::{self, Objective, Settings, Shape};
use paracord_planner::pace::pace;
use paracord_planner::ramp::alone;
use paracord_planner::scenario::Scenario;
use paracord_planner::space::Space;
use paracord_planner::verify::{verify, verify_profile};

fn generated(layout: Layout, m: usize, seed: u64) -> Scenario {
    let text = scenario(layout, m, seed).unwrap();
    let mut sc = Scenario::parse(&text, Path::new("generated.toml")).unwrap();
    // The roadmap method only as a bystander: few samples keep the test short.
    sc.params.samples = sc.params.samples.min(200);
    sc
}

#[test]
fn no_plan_of_any_method_beats_the_lower_bound() {
    let mut checked = 0;
    for (layout, m) in [
        (Layout::Star, 4),
        (Layout::Star, 6),
        (Layout::CrossingCorridors, 4),
        (Layout::DenseWarehouse, 6),
    ] {
        for seed in [17, 29] {
            let sc = generated(layout, m, seed);
            let c = compare(&sc, &BenchMethod::ALL);
            assert!(c.bound_makespan.is_finite() && c.bound_total.is_finite());
            for r in &c.results {
                let (Some(makespan), Some(total)) = (r.makespan, r.total) else {
                    assert_eq!(
                        r.method,
                        BenchMethod::Delay,
                        "{} {seed}: {} found no plan",
                        c.scenario,
                        r.method
                    );
                    continue;
                };
                assert!(
                    r.verified,
                    "{} {seed}: {}'s plan fails the check",
                    c.scenario, r.method
                );
                assert!(
                    makespan >= c.bound_makespan - 1e-9 && total >= c.bound_total - 1e-9,
                    "{} seed {seed}: {} ({makespan}, {total}) beats the bound ({}, {})",
                    c.scenario,
                    r.method,
                    c.bound_makespan,
                    c.bound_total
                );
                checked += 1;
            }
            // Passing orders are never later than first come, first served.
            let of = |m: BenchMethod| c.results.iter().find(|r| r.method == m).unwrap();
            let fcfs = of(BenchMethod::Fcfs);
            assert!(of(BenchMethod::Orders).makespan <= fcfs.makespan.map(|x| x + 1e-6));
            assert!(of(BenchMethod::OrdersTotal).total <= fcfs.total.map(|x| x + 1e-6));
        }
    }
    assert!(checked >= 40, "{checked} plans checked");
}

#[test]
fn plans_by_passing_orders_verify_and_repeat() {
    for (layout, m, seed) in [(Layout::CrossingCorridors, 6, 41), (Layout::Star, 5, 43)] {
        let sc = generated(layout, m, seed);
        for objective in [Objective::Makespan, Objective::Total] {
            let plan = || {
                paracord_planner::plan_orders(&sc, objective, &Budget::unlimited(), &mut |_| {})
                    .unwrap()
                    .0
            };
            let (a, b) = (plan(), plan());
            for (x, y) in [
                (&a.time_only, &b.time_only),
                (&a.time_safety, &b.time_safety),
            ] {
                assert_eq!(x.plan, y.plan, "same scenario and seed, same plan");
                verify(&a.space, &x.plan).unwrap();
                verify_profile(&a.space, &x.profile, &sc.accel_limits()).unwrap();
            }
            // The time + safety plan is the cheaper in safety cost, unless it is the one
            // of the two that leaves the executor room to stop (preferred to cost).
            let limits = sc.accel_limits();
            let room = |p| paracord_planner::room::leaves_room(&a.space, p, &limits);
            if room(&a.time_safety.profile) == room(&a.time_only.profile) {
                assert!(
                    a.time_safety.metrics.safety_cost <= a.time_only.metrics.safety_cost + 1e-9
                );
            }
        }
    }
}

/// Each robot timed within its own limits ([`pace`]) on fresh seeds of the hard layouts,
/// on the planner's obstacle and a grown one: the profile passes the independent check
/// (exact footprints keep the margin, every limit kept, speeds continuous, some robot at a
/// limit on every piece), no robot arrives before its least time at top speed or its
/// trapezoid alone, and the drives reach both ways of keeping a wait (a robot at rest on
/// its path, a robot that brakes and speeds up again without stopping).
#[test]
fn robots_paced_each_within_its_own_limits_keep_the_margin_and_the_limits() {
    let (mut rests, mut dips, mut coarser) = (0, 0, 0);
    for (layout, m, seed) in [
        (Layout::Star, 6, 101),
        (Layout::CrossingCorridors, 8, 103),
        (Layout::DenseWarehouse, 8, 107),
        (Layout::Star, 9, 109),
        (Layout::CrossingCorridors, 5, 113),
    ] {
        let sc = generated(layout, m, seed);
        let space = Space::new(&sc).with_tables();
        let limits = sc.accel_limits();
        for share in [1.0, 0.25] {
            let settings = Settings::planner(Objective::Makespan, seed);
            let threshold = share * sc.params.safety.u_max;
            let (_, report, waits) = orders::plan(
                &space,
                threshold,
                Shape::Staircase,
                &settings,
                &Budget::unlimited(),
            )
            .unwrap();
            let waits = waits.expect("every side possible");
            let p = pace(&waits, &limits, usize::MAX)
                .unwrap_or_else(|| panic!("{layout:?}-{m} {seed}: the drives do not settle"));
            verify_profile(&space, &p, &limits)
                .unwrap_or_else(|e| panic!("{layout:?}-{m} {seed} at {share} u_max: {e}"));
            // With fewer knots allowed, bounds held as one: still checked, and no longer.
            if let Some(fewer) = pace(&waits, &limits, p.len() * 2 / 3) {
                assert!(fewer.len() <= p.len() * 2 / 3);
                verify_profile(&space, &fewer, &limits)
                    .unwrap_or_else(|e| panic!("{layout:?}-{m} {seed}, fewer knots: {e}"));
                coarser += 1;
            }
            for i in 0..m {
                let length = space.lengths[i];
                let arrival = (0..p.len())
                    .find(|&k| p.knot(k)[i] >= length - 1e-9)
                    .map(|k| p.times[k])
                    .expect("arrives");
                let trapezoid = alone(
                    length,
                    space.max_speeds[i],
                    limits.accel[i],
                    limits.decel[i],
                );
                assert!(
                    arrival >= report.arrivals[i] - 1e-6 && arrival >= trapezoid - 1e-6,
                    "{layout:?}-{m} {seed}: robot {i} at {arrival} s, before {} or {trapezoid}",
                    report.arrivals[i]
                );
                // A piece at rest between the start and the goal; a start left late.
                rests += (0..p.len() - 1)
                    .filter(|&k| {
                        let s = p.knot(k)[i];
                        p.velocity(k)[i] == 0.0
                            && p.acceleration(k, i) == 0.0
                            && s > 0.0
                            && s < length - 1e-6
                    })
                    .count();
                // Braking, then speeding up again still moving: a bound passed while
                // moving.
                dips += (0..p.len() - 2)
                    .filter(|&k| {
                        p.acceleration(k, i) < 0.0
                            && p.acceleration(k + 1, i) > 0.0
                            && p.velocity(k + 1)[i] > 1e-3
                    })
                    .count();
            }
        }
    }
    assert!(coarser >= 3, "{coarser} profiles with fewer knots");
    assert!(
        rests >= 3 && dips >= 3,
        "{rests} rests on the way, {dips} bounds passed moving"
    );
}

/// The time + safety plan by passing orders, the one the executor runs, leaves it room to
/// stop the fleet from any moment without breaking the margin (`room::stop_clearance`) where
/// a candidate does: on crossing-short the cheapest candidate (the fleet ramped as one)
/// passes A1 and A2 so that stopping would bring them to 0.036 m, and the executor held the
/// run there for 1 s; and on fresh seeds of the hard layouts.
#[test]
fn the_time_and_safety_plan_leaves_the_executor_room_to_stop() {
    use paracord_planner::room::stop_clearance;
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/crossing-short.toml");
    let mut cases = vec![("crossing-short".to_string(), Scenario::load(&file).unwrap())];
    for (layout, m, seed) in [
        (Layout::CrossingCorridors, 6, 251),
        (Layout::DenseWarehouse, 10, 257),
        (Layout::Star, 6, 263),
    ] {
        cases.push((format!("{layout:?}-{m} {seed}"), generated(layout, m, seed)));
    }
    let mut report = String::new();
    for (name, sc) in &cases {
        let (o, _) = paracord_planner::plan_orders(
            sc,
            Objective::Makespan,
            &Budget::unlimited(),
            &mut |_| {},
        )
        .unwrap();
        let limits = sc.accel_limits();
        let room = stop_clearance(&o.space, &o.time_safety.profile, &limits);
        let fastest = stop_clearance(&o.space, &o.time_only.profile, &limits);
        report.push_str(&format!(
            "{name}: time + safety {:.3} s leaves {room:.4} m, time only {:.3} s leaves {fastest:.4} m\n",
            o.time_safety.metrics.makespan, o.time_only.metrics.makespan
        ));
        verify_profile(&o.space, &o.time_safety.profile, &limits).unwrap();
        assert!(room >= o.space.margin, "{report}");
    }
    eprintln!("{report}");
}
