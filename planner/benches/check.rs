//! How long the schedule checker (`paracord_shared::check`, run by `paracord publish` and
//! `paracord-exec` before anything moves) takes.
//!
//! `cargo bench -p paracord-planner --bench check [-- RUNS]` checks the time + safety plan
//! of every shipped scenario and of a generated 32-robot warehouse RUNS times (default 200)
//! and prints the median and the largest time and the states checked; then the worst case
//! the budget allows: 32 robots side by side for 1000 m, 1e-7 m beyond the margin with the
//! finest step, so that no stride is proven and the walk runs into its budget (`MAX_STATES`
//! states), and the same with 2 robots.

use std::path::PathBuf;
use std::time::Instant;

use paracord_planner::bench::median;
use paracord_planner::export::schedule_wire;
use paracord_planner::scenario::Scenario;
use paracord_shared::check::{check, MAX_CHECKS, MAX_STATES};
use paracord_shared::wire::{
    encode, Schedule, WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, MAX_ENCODED, VERSION,
};

fn bench(label: &str, s: &Schedule, runs: usize) {
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let t0 = Instant::now();
        let r = check(s);
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        last = Some(r);
    }
    let max = times.iter().copied().fold(0.0, f64::max);
    let outcome = match last.expect("at least one run") {
        Ok(c) => format!("passes, {} states checked", c.checks),
        Err(e) => format!("refused: {e}"),
    };
    println!(
        "{label:<24} {:>3} robots {:>5} knots  median {:>9.3} ms  max {:>9.3} ms  {outcome}",
        s.dim(),
        s.knots.len(),
        median(times).expect("at least one run"),
        max
    );
}

fn planned(sc: &Scenario) -> Box<Schedule> {
    let out = paracord_planner::plan(sc, &mut |_| {}).expect("the scenario plans");
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let bytes = schedule_wire(
        &names,
        &out.space,
        &sc.accel_limits(),
        &out.time_safety.profile,
        sc.dt,
    )
    .unwrap();
    let mut s = Schedule::boxed();
    s.decode_from(&bytes).expect("a planned schedule decodes");
    s
}

/// `m` robots with 0.2 m squares on parallel lines 1000 m long, 0.7 m + 1e-7 m apart,
/// driving side by side: every neighbouring pair is 1e-7 m beyond the 0.5 m margin.
fn worst_case(m: usize) -> Box<Schedule> {
    let robots: Vec<WireRobot> = (0..m)
        .map(|i| WireRobot {
            name: format!("R{i}").as_str().try_into().unwrap(),
            max_speed: 1.0,
            max_accel: f64::INFINITY,
            max_decel: f64::INFINITY,
            start: [0.0, i as f64 * (0.7 + 1e-7)],
            heading: 0.0,
            segments: heapless::Vec::from_slice(&[WireSegment::Line(1000.0)]).unwrap(),
            footprint: heapless::Vec::from_slice(&[
                [-0.1, -0.1],
                [0.1, -0.1],
                [0.1, 0.1],
                [-0.1, 0.1],
            ])
            .unwrap(),
        })
        .collect();
    let mut knots = [(0.0, 0.0), (1000.0, 1000.0)].map(|(t, s)| WireKnot {
        t,
        s: heapless::Vec::from_slice(&vec![s; m]).unwrap(),
        v: heapless::Vec::new(),
        a: heapless::Vec::new(),
    });
    paracord_shared::wire::jump_velocities(&mut knots);
    let header = WireHeader {
        magic: MAGIC,
        version: VERSION,
        robots: m as u16,
        knots: 2,
        dt: 0.1,
        eta: 1.0,
        d_star: 1.0,
        u_max: 10.0,
        margin: 0.5,
        step: 0.001,
        revision: 0,
    };
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = encode(&mut buf, &header, &robots, &knots).unwrap();
    let mut s = Schedule::boxed();
    s.decode_from(&buf[..n]).unwrap();
    s
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200);
    let config = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&config)
        .expect("config/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    println!("schedule checker: {runs} runs each, time + safety plans");
    for file in files {
        let sc = Scenario::load(&file).expect("shipped scenarios load");
        bench(&sc.name, &planned(&sc), runs);
    }
    let text =
        paracord_planner::generate::scenario(paracord_planner::generate::Layout::Warehouse, 32, 1)
            .expect("a generated warehouse");
    let sc = Scenario::parse(&text, std::path::Path::new("warehouse-32.toml"))
        .expect("the generated scenario loads");
    bench("generated warehouse-32", &planned(&sc), runs.div_ceil(10));
    println!(
        "worst case: the walk runs into MAX_STATES = {MAX_STATES} or MAX_CHECKS = {MAX_CHECKS}"
    );
    bench("32 side by side", &worst_case(32), 1);
    bench("2 side by side", &worst_case(2), 1);
}
