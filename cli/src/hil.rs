//! `paracord hil`: one hardware-in-the-loop case in lockstep, with a fault script.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use paracord_executor::exit::Exit;
use paracord_executor::sim::Model;
use paracord_planner::budget::Budget;
use paracord_planner::export;
use paracord_planner::scenario::Scenario;
use paracord_shared::limits;

use crate::flags::in_range;
use crate::sim_setup::{sim_flags, sim_params};
use crate::Outcome;

#[derive(Args)]
pub(crate) struct HilArgs {
    /// The scenario.
    scenario: PathBuf,
    /// The fault script (see config/faults/README.md); default: no fault.
    #[arg(long)]
    faults: Option<PathBuf>,
    /// Seed of the simulated noise: any integer from 0 to 2^64 - 1.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Control rate, Hz, in [1, 1000] (also the simulated drivers' step); default: the
    /// --config file's rate_hz, else 100.
    #[arg(long)]
    rate: Option<f64>,
    /// The executor's runtime settings (as `paracord-exec --config`; see
    /// config/runtime/executor.toml for every key and its default): for example a longer
    /// feedback_timeout for robots that report at 10 Hz.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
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
    /// Record the run as an MCAP file for Foxglove (the channels of `paracord-exec
    /// --record`, on the lockstep clock from 0).
    #[arg(long, value_name = "FILE.mcap")]
    record: Option<PathBuf>,
    /// The planner whose time + safety plan runs: orders (passing orders at the conflicts,
    /// as `paracord plan` picks it: each robot timed on its own or the fleet ramped as
    /// one) or prm (the paper's roadmap, as `paracord plan --method prm`).
    #[arg(long, value_enum, default_value = "orders")]
    method: HilMethod,
    /// Stop planning after this many seconds, in (0, 86400], and run the best plan found
    /// so far (as `paracord plan --time-limit`; for large fleets). A plan cut short depends
    /// on the machine's speed, so the run and its trace hash are repeatable only without it.
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// How plan time runs: reschedule (each robot on its own plan time, waiting only where
    /// the plan has it let another pass first, up to that one's progress; a conflict at
    /// which a robot waits for one far behind is passed in the other order where that is
    /// predicted to gain), orders (the same, the plan's orders kept) or clock (one plan
    /// time for the fleet: any robot's lag slows all); default: the --config file's
    /// execution, else reschedule.
    #[arg(long, value_enum)]
    execution: Option<paracord_executor::control::Execution>,
    /// Run a cell's missions instead of one plan: SCENARIO is then a cell (a fleet on a
    /// route map, see config/cells/README.md) and FILE its missions. Each mission is planned
    /// into the running fleet as a schedule revision that takes over 0.5 s after it is
    /// planned; prints `missions: C of N completed`, the throughput per hour and the mission
    /// time over the same drive alone (p50, p95), and every property broken at the true
    /// poses. Exit code 4 when a property broke or a mission did not complete.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["cross_process", "record", "method", "time_limit"])]
    missions: Option<PathBuf>,
}

/// The planners `paracord hil` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum HilMethod {
    /// Passing orders at the conflicts.
    Orders,
    /// The paper's roadmap method.
    Prm,
}

impl HilMethod {
    /// The method's name on the command line.
    pub(crate) fn name(self) -> &'static str {
        match self {
            HilMethod::Prm => "prm",
            HilMethod::Orders => "orders",
        }
    }
}

/// The robots' names, the encoded schedule and the schedule decoded.
pub(crate) type Planned = (Vec<String>, Vec<u8>, Box<paracord_shared::wire::Schedule>);

/// The scenario's time + safety plan as the executor reads it: the robots' names, the
/// encoded schedule and the schedule decoded. Exit 3 without a plan, 1 if it does not
/// encode.
pub(crate) fn planned_schedule(
    sc: &Scenario,
    method: HilMethod,
) -> Result<Planned, (Exit, anyhow::Error)> {
    planned_within(sc, method, &Budget::unlimited()).map(|(planned, _)| planned)
}

