//! The cost of one control cycle (`Executor::cycle`, the pure decision: monitor and
//! setpoints) against fleet size, in the monitor's cheap and expensive situations.
//!
//! `cargo bench -p paracord-executor --bench cycle [-- CYCLES]` runs CYCLES cycles
//! (default 20000) per case and prints p50, p99 and max in microseconds:
//! - `tracking`: every robot on its plan (the common case);
//! - `lagging`: the driving robot 5 m behind its plan, so the lag check samples the plan
//!   ahead (up to 32 plan states a cycle, each a whole-fleet clearance);
//! - `recovering`: a clearance hold with every robot at rest, so the recovery walk tries
//!   both robots of the pair on, 2 cm at a time, every cycle.
//!
//! Robots are those of the executor's tests: m robots on lines through one centre, driving
//! one after another.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use hdrhistogram::Histogram;
use paracord_executor::control::{Config, Executor};
use paracord_shared::msg::{DriverStatus, Feedback};
use paracord_shared::MAX_ROBOTS;

fn main() {
    let cycles: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20_000);
    println!("Executor::cycle, {cycles} cycles per case (us)");
    println!(
        "{:>6} {:<11} {:>8} {:>8} {:>8}",
        "robots", "case", "p50", "p99", "max"
    );
    for m in [2usize, 8, 16, 32] {
        for case in ["tracking", "lagging", "recovering"] {
            let h = run(m, case, cycles);
            println!(
                "{m:>6} {case:<11} {:>8.2} {:>8.2} {:>8.2}",
                h.value_at_quantile(0.5) as f64 / 1e3,
                h.value_at_quantile(0.99) as f64 / 1e3,
                h.max() as f64 / 1e3
            );
        }
    }
}

fn run(m: usize, case: &str, cycles: u64) -> Histogram<u64> {
    let sch = common::crossing_one_by_one(m, 1.0);
    let mut exec = Executor::new(sch.boxed_copy(), Config::default()).expect("executor");
    let mut hist = Histogram::<u64>::new_with_bounds(1, 1_000_000_000, 3).expect("histogram");
    let period = exec.config().period_ns();
    let mut planned = [0.0f64; MAX_ROBOTS];
    for k in 0..cycles {
        let now = 1_000_000_000 + k * period;
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        sch.state_at(exec.plan_time(), &mut planned[..m]);
        for (i, slot) in fb.iter_mut().enumerate().take(m) {
            let s = match case {
                // Robot 0 drives first: 5 m behind, it stands at its start.
                "lagging" if i == 0 => (planned[0] - 5.0).max(0.0),
                // Robot 0 just past the centre in front of robot 1, both at rest.
                "recovering" if i == 0 => 5.36,
                "recovering" if i == 1 => 4.64,
                "recovering" => 0.0,
                _ => planned[i],
            };
            let mut f = Feedback::at_start(i as u32, DriverStatus::Ok);
            f.seq = k + 1;
            f.time_ns = now;
            f.set_path_position(&sch.paths[i], s);
            *slot = Some(f);
        }
        let t0 = Instant::now();
        exec.cycle(now, &fb[..m]);
        hist.record(t0.elapsed().as_nanos().max(1) as u64).ok();
        if exec.finished() {
            exec = Executor::new(sch.boxed_copy(), Config::default()).expect("executor");
        }
    }
    hist
}
