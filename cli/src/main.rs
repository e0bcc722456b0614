//! `paracord`: the command line of paracord. One module per subcommand; the work is in
//! the libraries (`paracord_planner` plans, `paracord_executor` runs, simulates and
//! measures). Every failure ends with a code of the one table in
//! [`paracord_executor::exit`].

mod bench;
mod cell;
mod demo;
mod experiment;
mod flags;
mod gen;
mod hil;
mod lifelong;
mod plan;
mod publish;
mod report;
mod ros2_setup;
mod sim_setup;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use paracord_executor::exit::Exit;

use bench::latency::{BenchLatencyArgs, LatencyPeerArgs};
use bench::planner::BenchPlannerArgs;
use bench::scale::BenchScaleArgs;
use bench::tracking::BenchTrackingArgs;
use demo::DemoArgs;
use gen::GenArgs;
use hil::HilArgs;
use plan::PlanArgs;
use publish::PublishArgs;
use report::ReportArgs;

#[global_allocator]
static ALLOC: paracord_planner::meter::Metered = paracord_planner::meter::Metered;

/// What a subcommand returns: done, or its ending on the exit code table and why.
type Outcome = Result<(), (Exit, anyhow::Error)>;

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
    /// The paper's experiment (section 7): the plan against reactive robots, in simulation.
    ///
    /// Case 1, planned: the time + safety plan executed in lockstep by the executor and
    /// simulated unicycle drivers. Case 2, reactive: no plan; the first robot drives
    /// straight to its goal at top speed, every other one follows its path and avoids the
    /// robots in front of it with ARIA's front-avoid behaviour (eq. 19, the scenario's
    /// reactive keys), leaving its path and coming back (with --all-reactive the first
    /// too). Prints each robot's arrival, the distance it drove and how far it strayed from
    /// its path, the smallest distance between two footprints, the first contact, and the
    /// ratio of the two cases' times, and draws OUT/experiment-NAME.svg/png (trajectories,
    /// distance over time). Deterministic. Exit code 1: bad input; 3: no plan; 4: the
    /// planned case broke a property.
    Experiment(experiment::ExperimentArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Write a generated scenario: a warehouse grid, a row of crossroads, a star of lines,
    /// crossing corridors or a dense warehouse, 2 to 128 robots.
    ///
    /// warehouse: half the robots drive east along aisles 2.5 m apart, the others north
    /// along cross aisles, every east-bound robot crossing every north-bound one.
    /// intersection: four-way crossroads 40 m apart, up to four robots each (east, west,
    /// north, south). The next three make coordination hard. star: every robot on its own
    /// straight line through one central area, each reaching the centre 0.5 to 1.5 s after
    /// the one before. crossing-corridors: narrow two-way corridors 6 m apart (lanes 0.9 m
    /// apart); each robot leaves a parking bay, turns at a crossing into another corridor
    /// and parks off it; a larger AGV (0.9 x 0.6 m) among the footprints.
    /// dense-warehouse: aisles 1.6 m apart, starts timed so that the two robots of each
    /// crossing reach it within about a second of each other. Starts, speeds, footprints
    /// and routes vary with the seed; every start and goal lies off the other paths, so a
    /// plan always exists.
    Gen(GenArgs),
    /// Check a cell (a fleet on a route map) and, with --missions, its missions; print
    /// its robots, the routes between its stations and its missions, and draw its map.
    ///
    /// The scenario names its map (map = "FILE.map.toml", relative to the scenario) and
    /// gives every robot a start station. Prints the map's size, where each robot starts,
    /// the length of the route from every station to every other (the shortest along the
    /// lanes, corners rounded, never through a station), and with --missions how many each
    /// robot has and how long their routes are; draws OUT/cell-NAME.svg and .png. Exit code
    /// 0: the cell (and the missions) are usable; 1: bad input, the message names the file,
    /// the line and the key.
    Cell(cell::CellArgs),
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
    /// Every coordination method side by side against a lower bound: the delay plan
    /// (longest drive first), first come first served reservation of each conflict zone,
    /// the paper's roadmap (prm), passing orders minimising the makespan and the sum of
    /// arrival times, and passing orders with ten times the effort.
    ///
    /// On scenario files and on generated scenarios over layout seeds 1 to N (`--gen
    /// star:6,dense-warehouse:16`). Prints every run (makespan and sum of arrival times at
    /// top speeds, their gaps to the lower bound and to the best plan any method found,
    /// planning time, the independent check) and the medians over the seeds, and writes
    /// every run to a JSON file.
    Methods(bench::methods::BenchMethodsArgs),
    /// How planning time and memory grow with the fleet: generated warehouse and
    /// intersection scenarios (see `paracord gen`) of 4 to 32 robots at several sample
    /// counts, every plan checked at ten times the planner's resolution.
    ///
    /// Prints a table (medians over the seeds), writes every run to a JSON file and draws
    /// time and peak heap against the number of robots.
    Scale(BenchScaleArgs),
    /// How closely the simulated robots follow their plans: for each scenario, the plan
    /// that jumps and the acceleration-limited plan (the scenario's own limits, or
    /// `--accel`/`--decel` for robots without), each run nominally in lockstep with the very
    /// same simulated robots (each with its limited plan's limits).
    ///
    /// Prints a table: planning time, planned makespan and its lower bound (each robot
    /// alone on its trapezoid), the run's duration, the true tracking error's p50, p99 and
    /// maximum over every robot and cycle, holds, the share of cycles the executor slowed
    /// plan time because robots lagged, and the true clearance over the margin.
    Tracking(BenchTrackingArgs),
    /// What one robot's delay costs the fleet under each way of running plan time: one
    /// plan clock, passing orders, and rescheduling.
    ///
    /// For each scenario the passing-orders plan is made once; the robot that passes first
    /// at the most conflicts is delayed: stalls of 5 to 20 s before, in and after its
    /// first such conflict, half speed, and its reports lost for 3 s (a driver that dies
    /// and is restarted). Prints, per case and way, the robot-seconds lost against the
    /// plan (and their share of one clock's), the makespan, holds, reschedules and the true
    /// clearance over the margin; then each way's total. Exit code 4 if a run broke a
    /// property. About a minute with the defaults; --generate dense-warehouse:100:1 adds a
    /// 100-robot fleet (several minutes).
    Delays(bench::delays::BenchDelaysArgs),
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
    /// ROS 2 robots: how old a command is when the robot's node takes it, from the
    /// executor's send stamp through the bridge and DDS, over loopback and across a veth
    /// link between two network namespaces (clean, 1% loss, 50 ms each way, both).
    ///
    /// Each configuration is a whole `paracord demo --ros2` run with TwistStamped commands
    /// (every process on this machine: one clock). Prints the medians over the runs of the
    /// p50, p99 and maximum age, the commands taken, and the executor's holds. The
    /// namespace rows need root, iproute2 and nftables (skipped, saying why, without).
    /// About 3 minutes a run with the paper experiment.
    Ros2(bench::ros2::BenchRos2Args),
    /// The other end of `bench latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(LatencyPeerArgs),
}

