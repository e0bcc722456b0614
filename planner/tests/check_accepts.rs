//! The schedule checker (`paracord_shared::check`) accepts what the planner writes: every
//! plan of every shipped scenario passes it, given directly and after a round trip through
//! the bytes (the checker never refuses what the planner legitimately writes).

mod common;

use common::{config_files, decoded, plan_file, tampered, through_wire};
use paracord_shared::check::check;

#[test]
fn every_plan_of_every_shipped_scenario_passes_the_checker() {
    for file in config_files() {
        for (objective, bytes) in ["time-only", "time+safety"].iter().zip(plan_file(&file)) {
            let s = decoded(&bytes);
            let r = check(&s);
            eprintln!(
                "{} {objective}: {} robots, {} knots: {r:?}",
                file.display(),
                s.dim(),
                s.knots.len(),
            );
            r.unwrap_or_else(|e| panic!("{} {objective}: {e}", file.display()));
        }
    }
}

#[test]
fn the_good_plan_passes_both_ways() {
    let s = tampered(|_| {});
    let direct = check(&s).unwrap();
    let wired = through_wire(&s).unwrap();
    assert_eq!(direct, wired);
    assert!(direct.min_clearance >= s.margin);
}
