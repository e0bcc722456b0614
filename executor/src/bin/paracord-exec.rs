//! `paracord-exec`: the real-time executor process of a fleet.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use paracord_executor::clock::{Clock, MonotonicClock};
use paracord_executor::control::{Config, Executor};
use paracord_executor::exit::Exit;
use paracord_executor::runner::{
    apply_rt, sleep_until_or_stop, stop_on_signals, stop_requested, summary, time_limit, Ending,
    Loop, RtSettings,
};
use paracord_executor::settings::{cpu_flag, flag_in};
use paracord_executor::transport::{clean_stale_resources, receive_schedule, ExecutorPorts};
use paracord_shared::limits;
use paracord_shared::wire::Schedule;

/// Follows the fleet's schedule in real time: streams setpoints to every robot's driver,
/// reads their feedback, and slows or holds the fleet when a robot lags, feedback fails
/// or risk grows. A driver reporting a fault wakes it between cycles (the fleet's alarm),
/// so that hold goes out at once.
///
/// Every number has a range (below, and in config/runtime/executor.toml for the settings
/// file); a value outside it is refused with exit code 1, naming the flag or the file,
/// line and key. SIGINT and SIGTERM are honoured at any point, also while waiting for the
/// schedule or the drivers, within about 10 ms at any rate: the robots are commanded to
/// stop and the process exits with code 2.
///
/// Exit codes (the table in the README): 0 finished, 1 bad input (also a bad flag or settings
/// file), 2 stopped by a signal, 5 timed out or a driver stopped answering.
#[derive(Parser)]
#[command(name = "paracord-exec", version)]
struct Args {
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// Runtime settings file (see config/runtime/executor.toml for every key and its default).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Control rate, Hz, in [1, 1000] [default 100].
    #[arg(long, value_parser = flag_in(limits::RATE_HZ, "Hz"))]
    rate: Option<f64>,
    /// How long to wait for a schedule, s, in (0, 86400].
    #[arg(long, default_value_t = 10.0, value_parser = flag_in(limits::WAIT, "s"))]
    schedule_timeout: f64,
    /// How long to wait for every driver's first feedback, s, in (0, 86400].
    #[arg(long, default_value_t = 10.0, value_parser = flag_in(limits::WAIT, "s"))]
    driver_timeout: f64,
    /// Tracking error beyond which plan time slows, m, in (0, 10] (it stops at twice this)
    /// [default 0.1].
    #[arg(long, value_parser = flag_in(limits::TOLERANCE, "m"))]
    lag_tolerance: Option<f64>,
    /// How plan time runs: reschedule (each robot on its own plan time, waiting only where
    /// the plan has it let another pass first; a conflict at which a robot waits for one
    /// far behind is passed in the other order where that gains), orders (the same
    /// without changing orders) or clock (one plan time for the fleet: any robot's lag
    /// slows all) [default: the --config file's execution, else reschedule].
    #[arg(long, value_enum)]
    execution: Option<paracord_executor::control::Execution>,
    /// Feedback older than this holds its robot (alone with passing orders, the fleet with
    /// one plan clock or before the run starts), s, in [0.002, 10] and at least two
    /// control periods [default: 0.1 or two periods, whichever is longer].
    #[arg(long, value_parser = flag_in(limits::FEEDBACK_TIMEOUT, "s"))]
    feedback_timeout: Option<f64>,
    /// Give up (and hold) after this many seconds, in (0, 86400]; default: 3 x makespan +
    /// 30 s (`runner::time_limit`).
    #[arg(long, value_parser = flag_in(limits::WAIT, "s"))]
    max_seconds: Option<f64>,
    /// Write a trace of the run (one row per robot and cycle) to this CSV file.
    #[arg(long)]
    trace: Option<std::path::PathBuf>,
    /// Record the run as an MCAP file for Foxglove: the executor's status, every robot's
    /// setpoints, reports, reported and planned poses, and a scene of the paths and
    /// footprints (written after the run; the loop only fills preallocated rows).
    #[arg(long, value_name = "FILE.mcap")]
    record: Option<std::path::PathBuf>,
    /// Lockstep mode: a simulated clock advanced one period per step, each step waiting
    /// for every driver's acknowledgement (drivers run `paracord-sim --lockstep`).
    #[arg(long)]
    lockstep: bool,
    /// Lockstep: the fault script (executor-side faults: kill-executor, jitter).
    #[arg(long)]
    faults: Option<std::path::PathBuf>,
    /// Lockstep: the seed (of the clock jitter).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Lock memory with mlockall.
    #[arg(long)]
    mlock: bool,
    /// Run with SCHED_FIFO at this priority, 1 to 99.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    priority: Option<i32>,
    /// Pin to this CPU: one this process may run on (0 to the number of CPUs - 1 unless
    /// its affinity is restricted).
    #[arg(long, value_parser = cpu_flag)]
    cpu: Option<usize>,
}

