//! `paracord-sim`: a simulated robot driver, using the same driver API a real driver uses.

use std::collections::VecDeque;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::{anyhow, bail, Context};
use clap::Parser;
use paracord_executor::clock::{Clock, MonotonicClock};
use paracord_executor::driver::Driver;
use paracord_executor::exit::Exit;
use paracord_executor::runner::{sleep_until_or_stop, stop_on_signals, stop_requested};
use paracord_executor::settings::flag_in;
use paracord_executor::sim::{ranges, Model, SimParams, SimRobot};
use paracord_shared::limits;
use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};

/// Simulates one robot of a fleet: follows the executor's setpoints with an acceleration
/// limit and a first-order lag (optionally noisy, slow, delayed or stalling), publishes
/// feedback at its own rate, and ramps to a stop when setpoints grow older than the
/// watchdog timeout.
///
/// Every number has a range (below); a value outside it is refused with exit code 1,
/// naming the flag. SIGINT and SIGTERM are honoured at any point (within about 10 ms),
/// also while waiting for the schedule or the executor: the simulated robot is commanded
/// to zero speed and ramped to rest at its acceleration limit (for at most 2 s; at once in
/// lockstep), then the process exits.
///
/// Exit codes: 0 the run is over (the executor stopped the robot), 1 error (also a bad
/// flag), 2 stopped by a signal (as paracord-exec).
///
/// The unicycle model (the default) is a differential-drive base with a true pose in the
/// plane that follows its path with the Stanley law plus curvature feedforward; its report
/// is its measured pose projected onto the path. The path model is a point on the path.
#[derive(Parser)]
#[command(name = "paracord-sim", version)]
struct Args {
    /// Robot model: unicycle (a differential-drive base following its path) or path (a
    /// point always exactly on its path).
    #[arg(long, default_value_t = Model::Unicycle)]
    model: Model,
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// The robot to simulate (a name in the schedule).
    #[arg(long)]
    robot: String,
    /// Feedback rate, Hz, in [1, 1000] (in lockstep: 1 / the step).
    #[arg(long, default_value_t = 100.0, value_parser = flag_in(limits::RATE_HZ, "Hz"))]
    rate: f64,
    /// Time to reach top speed at the acceleration limit, s, in (0, 60] (used without
    /// --accel).
    #[arg(long, default_value_t = SimParams::default().accel_time, value_parser = flag_in(ranges::ACCEL_TIME, "s"))]
    accel_time: f64,
    /// Linear acceleration limit, m/s², in (0, 100] (default: the robot's `max_accel` in
    /// the schedule, or top speed / --accel-time without one).
    #[arg(long, value_parser = flag_in(ranges::ACCEL, "m/s²"))]
    accel: Option<f64>,
    /// Linear deceleration limit, m/s², in (0, 100] (default: the robot's `max_decel` in the
    /// schedule, or --accel).
    #[arg(long, value_parser = flag_in(ranges::ACCEL, "m/s²"))]
    decel: Option<f64>,
    /// Unicycle: top angular rate, rad/s, in (0, 100].
    #[arg(long, default_value_t = SimParams::default().max_turn_rate, value_parser = flag_in(ranges::TURN_RATE, "rad/s"))]
    max_turn_rate: f64,
    /// Unicycle: angular acceleration limit, rad/s², in (0, 1000].
    #[arg(long, default_value_t = SimParams::default().turn_accel, value_parser = flag_in(ranges::TURN_ACCEL, "rad/s²"))]
    turn_accel: f64,
    /// Unicycle: initial lateral offset from the start of the path, m (left positive), in
    /// [-10, 10].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(ranges::INITIAL_LATERAL, "m"))]
    initial_lateral: f64,
    /// Unicycle: initial heading error, rad (counter-clockwise positive), in [-pi, pi].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(ranges::INITIAL_HEADING, "rad"))]
    initial_heading: f64,
    /// Unicycle: sideways drift while driving, m/s to the left of the path (a disturbance
    /// the follower fights), in [-0.2, 0.2].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(ranges::DRIFT, "m/s"))]
    drift: f64,
    /// Unicycle: standard deviation of noise on the reported heading, rad, in [0, pi].
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::HEADING_NOISE, "rad"))]
    heading_noise: f64,
    /// Odometry bias: the reported pose drifts from the true one by this fraction of the
    /// distance driven (0.02: 2 cm per metre), in [0, 0.1].
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::ODOMETRY_BIAS, ""))]
    odometry_bias: f64,
    /// Direction of the odometry bias relative to the direction of travel, rad (0: along
    /// it, 1.5708: to the left), in [-2 pi, 2 pi].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(ranges::BIAS_ANGLE, "rad"))]
    odometry_bias_angle: f64,
    /// First-order velocity lag, s, in (0, 10].
    #[arg(long, default_value_t = SimParams::default().lag, value_parser = flag_in(ranges::LAG, "s"))]
    lag: f64,
    /// Standard deviation of noise on the reported position, m (on s for the path model,
    /// on each of x and y for the unicycle), in [0, 0.3] (map-based lidar localisation: 1
    /// to 5 cm; 0.3 m is a robot that is lost).
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::NOISE, "m"))]
    noise: f64,
    /// Time constant of the position noise, s, in [0, 60]: 0 is white noise (independent
    /// at every report), above 0 a first-order Gauss-Markov process with the same standard
    /// deviation (the slowly wandering error of a localiser against its map: 0.5 to 5 s).
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::NOISE_TAU, "s"))]
    noise_tau: f64,
    /// Fraction of the commanded speed actually reached (0.8 = 20% slow, 1.3 = 30%
    /// overspeed), in (0, 2].
    #[arg(long, default_value_t = 1.0, value_parser = flag_in(ranges::SPEED_FACTOR, ""))]
    speed_factor: f64,
    /// Stall from this many seconds after start, in [0, 86400] ...
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::STALL, "s"))]
    stall_at: f64,
    /// ... for this many seconds, in [0, 86400].
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::STALL, "s"))]
    stall_for: f64,
    /// Delay feedback by this many seconds, in [0, 10].
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::DELAY, "s"))]
    delay: f64,
    /// Stop the robot when setpoints are older than this, s, in (0, 5].
    #[arg(long, default_value_t = SimParams::default().watchdog, value_parser = flag_in(ranges::WATCHDOG, "s"))]
    watchdog: f64,
    /// The robot's footprint, declared to the executor (which refuses a schedule whose
    /// footprint does not contain it, and judges clearance with it): LENGTHxWIDTH (a
    /// rectangle centred on the path point, m) or a convex polygon X,Y X,Y X,Y ... in the
    /// body frame (x forward, y left, m). Default: the schedule's.
    #[arg(long, allow_hyphen_values = true, value_parser = footprint_flag)]
    footprint: Option<paracord_shared::footprint::Footprint>,
    /// The robot's top speed, m/s, in (0, 10], declared to the executor (which refuses a
    /// faster schedule) and simulated. Default: the schedule's.
    #[arg(long, value_parser = flag_in(limits::MAX_SPEED, "m/s"))]
    max_speed: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Lockstep mode: step the simulation one period (1 / rate) per setpoint of the
    /// executor (`paracord-exec --lockstep`), acknowledging every step.
    #[arg(long)]
    lockstep: bool,
    /// Lockstep: the fault script (driver-side faults of this robot).
    #[arg(long)]
    faults: Option<std::path::PathBuf>,
    /// How long to wait for the schedule (in lockstep also for each setpoint), s, in (0,
    /// 86400].
    #[arg(long, default_value_t = 10.0, value_parser = flag_in(limits::WAIT, "s"))]
    timeout: f64,
}