/// [`planned_schedule`] within `budget`, and what the budget cut short (empty when
/// nothing).
pub(crate) fn planned_within(
    sc: &Scenario,
    method: HilMethod,
    budget: &Budget,
) -> Result<(Planned, Vec<String>), (Exit, anyhow::Error)> {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let no_plan = |e: anyhow::Error| (Exit::NoPlan, e);
    let outcome = match method {
        HilMethod::Prm => paracord_planner::plan_within(sc, budget, &mut |_| {})
            .map_err(|e| no_plan(anyhow::Error::new(e)))?,
        HilMethod::Orders => {
            paracord_planner::plan_orders(
                sc,
                paracord_planner::orders::Objective::Makespan,
                budget,
                &mut |_| {},
            )
            .map_err(|e| no_plan(anyhow::Error::new(e)))?
            .0
        }
    };
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let bytes = export::schedule_wire(
        &names,
        &outcome.space,
        &sc.accel_limits(),
        &outcome.time_safety.profile,
        sc.dt,
    )
    .map_err(|e| input(anyhow::Error::new(e)))?;
    let mut schedule = paracord_shared::wire::Schedule::boxed();
    schedule
        .decode_from(&bytes)
        .map_err(|e| input(anyhow::anyhow!("the encoded schedule is invalid: {e}")))?;
    Ok(((names, bytes, schedule), outcome.cut_short))
}