fn run(args: Args) -> anyhow::Result<Ending> {
    let stop = stop_on_signals();
    let (mut config, mut rt) = match &args.config {
        Some(path) => paracord_executor::settings::load(path)?,
        None => (Config::default(), RtSettings::default()),
    };
    if let Some(rate) = args.rate {
        config.set_rate(rate);
    }
    config.lag_tolerance = args.lag_tolerance.unwrap_or(config.lag_tolerance);
    config.feedback_timeout = args.feedback_timeout.unwrap_or(config.feedback_timeout);
    config.execution = args.execution.unwrap_or(config.execution);
    rt.lock_memory |= args.mlock;
    rt.priority = args.priority.or(rt.priority);
    rt.cpu = args.cpu.or(rt.cpu);
    config.validate()?;
    let stale = clean_stale_resources(&args.fleet);
    if stale > 0 {
        eprintln!("paracord-exec: removed resources of {stale} dead processes from shared memory");
    }
    let bytes = match receive_schedule(
        &args.fleet,
        "exec",
        Duration::from_secs_f64(args.schedule_timeout),
    ) {
        Ok(bytes) => bytes,
        Err(e) if stop_requested() => {
            eprintln!("paracord-exec: {e}; no robot was moved");
            return Ok(Ending::Stopped);
        }
        Err(e) => return Err(e.into()),
    };
    let mut schedule = Schedule::boxed();
    // Decode and check before opening any port: a refused schedule moves nothing.
    let verdict = schedule
        .decode_from(&bytes)
        .map_err(|e| e.to_string())
        .and_then(|()| paracord_shared::check::check(&schedule).map_err(|e| e.to_string()));
    if let Err(reason) = verdict {
        bail!("rejected the schedule: {reason}; no robot was moved");
    }
    // A runtime file's robot that the schedule does not have, named at its line.
    if let Err(e) = config.check_robots(&schedule.names) {
        bail!(
            "{}; no robot was moved",
            e.in_file(args.config.as_deref(), &schedule.names)
        );
    }
    let names: Vec<String> = schedule.names.iter().map(|n| n.to_string()).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    eprintln!(
        "paracord-exec: fleet {}: schedule of {} robots ({}), makespan {:.2} s, {} knots; control at {} Hz",
        args.fleet,
        names.len(),
        names.join(", "),
        schedule.makespan(),
        schedule.knots.len(),
        config.rate_hz
    );
    for line in apply_rt(&rt) {
        eprintln!("paracord-exec: {line}");
    }
    let mut ports = ExecutorPorts::open(&args.fleet, &refs, paracord_shared::wire::digest(&bytes))?;
    if args.lockstep {
        #[cfg(feature = "harness")]
        return lockstep(&args, schedule, config, &mut ports, &refs);
        #[cfg(not(feature = "harness"))]
        bail!("--lockstep needs paracord-executor's feature `harness` (on by default)");
    }
    let clock = MonotonicClock;
    // Hold every robot until every driver has reported within feedback_timeout at the
    // same cycle: nothing moves before the run starts.
    let mut waiting = Executor::new(schedule.boxed_copy(), config)?;
    waiting.hold_until_start();
    let mut lp = Loop::new();
    let t0 = Instant::now();
    let period = config.period_ns();
    let mut deadline = clock.now_ns();
    let mut bodies = vec![None; names.len()];
    loop {
        lp.cycle(&mut waiting, &mut ports, &clock);
        // Every robot's declared body must fit the schedule before anything moves.
        ports.read_bodies(&mut bodies);
        if let Some((i, why)) = paracord_shared::body::first_misfit(&bodies, &schedule) {
            tell_stop(&mut waiting, &mut lp, &mut ports, &clock);
            bail!(
                "the schedule does not fit robot {} as its driver declares it: {why}; no robot was moved (plan for the robots' real bodies and limits)",
                names[i]
            );
        }
        if waiting.ready() && bodies.iter().all(Option::is_some) {
            break;
        }
        let stopping = stop.load(std::sync::atomic::Ordering::Relaxed);
        let given_up = t0.elapsed().as_secs_f64() > args.driver_timeout;
        if stopping || given_up {
            // Tell the drivers that reported so far that the run is over.
            tell_stop(&mut waiting, &mut lp, &mut ports, &clock);
            if stopping {
                eprintln!("paracord-exec: stopped by a signal while waiting for the drivers");
                return Ok(Ending::Stopped);
            }
            let now = clock.now_ns();
            let silent: Vec<usize> = waiting.silent_robots(now).into_iter().collect();
            let (missing, late): (Vec<usize>, Vec<usize>) = silent
                .into_iter()
                .partition(|&i| waiting.latest_feedback(i).is_none());
            let list = |v: &[usize]| {
                v.iter()
                    .map(|&i| names[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let undeclared: Vec<usize> = (0..names.len())
                .filter(|&i| bodies[i].is_none() && !missing.contains(&i))
                .collect();
            if missing.is_empty() && late.is_empty() && !undeclared.is_empty() {
                bail!(
                    "the drivers of {} report but declared no body (footprint, top speed): a driver built on paracord_executor::driver declares one when it connects; every robot was told to stop",
                    list(&undeclared)
                );
            }
            if !missing.is_empty() {
                bail!(
                    "no feedback from {} after {:.1} s: start a driver for each (e.g. paracord-sim --fleet {} --robot NAME); every robot was told to stop",
                    list(&missing),
                    args.driver_timeout,
                    args.fleet
                );
            }
            bail!(
                "the drivers of {} report, but never all within feedback_timeout ({} s) of the same cycle in {:.1} s: raise feedback_timeout to more than their reports' interval; every robot was told to stop",
                list(&late),
                config.feedback_timeout,
                args.driver_timeout
            );
        }
        deadline += period;
        sleep_until_or_stop(&clock, deadline, stop);
    }
    eprintln!(
        "paracord-exec: all {} drivers reporting after {:.2} s; running",
        names.len(),
        t0.elapsed().as_secs_f64()
    );
    ports.begin_run();
    // The monitor judges clearance with the bodies the drivers declared (inside the
    // schedule's, as checked).
    let mut schedule = schedule;
    for (i, body) in bodies.iter().enumerate() {
        let Some(b) = body else { continue };
        if let (Ok(footprint), Some(slot)) = (b.footprint(), schedule.footprints.get_mut(i)) {
            *slot = footprint;
        }
    }
    let mut exec = Executor::new(schedule, config)?;
    // On the real clock a rescheduling decision that is late is refused, not waited for.
    exec.reschedule_in_real_time();
    exec.adopt_feedback(&waiting);
    // After a crash of an earlier executor the robots stand part way: resume there.
    exec.start_where_robots_are();
    let m = exec.schedule().dim();
    if (0..m).any(|i| exec.plan_time_of(i) > 0.0) {
        let own = if config.execution == paracord_executor::control::Execution::Clock {
            String::new()
        } else {
            let each: Vec<String> = (0..m)
                .map(|i| format!("{} {:.2} s", exec.schedule().names[i], exec.plan_time_of(i)))
                .collect();
            format!(" (each robot on its own: {})", each.join(", "))
        };
        eprintln!(
            "paracord-exec: robots stand part way through the plan: resuming at plan time {:.2} s{own}",
            exec.plan_time()
        );
    }
    let max_seconds = args
        .max_seconds
        .unwrap_or_else(|| time_limit(exec.schedule().makespan()));
    let mut lp = Loop::new();
    if args.trace.is_some() || args.record.is_some() {
        let rows = (max_seconds * config.rate_hz).ceil() as usize + 16;
        lp = lp.with_trace(paracord_executor::trace::Trace::new(names.len(), rows));
    }
    let stats = lp.run(&mut exec, &mut ports, &clock, stop, max_seconds);
    print!("{}", summary(&exec, &stats));
    if let (Some(path), Some(trace)) = (&args.trace, &stats.trace) {
        trace
            .write_csv(path, &refs)
            .with_context(|| format!("cannot write the trace {}", path.display()))?;
        eprintln!(
            "paracord-exec: wrote {} cycles to {}",
            trace.rows(),
            path.display()
        );
        if trace.dropped > 0 {
            eprintln!(
                "paracord-exec: the trace kept the first {} cycles ({} MiB); {} later cycles were not recorded",
                trace.rows(),
                paracord_executor::trace::Trace::MAX_BYTES >> 20,
                trace.dropped
            );
        }
    }
    if let (Some(path), Some(trace)) = (&args.record, &stats.trace) {
        // Log times on the wall clock: the run ended now.
        let now_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        let last = trace.iter().last().map(|r| r.t).unwrap_or(0.0);
        let start_ns = now_ns.saturating_sub((last * 1e9) as u64);
        let n = paracord_executor::record::write_mcap_file(path, exec.schedule(), trace, start_ns)
            .with_context(|| format!("cannot write the recording {}", path.display()))?;
        eprintln!(
            "paracord-exec: recorded {} cycles ({n} messages) to {}",
            trace.rows(),
            path.display()
        );
    }
    Ok(stats.ending)
}

/// Runs the schedule in lockstep with `paracord-sim --lockstep` drivers; prints the trace
/// hash and writes the trace to `--trace`.
#[cfg(feature = "harness")]
fn lockstep(
    args: &Args,
    schedule: Box<Schedule>,
    config: Config,
    ports: &mut ExecutorPorts,
    names: &[&str],
) -> anyhow::Result<Ending> {
    let script = match &args.faults {
        Some(f) => paracord_executor::faults::load_for(f, names)?,
        None => paracord_executor::faults::FaultScript::none(),
    };
    let mut exec = Executor::new(schedule, config)?;
    let stop = stop_on_signals();
    let last_progress = std::cell::Cell::new(Instant::now());
    let limit = Duration::from_secs_f64(args.driver_timeout);
    let ports_cell = std::cell::RefCell::new(ports);
    let looped = paracord_executor::lockstep::exec_loop(
        &mut exec,
        &script,
        args.seed,
        |buf| {
            ports_cell.borrow_mut().read_feedback(buf);
        },
        |e| {
            let out = e.output();
            ports_cell
                .borrow_mut()
                .send(&out.setpoints[..names.len()], &out.status, 0);
            last_progress.set(Instant::now());
        },
        || {
            std::thread::sleep(Duration::from_micros(20));
            !stop.load(std::sync::atomic::Ordering::Relaxed)
                && last_progress.get().elapsed() < limit
        },
    );
    let (trace, ending) = match looped {
        Ok(done) => done,
        // Given up waiting: a signal stops the run (2), a silent driver times it out (5).
        Err(e @ paracord_executor::lockstep::LockstepError::NoAcknowledgement { .. }) => {
            eprintln!("paracord-exec: {e}");
            return Ok(if stop.load(std::sync::atomic::Ordering::Relaxed) {
                Ending::Stopped
            } else {
                Ending::TimedOut
            });
        }
        Err(e) => return Err(e.into()),
    };
    let hash = paracord_executor::lockstep::fnv1a(trace.as_bytes());
    println!(
        "lockstep {ending}: {} cycles, plan time {:.2} s of {:.2} s, trace hash {hash:016x}",
        exec.stats().cycles,
        exec.plan_time(),
        exec.schedule().makespan()
    );
    if let Some(path) = &args.trace {
        std::fs::write(path, &trace)
            .with_context(|| format!("cannot write the trace {}", path.display()))?;
    }
    use paracord_executor::lockstep::Ending as Lockstep;
    Ok(match ending {
        Lockstep::Finished => Ending::Finished,
        // Held to the end (a driver died): the robots stand, as after a signal (code 2,
        // "held" in the README's table).
        Lockstep::Held | Lockstep::Stopped => Ending::Stopped,
        Lockstep::TimedOut => Ending::TimedOut,
        // exec_loop never rejects (that is the in-process run's ending for a bad schedule).
        Lockstep::Rejected => anyhow::bail!("the lockstep run rejected the schedule"),
    })
}

/// Sends stop setpoints for long enough that every driver has found this run's
/// blackboard and read one (a driver looks for a new run after
/// [`paracord_executor::transport::REJOIN_QUIET`] without setpoints, then every
/// [`paracord_executor::transport::SCAN_PERIOD`]), before the executor exits before its run.
fn tell_stop(
    waiting: &mut Executor,
    lp: &mut Loop,
    ports: &mut ExecutorPorts,
    clock: &MonotonicClock,
) {
    use paracord_executor::transport::{REJOIN_QUIET, SCAN_PERIOD};
    waiting.stop();
    let until = Instant::now() + Duration::from_secs_f64(REJOIN_QUIET + 3.0 * SCAN_PERIOD);
    let period = Duration::from_nanos(waiting.config().period_ns());
    while Instant::now() < until {
        lp.cycle(waiting, ports, clock);
        std::thread::sleep(period);
    }
}

fn main() -> ExitCode {
    let args: Args = match paracord_executor::runner::parse_args() {
        Ok(args) => args,
        Err(code) => return code,
    };
    match run(args) {
        Ok(Ending::Finished) => Exit::Success.into(),
        Ok(Ending::Stopped) => Exit::Stopped.into(),
        Ok(Ending::TimedOut) => Exit::TimedOut.into(),
        Err(e) => {
            eprintln!("paracord-exec: error: {e:#}");
            Exit::Input.into()
        }
    }
}