/// Lockstep: step k applies the setpoint of cycle k - 1 and acknowledges with
/// `setpoint_seq = k`; a message with `seq = 0` acknowledges without a measurement.
fn lockstep(args: &Args, params: SimParams) -> anyhow::Result<f64> {
    use paracord_executor::lockstep::LockstepDriver;
    use paracord_executor::transport::{receive_schedule, DriverPorts};
    let stop = stop_on_signals();
    // Its keys and ranges at once (a bad script fails before any wait); its robots once
    // the schedule names them.
    if let Some(f) = &args.faults {
        paracord_executor::faults::load(f)?;
    }
    let bytes = receive_schedule(
        &args.fleet,
        &format!("sim-{}", args.robot),
        Duration::from_secs_f64(args.timeout),
    )?;
    let mut schedule = paracord_shared::wire::Schedule::boxed();
    schedule
        .decode_from(&bytes)
        .context("the fleet's schedule is invalid")?;
    paracord_shared::check::check(&schedule).context("the fleet's schedule is refused")?;
    let index = schedule
        .names
        .iter()
        .position(|n| n.as_str() == args.robot)
        .ok_or_else(|| anyhow!("robot {:?} is not in the schedule", args.robot))?;
    let names: Vec<&str> = schedule.names.iter().map(|n| n.as_str()).collect();
    let script = match &args.faults {
        Some(f) => paracord_executor::faults::load_for(f, &names)?,
        None => paracord_executor::faults::FaultScript::none(),
    };
    let mut ports = DriverPorts::open(
        &args.fleet,
        &args.robot,
        index as u32,
        paracord_shared::wire::digest(&bytes),
    )?;
    let mut driver = LockstepDriver::new(&schedule, index, &script, params, args.seed);
    let period = (1e9 / args.rate).round() as u64;
    let ack = |fb: Option<Feedback>, k: u64| {
        let mut f = fb.unwrap_or(Feedback::at_start(index as u32, DriverStatus::Ok));
        f.setpoint_seq = k;
        f
    };
    let mut k = 0u64;
    let fb = driver.step(0, period, 0.0, None);
    ports.send_feedback(ack(fb, 0));
    let mut last = std::time::Instant::now();
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let Some(sp) = ports.newest_setpoint() else {
            if last.elapsed() > Duration::from_secs_f64(args.timeout) {
                bail!("no setpoint for step {} within {} s", k + 1, args.timeout);
            }
            // Until the executor has taken the first acknowledgement, repeat it.
            if k == 0 && last.elapsed() > Duration::from_millis(50) {
                ports.send_feedback(ack(driver.delivered(), 0));
            }
            std::thread::sleep(Duration::from_micros(20));
            continue;
        };
        last = std::time::Instant::now();
        if sp.mode == Mode::Stop as u32 {
            break;
        }
        if sp.seq != k + 1 {
            bail!("lockstep: setpoint {} where {} was due", sp.seq, k + 1);
        }
        k += 1;
        let fb = driver.step(k, period, sp.plan_time, Some(sp));
        ports.send_feedback(ack(fb, k));
    }
    Ok(driver.sim().s())
}

