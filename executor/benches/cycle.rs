//! The cost of one control cycle (`Executor::cycle`, the pure decision: monitor and
//! setpoints) against fleet size, in the monitor's cheap and expensive situations.
//!
//! `cargo bench -p paracord-executor --bench cycle [-- CYCLES]` runs CYCLES cycles
//! (default 20000) per case and prints p50, p99 and max in microseconds, and the share of
//! cycles held, with plan time slowed for lag, and moving a robot to recover.
//!
//! Two fleets:
//! - `crossing` (2 to 32 robots; more would overlap at their starts): the executor's test
//!   robots on lines through one centre, driving one after another;
//! - `convoys` (32 to 128 robots, 8 lanes at 0.5 rad): robots nose to tail and side by
//!   side 2.5 cm apart (0.5 cm above the margin), all driving at once, so every robot has
//!   up to four neighbours within the lag check's reach: the densest fleet the monitor
//!   watches.
//!
//! Cases:
//! - `tracking`: every robot on its plan (the common case);
//! - `lagging` (crossing): the driving robot 5 m behind its plan, so the lag check samples
//!   the plan ahead (up to 32 plan states a cycle);
//! - `all-lag` (convoys): every robot 2 to 6 mm behind its plan, as a fleet of real drives
//!   trails its commands, with the plan's clearance within reach of the margin
//!   everywhere: the lag check samples the plan ahead for every robot's pairs;
//! - `recovering`: a clearance hold with every robot at rest, so the recovery walk tries
//!   both robots of the pair on, 2 cm at a time, every cycle.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use hdrhistogram::Histogram;
use paracord_executor::control::{Config, Executor};
use paracord_shared::msg::{DriverStatus, Feedback};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

/// Lanes of the `convoys` fleet.
const LANES: usize = 8;
/// Heading of its lanes, rad (not along an axis: footprints' boxes are not tight).
const CONVOY_HEADING: f64 = 0.5;

fn main() {
    let cycles: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20_000);
    println!("Executor::cycle, {cycles} cycles per case (us)");
    println!(
        "{:<9} {:>6} {:<11} {:>8} {:>8} {:>8} {:>6} {:>6} {:>6}",
        "fleet", "robots", "case", "p50", "p99", "max", "held%", "lag%", "recov%"
    );
    let fleets: [(&str, &[usize], [&str; 3]); 2] = [
        (
            "crossing",
            &[2, 8, 16, 32],
            ["tracking", "lagging", "recovering"],
        ),
        (
            "convoys",
            &[32, 64, 100, 128],
            ["tracking", "all-lag", "recovering"],
        ),
    ];
    for (fleet, sizes, cases) in fleets {
        for &m in sizes {
            let sch = if fleet == "crossing" {
                common::crossing_one_by_one(m, 1.0)
            } else {
                common::convoys(m, LANES, 0.025, 1.0, CONVOY_HEADING)
            };
            for case in cases {
                let (h, seen) = run(&sch, fleet, case, cycles);
                let pct = |n: u64| 100.0 * n as f64 / cycles as f64;
                println!(
                    "{fleet:<9} {m:>6} {case:<11} {:>8.2} {:>8.2} {:>8.2} {:>6.1} {:>6.1} {:>6.1}",
                    h.value_at_quantile(0.5) as f64 / 1e3,
                    h.value_at_quantile(0.99) as f64 / 1e3,
                    h.max() as f64 / 1e3,
                    pct(seen.held),
                    pct(seen.lagged),
                    pct(seen.recovering),
                );
            }
        }
    }
}

/// Where robot `i` is reported in `case`, with the plan at `planned`.
fn reported(fleet: &str, case: &str, i: usize, planned: &[f64]) -> f64 {
    match (fleet, case) {
        // Robot 0 drives first: 5 m behind, it stands at its start.
        ("crossing", "lagging") if i == 0 => (planned[0] - 5.0).max(0.0),
        // Robot 1 at the centre, robot 0 just past it with its rear end there (touching
        // at any angle between their lines), both at rest.
        ("crossing", "recovering") if i == 0 => 5.2,
        ("crossing", "recovering") if i == 1 => 5.0,
        ("crossing", "recovering") => 0.0,
        // 2 to 6 mm behind, robot by robot.
        (_, "all-lag") => (planned[i] - 0.002 - 0.0004 * ((i * 7) % 11) as f64).max(0.0),
        // The second robot of lane 0 1 cm into the gap behind the first (0.015 m left,
        // under the margin): held at plan time 0, every robot at rest.
        ("convoys", "recovering") if i == LANES => planned[i] + 0.01,
        _ => planned[i],
    }
}

/// What the executor did over a case's cycles: that the case is the situation it names.
#[derive(Default)]
struct Seen {
    held: u64,
    lagged: u64,
    recovering: u64,
}

impl Seen {
    fn add(&mut self, exec: &Executor) {
        let st = exec.stats();
        self.held += st.hold_cycles;
        self.lagged += st.lag_cycles;
        self.recovering += st.recovery_cycles;
    }
}

fn run(sch: &Schedule, fleet: &str, case: &str, cycles: u64) -> (Histogram<u64>, Seen) {
    let m = sch.dim();
    // Exact positions, and no allowance for their uncertainty: the convoys pass 5 mm
    // above the margin, less than 3 sigma of even 1 mm estimates (the allowance costs the
    // same to compute whatever k is).
    let config = Config {
        uncertainty_k: 0.0,
        ..Config::default()
    };
    let fresh = || Executor::new(sch.boxed_copy(), config).expect("executor");
    let mut exec = fresh();
    let mut hist = Histogram::<u64>::new_with_bounds(1, 1_000_000_000, 3).expect("histogram");
    let period = exec.config().period_ns();
    let mut planned = [0.0f64; MAX_ROBOTS];
    // Each robot's last reported position: its speed is what it moved since (a report
    // that stands while its position moves on disagrees with its own odometry, and the
    // estimator relocalises it).
    let mut last: [Option<f64>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut seen = Seen::default();
    for k in 0..cycles {
        let now = 1_000_000_000 + k * period;
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        sch.state_at(exec.plan_time(), &mut planned[..m]);
        for (i, slot) in fb.iter_mut().enumerate().take(m) {
            let mut f = Feedback::at_start(i as u32, DriverStatus::Ok);
            f.seq = k + 1;
            f.time_ns = now;
            let s = reported(fleet, case, i, &planned[..m]);
            f.set_path_position(&sch.paths[i], s);
            f.v = last[i].map_or(0.0, |p| (s - p) * 1e9 / period as f64);
            last[i] = Some(s);
            // The positions are exact: stated as 1 mm, as the simulated robots state theirs
            // (unstated, the executor would take the configured 5 cm, and the convoys, 2.5
            // cm apart, would be held throughout).
            f.pose_sigma = 0.001;
            f.heading_sigma = 0.001;
            *slot = Some(f);
        }
        let t0 = Instant::now();
        exec.cycle(now, &fb[..m]);
        hist.record(t0.elapsed().as_nanos().max(1) as u64).ok();
        if exec.finished() {
            seen.add(&exec);
            exec = fresh();
            last = [None; MAX_ROBOTS];
        }
    }
    seen.add(&exec);
    (hist, seen)
}
