//! `paracord bench latency`: the latency benchmark between processes (its measurements and
//! tables live in `paracord_executor::latency`).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use paracord_executor::exit::Exit;
use paracord_executor::latency::{self, DeliveryConfig, Transport, Wake};
use paracord_planner::export;
use paracord_planner::scenario::Scenario;
use paracord_shared::limits::{self, Range};

use crate::flags::write_output;
use crate::flags::{count_in, counts_in, in_range, progress_bar};
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchLatencyArgs {
    /// Runs of every configuration, 1 to 100.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Fleet sizes, comma-separated, each 2 to 128.
    #[arg(long, value_delimiter = ',', default_value = "2,8,16,32")]
    robots: Vec<usize>,
    /// Control rates, Hz, comma-separated, each 1 to 1000.
    #[arg(long, value_delimiter = ',', default_value = "100,1000")]
    rates: Vec<f64>,
    /// Transports, comma-separated: iceoryx2, udp, unix.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "iceoryx2,udp,unix"
    )]
    transports: Vec<Transport>,
    /// Pings of the floor, per wake-up mode and run, 1 to 10000000.
    #[arg(long, default_value_t = 100_000)]
    floor_samples: usize,
    /// Pings of the paced floor (busy-poll, one ping per period at the highest of
    /// --rates, like the executor's cycles), per run, 1 to 10000000.
    #[arg(long, default_value_t = 20_000)]
    paced_floor_samples: usize,
    /// Setpoints to aim for per configuration (rate x robots x time), 1 to 1000000000 ...
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// ... running each configuration at most this long, s, in (0, 3600] (and at least 3 s).
    #[arg(long, default_value_t = 20.0)]
    max_seconds: f64,
    /// Where the JSON goes.
    #[arg(long, default_value = "out/bench-latency.json")]
    json: PathBuf,
}

/// The ends of the benchmark that run in a process of their own.
#[derive(Clone, Copy, clap::ValueEnum)]
enum PeerRole {
    /// The floor's answering end.
    Floor,
    /// Every robot's driver end of a delivery run.
    Drivers,
}

