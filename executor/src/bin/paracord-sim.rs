//! `paracord-sim`: a simulated robot driver, using the same driver API a real driver uses.

use std::collections::VecDeque;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::Parser;
use paracord_executor::clock::{Clock, MonotonicClock};
use paracord_executor::driver::Driver;
use paracord_executor::runner::stop_on_signals;
use paracord_executor::sim::{SimParams, SimRobot};
use paracord_shared::msg::{Feedback, Mode};

/// Simulates one robot of a fleet: follows the executor's setpoints with an acceleration
/// limit and a first-order lag (optionally noisy, slow, delayed or stalling), publishes
/// feedback at its own rate, and ramps to a stop when setpoints grow older than the
/// watchdog timeout. Exits when the run is over or on SIGINT/SIGTERM.
#[derive(Parser)]
#[command(name = "paracord-sim", version)]
struct Args {
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// The robot to simulate (a name in the schedule).
    #[arg(long)]
    robot: String,
    /// Feedback rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Time to reach top speed at the acceleration limit, s.
    #[arg(long, default_value_t = SimParams::default().accel_time)]
    accel_time: f64,
    /// First-order velocity lag, s.
    #[arg(long, default_value_t = SimParams::default().lag)]
    lag: f64,
    /// Standard deviation of noise on the reported position, m.
    #[arg(long, default_value_t = 0.0)]
    noise: f64,
    /// Fraction of the commanded speed actually reached (0.8 = 20% slow).
    #[arg(long, default_value_t = 1.0)]
    speed_factor: f64,
    /// Stall from this many seconds after start ...
    #[arg(long, default_value_t = 0.0)]
    stall_at: f64,
    /// ... for this many seconds.
    #[arg(long, default_value_t = 0.0)]
    stall_for: f64,
    /// Delay feedback by this many seconds.
    #[arg(long, default_value_t = 0.0)]
    delay: f64,
    /// Stop the robot when setpoints are older than this, s.
    #[arg(long, default_value_t = SimParams::default().watchdog)]
    watchdog: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// How long to wait for the schedule, s.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let stop = stop_on_signals();
    let mut driver = match Driver::connect(
        &args.fleet,
        &args.robot,
        Duration::from_secs_f64(args.timeout),
    ) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("paracord-sim {}: error: {e}", args.robot);
            return ExitCode::from(1);
        }
    };
    driver.set_watchdog(args.watchdog);
    let params = SimParams {
        accel_time: args.accel_time,
        lag: args.lag,
        noise: args.noise,
        speed_factor: args.speed_factor,
        watchdog: args.watchdog,
        stall_start: args.stall_at,
        stall_duration: args.stall_for,
        seed: args.seed,
    };
    let mut sim = SimRobot::new(
        driver.index(),
        driver.path().clone(),
        driver.max_speed(),
        params,
    );
    let clock = MonotonicClock;
    let period = (1e9 / args.rate.clamp(1.0, 10_000.0)) as u64;
    let delay_ns = (args.delay.max(0.0) * 1e9) as u64;
    let mut queue: VecDeque<Feedback> = VecDeque::with_capacity(1024);
    let mut deadline = clock.now_ns();
    let mut stopped_since: Option<u64> = None;
    while !stop.load(Ordering::Relaxed) {
        let now = clock.now_ns();
        if let Some(sp) = driver.poll(now) {
            sim.apply(now, &sp);
            if sp.mode == Mode::Stop as u32 {
                stopped_since.get_or_insert(now);
            } else {
                stopped_since = None;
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
        // The run is over: stop setpoints for half a second and the robot at rest.
        if stopped_since.is_some_and(|t| now - t > 500_000_000) && sim.v().abs() < 1e-6 {
            break;
        }
        deadline += period;
        clock.sleep_until(deadline);
    }
    eprintln!(
        "paracord-sim {}: stopped at s = {:.4} m",
        args.robot,
        sim.s()
    );
    ExitCode::SUCCESS
}
