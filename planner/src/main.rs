//! `paracord`: the command-line front of the planner.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use paracord_executor::sim::Model;
use paracord_planner::export::{self, RoadmapSize};
use paracord_planner::saved::{read_schedule, SavedRoadmap, SavedTrace};
use paracord_planner::scenario::{Scenario, SimLimits};
use paracord_planner::{Outcome, Solution};
use paracord_shared::limits::{self, Range};

#[global_allocator]
static ALLOC: paracord_planner::meter::Metered = paracord_planner::meter::Metered;

/// Exit code for bad input (an unreadable or invalid scenario, an unwritable output).
const EXIT_INPUT: u8 = 1;
/// Exit code when no collision-free coordination was found.
const EXIT_NO_PATH: u8 = 3;
/// Exit code of `paracord hil` when a run broke a property.
const EXIT_VIOLATION: u8 = 4;

#[derive(Parser)]
#[command(
    name = "paracord",
    version,
    about = "Coordinates robots on fixed paths: collision-free, Pareto-optimal, safety-aware velocity schedules",
    long_about = "paracord plans when each robot should go how fast along its fixed path so that no two \
                  robots ever collide, all finish as early as possible (at every instant at least one \
                  robot drives at top speed) and they keep away from likely collision points.\n\n\
                  Scenarios are TOML files; see config/README.md for every key and its default."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a scenario twice (time only, and time + safety), print both, write the schedules.
    ///
    /// Writes DIR/schedule.json (time + safety), DIR/schedule-time-only.json,
    /// DIR/trajectory.csv, DIR/trajectory-time-only.csv and the figures:
    /// coordination.svg/png (two robots) or coordination-pairs.svg/png (three or more),
    /// velocities.svg/png, workspace.svg/png and animation.gif. Exit code 1: bad input;
    /// 3: no collision-free coordination found (nothing is written).
    Plan(PlanArgs),
    /// Redraw the figures of a planned output directory from its saved files.
    ///
    /// Reads DIR/schedule.json and DIR/schedule-time-only.json (and DIR/roadmap.json when
    /// present) and writes the figures into DIR.
    Report(ReportArgs),
    /// Put a planned schedule on the fleet's schedule service and keep it on offer.
    ///
    /// Reads DIR/schedule.json (the time + safety plan) and offers it, with history, on
    /// paracord/FLEET/schedule, so that an executor or driver started later still receives
    /// it. Runs until SIGINT/SIGTERM (seen within 5 ms) or --for seconds. Exit code 0 when
    /// the offer ended (by a signal or after --for); 1: bad input.
    Publish(PublishArgs),
    /// Plan a scenario and run it: the executor and one simulated driver per robot as
    /// separate processes over iceoryx2, to the end, then print the executor's summary.
    Demo(DemoArgs),
    /// Run one hardware-in-the-loop case: the scenario's plan, executed in lockstep on a
    /// simulated clock by the executor and simulated drivers, with a fault script.
    ///
    /// Prints the outcome (ending, time against the makespan, holds, clearance and U_rep at
    /// the simulated true poses, the trace hash) and every property the run broke. Exit
    /// code 0: all properties held; 4: some did not.
    Hil(HilArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Write a generated scenario: a warehouse grid or a row of crossroads, 2 to 32 robots.
    ///
    /// warehouse: half the robots drive east along aisles 2.5 m apart, the others north
    /// along cross aisles, every east-bound robot crossing every north-bound one.
    /// intersection: four-way crossroads 40 m apart, up to four robots each (east, west,
    /// north, south). Starts are staggered and speeds and footprints vary with the seed;
    /// every start and goal lies off the other paths, so a plan always exists.
    Gen(GenArgs),
}

#[derive(Args)]
struct GenArgs {
    /// The layout.
    #[arg(value_enum)]
    layout: GenLayout,
    /// Number of robots, 2 to 32.
    #[arg(long, short = 'm', default_value_t = 8)]
    robots: usize,
    /// Seed of the staggering, speeds and footprints: any integer from 0 to 2^64 - 1.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The scenario file to write (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum GenLayout {
    Warehouse,
    Intersection,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// How good and how fast the planner is: for each scenario, the exact lattice reference
    /// at dt and dt/2, and the roadmap planner at several sample counts over several seeds.
    ///
    /// Prints a table per scenario (medians over the seeds: time-only makespan and its gap
    /// to the lattice optimum at dt, the gap of the time + safety cost, planning time,
    /// roadmap size, peak heap) and writes every run to a JSON file. The lattice at dt/2 of
    /// a three-robot scenario takes about a minute and a gigabyte.
    Planner(BenchPlannerArgs),
    /// How planning time and memory grow with the fleet: generated warehouse and
    /// intersection scenarios (see `paracord gen`) of 4 to 32 robots at several sample
    /// counts, every plan checked at ten times the planner's resolution.
    ///
    /// Prints a table (medians over the seeds), writes every run to a JSON file and draws
    /// time and peak heap against the number of robots.
    Scale(BenchScaleArgs),
    /// Latency between processes: the raw iceoryx2 floor (busy-poll and WaitSet, back to
    /// back, and busy-poll paced at the control rate), setpoint delivery by the executor's
    /// own loop over iceoryx2, UDP and Unix sockets at 100 Hz and 1 kHz with 2 to 32 robots
    /// (all robots, and one driver's own view), hold reaction (a driver's fault raises the
    /// link's alarm), and loop jitter.
    ///
    /// Each run measures the floors first, and an in-run floor (raw iceoryx2 pings) during
    /// every delivery run, so ratios are taken within one run and the same minutes. Prints
    /// the medians over the runs with their range, and writes every run to a JSON file. The
    /// executor runs on CPU 0 (SCHED_FIFO 80 and mlockall where granted), the drivers'
    /// process busy-polls on CPU 1. Takes about 8 minutes a run with the defaults.
    Latency(BenchLatencyArgs),
    /// The other end of `bench latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(LatencyPeerArgs),
}