/// The simulated robot's behaviour from the command line.
fn sim_params(args: &Args) -> SimParams {
    SimParams {
        model: args.model,
        accel_time: args.accel_time,
        accel: args.accel,
        decel: args.decel,
        lag: args.lag,
        noise: args.noise,
        noise_tau: args.noise_tau,
        heading_noise: args.heading_noise,
        speed_factor: args.speed_factor,
        watchdog: args.watchdog,
        stall_start: args.stall_at,
        stall_duration: args.stall_for,
        max_turn_rate: args.max_turn_rate,
        turn_accel: args.turn_accel,
        initial_lateral: args.initial_lateral,
        initial_heading: args.initial_heading,
        drift: args.drift,
        follow_offset: 0.0,
        odometry_bias: args.odometry_bias,
        odometry_bias_angle: args.odometry_bias_angle,
        seed: args.seed,
    }
}

/// The longest a signalled robot is ramped toward rest before the process exits, ns.
const STOP_RAMP_NS: u64 = 2_000_000_000;

fn main() -> ExitCode {
    let args: Args = match paracord_executor::runner::parse_args() {
        Ok(args) => args,
        Err(code) => return code,
    };
    if let Err(e) = sim_params(&args).validate() {
        eprintln!("paracord-sim {}: error: {e}", args.robot);
        return ExitCode::from(Exit::Input);
    }
    if args.lockstep {
        let params = sim_params(&args);
        return match lockstep(&args, params) {
            Ok(s) if stop_requested() => {
                eprintln!(
                    "paracord-sim {}: lockstep stopped by a signal at s = {s:.4} m",
                    args.robot
                );
                ExitCode::from(Exit::Stopped)
            }
            Ok(s) => {
                eprintln!("paracord-sim {}: lockstep done at s = {s:.4} m", args.robot);
                ExitCode::SUCCESS
            }
            Err(e) if stop_requested() => {
                eprintln!("paracord-sim {}: {e:#}", args.robot);
                ExitCode::from(Exit::Stopped)
            }
            Err(e) => {
                eprintln!("paracord-sim {}: error: {e:#}", args.robot);
                ExitCode::from(Exit::Input)
            }
        };
    }
    let stop = stop_on_signals();
    let wait = Duration::from_secs_f64(args.timeout);
    let connected = if args.footprint.is_some() || args.max_speed.is_some() {
        declared(&args).and_then(|body| {
            Driver::connect_as(&args.fleet, &args.robot, &body, wait).map_err(Into::into)
        })
    } else {
        Driver::connect(&args.fleet, &args.robot, wait).map_err(Into::into)
    };
    let mut driver = match connected {
        Ok(d) => d,
        Err(e) if stop_requested() => {
            eprintln!("paracord-sim {}: {e:#}", args.robot);
            return ExitCode::from(Exit::Stopped);
        }
        Err(e) => {
            eprintln!("paracord-sim {}: error: {e:#}", args.robot);
            return ExitCode::from(Exit::Input);
        }
    };
    driver.set_watchdog(args.watchdog);
    let (accel, decel) = driver.accel_limits();
    let params = sim_params(&args).with_schedule_limits(accel, decel);
    // The robot as declared: no faster than its own top speed, whatever the schedule says.
    let mut sim = SimRobot::new(
        driver.index(),
        driver.path().clone(),
        args.max_speed.unwrap_or(driver.max_speed()),
        params,
    );
    let clock = MonotonicClock;
    let period = (1e9 / args.rate).round() as u64;
    let delay_ns = (args.delay * 1e9) as u64;
    let mut queue: VecDeque<Feedback> = VecDeque::with_capacity(1024);
    let mut deadline = clock.now_ns();
    let mut stopped_since: Option<u64> = None;
    // Since when a signal has the robot ramp to rest.
    let mut signalled_at: Option<u64> = None;
    loop {
        let now = clock.now_ns();
        if signalled_at.is_none() && stop.load(Ordering::Relaxed) {
            // Zero speed from now on, whatever the executor says.
            signalled_at = Some(now);
            let halt = Setpoint {
                seq: u64::MAX,
                mode: Mode::Stop as u32,
                ..Setpoint::hold(driver.index())
            };
            sim.apply(now, &halt);
            deadline = now;
        }
        if signalled_at.is_none() {
            if let Some(sp) = driver.poll(now) {
                sim.apply(now, &sp);
                if sp.mode == Mode::Stop as u32 {
                    stopped_since.get_or_insert(now);
                } else {
                    stopped_since = None;
                }
            }
        }
        sim.step(now);
        queue.push_back(sim.feedback(now));
        while queue
            .front()
            .is_some_and(|f| now.saturating_sub(f.time_ns) >= delay_ns)
        {
            if let Some(fb) = queue.pop_front() {
                driver.send(fb);
            }
        }
        let at_rest = sim.v().abs() < 1e-6;
        if let Some(t) = signalled_at {
            if at_rest || now.saturating_sub(t) > STOP_RAMP_NS {
                break;
            }
            // Ramp down at no less than 100 Hz, whatever the feedback rate.
            deadline += period.min(paracord_executor::runner::STOP_SLICE_NS);
            clock.sleep_until(deadline);
            continue;
        }
        // The run is over: stop setpoints for half a second and the robot at rest.
        if stopped_since.is_some_and(|t| now - t > 500_000_000) && at_rest {
            break;
        }
        deadline += period;
        sleep_until_or_stop(&clock, deadline, stop);
    }
    if signalled_at.is_some() {
        eprintln!(
            "paracord-sim {}: stopped by a signal at s = {:.4} m, v = {:.4} m/s",
            args.robot,
            sim.s(),
            sim.v()
        );
        return ExitCode::from(Exit::Stopped);
    }
    eprintln!(
        "paracord-sim {}: stopped at s = {:.4} m",
        args.robot,
        sim.s()
    );
    ExitCode::SUCCESS
}

