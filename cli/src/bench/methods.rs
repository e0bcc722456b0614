//! `paracord bench methods`: every coordination method side by side against the lower
//! bound, on scenario files and on generated scenarios over several seeds.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use paracord_executor::exit::Exit;
use paracord_planner::compare::{compare, BenchMethod, Comparison};
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::scenario::Scenario;
use paracord_shared::stats::median;

use crate::flags::{count_in, fmt_opt, print_table, progress_bar, write_output};
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchMethodsArgs {
    /// Scenario files (each run once, with its own settings).
    scenarios: Vec<PathBuf>,
    /// Generated scenarios, LAYOUT:ROBOTS comma-separated (e.g. star:6,dense-warehouse:16),
    /// each with layout seeds 1 to --seeds [default: star:6,star:8 when no file is named].
    #[arg(long, value_delimiter = ',')]
    gen: Vec<String>,
    /// Layout seeds 1 to N of each generated scenario; N is 1 to 100.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Methods, comma-separated, of: delay, fcfs, prm, orders, orders-total, orders-x10.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "delay,fcfs,prm,orders,orders-total,orders-x10"
    )]
    methods: Vec<BenchMethod>,
    /// Print Markdown tables (for BENCHMARKS.md).
    #[arg(long)]
    markdown: bool,
    /// Where the JSON of every run goes.
    #[arg(long, default_value = "out/bench-methods.json")]
    json: PathBuf,
}

/// `LAYOUT:ROBOTS`.
fn parse_gen(spec: &str) -> anyhow::Result<(Layout, usize)> {
    let (layout, m) = spec
        .split_once(':')
        .with_context(|| format!("--gen {spec}: write LAYOUT:ROBOTS, e.g. star:6"))?;
    let layout = Layout::from_str(layout, true).map_err(|_| {
        let names: Vec<String> = Layout::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        anyhow::anyhow!(
            "--gen {spec}: no layout {layout:?}; one of {}",
            names.join(", ")
        )
    })?;
    let m: usize = m
        .parse()
        .with_context(|| format!("--gen {spec}: {m:?} is not a number of robots"))?;
    count_in("robots of --gen", m, 2, paracord_shared::MAX_ROBOTS)?;
    Ok((layout, m))
}

fn pct(value: Option<f64>, reference: f64) -> String {
    fmt_opt(value.map(|v| 100.0 * (v / reference - 1.0)), 1)
}

/// The best makespan and total any method found on `c`.
fn best(c: &Comparison) -> (f64, f64) {
    let f = |get: &dyn Fn(&paracord_planner::compare::Result) -> Option<f64>| {
        c.results
            .iter()
            .filter(|r| r.verified)
            .filter_map(get)
            .fold(f64::INFINITY, f64::min)
    };
    (f(&|r| r.makespan), f(&|r| r.total))
}