pub(crate) fn run(args: HilArgs) -> Outcome {
    use paracord_executor::faults::{self, FaultScript};
    let input = |e: anyhow::Error| (Exit::Input, e);
    let mut config = match &args.config {
        Some(f) => {
            paracord_executor::settings::load(f)
                .map_err(|e| input(e.into()))?
                .0
        }
        None => paracord_executor::control::Config::default(),
    };
    if let Some(rate) = args.rate {
        in_range("rate", rate, limits::RATE_HZ, " Hz").map_err(input)?;
        config.set_rate(rate);
    }
    if let Some(e) = args.execution {
        config.execution = e;
    }
    if let Some(file) = &args.missions {
        return run_missions(&args, file, config);
    }
    let rate = config.rate_hz;
    let budget = match args.time_limit {
        None => Budget::unlimited(),
        Some(t) => {
            in_range("time-limit", t, limits::WAIT, " s").map_err(input)?;
            Budget::of(std::time::Duration::from_secs_f64(t))
        }
    };
    let sc = Scenario::load(&args.scenario).map_err(|e| input(e.into()))?;
    let robots: Vec<&str> = sc.robots.iter().map(|r| r.name.as_str()).collect();
    let script = match &args.faults {
        Some(f) => faults::load_for(f, &robots).map_err(|e| input(e.into()))?,
        None => FaultScript::none(),
    };
    config.validate().map_err(|e| input(e.into()))?;
    // A robot of the runtime file's [robots] tables that the scenario does not have.
    config
        .check_robots(&robots)
        .map_err(|e| input(anyhow::anyhow!(e.in_file(args.config.as_deref(), &robots))))?;
    let planning = Instant::now();
    eprintln!(
        "planning {} ({} robots, {}) ...",
        sc.name,
        sc.robots.len(),
        args.method.name()
    );
    let ((names, bytes, schedule), cut_short) = planned_within(&sc, args.method, &budget)?;
    println!(
        "planned {} ({} robots, {}) in {:.1} s{}",
        sc.name,
        sc.robots.len(),
        args.method.name(),
        planning.elapsed().as_secs_f64(),
        if cut_short.is_empty() {
            String::new()
        } else {
            format!(
                "; cut short by --time-limit: {} (the best plan found in time runs)",
                cut_short.join("; ")
            )
        }
    );
    let sim = sim_params(&sc.sim, args.model);
    for f in script.inapplicable(args.model) {
        println!(
            "  note: {} faults do nothing to the {} model (its robots are always on their paths): ignored",
            f.kind.name(),
            args.model
        );
    }
    let t0 = Instant::now();
    let out = match &args.record {
        None => paracord_executor::lockstep::run(&schedule, &script, config, sim, args.seed),
        Some(path) => {
            let (out, trace) = paracord_executor::lockstep::run_recording(
                &schedule, &script, config, sim, args.seed,
            );
            let n = paracord_executor::record::write_mcap_file(path, &schedule, &trace, 0)
                .map_err(|e| input(anyhow::Error::new(e).context(format!("{}", path.display()))))?;
            println!(
                "  recorded {} cycles ({n} messages) to {}",
                trace.rows(),
                path.display()
            );
            out
        }
    };
    println!(
        "hil {} x {} ({} model, {} plan, {} execution): {} after {:.2} s (planned makespan {:.2} s, {:+.1}%), {} cycles in {:.2} s of real time",
        sc.name,
        script.name,
        args.model,
        args.method.name(),
        config.execution.name(),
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
    print_arrivals(&schedule.names, &out);
    let (records, count) = &out.reschedules;
    if *count > 0 {
        println!("  reschedules {count} (conflicts passed in the other order than the plan's)");
        for r in records {
            println!(
                "    at plan time {:.2} s: {} conflict{} flipped, predicted arrivals {:.1} -> {:.1} robot-seconds (gain {:.1}), decided in {:.0} ms",
                r.plan_time,
                r.flips,
                if r.flips == 1 { "" } else { "s" },
                r.keep,
                r.new,
                r.keep - r.new,
                r.took * 1e3
            );
        }
    }
    println!("  holds {}", out.holds.len());
    for h in &out.holds {
        println!(
            "    at plan time {:.2} s for {} cycles: {}",
            h.plan_time,
            h.cycles,
            h.describe(&schedule.names)
        );
    }
    print_innovations(&schedule.names, &out.innovations);
    if !out.cycle_ns.is_empty() {
        let mut ns = out.cycle_ns.clone();
        ns.sort_unstable();
        let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize] as f64 / 1e3;
        println!(
            "  executor decision (Executor::cycle alone, wall time here) p50 {:.1} us, p99 {:.1} us, max {:.1} us (period {:.0} us)",
            at(0.5),
            at(0.99),
            at(1.0),
            1e6 / rate
        );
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
        let hash = paracord_executor::orchestrate::cross_process(
            &paracord_executor::orchestrate::CrossProcess {
                schedule: &bytes,
                robots: &names,
                sim_args: &sim_flags(args.model, &sc.sim),
                rate_hz: rate,
                seed: args.seed,
                faults: args.faults.as_deref(),
                config: args.config.as_deref(),
                execution: args.execution,
            },
        )
        .map_err(|e| {
            use paracord_executor::orchestrate::OrchestrateError as E;
            let exit = match &e {
                E::Lockstep { status, .. } => Exit::of_child(*status),
                E::NoHash { .. } => Exit::ChildFailed,
                _ => Exit::Input,
            };
            (exit, anyhow::Error::new(e))
        })?;
        if paracord_executor::runner::stop_requested() {
            return Err((Exit::Stopped, anyhow::anyhow!("stopped by a signal")));
        }
        let same = hash == out.hash;
        println!(
            "  cross-process trace hash {hash:016x}: {}",
            if same { "the same" } else { "DIFFERENT" }
        );
        if !same {
            return Err((
                Exit::Violation,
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
            Exit::Violation,
            anyhow::anyhow!("{} properties violated", out.violations.len()),
        ))
    }
}

/// Each robot's arrival against the plan (all robots up to 16, else the latest ones) and
/// the robot-seconds lost.
fn print_arrivals<N: AsRef<str>>(names: &[N], out: &paracord_executor::lockstep::Outcome) {
    let late: Vec<(usize, f64)> = out
        .arrivals
        .iter()
        .zip(&out.planned_arrivals)
        .map(|(&a, &p)| a - p)
        .enumerate()
        .collect();
    let never = out.arrivals.iter().filter(|a| a.is_infinite()).count();
    println!(
        "  robot-seconds lost against the plan {:.1} (over {} robots; {} later than planned by more than 0.1 s{})",
        out.robot_seconds_lost(),
        late.len(),
        late.iter().filter(|(_, d)| *d > 0.1).count(),
        if never > 0 {
            format!(", {never} never arrived")
        } else {
            String::new()
        }
    );
    let mut shown = late.clone();
    if shown.len() > 16 {
        shown.sort_by(|a, b| b.1.total_cmp(&a.1));
        shown.truncate(8);
        println!("  the 8 latest arrivals:");
    }
    let line: Vec<String> = shown
        .iter()
        .map(|&(i, d)| {
            let name = names.get(i).map(|n| n.as_ref()).unwrap_or("?");
            if d.is_finite() {
                format!("{name} {:.2} s ({d:+.2})", out.arrivals[i])
            } else {
                format!("{name} never")
            }
        })
        .collect();
    for chunk in line.chunks(4) {
        println!("    arrived: {}", chunk.join(", "));
    }
}

/// Each robot's reports against the executor's estimate of it (all robots up to 16, else
/// the fleet's totals and the robots that relocalised or were lost).
fn print_innovations<N: AsRef<str>>(
    names: &[N],
    innovations: &[paracord_shared::estimate::Innovations],
) {
    println!(
        "  localisation (each robot's reports against its estimate: fused, outliers, relocalised, lost; mean NIS, about 2 for noise as stated; RMS innovation; the estimate's largest sigma):"
    );
    let line = |name: &str, i: &paracord_shared::estimate::Innovations| {
        println!(
            "    {name}: {} fused, {} outliers, {} relocalised, {} lost; NIS {:.2}, RMS {:.4} m, sigma up to {:.4} m",
            i.accepted,
            i.outliers,
            i.relocalisations,
            i.lost,
            i.mean_nis(),
            i.rms(),
            i.sigma_max
        )
    };
    let named = names.iter().map(|n| n.as_ref()).zip(innovations);
    if innovations.len() <= 16 {
        named.for_each(|(n, i)| line(n, i));
        return;
    }
    let mut all = paracord_shared::estimate::Innovations::default();
    for i in innovations {
        all.accepted += i.accepted;
        all.outliers += i.outliers;
        all.relocalisations += i.relocalisations;
        all.lost += i.lost;
        all.nis_sum += i.nis_sum;
        all.square_sum += i.square_sum;
        all.sigma_max = all.sigma_max.max(i.sigma_max);
    }
    line(&format!("all {} robots", innovations.len()), &all);
    named
        .filter(|(_, i)| i.relocalisations > 0 || i.lost > 0)
        .for_each(|(n, i)| line(n, i));
}

/// `paracord hil CELL --missions FILE`: the cell's missions in lockstep.
fn run_missions(
    args: &HilArgs,
    file: &std::path::Path,
    config: paracord_executor::control::Config,
) -> Outcome {
    use paracord_executor::faults::{self, FaultScript};
    let input = |e: anyhow::Error| (Exit::Input, e);
    let cell =
        paracord_planner::io::cell::Cell::load(&args.scenario).map_err(|e| input(e.into()))?;
    let missions =
        paracord_planner::io::missions::load(file, &cell).map_err(|e| input(e.into()))?;
    let robots: Vec<&str> = cell.vehicles.iter().map(|v| v.name.as_str()).collect();
    let script = match &args.faults {
        Some(f) => faults::load_for(f, &robots).map_err(|e| input(e.into()))?,
        None => FaultScript::none(),
    };
    config.validate().map_err(|e| input(e.into()))?;
    config
        .check_robots(&robots)
        .map_err(|e| input(anyhow::anyhow!(e.in_file(args.config.as_deref(), &robots))))?;
    let sim = sim_params(&cell.sim, args.model);
    let (name, n) = (cell.name.clone(), missions.len());
    eprintln!(
        "running {n} missions of {name} ({} robots) in lockstep ...",
        robots.len()
    );
    let started = Instant::now();
    let run = crate::lifelong::run(cell, missions, &script, config, sim, args.seed)
        .map_err(|e| input(anyhow::anyhow!("{}: {e}", args.scenario.display())))?;
    let s = &run.summary;
    println!(
        "hil {name} x {} ({} model, {} execution): {} missions in {:.1} s of run time, {} revisions, {:.1} s of real time",
        script.name,
        args.model,
        run.execution.name(),
        n,
        run.elapsed,
        run.revisions,
        started.elapsed().as_secs_f64()
    );
    println!(
        "missions: {} of {} completed, {:.0} per hour; over free drive p50 {:.3} p95 {:.3} (worst {:.3})",
        s.completed, s.total, s.per_hour, s.over_free_p50, s.over_free_p95, s.over_free_max
    );
    println!(
        "true poses: min clearance {:.4} m, max U_rep {:.3}; {} holds",
        run.min_clearance, run.max_u, run.holds
    );
    for w in &s.waits {
        println!("  {w}");
    }
    for r in &run.refused {
        println!("  refused: {r}");
    }

    println!("trace hash {:016x}", run.hash);
    if let Some(path) = &args.trace {
        crate::flags::write_output(path, &run.trace).map_err(input)?;
    }
    if run.violations.is_empty() && s.completed == s.total {
        println!("all properties held");
        Ok(())
    } else {
        for v in &run.violations {
            println!("  violated: {v}");
        }
        Err((
            Exit::Violation,
            anyhow::anyhow!(
                "{} properties broken, {} of {} missions completed",
                run.violations.len(),
                s.completed,
                s.total
            ),
        ))
    }
}
