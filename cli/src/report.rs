//! `paracord report`: redraw the figures of a planned output directory.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::saved::{read_schedule, SavedRoadmap, SavedTrace};

use crate::Outcome;

#[derive(Args)]
pub(crate) struct ReportArgs {
    /// The output directory of an earlier `paracord plan`.
    dir: PathBuf,
    /// Do not draw the roadmap even if DIR/roadmap.json exists.
    #[arg(long)]
    no_roadmap: bool,
}

pub(crate) fn figures(dir: &std::path::Path, no_roadmap: bool) -> anyhow::Result<Vec<PathBuf>> {
    let safe = read_schedule(&dir.join("schedule.json"))?;
    let fast = read_schedule(&dir.join("schedule-time-only.json"))?;
    let rm_path = dir.join("roadmap.json");
    let roadmap = if !no_roadmap && rm_path.exists() {
        Some(SavedRoadmap::read(&rm_path)?)
    } else {
        None
    };
    // A trace from an earlier run of a different plan would not match: only a trace
    // newer than the schedule is drawn.
    let trace_path = dir.join("trace.csv");
    let newer = |a: &std::path::Path, b: &std::path::Path| -> bool {
        let m = |p: &std::path::Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
        matches!((m(a), m(b)), (Some(x), Some(y)) if x >= y)
    };
    let trace = if trace_path.exists() && newer(&trace_path, &dir.join("schedule.json")) {
        Some(SavedTrace::read(&trace_path)?)
    } else {
        None
    };
    let inputs = paracord_planner::figures::Inputs {
        safe: &safe,
        fast: &fast,
        roadmap: roadmap.as_ref(),
        trace: trace.as_ref(),
    };
    Ok(paracord_planner::figures::write_all(dir, &inputs)?)
}

pub(crate) fn run(args: ReportArgs) -> Outcome {
    let t0 = Instant::now();
    let files = figures(&args.dir, args.no_roadmap).map_err(|e| (Exit::Input, e))?;
    for f in &files {
        println!("{}", f.display());
    }
    eprintln!(
        "drew {} figures in {:.1} s",
        files.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
