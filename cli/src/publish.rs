//! `paracord publish`: offer a planned schedule on the fleet's schedule service.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::saved::read_wire;

use crate::Outcome;

#[derive(Args)]
pub(crate) struct PublishArgs {
    /// The output directory of an earlier `paracord plan`.
    dir: PathBuf,
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// Stop offering after this many seconds (default: until interrupted).
    #[arg(long = "for")]
    seconds: Option<f64>,
}

/// The wire bytes of DIR/schedule.json, encoded from what the file holds.
pub(crate) fn wire_of(dir: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    Ok(read_wire(&dir.join("schedule.json"))?)
}

/// The wire bytes of DIR/schedule.json, decoded again and checked by the shared schedule
/// checker (what `paracord-exec` will check): a schedule that fails is refused.
pub(crate) fn checked_wire_of(dir: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    let file = dir.join("schedule.json");
    let bytes = wire_of(dir)?;
    let mut schedule = paracord_shared::wire::Schedule::boxed();
    let refused = || format!("{}: refusing to publish the schedule", file.display());
    schedule.decode_from(&bytes).with_context(refused)?;
    paracord_shared::check::check(&schedule).with_context(refused)?;
    Ok(bytes)
}

pub(crate) fn run(args: PublishArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let bytes = checked_wire_of(&args.dir).map_err(input)?;
    let stop = paracord_executor::runner::stop_on_signals();
    paracord_executor::transport::clean_stale_resources(&args.fleet);
    let offer = paracord_executor::transport::SchedulePublisher::offer(&args.fleet, &bytes)
        .map_err(|e| input(e.into()))?;
    eprintln!(
        "offering {} ({} bytes) on paracord/{}/schedule; Ctrl-C to stop",
        args.dir.join("schedule.json").display(),
        bytes.len(),
        args.fleet
    );
    let t0 = Instant::now();
    while !stop.load(std::sync::atomic::Ordering::Relaxed)
        && args.seconds.is_none_or(|s| t0.elapsed().as_secs_f64() < s)
    {
        offer.serve();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Ok(())
}