/// Parses `--footprint`: LENGTHxWIDTH, or X,Y X,Y X,Y ... (a convex polygon).
fn footprint_flag(s: &str) -> Result<paracord_shared::footprint::Footprint, String> {
    use paracord_shared::footprint::Footprint;
    let number = |x: &str| -> Result<f64, String> {
        x.trim()
            .parse::<f64>()
            .map_err(|e| format!("{x:?} is not a number ({e})"))
    };
    let footprint = if let Some((l, w)) = s.split_once(['x', 'X']).filter(|_| !s.contains(',')) {
        Footprint::rectangle(number(l)?, number(w)?)
    } else {
        let mut points = Vec::new();
        for p in s.split_whitespace() {
            let (x, y) = p
                .split_once(',')
                .ok_or_else(|| format!("{p:?} is not a vertex X,Y"))?;
            points.push(paracord_shared::geometry::vec2(number(x)?, number(y)?));
        }
        Footprint::polygon(&points)
    };
    let footprint = footprint.map_err(|e| e.to_string())?;
    if footprint.radius() > limits::FOOTPRINT_EXTENT.max {
        return Err(format!(
            "a footprint reaches at most {} m from the path point",
            limits::FOOTPRINT_EXTENT.max
        ));
    }
    Ok(footprint)
}

/// The body given by `--footprint`, `--max-speed`, `--accel` and `--decel`; what they
/// leave out is the schedule's (read by the driver when it connects, so taken here as
/// the loosest: no check on it).
fn declared(args: &Args) -> anyhow::Result<paracord_executor::driver::RobotBody> {
    let Some(footprint) = args.footprint.clone() else {
        anyhow::bail!("--max-speed needs --footprint too: the robot's body is both");
    };
    let Some(max_speed) = args.max_speed else {
        anyhow::bail!("--footprint needs --max-speed too: the robot's body is both");
    };
    Ok(paracord_executor::driver::RobotBody {
        footprint,
        max_speed,
        max_accel: args.accel.unwrap_or(f64::INFINITY),
        max_decel: args.decel.or(args.accel).unwrap_or(f64::INFINITY),
    })
}
