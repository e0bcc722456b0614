//! `paracord bench planner`: how good and how fast the planner is on the shipped scenarios.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::scenario::Scenario;
use paracord_shared::limits;

use crate::flags::write_output;
use crate::flags::{count_in, counts_in, fmt_opt, progress_bar, table};
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchPlannerArgs {
    /// Scenarios (default: the five shipped in config/).
    scenarios: Vec<PathBuf>,
    /// Sample counts, comma-separated, each 1 to 1000000.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "250,500,1000,2000,4000,8000"
    )]
    samples: Vec<usize>,
    /// Seeds 1 to N for each sample count; N is 1 to 1000.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Neighbours per vertex, 1 to 1000 (default: each scenario's own planner.neighbours).
    #[arg(long)]
    neighbours: Option<usize>,
    /// Skip the lattice at dt/2.
    #[arg(long)]
    no_half_dt: bool,
    /// Skip the lattice reference (no gaps are reported).
    #[arg(long)]
    no_grid: bool,
    /// Where the JSON goes.
    #[arg(long, default_value = "out/bench-planner.json")]
    json: PathBuf,
}

/// The scenarios shipped in config/ (the benchmark's default).
const SHIPPED: [&str; 5] = [
    "config/paper-experiment.toml",
    "config/paper-two-robots.toml",
    "config/paper-three-robots.toml",
    "config/intersection-four.toml",
    "config/warehouse-eight.toml",
];

pub(crate) fn run(args: BenchPlannerArgs) -> Outcome {
    use paracord_planner::bench;
    let input = |e: anyhow::Error| (Exit::Input, e);
    let files: Vec<PathBuf> = if args.scenarios.is_empty() {
        SHIPPED.iter().map(PathBuf::from).collect()
    } else {
        args.scenarios.clone()
    };
    counts_in("samples", &args.samples, 1, limits::MAX_SAMPLES as usize).map_err(input)?;
    count_in("seeds", args.seeds, 1, 1000).map_err(input)?;
    if let Some(k) = args.neighbours {
        count_in("neighbours", k, 1, limits::MAX_NEIGHBOURS as usize).map_err(input)?;
    }
    let mut scenarios = Vec::new();
    for f in &files {
        let mut sc = Scenario::load(f)
            .with_context(|| {
                format!(
                    "cannot read scenario {} (run from the repository root, or name scenarios)",
                    f.display()
                )
            })
            .map_err(input)?;
        if let Some(k) = args.neighbours {
            sc.params.neighbours = k;
        }
        // Every sample count must fit, as `plan` would check it.
        for &n in &args.samples {
            let mut with_n = sc.clone();
            with_n.params.samples = n;
            with_n
                .need()
                .check()
                .map_err(|e| input(anyhow::anyhow!("{}: at --samples {n}: {e}", f.display())))?;
        }
        scenarios.push(sc);
    }
    let grids_each = if args.no_grid {
        0
    } else if args.no_half_dt {
        1
    } else {
        2
    };
    let total = scenarios.len() as u64 * (args.samples.len() as u64 * args.seeds + grids_each);
    let bar = progress_bar(total);
    println!(
        "planner benchmark: {} threads; medians over seeds 1..={}; gaps against the lattice optimum at dt{}",
        rayon::current_num_threads(),
        args.seeds,
        if paracord_planner::meter::installed() {
            ""
        } else {
            " (heap meter not installed)"
        }
    );
    let mut all = Vec::new();
    for sc in &scenarios {
        let mut grid = Vec::new();
        if !args.no_grid {
            let mut dts = vec![sc.dt];
            if !args.no_half_dt {
                dts.push(sc.dt / 2.0);
            }
            for dt in dts {
                bar.set_message(format!("{}: lattice at dt = {dt} s", sc.name));
                grid.push(bench::grid_reference(sc, dt));
                bar.inc(1);
            }
        }
        let mut rows = Vec::new();
        for &n in &args.samples {
            let mut runs = Vec::new();
            for seed in 1..=args.seeds {
                bar.set_message(format!("{}: n = {n}, seed {seed}", sc.name));
                runs.push(bench::run(sc, n, seed));
                bar.inc(1);
            }
            rows.push(bench::row(n, runs, grid.first()));
        }
        let result = bench::ScenarioBench {
            scenario: sc.name.clone(),
            robots: sc.robots.len(),
            default_samples: sc.params.samples,
            neighbours: sc.params.neighbours,
            mu: sc.params.mu,
            grid,
            rows,
        };
        bar.suspend(|| print_bench(&result));
        all.push(result);
    }
    bar.finish_and_clear();
    let text = serde_json::to_string_pretty(&all).unwrap_or_default();
    write_output(&args.json, &text).map_err(input)?;
    println!("wrote {}", args.json.display());
    Ok(())
}

fn print_bench(b: &paracord_planner::bench::ScenarioBench) {
    println!();
    println!(
        "{} ({} robots, k = {}, mu = {})",
        b.scenario, b.robots, b.neighbours, b.mu
    );
    for g in &b.grid {
        match &g.refused {
            None => println!(
                "  lattice at dt = {} s: {} points, time only {} s, time + safety cost {}, {:.1} s, {:.0} MB",
                g.dt,
                g.points,
                fmt_opt(g.time_only_makespan, 3),
                fmt_opt(g.time_safety_cost, 3),
                g.seconds,
                g.peak_bytes as f64 / 1e6
            ),
            Some(why) => println!("  lattice at dt = {} s: none ({why})", g.dt),
        }
    }
    let mut t = table(
        &[
            "",
            "n",
            "makespan",
            "gap t[%]",
            "gap J[%]",
            "plan [ms]",
            "verts",
            "cands",
            "checked",
            "peak [MB]",
            "verified",
        ],
        0,
    );
    for r in &b.rows {
        let mark = if r.samples == b.default_samples {
            "*"
        } else {
            ""
        };
        t.add_row(vec![
            mark.to_string(),
            r.samples.to_string(),
            fmt_opt(r.time_only_makespan, 3),
            fmt_opt(r.time_only_gap_percent, 2),
            fmt_opt(r.time_safety_gap_percent, 2),
            format!("{:.1}", r.plan_ms),
            format!("{:.0}", r.vertices),
            format!("{:.0}", r.candidates),
            format!("{:.0}", r.checked),
            format!("{:.1}", r.peak_bytes / 1e6),
            format!("{}/{}", r.verified, r.runs.len()),
        ]);
    }
    println!("{t}");
    println!("  (* the scenario's own sample count; gap J: makespan + mu * safety cost)");
}