#[derive(Args)]
struct BenchLatencyArgs {
    /// Runs of every configuration, 1 to 100.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Fleet sizes, comma-separated, each 2 to 32.
    #[arg(long, value_delimiter = ',', default_value = "2,8,16,32")]
    robots: Vec<usize>,
    /// Control rates, Hz, comma-separated, each 1 to 1000.
    #[arg(long, value_delimiter = ',', default_value = "100,1000")]
    rates: Vec<f64>,
    /// Transports, comma-separated: iceoryx2, udp, unix.
    #[arg(long, value_delimiter = ',', default_value = "iceoryx2,udp,unix")]
    transports: Vec<String>,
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

#[derive(Args)]
struct LatencyPeerArgs {
    /// floor or drivers.
    role: String,
    #[arg(long, default_value = "bench")]
    tag: String,
    #[arg(long, default_value = "busy-poll")]
    wake: String,
    #[arg(long)]
    ready: PathBuf,
    #[arg(long, default_value = "iceoryx2")]
    transport: String,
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

#[derive(Args)]
struct BenchScaleArgs {
    /// Fleet sizes, comma-separated, each 2 to 32.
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

#[derive(Args)]
struct BenchPlannerArgs {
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

#[derive(Args)]
struct HilArgs {
    /// The scenario.
    scenario: PathBuf,
    /// The fault script (see config/faults/README.md); default: no fault.
    #[arg(long)]
    faults: Option<PathBuf>,
    /// Seed of the simulated noise: any integer from 0 to 2^64 - 1.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Control rate, Hz, in [1, 1000] (also the simulated drivers' step).
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Write the trace (a line per cycle) to this file.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Also run the case across processes (paracord-exec --lockstep and one paracord-sim
    /// --lockstep per robot over iceoryx2) and check that its trace hash is the same.
    #[arg(long)]
    cross_process: bool,
    /// The simulated robots: unicycle (differential-drive bases following their paths)
    /// or path (points always exactly on their paths).
    #[arg(long, default_value_t = Model::Unicycle)]
    model: Model,
}

#[derive(Args)]
struct PublishArgs {
    /// The output directory of an earlier `paracord plan`.
    dir: PathBuf,
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// Stop offering after this many seconds (default: until interrupted).
    #[arg(long = "for")]
    seconds: Option<f64>,
}

#[derive(Args)]
struct DemoArgs {
    /// The scenario to run.
    #[arg(default_value = "config/paper-experiment.toml")]
    scenario: PathBuf,
    /// Where the plan's files go.
    #[arg(long, short, default_value = "out/demo")]
    out: PathBuf,
    /// Control rate of the executor, Hz, in [1, 1000].
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Fleet name (default: demo-PID, unique per run).
    #[arg(long)]
    fleet: Option<String>,
    /// Extra arguments for every simulated driver (e.g. "--noise 0.005"; see
    /// paracord-sim --help). The model (--model) and the scenario's `[sim]` limits are
    /// passed already.
    #[arg(long, allow_hyphen_values = true, default_value = "")]
    sim_args: String,
    /// The simulated robots: unicycle (differential-drive bases following their paths)
    /// or path (points always exactly on their paths).
    #[arg(long, default_value_t = Model::Unicycle)]
    model: Model,
    /// Also draw the figures of the plan.
    #[arg(long)]
    figures: bool,
}

#[derive(Args)]
struct ReportArgs {
    /// The output directory of an earlier `paracord plan`.
    dir: PathBuf,
    /// Do not draw the roadmap even if DIR/roadmap.json exists.
    #[arg(long)]
    no_roadmap: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Method {
    /// Probabilistic roadmap and A* (sections 4 and 5 of the paper).
    Prm,
    /// Exact dynamic programming on a lattice (a reference for the optimality gap).
    Grid,
}

#[derive(Args)]
struct PlanArgs {
    /// The scenario file (TOML), e.g. config/paper-experiment.toml.
    scenario: PathBuf,
    /// prm: the paper's roadmap method; grid: the exact lattice reference (dynamic
    /// programming with steps v_max * dt; at most 4 robots and 100 M lattice points, about 13 bytes each).
    #[arg(long, value_enum, default_value = "prm")]
    method: Method,
    /// Output directory (created if missing).
    #[arg(long, short, default_value = "out")]
    out: PathBuf,
    /// Weight of the safety cost in the time + safety plan, in [0, 1000000] [scenario:
    /// planner.mu, default 1].
    #[arg(long)]
    mu: Option<f64>,
    /// Number of random samples n, 0 to 1000000 [scenario: planner.samples, default 1000].
    #[arg(long)]
    samples: Option<usize>,
    /// Neighbours k per vertex and direction, 1 to 1000 [scenario: planner.neighbours,
    /// default 10].
    #[arg(long)]
    neighbours: Option<usize>,
    /// Seed of the sampler, any integer from 0 to 2^64 - 1 [scenario: planner.seed,
    /// default 1].
    #[arg(long)]
    seed: Option<u64>,
    /// Period of the trajectory.csv rows, s, in [0.001, 10] [scenario: dt, default 0.1].
    #[arg(long)]
    dt: Option<f64>,
    /// Print only the table, no progress.
    #[arg(long, short)]
    quiet: bool,
    /// Also write DIR/roadmap.json and draw the roadmap in the coordination-space figure.
    #[arg(long)]
    roadmap: bool,
    /// Do not draw figures (SVG, PNG and GIF); `paracord report DIR` can draw them later.
    #[arg(long)]
    no_figures: bool,
    /// Stop planning after this many seconds, in (0, 86400], and keep the best plans found
    /// so far (sampling stops at 40% of the time, choosing the candidate edges at 60%; the
    /// delay plan, which a search cut short falls back on, stops when the time is up but
    /// not before 1 s). The output says what was cut short. Not with --method grid.
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
}

/// `x` when it is finite and inside `range`: the range of flag `--name`.
fn in_range(name: &str, x: f64, range: Range, unit: &str) -> anyhow::Result<f64> {
    anyhow::ensure!(
        range.contains(x),
        "--{name} must be a finite number in {range}{unit}, got {}",
        paracord_planner::scenario::number(x)
    );
    Ok(x)
}

/// `x` when it is in `min..=max`: the range of flag `--name`.
fn count_in<T: Copy + PartialOrd + std::fmt::Display>(
    name: &str,
    x: T,
    min: T,
    max: T,
) -> anyhow::Result<T> {
    anyhow::ensure!(
        min <= x && x <= max,
        "--{name} must be an integer from {min} to {max}, got {x}"
    );
    Ok(x)
}

/// Every count in a comma-separated list flag, and at least one.
fn counts_in(name: &str, xs: &[usize], min: usize, max: usize) -> anyhow::Result<()> {
    anyhow::ensure!(!xs.is_empty(), "--{name} needs at least one value");
    for &x in xs {
        count_in(name, x, min, max)?;
    }
    Ok(())
}

fn load(args: &PlanArgs) -> anyhow::Result<Scenario> {
    // The flags first: a bad flag is reported whatever the scenario holds.
    if let Some(mu) = args.mu {
        in_range("mu", mu, limits::MU, "")?;
    }
    if let Some(n) = args.samples {
        count_in("samples", n, 0, limits::MAX_SAMPLES as usize)?;
    }
    if let Some(k) = args.neighbours {
        count_in("neighbours", k, 1, limits::MAX_NEIGHBOURS as usize)?;
    }
    if let Some(dt) = args.dt {
        in_range("dt", dt, limits::DT, " s")?;
    }
    if let Some(t) = args.time_limit {
        in_range("time-limit", t, limits::WAIT, " s")?;
        anyhow::ensure!(
            matches!(args.method, Method::Prm),
            "--time-limit is for --method prm; the lattice of --method grid is bounded by its size"
        );
    }
    let mut sc = Scenario::load(&args.scenario)?;
    if let Some(mu) = args.mu {
        sc.params.mu = mu;
    }
    if let Some(n) = args.samples {
        sc.params.samples = n;
    }
    if let Some(k) = args.neighbours {
        sc.params.neighbours = k;
    }
    if let Some(seed) = args.seed {
        sc.params.seed = seed;
    }
    if let Some(dt) = args.dt {
        sc.dt = dt;
    }
    // The scenario was within bounds with its own parameters; the flags may change that.
    sc.need().check().map_err(|e| {
        anyhow::anyhow!(
            "{}: with the command-line overrides: {e} (or lower --samples / --neighbours, raise --dt)",
            args.scenario.display()
        )
    })?;
    Ok(sc)
}

fn row(label: &str, s: &Solution, roadmap_ms: f64, involved_safety: bool) -> String {
    let m = &s.metrics;
    let safety = if involved_safety {
        format!("{:.4}", m.safety_cost)
    } else {
        format!("({:.4})", m.safety_cost)
    };
    format!(
        "{label:<14} {:>12.3} {:>12.3} {:>12} {:>10.4} {:>14.4} {:>12.1} {:>9}",
        m.makespan,
        m.motion_cost,
        safety,
        m.max_potential,
        m.min_clearance,
        roadmap_ms + s.search_time.as_secs_f64() * 1e3,
        s.plan.len(),
    )
}

fn print_table(sc: &Scenario, o: &Outcome) {
    let ms = o.roadmap_time.as_secs_f64() * 1e3;
    if o.roadmap.is_empty() {
        println!(
            "scenario {}: {} robots; exact lattice reference (method grid)",
            sc.name,
            sc.robots.len()
        );
    } else {
        println!(
        "scenario {}: {} robots; roadmap {} vertices, {} candidate edges ({} checked, {} feasible), sampled in {:.1} ms (n = {}, k = {}, step = {} m, seed = {})",
        sc.name,
        sc.robots.len(),
        o.roadmap.len(),
        o.roadmap.stats.candidates,
        o.roadmap.stats.checked,
        o.roadmap.edges.len(),
        ms,
        sc.params.samples,
        sc.params.neighbours,
        sc.params.step,
        sc.params.seed
    );
    }
    println!(
        "{:<14} {:>12} {:>12} {:>12} {:>10} {:>14} {:>12} {:>9}",
        "plan",
        "makespan [s]",
        "motion cost",
        "safety cost",
        "max U_rep",
        "min clear. [m]",
        "plan [ms]",
        "knots"
    );
    println!("{}", row("time only", &o.time_only, ms, false));
    println!(
        "{}",
        row(
            &format!("time+safety({})", o.time_safety.mu),
            &o.time_safety,
            ms,
            true
        )
    );
    println!("(safety cost: eq. 14 without mu; in brackets where it was not optimised; plan time includes the shared roadmap)");
}

fn run_plan(args: PlanArgs) -> Result<(), (u8, anyhow::Error)> {
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
    let sc = load(&args).map_err(input)?;
    let quiet = args.quiet;
    let budget = match args.time_limit {
        None => paracord_planner::budget::Budget::unlimited(),
        // In range (checked by `load`), so a valid duration.
        Some(t) => paracord_planner::budget::Budget::of(std::time::Duration::from_secs_f64(t)),
    };
    let start = Instant::now();
    // A spinner with the current stage while planning runs (hidden when stderr is not a
    // terminal); the stage lines stay above it as a log.
    let spinner = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new_spinner().with_style(
            indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(std::time::Duration::from_millis(100));
        bar
    };
    let mut progress = |msg: &str| {
        if !quiet {
            let line = format!("[{:>7.1} ms] {msg}", start.elapsed().as_secs_f64() * 1e3);
            // A hidden spinner (stderr not a terminal) would swallow the line.
            if spinner.is_hidden() {
                eprintln!("{line}");
            } else {
                spinner.println(line);
            }
            spinner.set_message(msg.to_string());
        }
    };
    progress(&format!(
        "planning {} ({} robots)",
        sc.name,
        sc.robots.len()
    ));
    let mut outcome = match args.method {
        Method::Prm => paracord_planner::plan_within(&sc, &budget, &mut progress).map_err(|e| {
            spinner.finish_and_clear();
            (EXIT_NO_PATH, anyhow::Error::new(e))
        })?,
        Method::Grid => {
            let (o, points) =
                paracord_planner::plan_grid(&sc, sc.dt, &mut progress).map_err(|e| match e {
                    paracord_planner::grid::GridError::NoPath => {
                        (EXIT_NO_PATH, anyhow::Error::new(e))
                    }
                    _ => (EXIT_INPUT, anyhow::Error::new(e)),
                })?;
            println!(
                "grid reference: lattice of {points} points at dt = {} s",
                sc.dt
            );
            o
        }
    };
    spinner.finish_and_clear();
    print_table(&sc, &outcome);
    if !outcome.cut_short.is_empty() {
        let line = format!(
            "cut short by --time-limit: {}; these are the best plans found in time",
            outcome.cut_short.join("; ")
        );
        println!("{line}");
        if quiet {
            eprintln!("warning: {line}");
        }
    }
    // The plans are known now: their rows must fit as well, and they must be schedules an
    // executor accepts.
    for sol in [&outcome.time_only, &outcome.time_safety] {
        let makespan = sol.metrics.makespan;
        if !limits::MAKESPAN.contains(makespan) {
            return Err(input(anyhow::anyhow!(
                "{}: the plan lasts {makespan:.4e} s; a schedule lasts at most {} s",
                args.scenario.display(),
                limits::MAKESPAN.max
            )));
        }
        let rows = paracord_planner::need::rows(sc.robots.len(), sc.dt, makespan);
        let bytes = paracord_planner::need::row_bytes(rows);
        if !bytes.is_finite() || bytes > paracord_planner::need::MAX_BYTES {
            return Err(input(anyhow::anyhow!(
                "{}: trajectory.csv would have {rows:.3e} rows ({:.3} GB) for a plan of {makespan:.3} s \
                 at dt = {} s; paracord writes at most {:.3} GB: use a larger dt (--dt)",
                args.scenario.display(),
                bytes / 1e9,
                sc.dt,
                paracord_planner::need::MAX_BYTES / 1e9
            )));
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output directory {}", args.out.display()))
        .map_err(input)?;
    let size = RoadmapSize {
        vertices: outcome.roadmap.len(),
        edges: outcome.roadmap.edges.len(),
    };
    let files = [
        (
            "schedule.json",
            "trajectory.csv",
            "time+safety",
            &outcome.time_safety,
        ),
        (
            "schedule-time-only.json",
            "trajectory-time-only.csv",
            "time-only",
            &outcome.time_only,
        ),
    ];
    for (json, csv, objective, sol) in files {
        let text = export::schedule_json(&sc, &sol.plan, &sol.metrics, objective, sol.mu, size);
        let path = args.out.join(json);
        export::write_atomic(&path, &text)
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(input)?;
        let text = export::trajectory_csv(&sc, &outcome.space, &sol.plan, sc.dt);
        let path = args.out.join(csv);
        export::write_atomic(&path, &text)
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(input)?;
    }
    progress(&format!(
        "wrote {}/schedule.json, schedule-time-only.json, trajectory.csv, trajectory-time-only.csv",
        args.out.display()
    ));
    if args.roadmap {
        // The searches checked only the edges they needed; the figure shows them all.
        if outcome.roadmap.stats.checked < outcome.roadmap.stats.candidates {
            outcome.roadmap.check_all(&outcome.space);
        }
        let path = args.out.join("roadmap.json");
        let text = serde_json::to_string(&SavedRoadmap::of(&outcome.roadmap)).unwrap_or_default();
        export::write_atomic(&path, &text)
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(input)?;
    } else {
        // A roadmap left from an earlier run would not match this plan.
        let _ = std::fs::remove_file(args.out.join("roadmap.json"));
    }
    if !args.no_figures {
        let files = figures(&args.out, false).map_err(input)?;
        progress(&format!("drew {} figures", files.len()));
    }
    Ok(())
}

fn figures(dir: &std::path::Path, no_roadmap: bool) -> anyhow::Result<Vec<PathBuf>> {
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

fn run_report(args: ReportArgs) -> Result<(), (u8, anyhow::Error)> {
    let t0 = Instant::now();
    let files = figures(&args.dir, args.no_roadmap).map_err(|e| (EXIT_INPUT, e))?;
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

/// The wire bytes of DIR/schedule.json.
fn wire_of(dir: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    let saved = read_schedule(&dir.join("schedule.json"))?;
    export::schedule_wire(&saved.names, &saved.space, &saved.plan, saved.dt)
        .map_err(anyhow::Error::msg)
}

/// The wire bytes of DIR/schedule.json, decoded again and checked by the shared schedule
/// checker (what `paracord-exec` will check): a schedule that fails is refused.
fn checked_wire_of(dir: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    let file = dir.join("schedule.json");
    let bytes = wire_of(dir)?;
    let mut schedule = Box::new(paracord_shared::wire::Schedule::new());
    let refused = || format!("{}: refusing to publish the schedule", file.display());
    schedule.decode_from(&bytes).with_context(refused)?;
    paracord_shared::check::check(&schedule).with_context(refused)?;
    Ok(bytes)
}

fn run_publish(args: PublishArgs) -> Result<(), (u8, anyhow::Error)> {
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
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

/// A binary next to this one (paracord-exec, paracord-sim).
fn sibling(name: &str) -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe()?;
    let path = exe.with_file_name(name);
    anyhow::ensure!(
        path.exists(),
        "{} not found next to {}: build the workspace (cargo build --release)",
        name,
        exe.display()
    );
    Ok(path)
}

fn run_demo(args: DemoArgs) -> Result<(), (u8, anyhow::Error)> {
    use std::process::{Command as Proc, Stdio};
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
    in_range("rate", args.rate, limits::RATE_HZ, " Hz").map_err(input)?;
    let exec_bin = sibling("paracord-exec").map_err(input)?;
    let sim_bin = sibling("paracord-sim").map_err(input)?;
    let plan_args = PlanArgs {
        method: Method::Prm,
        scenario: args.scenario.clone(),
        out: args.out.clone(),
        mu: None,
        samples: None,
        neighbours: None,
        seed: None,
        dt: None,
        quiet: true,
        roadmap: false,
        no_figures: !args.figures,
        time_limit: None,
    };
    run_plan(plan_args)?;
    let limits = Scenario::load(&args.scenario)
        .map_err(|e| input(e.into()))?
        .sim;
    let bytes = wire_of(&args.out).map_err(input)?;
    let saved = read_schedule(&args.out.join("schedule.json")).map_err(|e| input(e.into()))?;
    let fleet = args
        .fleet
        .clone()
        .unwrap_or_else(|| format!("demo-{}", std::process::id()));
    let stale = paracord_executor::transport::clean_stale_resources(&fleet);
    if stale > 0 {
        eprintln!("demo: removed resources of {stale} crashed processes from shared memory");
    }
    let offer = paracord_executor::transport::SchedulePublisher::offer(&fleet, &bytes)
        .map_err(|e| input(e.into()))?;
    let stop = paracord_executor::runner::stop_on_signals();
    let mut sims = Vec::new();
    for name in &saved.names {
        let mut cmd = Proc::new(&sim_bin);
        cmd.args(["--fleet", &fleet, "--robot", name])
            .args(sim_flags(args.model, &limits))
            .args(args.sim_args.split_whitespace())
            .stdin(Stdio::null());
        sims.push(
            cmd.spawn()
                .with_context(|| format!("cannot start {}", sim_bin.display()))
                .map_err(input)?,
        );
    }
    eprintln!(
        "demo: fleet {fleet}: executor at {} Hz and {} simulated drivers",
        args.rate,
        sims.len()
    );
    let trace_path = args.out.join("trace.csv");
    let mut exec = Proc::new(&exec_bin)
        .args(["--fleet", &fleet, "--rate", &args.rate.to_string()])
        .arg("--trace")
        .arg(&trace_path)
        .stdin(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start {}", exec_bin.display()))
        .map_err(input)?;
    let status = loop {
        if let Some(st) = exec.try_wait().map_err(|e| input(e.into()))? {
            break st;
        }
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            // SAFETY: kill with a valid pid of our own child.
            unsafe { libc::kill(exec.id() as i32, libc::SIGINT) };
        }
        offer.serve();
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    // Give the drivers a moment to see the stop, then end and reap them.
    let t0 = Instant::now();
    for sim in &mut sims {
        while sim.try_wait().ok().flatten().is_none() && t0.elapsed().as_secs_f64() < 2.0 {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        if sim.try_wait().ok().flatten().is_none() {
            // SAFETY: kill with a valid pid of our own child.
            unsafe { libc::kill(sim.id() as i32, libc::SIGTERM) };
        }
        let _ = sim.wait();
    }
    // Nothing of the fleet runs any more: leave nothing of it in shared memory.
    drop(offer);
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    if args.figures && trace_path.exists() {
        let files = figures(&args.out, false).map_err(input)?;
        eprintln!(
            "demo: drew {} figures (planned against actual) in {}",
            files.len(),
            args.out.display()
        );
    }
    if status.success() {
        Ok(())
    } else {
        Err((
            status.code().unwrap_or(1) as u8,
            anyhow::anyhow!("the executor ended with {status}"),
        ))
    }
}

fn run_hil(args: HilArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_executor::faults::{self, FaultScript};
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
    in_range("rate", args.rate, limits::RATE_HZ, " Hz").map_err(input)?;
    let sc = Scenario::load(&args.scenario).map_err(|e| input(e.into()))?;
    let script = match &args.faults {
        Some(f) => faults::load(f).map_err(|e| input(anyhow::Error::msg(e)))?,
        None => FaultScript::none(),
    };
    let config = paracord_executor::control::Config {
        rate_hz: args.rate,
        ..Default::default()
    };
    config.validate().map_err(|e| input(e.into()))?;
    let outcome = paracord_planner::plan(&sc, &mut |_| {})
        .map_err(|e| (EXIT_NO_PATH, anyhow::Error::new(e)))?;
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let bytes = export::schedule_wire(&names, &outcome.space, &outcome.time_safety.plan, sc.dt)
        .map_err(|e| input(anyhow::Error::msg(e)))?;
    let mut schedule = Box::new(paracord_shared::wire::Schedule::new());
    schedule
        .decode_from(&bytes)
        .map_err(|e| input(anyhow::anyhow!("the encoded schedule is invalid: {e}")))?;
    let sim = sc.sim.params(args.model);
    for f in script.inapplicable(args.model) {
        println!(
            "  note: {} faults do nothing to the {} model (its robots are always on their paths): ignored",
            f.kind.name(),
            args.model
        );
    }
    let t0 = Instant::now();
    let out = paracord_executor::lockstep::run(&schedule, &script, config, sim, args.seed);
    println!(
        "hil {} x {} ({} model): {} after {:.2} s (planned makespan {:.2} s, {:+.1}%), {} cycles in {:.2} s of real time",
        sc.name,
        script.name,
        args.model,
        out.ending,
        out.elapsed,
        out.makespan,
        (out.elapsed / out.makespan - 1.0) * 100.0,
        out.cycles,
        t0.elapsed().as_secs_f64()
    );
    println!(
        "  min clearance at true poses {:.4} m, max U_rep at true state {:.4} (U_max {})",
        out.min_clearance, out.max_u, sc.params.safety.u_max
    );
    println!("  holds {}", out.holds.len());
    for (cause, at, cycles) in &out.holds {
        println!("    at plan time {at:.2} s for {cycles} cycles: {cause}");
    }
    println!(
        "  trace hash {:016x} ({} lines)",
        out.hash,
        out.trace.lines().count()
    );
    if let Some(path) = &args.trace {
        export::write_atomic(path, &out.trace)
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(input)?;
    }
    let kills_executor = script
        .faults
        .iter()
        .any(|f| matches!(f.kind, paracord_executor::faults::Kind::KillExecutor));
    if args.cross_process && kills_executor {
        println!("  cross-process: skipped (kill-executor runs in one process or in real time)");
    } else if args.cross_process {
        let hash = hil_cross_process(&args, &names, &bytes, &sc.sim).map_err(input)?;
        let same = hash == out.hash;
        println!(
            "  cross-process trace hash {hash:016x}: {}",
            if same { "the same" } else { "DIFFERENT" }
        );
        if !same {
            return Err((
                EXIT_VIOLATION,
                anyhow::anyhow!("the cross-process trace differs from the in-process one"),
            ));
        }
    }
    let checked: Vec<&str> = paracord_executor::lockstep::PROPERTIES
        .iter()
        .map(|(tag, _)| *tag)
        .collect();
    println!(
        "  properties checked at the true poses: {}",
        checked.join(", ")
    );
    if out.violations.is_empty() {
        println!("  all properties held");
        Ok(())
    } else {
        for v in &out.violations {
            println!("  VIOLATED: {v}");
        }
        Err((
            EXIT_VIOLATION,
            anyhow::anyhow!("{} properties violated", out.violations.len()),
        ))
    }
}

/// The paracord-sim arguments that give `SimLimits::params` (numbers print exactly: the
/// cross-process run simulates the very same robots).
fn sim_flags(model: Model, limits: &SimLimits) -> Vec<String> {
    let mut v = vec!["--model".to_string(), model.name().to_string()];
    for (flag, value) in [
        ("--accel", limits.accel),
        ("--max-turn-rate", limits.max_turn_rate),
        ("--turn-accel", limits.turn_accel),
    ] {
        if let Some(x) = value {
            v.push(flag.into());
            v.push(x.to_string());
        }
    }
    v
}

/// Runs a hil case across processes and returns the executor's trace hash.
fn hil_cross_process(
    args: &HilArgs,
    names: &[String],
    bytes: &[u8],
    limits: &SimLimits,
) -> anyhow::Result<u64> {
    use std::process::{Command as Proc, Stdio};
    let exec_bin = sibling("paracord-exec")?;
    let sim_bin = sibling("paracord-sim")?;
    let fleet = format!("hil-{}", std::process::id());
    paracord_executor::transport::clean_stale_resources(&fleet);
    let offer = paracord_executor::transport::SchedulePublisher::offer(&fleet, bytes)?;
    let rate = args.rate.to_string();
    let seed = args.seed.to_string();
    let mut common: Vec<String> = vec![
        "--fleet".into(),
        fleet.clone(),
        "--rate".into(),
        rate,
        "--seed".into(),
        seed,
        "--lockstep".into(),
    ];
    if let Some(f) = &args.faults {
        common.push("--faults".into());
        common.push(f.display().to_string());
    }
    let mut children = Vec::new();
    for name in names {
        children.push(
            Proc::new(&sim_bin)
                .args(&common)
                .args(["--robot", name])
                .args(sim_flags(args.model, limits))
                .stdin(Stdio::null())
                .spawn()?,
        );
    }
    let mut exec = Proc::new(&exec_bin)
        .args(&common)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()?;
    let status = loop {
        if let Some(st) = exec.try_wait()? {
            break st;
        }
        offer.serve();
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let mut stdout = String::new();
    if let Some(mut out) = exec.stdout.take() {
        use std::io::Read as _;
        out.read_to_string(&mut stdout)?;
    }
    for c in &mut children {
        let t0 = Instant::now();
        while c.try_wait()?.is_none() && t0.elapsed().as_secs_f64() < 2.0 {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        if c.try_wait()?.is_none() {
            let _ = c.kill();
        }
        let _ = c.wait();
    }
    drop(offer);
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    anyhow::ensure!(
        status.success() || status.code() == Some(2),
        "the lockstep executor ended with {status}: {stdout}"
    );
    let hash = stdout
        .split_whitespace()
        .skip_while(|w| *w != "hash")
        .nth(1)
        .and_then(|h| u64::from_str_radix(h, 16).ok())
        .ok_or_else(|| anyhow::anyhow!("no trace hash in the executor's output: {stdout}"))?;
    Ok(hash)
}

fn run_gen(args: GenArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_planner::generate::{scenario, Layout};
    let layout = match args.layout {
        GenLayout::Warehouse => Layout::Warehouse,
        GenLayout::Intersection => Layout::Intersection,
    };
    let text = scenario(layout, args.robots, args.seed)
        .map_err(|e| (EXIT_INPUT, anyhow::anyhow!("--robots: {e}")))?;
    match &args.out {
        None => print!("{text}"),
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create {}", dir.display()))
                    .map_err(|e| (EXIT_INPUT, e))?;
            }
            export::write_atomic(path, &text)
                .with_context(|| format!("cannot write {}", path.display()))
                .map_err(|e| (EXIT_INPUT, e))?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

fn run_latency_peer(a: LatencyPeerArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_planner::latency::{self, Transport, Wake};
    let input = |e: latency::BenchError| (EXIT_INPUT, anyhow::Error::new(e));
    match a.role.as_str() {
        "floor" => {
            let wake = if a.wake == "waitset" {
                Wake::WaitSet
            } else {
                Wake::Busy
            };
            latency::floor_peer(&a.tag, wake, &a.ready).map_err(input)
        }
        "drivers" => {
            let transport = Transport::parse(&a.transport).ok_or_else(|| {
                (
                    EXIT_INPUT,
                    anyhow::anyhow!("unknown transport {}", a.transport),
                )
            })?;
            latency::drivers_peer(&latency::DriversArgs {
                transport,
                fleet: a.fleet,
                base_port: a.base_port,
                dir: a.dir,
                schedule: a
                    .schedule
                    .ok_or_else(|| (EXIT_INPUT, anyhow::anyhow!("--schedule is required")))?,
                rate_hz: a.rate,
                seconds: a.seconds,
                ready: a.ready,
                out: a
                    .out
                    .ok_or_else(|| (EXIT_INPUT, anyhow::anyhow!("--out is required")))?,
            })
            .map_err(input)
        }
        other => Err((EXIT_INPUT, anyhow::anyhow!("unknown peer role {other}"))),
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
    export::schedule_wire(&names, &out.space, &out.time_safety.plan, sc.dt)
        .map_err(anyhow::Error::msg)
}

fn range(values: &[f64]) -> String {
    let med = paracord_planner::bench::median(values.iter().copied()).unwrap_or(f64::NAN);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if values.len() > 1 {
        format!("{med:.1} [{lo:.1}-{hi:.1}]")
    } else {
        format!("{med:.1}")
    }
}

fn run_bench_latency(args: BenchLatencyArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_planner::latency::{self, DeliveryConfig, Transport, Wake};
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
    let transports: Vec<Transport> = args
        .transports
        .iter()
        .map(|t| {
            Transport::parse(t).ok_or_else(|| {
                input(anyhow::anyhow!(
                    "unknown transport {t:?}: use iceoryx2, udp or unix"
                ))
            })
        })
        .collect::<Result<_, _>>()?;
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
    let recorded = 1.0 - 1.0 / paracord_planner::latency::OWN_POLL_EVERY as f64;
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
    for &t in &transports {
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
    print_latency(&floors, &deliveries);
    if let Some(dir) = args.json.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create {}", dir.display()))
            .map_err(input)?;
    }
    let text = serde_json::to_string_pretty(&runs_json).unwrap_or_default();
    export::write_atomic(&args.json, &text)
        .with_context(|| format!("cannot write {}", args.json.display()))
        .map_err(input)?;
    println!("wrote {}", args.json.display());
    Ok(())
}

/// The busy-poll floor of one run: back to back, or paced at the control rate.
fn busy_floor(
    run: &[paracord_planner::latency::FloorResult],
    paced: bool,
) -> Option<&paracord_planner::latency::FloorResult> {
    run.iter()
        .find(|f| f.wake == paracord_planner::latency::Wake::Busy && f.paced_hz.is_some() == paced)
}

/// Per run, the p99 of configuration `k` (the summary `of` picks) over the one-way p99 of
/// that run's busy-poll floor, back to back or `paced`; runs without it are skipped.
fn p99_over_floor(
    floors: &[Vec<paracord_planner::latency::FloorResult>],
    deliveries: &[Vec<paracord_planner::latency::DeliveryResult>],
    k: usize,
    paced: bool,
    of: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> &paracord_planner::latency::Summary,
) -> Vec<f64> {
    deliveries
        .iter()
        .zip(floors)
        .filter_map(|(d, fl)| Some(of(&d[k]).p99_us / busy_floor(fl, paced)?.one_way.p99_us))
        .collect()
}

/// Per run, the p99 of configuration `k` (the summary `of` picks) over the one-way p99 of
/// the in-run floor measured during that same delivery run; runs without it are skipped.
fn p99_over_in_run(
    deliveries: &[Vec<paracord_planner::latency::DeliveryResult>],
    k: usize,
    of: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> &paracord_planner::latency::Summary,
) -> Vec<f64> {
    deliveries
        .iter()
        .filter(|d| d[k].drivers.in_run_floor.samples > 0)
        .map(|d| of(&d[k]).p99_us / d[k].drivers.in_run_floor.p99_us)
        .collect()
}

/// The p50, p99, p99.9 and max of configuration `k` (the summary `of` picks), each as the
/// median and range over the runs.
fn percentiles(
    deliveries: &[Vec<paracord_planner::latency::DeliveryResult>],
    k: usize,
    of: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> &paracord_planner::latency::Summary,
) -> [String; 4] {
    let col = |f: fn(&paracord_planner::latency::Summary) -> f64| {
        range(&deliveries.iter().map(|d| f(of(&d[k]))).collect::<Vec<_>>())
    };
    [
        col(|s| s.p50_us),
        col(|s| s.p99_us),
        col(|s| s.p999_us),
        col(|s| s.max_us),
    ]
}

fn print_latency(
    floors: &[Vec<paracord_planner::latency::FloorResult>],
    deliveries: &[Vec<paracord_planner::latency::DeliveryResult>],
) {
    let runs = floors.len();
    println!("latency benchmark: {runs} runs; medians over the runs [range]; microseconds");
    if let Some(d) = deliveries.first().and_then(|d| d.first()) {
        println!("executor real-time settings: {}", d.rt.join("; "));
    }
    println!();
    println!("floor: raw iceoryx2 publish-subscribe ping-pong, Setpoint payload, one way");
    println!(
        "{:<10} {:>8} {:>20} {:>20} {:>20} {:>20} {:>20}",
        "peer", "samples", "p50", "p99", "p99.9", "max", "round trip p50"
    );
    let paced = floors
        .first()
        .and_then(|r| busy_floor(r, true))
        .and_then(|f| f.paced_hz)
        .map_or("paced".to_string(), |hz| format!("paced {hz} Hz"));
    for (w, name) in ["busy-poll", "waitset", paced.as_str()].iter().enumerate() {
        let col = |f: &dyn Fn(&paracord_planner::latency::FloorResult) -> f64| {
            range(
                &floors
                    .iter()
                    .filter_map(|r| r.get(w))
                    .map(f)
                    .collect::<Vec<_>>(),
            )
        };
        println!(
            "{:<10} {:>8} {:>20} {:>20} {:>20} {:>20} {:>20}",
            name,
            floors
                .first()
                .and_then(|r| r.get(w))
                .map_or(0, |f| f.one_way.samples),
            col(&|f| f.one_way.p50_us),
            col(&|f| f.one_way.p99_us),
            col(&|f| f.one_way.p999_us),
            col(&|f| f.one_way.max_us),
            col(&|f| f.round_trip.p50_us)
        );
    }
    println!();
    println!("(paced: busy-poll, one ping per period at the highest rate, as long as a delivery run: the same background noise)");
    println!();
    println!("setpoint delivery: executor stamp to driver receive (all robots), and p99 over the busy-poll floor's one-way p99");
    println!("of the same run, back to back and paced, and over the in-run floor's (raw pings during this very delivery run)");
    println!("(seen: setpoints received of those sent; a driver that polls too late sees only the newer one;");
    println!(" send: the executor's time from the stamp until every setpoint and the status are written)");
    println!(
        "{:<9} {:>5} {:>3} {:>8} {:>7} {:>16} {:>16} {:>16} {:>16} {:>14} {:>14} {:>14} {:>16} {:>14}",
        "transport",
        "Hz",
        "m",
        "samples",
        "seen",
        "p50",
        "p99",
        "p99.9",
        "max",
        "p99 / floor",
        "p99 / paced",
        "p99 / in-run",
        "last - first p50",
        "send p50/p99"
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let c = &deliveries[0][k].config;
        let pick = |f: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> f64| {
            deliveries.iter().map(|d| f(&d[k])).collect::<Vec<_>>()
        };
        let ratio = p99_over_floor(floors, deliveries, k, false, &|d| &d.drivers.delivery);
        let ratio_paced = p99_over_floor(floors, deliveries, k, true, &|d| &d.drivers.delivery);
        let ratio_in_run = p99_over_in_run(deliveries, k, &|d| &d.drivers.delivery);
        let [p50, p99, p999, max] = percentiles(deliveries, k, &|d| &d.drivers.delivery);
        let spread = pick(&|d| d.drivers.last_robot.p50_us - d.drivers.first_robot.p50_us);
        let seen = pick(&|d| {
            100.0 * d.drivers.received as f64
                / ((d.jitter.cycles + d.alarm_cycles) as f64 * d.config.robots as f64).max(1.0)
        });
        println!(
            "{:<9} {:>5} {:>3} {:>8} {:>6.1}% {:>16} {:>16} {:>16} {:>16} {:>14} {:>14} {:>14} {:>16} {:>14}",
            c.transport.name(),
            c.rate_hz,
            c.robots,
            deliveries[0][k].drivers.delivery.samples,
            paracord_planner::bench::median(seen).unwrap_or(0.0),
            p50,
            p99,
            p999,
            max,
            range(&ratio),
            range(&ratio_paced),
            range(&ratio_in_run),
            range(&spread),
            format!(
                "{:.1}/{:.1}",
                paracord_planner::bench::median(pick(&|d| d.send.p50_us)).unwrap_or(0.0),
                paracord_planner::bench::median(pick(&|d| d.send.p99_us)).unwrap_or(0.0)
            )
        );
    }
    println!();
    println!("one driver's view: every {}th cycle one robot in turn is polled alone, as its own driver process would;", paracord_planner::latency::OWN_POLL_EVERY);
    println!(
        "(the table above includes the single drivers' process polling the other robots first)"
    );
    println!(
        "{:<9} {:>5} {:>3} {:>8} {:>16} {:>16} {:>16} {:>16} {:>14} {:>14} {:>14}",
        "transport",
        "Hz",
        "m",
        "samples",
        "p50",
        "p99",
        "p99.9",
        "max",
        "p99 / floor",
        "p99 / paced",
        "p99 / in-run"
    );
    for k in 0..n {
        let c = &deliveries[0][k].config;
        let ratio = p99_over_floor(floors, deliveries, k, false, &|d| &d.drivers.own_poll);
        let ratio_paced = p99_over_floor(floors, deliveries, k, true, &|d| &d.drivers.own_poll);
        let ratio_in_run = p99_over_in_run(deliveries, k, &|d| &d.drivers.own_poll);
        let [p50, p99, p999, max] = percentiles(deliveries, k, &|d| &d.drivers.own_poll);
        println!(
            "{:<9} {:>5} {:>3} {:>8} {:>16} {:>16} {:>16} {:>16} {:>14} {:>14} {:>14}",
            c.transport.name(),
            c.rate_hz,
            c.robots,
            deliveries[0][k].drivers.own_poll.samples,
            p50,
            p99,
            p999,
            max,
            range(&ratio),
            range(&ratio_paced),
            range(&ratio_in_run),
        );
    }
    println!();
    println!("in-run floor: raw iceoryx2 pings from a thread of the executor's process, one per period, half a period");
    println!(
        "after the cycles, busy-polled by the drivers' process during each delivery run; one way"
    );
    println!(
        "{:<9} {:>5} {:>3} {:>8} {:>16} {:>16} {:>16} {:>16}",
        "transport", "Hz", "m", "samples", "p50", "p99", "p99.9", "max"
    );
    for k in 0..n {
        let c = &deliveries[0][k].config;
        let [p50, p99, p999, max] = percentiles(deliveries, k, &|d| &d.drivers.in_run_floor);
        println!(
            "{:<9} {:>5} {:>3} {:>8} {:>16} {:>16} {:>16} {:>16}",
            c.transport.name(),
            c.rate_hz,
            c.robots,
            deliveries[0][k].drivers.in_run_floor.samples,
            p50,
            p99,
            p999,
            max,
        );
    }
    println!();
    println!("hold reaction: robot 0's fault feedback sent to every driver holding; target: one period + transport p99");
    println!(
        "(the fault raises the link's alarm and the executor holds at once, in an extra cycle;"
    );
    println!(" alarm cycles: those the executor ran, of the trials, run 1)");
    println!(
        "{:<9} {:>5} {:>3} {:>7} {:>16} {:>16} {:>16} {:>12} {:>12}",
        "transport", "Hz", "m", "trials", "p50", "p99", "max", "target", "alarm cycles"
    );
    for k in 0..n {
        let c = &deliveries[0][k].config;
        let pick = |f: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> f64| {
            deliveries.iter().map(|d| f(&d[k])).collect::<Vec<_>>()
        };
        let mut p99 = pick(&|d| d.drivers.delivery.p99_us);
        p99.sort_by(f64::total_cmp);
        println!(
            "{:<9} {:>5} {:>3} {:>7} {:>16} {:>16} {:>16} {:>12.0} {:>12}",
            c.transport.name(),
            c.rate_hz,
            c.robots,
            deliveries[0][k].drivers.hold_reaction.samples,
            range(&pick(&|d| d.drivers.hold_reaction.p50_us)),
            range(&pick(&|d| d.drivers.hold_reaction.p99_us)),
            range(&pick(&|d| d.drivers.hold_reaction.max_us)),
            1e6 / c.rate_hz + p99[p99.len() / 2],
            deliveries[0][k].alarm_cycles
        );
    }
    println!();
    println!("loop jitter: lateness of cycle starts (cyclictest: min, avg, max), and the executor's cycle time p99");
    println!(
        "{:<9} {:>5} {:>3} {:>7} {:>12} {:>12} {:>14} {:>10} {:>14}  histogram <5/10/20/50/100/200/500/1000/more us (run 1)",
        "transport", "Hz", "m", "cycles", "min", "avg", "max", "overruns", "cycle p99"
    );
    for k in 0..n {
        let c = &deliveries[0][k].config;
        let pick = |f: &dyn Fn(&paracord_planner::latency::DeliveryResult) -> f64| {
            deliveries.iter().map(|d| f(&d[k])).collect::<Vec<_>>()
        };
        let hist: Vec<String> = deliveries[0][k]
            .jitter
            .histogram
            .iter()
            .map(|(_, c)| c.to_string())
            .collect();
        println!(
            "{:<9} {:>5} {:>3} {:>7} {:>12} {:>12} {:>14} {:>10} {:>14}  {}",
            c.transport.name(),
            c.rate_hz,
            c.robots,
            deliveries[0][k].jitter.cycles,
            range(&pick(&|d| d.jitter.min_us)),
            range(&pick(&|d| d.jitter.avg_us)),
            range(&pick(&|d| d.jitter.max_us)),
            range(&pick(&|d| d.overruns as f64)),
            range(&pick(&|d| d.cycle.p99_us)),
            hist.join("/")
        );
    }
}

fn progress_bar(total: u64) -> indicatif::ProgressBar {
    indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    )
}

fn run_bench_scale(args: BenchScaleArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_planner::bench;
    use paracord_planner::figures::scaling;
    use paracord_planner::generate::Layout;
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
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
    .map_err(|e| input(anyhow::anyhow!(e)))?;
    bar.finish_and_clear();
    println!(
        "scaling: generated scenarios (seed 1), medians over planner seeds 1..={}, {} threads",
        args.seeds,
        rayon::current_num_threads()
    );
    println!(
        "{:<13} {:>6} {:>6} {:>6} {:>10} {:>9} {:>10} {:>8} {:>8} {:>9} {:>9}",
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
        "verified"
    );
    for r in &rows {
        println!(
            "{:<13} {:>6} {:>6} {:>6} {:>10.1} {:>9.1} {:>10} {:>7}% {:>8.0} {:>9.0} {:>6}/{}",
            r.layout,
            r.robots,
            r.meeting_pairs,
            r.row.samples,
            r.row.plan_ms,
            r.row.peak_bytes / 1e6,
            fmt_opt(r.row.time_only_makespan, 3),
            fmt_opt(r.row.over_lower_bound_percent, 1),
            r.row.vertices,
            r.row.checked,
            r.row.verified,
            r.row.runs.len()
        );
    }
    println!("(pairs: robot pairs whose paths meet; over LB: time-only makespan over the slowest robot alone at top speed)");
    if let Some(dir) = args.json.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create {}", dir.display()))
            .map_err(input)?;
    }
    let text = serde_json::to_string_pretty(&rows).unwrap_or_default();
    export::write_atomic(&args.json, &text)
        .with_context(|| format!("cannot write {}", args.json.display()))
        .map_err(input)?;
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
            EXIT_VIOLATION,
            anyhow::anyhow!("{unverified} runs found no plan or a plan that failed the check"),
        ));
    }
    Ok(())
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

fn run_bench_planner(args: BenchPlannerArgs) -> Result<(), (u8, anyhow::Error)> {
    use paracord_planner::bench;
    let input = |e: anyhow::Error| (EXIT_INPUT, e);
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
    if let Some(dir) = args.json.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create {}", dir.display()))
            .map_err(input)?;
    }
    let text = serde_json::to_string_pretty(&all).unwrap_or_default();
    export::write_atomic(&args.json, &text)
        .with_context(|| format!("cannot write {}", args.json.display()))
        .map_err(input)?;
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
    println!(
        "  {:>7} {:>10} {:>9} {:>9} {:>10} {:>8} {:>8} {:>8} {:>9} {:>9}",
        "n",
        "makespan",
        "gap t[%]",
        "gap J[%]",
        "plan [ms]",
        "verts",
        "cands",
        "checked",
        "peak [MB]",
        "verified"
    );
    for r in &b.rows {
        let mark = if r.samples == b.default_samples {
            "*"
        } else {
            " "
        };
        println!(
            " {mark}{:>7} {:>10} {:>9} {:>9} {:>10.1} {:>8.0} {:>8.0} {:>8.0} {:>9.1} {:>7}/{}",
            r.samples,
            fmt_opt(r.time_only_makespan, 3),
            fmt_opt(r.time_only_gap_percent, 2),
            fmt_opt(r.time_safety_gap_percent, 2),
            r.plan_ms,
            r.vertices,
            r.candidates,
            r.checked,
            r.peak_bytes / 1e6,
            r.verified,
            r.runs.len()
        );
    }
    println!("  (* the scenario's own sample count; gap J: makespan + mu * safety cost)");
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(args) => run_plan(args),
        Command::Report(args) => run_report(args),
        Command::Publish(args) => run_publish(args),
        Command::Demo(args) => run_demo(args),
        Command::Hil(args) => run_hil(args),
        Command::Bench(BenchCommand::Planner(args)) => run_bench_planner(args),
        Command::Bench(BenchCommand::Scale(args)) => run_bench_scale(args),
        Command::Bench(BenchCommand::Latency(args)) => run_bench_latency(args),
        Command::Bench(BenchCommand::LatencyPeer(args)) => run_latency_peer(args),
        Command::Gen(args) => run_gen(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((code, e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(code)
        }
    }
}