fn main() -> ExitCode {
    // Output piped into a reader that stops early (`paracord hil ... | head`) ends the
    // process quietly, as it does other command-line tools, instead of a panic on the
    // write. Rust ignores SIGPIPE by default; this restores the default action.
    // SAFETY: at the very start of main, before any thread exists; SIG_DFL is valid.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A bad flag is bad input (1) like any other; clap's own 2 means "stopped" here.
    let cli: Cli = match paracord_executor::runner::parse_args() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Plan(args) => plan::run(args),
        Command::Report(args) => report::run(args),
        Command::Publish(args) => publish::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Hil(args) => hil::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Bench(BenchCommand::Planner(args)) => bench::planner::run(args),
        Command::Bench(BenchCommand::Methods(args)) => bench::methods::run(args),
        Command::Bench(BenchCommand::Scale(args)) => bench::scale::run(args),
        Command::Bench(BenchCommand::Tracking(args)) => bench::tracking::run(args),
        Command::Bench(BenchCommand::Delays(args)) => bench::delays::run(args),
        Command::Bench(BenchCommand::Latency(args)) => bench::latency::run(args),
        Command::Bench(BenchCommand::Ros2(args)) => bench::ros2::run(args),
        Command::Bench(BenchCommand::LatencyPeer(args)) => bench::latency::run_peer(args),
        Command::Gen(args) => gen::run(args),
        Command::Cell(args) => cell::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((exit, e)) => {
            eprintln!("error: {e:#}");
            exit.into()
        }
    }
}
