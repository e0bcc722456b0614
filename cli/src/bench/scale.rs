//! `paracord bench scale`: planning time and memory against the fleet's size.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_shared::limits;

use crate::flags::write_output;
use crate::flags::{count_in, counts_in, fmt_opt, progress_bar, table};
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchScaleArgs {
    /// Fleet sizes, comma-separated, each 2 to 128.
    #[arg(long, value_delimiter = ',', default_value = "4,8,16,32")]
    robots: Vec<usize>,
    /// Sample counts, comma-separated, each 1 to 1000000.
    #[arg(long, value_delimiter = ',', default_value = "100,300,1000")]
    samples: Vec<usize>,
    /// Seeds 1 to N for each size and sample count; N is 1 to 1000.
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Where the JSON goes; the figure goes beside it (.svg and .png).
    #[arg(long, default_value = "out/bench-scale.json")]
    json: PathBuf,
}

pub(crate) fn run(args: BenchScaleArgs) -> Outcome {
    use paracord_planner::bench;
    use paracord_planner::figures::scaling;
    use paracord_planner::generate::Layout;
    let input = |e: anyhow::Error| (Exit::Input, e);
    counts_in("robots", &args.robots, 2, paracord_shared::MAX_ROBOTS).map_err(input)?;
    counts_in("samples", &args.samples, 1, limits::MAX_SAMPLES as usize).map_err(input)?;
    count_in("seeds", args.seeds, 1, 1000).map_err(input)?;
    let layouts = [Layout::Warehouse, Layout::Intersection];
    let total = (layouts.len() * args.robots.len() * args.samples.len()) as u64 * args.seeds;
    let bar = progress_bar(total);
    let rows = bench::scale(
        &layouts,
        &args.robots,
        &args.samples,
        args.seeds,
        &mut |msg| {
            bar.set_message(msg.to_string());
            bar.inc(1);
        },
    )
    .map_err(|e| input(e.into()))?;
    bar.finish_and_clear();
    println!(
        "scaling: generated scenarios (seed 1), medians over planner seeds 1..={}, {} threads",
        args.seeds,
        rayon::current_num_threads()
    );
    let mut t = table(
        &[
            "layout",
            "robots",
            "pairs",
            "n",
            "plan [ms]",
            "peak [MB]",
            "makespan",
            "over LB",
            "verts",
            "checked",
            "verified",
        ],
        1,
    );
    for r in &rows {
        t.add_row(vec![
            r.layout.to_string(),
            r.robots.to_string(),
            r.meeting_pairs.to_string(),
            r.row.samples.to_string(),
            format!("{:.1}", r.row.plan_ms),
            format!("{:.1}", r.row.peak_bytes / 1e6),
            fmt_opt(r.row.time_only_makespan, 3),
            format!("{}%", fmt_opt(r.row.over_lower_bound_percent, 1)),
            format!("{:.0}", r.row.vertices),
            format!("{:.0}", r.row.checked),
            format!("{}/{}", r.row.verified, r.row.runs.len()),
        ]);
    }
    println!("{t}");
    println!("(pairs: robot pairs whose paths meet; over LB: time-only makespan over the slowest robot alone at top speed)");
    let text = serde_json::to_string_pretty(&rows).unwrap_or_default();
    write_output(&args.json, &text).map_err(input)?;
    let mut series: Vec<scaling::Series> = Vec::new();
    for r in &rows {
        let label = format!("{}, n = {}", r.layout, r.row.samples);
        let point = (r.robots as f64, r.row.plan_ms, r.row.peak_bytes / 1e6);
        match series.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(point),
            None => series.push(scaling::Series {
                label,
                points: vec![point],
            }),
        }
    }
    let files =
        scaling::write(&args.json.with_extension(""), &series).map_err(|e| input(e.into()))?;
    println!(
        "wrote {} and {}",
        args.json.display(),
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let unverified: usize = rows.iter().map(|r| r.row.runs.len() - r.row.verified).sum();
    if unverified > 0 {
        return Err((
            Exit::Violation,
            anyhow::anyhow!("{unverified} runs found no plan or a plan that failed the check"),
        ));
    }
    Ok(())
}