pub(crate) fn run(args: BenchMethodsArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    count_in("seeds", args.seeds, 1, 100).map_err(input)?;
    let methods = &args.methods;
    let mut gens: Vec<(Layout, usize)> = args
        .gen
        .iter()
        .map(|g| parse_gen(g))
        .collect::<anyhow::Result<_>>()
        .map_err(input)?;
    if gens.is_empty() && args.scenarios.is_empty() {
        gens = vec![(Layout::Star, 6), (Layout::Star, 8)];
    }
    // (group, scenario) in the order they run.
    let mut jobs: Vec<(String, Scenario)> = Vec::new();
    for f in &args.scenarios {
        let sc = Scenario::load(f)
            .with_context(|| format!("cannot read scenario {}", f.display()))
            .map_err(input)?;
        jobs.push((sc.name.clone(), sc));
    }
    for &(layout, m) in &gens {
        for seed in 1..=args.seeds {
            let text = scenario(layout, m, seed).map_err(|e| input(e.into()))?;
            let name = format!("{}-{m} seed {seed}", layout.name());
            let sc = Scenario::parse(&text, std::path::Path::new(&name))
                .map_err(|e| input(anyhow::Error::new(e)))?;
            jobs.push((format!("{}-{m}", layout.name()), sc));
        }
    }
    let bar = progress_bar(jobs.len() as u64);
    let mut done: Vec<(String, Comparison)> = Vec::new();
    for (group, sc) in jobs {
        bar.set_message(format!("{} ({} robots)", sc.name, sc.robots.len()));
        let mut c = compare(&sc, methods);
        if group != sc.name {
            c.scenario = format!(
                "{group} seed {}",
                done.iter().filter(|(g, _)| *g == group).count() + 1
            );
        }
        done.push((group, c));
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "coordination methods: plans at top speeds (before acceleration limits); bound: the \
         lower bound of `paracord_planner::bound` (robots alone, and every pair alone with \
         every order of its conflicts); best: the best verified plan of any method; {} threads",
        rayon::current_num_threads()
    );
    // Every run.
    let header = [
        "scenario",
        "method",
        "robots",
        "conflicts",
        "makespan [s]",
        "vs bound [%]",
        "vs best [%]",
        "total [s]",
        "vs bound [%]",
        "vs best [%]",
        "plan [ms]",
        "verified",
    ];
    let mut rows = Vec::new();
    for (_, c) in &done {
        let (bm, bt) = best(c);
        for r in &c.results {
            rows.push(vec![
                c.scenario.clone(),
                r.method.name().to_string(),
                c.robots.to_string(),
                c.conflicts.to_string(),
                fmt_opt(r.makespan, 3),
                pct(r.makespan, c.bound_makespan),
                pct(r.makespan, bm),
                fmt_opt(r.total, 2),
                pct(r.total, c.bound_total),
                pct(r.total, bt),
                format!("{:.0}", r.ms),
                match (r.makespan, r.verified) {
                    (None, _) => "no plan",
                    (_, true) => "yes",
                    (_, false) => "NO",
                }
                .to_string(),
            ]);
        }
        rows.push(vec![
            c.scenario.clone(),
            "(bound)".to_string(),
            c.robots.to_string(),
            c.conflicts.to_string(),
            format!("{:.3}", c.bound_makespan),
            String::new(),
            pct(Some(c.bound_makespan), bm),
            format!("{:.2}", c.bound_total),
            String::new(),
            pct(Some(c.bound_total), bt),
            format!("{:.0}", c.bound_ms),
            String::new(),
        ]);
    }
    print_table(&header, &rows, args.markdown, 2);
    // Medians over the seeds of each generated scenario.
    let groups: Vec<String> = {
        let mut g: Vec<String> = done.iter().map(|(g, _)| g.clone()).collect();
        g.dedup();
        g
    };
    if done.len() > groups.len() {
        println!("\nmedians over the seeds (gaps per seed, then the median)");
        let header = [
            "scenario",
            "method",
            "runs",
            "makespan vs bound [%]",
            "makespan vs best [%]",
            "total vs bound [%]",
            "total vs best [%]",
            "total vs fcfs [%]",
            "plan [ms]",
            "verified",
        ];
        let mut rows = Vec::new();
        for g in &groups {
            let runs: Vec<&Comparison> = done
                .iter()
                .filter(|(x, _)| x == g)
                .map(|(_, c)| c)
                .collect();
            for m in BenchMethod::ALL.into_iter().filter(|m| methods.contains(m)) {
                let mut gaps: [Vec<f64>; 5] = Default::default();
                let (mut ms, mut ok) = (Vec::new(), 0);
                for c in &runs {
                    let (bm, bt) = best(c);
                    let fcfs = c
                        .results
                        .iter()
                        .find(|r| r.method == BenchMethod::Fcfs)
                        .and_then(|r| r.total);
                    let Some(r) = c.results.iter().find(|r| r.method == m) else {
                        continue;
                    };
                    ms.push(r.ms);
                    ok += usize::from(r.verified);
                    let gap =
                        |v: Option<f64>, reference: f64| v.map(|v| 100.0 * (v / reference - 1.0));
                    for (k, v) in [
                        gap(r.makespan, c.bound_makespan),
                        gap(r.makespan, bm),
                        gap(r.total, c.bound_total),
                        gap(r.total, bt),
                        fcfs.and_then(|f| gap(r.total, f)),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        gaps[k].extend(v);
                    }
                }
                let med = |v: &mut Vec<f64>| fmt_opt(median(v), 1);
                let mut cells = vec![g.clone(), m.name().to_string(), runs.len().to_string()];
                for v in &mut gaps {
                    cells.push(med(v));
                }
                cells.push(fmt_opt(median(&mut ms), 0));
                cells.push(format!("{ok}/{}", runs.len()));
                rows.push(cells);
            }
        }
        print_table(&header, &rows, args.markdown, 2);
    }
    let all: Vec<&Comparison> = done.iter().map(|(_, c)| c).collect();
    let json = serde_json::to_string_pretty(&all).map_err(|e| input(e.into()))?;
    write_output(&args.json, &json).map_err(input)?;
    eprintln!("wrote {}", args.json.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use paracord_planner::compare::BenchMethod;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: super::BenchMethodsArgs,
    }

    #[test]
    fn the_default_methods_are_every_method_in_order() {
        let cli = Cli::try_parse_from(["bench-methods"]).unwrap();
        assert_eq!(cli.args.methods, BenchMethod::ALL);
    }

    #[test]
    fn methods_are_parsed_by_their_names() {
        let cli = Cli::try_parse_from(["bench-methods", "--methods", "orders-x10,fcfs"]).unwrap();
        assert_eq!(
            cli.args.methods,
            [BenchMethod::OrdersX10, BenchMethod::Fcfs]
        );
        let Err(e) = Cli::try_parse_from(["bench-methods", "--methods", "fastest"]) else {
            panic!("--methods fastest parsed");
        };
        assert!(
            e.to_string()
                .contains("no method \"fastest\"; one of delay, fcfs"),
            "{e}"
        );
    }
}
