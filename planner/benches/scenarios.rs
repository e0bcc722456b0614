//! Planning time and plan quality on every shipped scenario.
//!
//! `cargo bench -p paracord-planner --bench scenarios [-- RUNS]` plans each scenario in
//! `config/` RUNS times (default 5) and prints the median planning time (roadmap build plus
//! both searches), the roadmap size and both rows of the paper's Table 2. The plans are the
//! same on every run (same seed), so only the times vary.

use std::path::PathBuf;
use std::time::Instant;

use paracord_planner::bench::median;
use paracord_planner::scenario::Scenario;

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(5);
    let config = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&config)
        .expect("config/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    println!(
        "planner on shipped scenarios: median of {runs} runs, {} threads",
        rayon::current_num_threads()
    );
    println!(
        "{:<20} {:>3} {:>6} {:>7} {:>10} {:>10} | {:<12} {:>9} {:>9} {:>8} {:>9}",
        "scenario",
        "m",
        "verts",
        "edges",
        "plan [ms]",
        "min [ms]",
        "plan",
        "makespan",
        "safety",
        "max U",
        "min clr"
    );
    for file in files {
        let sc = match Scenario::load(&file) {
            Ok(sc) => sc,
            Err(e) => {
                println!("{}: {e}", file.display());
                continue;
            }
        };
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..runs {
            let t0 = Instant::now();
            let o = paracord_planner::plan(&sc, &mut |_| {}).expect("shipped scenarios plan");
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            last = Some(o);
        }
        let o = last.expect("at least one run");
        let min = times.iter().copied().fold(f64::INFINITY, f64::min);
        let med = median(times).expect("at least one run");
        for (k, (label, s)) in [("time only", &o.time_only), ("time+safety", &o.time_safety)]
            .into_iter()
            .enumerate()
        {
            let head = if k == 0 {
                format!(
                    "{:<20} {:>3} {:>6} {:>7} {:>10.1} {:>10.1}",
                    sc.name,
                    sc.robots.len(),
                    o.roadmap.len(),
                    o.roadmap.edges.len(),
                    med,
                    min
                )
            } else {
                format!(
                    "{:<20} {:>3} {:>6} {:>7} {:>10} {:>10}",
                    "", "", "", "", "", ""
                )
            };
            let m = &s.metrics;
            println!(
                "{head} | {label:<12} {:>9.3} {:>9.4} {:>8.4} {:>9.4}",
                m.makespan, m.safety_cost, m.max_potential, m.min_clearance
            );
        }
    }
}
