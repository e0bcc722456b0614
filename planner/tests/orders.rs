//! Passing orders and the lower bound on scenarios they were not tuned to: fresh seeds of
//! the hard generated layouts. Every plan of every method passes the independent check,
//! and none beats the lower bound (a plan below it would prove the bound wrong); plans by
//! passing orders are the same for the same seed.

use std::path::Path;

use paracord_planner::budget::Budget;
use paracord_planner::compare::{compare, METHODS};
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::orders::Objective;
use paracord_planner::scenario::Scenario;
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
            let c = compare(&sc, &METHODS);
            assert!(c.bound_makespan.is_finite() && c.bound_total.is_finite());
            for r in &c.results {
                let (Some(makespan), Some(total)) = (r.makespan, r.total) else {
                    assert_eq!(
                        r.method, "delay",
                        "{} {seed}: {} found no plan",
                        c.scenario, r.method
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
            let of = |name: &str| c.results.iter().find(|r| r.method == name).unwrap();
            assert!(of("orders").makespan <= of("fcfs").makespan.map(|x| x + 1e-6));
            assert!(of("orders-total").total <= of("fcfs").total.map(|x| x + 1e-6));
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
            assert!(a.time_safety.metrics.safety_cost <= a.time_only.metrics.safety_cost + 1e-9);
        }
    }
}