#[derive(Args)]
pub(crate) struct LatencyPeerArgs {
    /// Which end.
    #[arg(value_enum)]
    role: PeerRole,
    #[arg(long, default_value = "bench")]
    tag: String,
    #[arg(long, value_enum, default_value = "busy-poll")]
    wake: Wake,
    #[arg(long)]
    ready: PathBuf,
    #[arg(long, value_enum, default_value = "iceoryx2")]
    transport: Transport,
    #[arg(long, default_value = "bench")]
    fleet: String,
    #[arg(long, default_value_t = 0)]
    base_port: u16,
    #[arg(long, default_value = ".")]
    dir: PathBuf,
    #[arg(long)]
    schedule: Option<PathBuf>,
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    #[arg(long, default_value_t = 1.0)]
    seconds: f64,
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(crate) fn run_peer(a: LatencyPeerArgs) -> Outcome {
    let input = |e: latency::BenchError| (Exit::Input, anyhow::Error::new(e));
    let required = |what: &str| (Exit::Input, anyhow::anyhow!("--{what} is required"));
    match a.role {
        PeerRole::Floor => latency::floor_peer(&a.tag, a.wake, &a.ready).map_err(input),
        PeerRole::Drivers => latency::drivers_peer(&latency::DriversArgs {
            transport: a.transport,
            fleet: a.fleet,
            base_port: a.base_port,
            dir: a.dir,
            schedule: a.schedule.ok_or_else(|| required("schedule"))?,
            rate_hz: a.rate,
            seconds: a.seconds,
            ready: a.ready,
            out: a.out.ok_or_else(|| required("out"))?,
        })
        .map_err(input),
    }
}

/// A planned schedule of `m` generated warehouse robots, slowed so that it lasts at least
/// `seconds`, encoded for the wire.
fn bench_schedule(m: usize, seconds: f64) -> anyhow::Result<Vec<u8>> {
    use paracord_planner::generate::{scenario, Layout};
    let text = scenario(Layout::Warehouse, m, 1)?;
    let name = format!("warehouse-{m}.toml");
    let mut sc = Scenario::parse(&text, std::path::Path::new(&name))?;
    let mut out = paracord_planner::plan(&sc, &mut |_| {})?;
    let makespan = out.time_safety.metrics.makespan;
    if makespan < seconds {
        let f = makespan / seconds;
        for r in &mut sc.robots {
            r.max_speed *= f;
        }
        out = paracord_planner::plan(&sc, &mut |_| {})?;
    }
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    export::schedule_wire(
        &names,
        &out.space,
        &sc.accel_limits(),
        &out.time_safety.profile,
        sc.dt,
    )
    .map_err(anyhow::Error::new)
}

pub(crate) fn run(args: BenchLatencyArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let transports = &args.transports;
    count_in("runs", args.runs, 1, 100).map_err(input)?;
    counts_in("robots", &args.robots, 2, paracord_shared::MAX_ROBOTS).map_err(input)?;
    if args.rates.is_empty() {
        return Err(input(anyhow::anyhow!("--rates needs at least one value")));
    }
    for &r in &args.rates {
        in_range("rates", r, limits::RATE_HZ, " Hz").map_err(input)?;
    }
    count_in("floor-samples", args.floor_samples, 1, 10_000_000).map_err(input)?;
    count_in(
        "paced-floor-samples",
        args.paced_floor_samples,
        1,
        10_000_000,
    )
    .map_err(input)?;
    count_in("samples", args.samples, 1, 1_000_000_000).map_err(input)?;
    in_range(
        "max-seconds",
        args.max_seconds,
        Range::above(0.0, 3600.0),
        " s",
    )
    .map_err(input)?;
    let exe = std::env::current_exe()
        .context("cannot find this program")
        .map_err(input)?;
    paracord_executor::transport::clean_all_stale_resources();
    // One cycle in OWN_POLL_EVERY is measured for one robot alone and left out of the
    // all-robots figures, so those need proportionally longer runs.
    let recorded = 1.0 - 1.0 / latency::OWN_POLL_EVERY as f64;
    let seconds = |rate: f64, m: usize| {
        (args.samples as f64 / (rate * m as f64 * recorded)).clamp(3.0, args.max_seconds.max(3.0))
    };
    eprintln!("planning the benchmark's schedules ...");
    let mut schedules = Vec::new();
    for &m in &args.robots {
        let longest = args
            .rates
            .iter()
            .map(|&r| seconds(r, m))
            .fold(0.0, f64::max);
        schedules.push(bench_schedule(m, longest + 3.0).map_err(input)?);
    }
    let mut configs: Vec<DeliveryConfig> = Vec::new();
    for &t in transports {
        for &r in &args.rates {
            for &m in &args.robots {
                configs.push(DeliveryConfig {
                    transport: t,
                    rate_hz: r,
                    robots: m,
                    seconds: seconds(r, m),
                });
            }
        }
    }
    let total = args.runs as u64 * (3 + configs.len() as u64);
    let bar = progress_bar(total);
    let pid = std::process::id();
    let mut runs_json = Vec::new();
    let mut floors: Vec<Vec<latency::FloorResult>> = Vec::new();
    let mut deliveries: Vec<Vec<latency::DeliveryResult>> = Vec::new();
    for run in 0..args.runs {
        let mut fl = Vec::new();
        for wake in [Wake::Busy, Wake::WaitSet] {
            bar.set_message(format!("run {}: floor, {}", run + 1, wake.name()));
            let tag = format!("{pid}-{run}-{}", wake.name());
            fl.push(
                latency::floor(&exe, wake, args.floor_samples, &tag, None)
                    .map_err(|e| input(e.into()))?,
            );
            bar.inc(1);
        }
        let pace = args.rates.iter().copied().fold(0.0, f64::max);
        bar.set_message(format!(
            "run {}: floor, busy-poll paced at {pace} Hz ({:.0} s)",
            run + 1,
            args.paced_floor_samples as f64 / pace
        ));
        let tag = format!("{pid}-{run}-paced");
        fl.push(
            latency::floor(&exe, Wake::Busy, args.paced_floor_samples, &tag, Some(pace))
                .map_err(|e| input(e.into()))?,
        );
        bar.inc(1);
        let mut dl = Vec::new();
        for (k, c) in configs.iter().enumerate() {
            bar.set_message(format!(
                "run {}: {} {} Hz {} robots ({:.0} s)",
                run + 1,
                c.transport.name(),
                c.rate_hz,
                c.robots,
                c.seconds
            ));
            let idx = args.robots.iter().position(|&m| m == c.robots).unwrap_or(0);
            let tag = format!("{pid}-{run}-{k}");
            // Below Linux's ephemeral range (32768 and up), so no outgoing socket holds it.
            let port = 10000 + ((pid % 100) as u16 * 100 + k as u16 * 40) % 20000;
            dl.push(
                latency::delivery(&exe, &schedules[idx], c, &tag, port)
                    .map_err(|e| input(e.into()))?,
            );
            bar.inc(1);
        }
        runs_json.push(serde_json::json!({ "run": run + 1, "floor": &fl, "delivery": &dl }));
        floors.push(fl);
        deliveries.push(dl);
    }
    bar.finish_and_clear();
    paracord_executor::latency::tables::print(&floors, &deliveries);
    let text = serde_json::to_string_pretty(&runs_json).unwrap_or_default();
    write_output(&args.json, &text).map_err(input)?;
    println!("wrote {}", args.json.display());
    Ok(())
}
