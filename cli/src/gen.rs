//! `paracord gen`: write a generated scenario.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::generate::{scenario, Layout};

use crate::flags::write_output;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct GenArgs {
    /// The layout.
    #[arg(value_enum)]
    layout: Layout,
    /// Number of robots, 2 to 128.
    #[arg(long, short = 'm', default_value_t = 8)]
    robots: usize,
    /// Seed of the layout's staggering, speeds, footprints and routes: any integer from 0
    /// to 2^64 - 1.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The scenario file to write (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

pub(crate) fn run(args: GenArgs) -> Outcome {
    let text = scenario(args.layout, args.robots, args.seed)
        .map_err(|e| (Exit::Input, anyhow::anyhow!("--robots: {e}")))?;
    match &args.out {
        None => print!("{text}"),
        Some(path) => {
            write_output(path, &text).map_err(|e| (Exit::Input, e))?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}
