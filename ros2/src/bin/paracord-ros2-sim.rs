//! `paracord-ros2-sim`: a simulated ROS 2 differential-drive robot.

use std::collections::VecDeque;
use std::io::Write as _;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use paracord_executor::clock::{Clock, MonotonicClock};
use paracord_executor::exit::Exit;
use paracord_executor::runner::{stop_on_signals, stop_requested};
use paracord_executor::settings::flag_in;
use paracord_executor::sim::noise::PositionNoise;
use paracord_executor::sim::rng::Gaussian;
use paracord_executor::sim::{ranges, unicycle::Limits, SimParams};
use paracord_ros2::config::{CmdType, PoseType};
use paracord_ros2::msgs::{
    ros_now_ns, Header, Odometry, Pose, PoseWithCovariance, Time, Twist, TwistWithCovariance,
};
use paracord_ros2::node::{self, CmdSubscription, Command, RosNode};
use paracord_ros2::robot::{CmdBase, DEFAULT_CMD_TIMEOUT};
use paracord_shared::geometry::Vec2;
use paracord_shared::limits;

/// A simulated ROS 2 robot: a node that subscribes to geometry_msgs/msg/Twist (or
/// TwistStamped) on /ROBOT/cmd_vel, drives the differential-drive model of paracord's
/// simulated robot (first-order lag, acceleration and braking limits, turn-rate limits)
/// and publishes nav_msgs/msg/Odometry on /ROBOT/odom in its odometry frame, which
/// starts where the robot is switched on (at --x, --y, --yaw of that frame; 0 by default).
///
/// Like a real base driver it stops when commands stop: a command older than
/// --cmd-timeout is replaced by zero and the base brakes at --decel.
///
/// For tests across a network link: --delay holds every received command and every
/// odometry message that long before it is applied or sent (a fixed delay in user space,
/// as this kernel has no netem), --trace writes the true pose at every step and --summary
/// writes what was received (with TwistStamped: the age of each setpoint when the base
/// first takes a command of it, after --delay, from the executor's send time in its
/// stamp).
///
/// Runs until SIGINT or SIGTERM (exit code 2) or for --duration (exit code 0).
#[derive(Parser)]
#[command(name = "paracord-ros2-sim", version)]
struct Args {
    /// The robot: its topics are in namespace /ROBOT unless --namespace is given.
    #[arg(long)]
    robot: String,
    /// The ROS namespace of its topics (default /ROBOT).
    #[arg(long)]
    namespace: Option<String>,
    /// Command topic, relative to the namespace.
    #[arg(long, default_value = "cmd_vel")]
    cmd_topic: String,
    /// Command type.
    #[arg(long, value_enum, default_value_t = CmdType::Twist)]
    cmd_type: CmdType,
    /// Odometry topic, relative to the namespace.
    #[arg(long, default_value = "odom")]
    odom_topic: String,
    /// What it publishes on the odometry topic: Odometry, or only the pose (PoseStamped,
    /// PoseWithCovarianceStamped) as a localisation would.
    #[arg(long, value_enum, default_value_t = PoseType::Odometry)]
    pose_type: PoseType,
    /// Odometry rate, Hz, in [1, 1000] (diff_drive_controller publishes at 50).
    #[arg(long, default_value_t = 50.0, value_parser = flag_in(limits::RATE_HZ, "Hz"))]
    rate: f64,
    /// Top speed, m/s, in (0, 10] (commands beyond it are clipped).
    #[arg(long, default_value_t = 1.0, value_parser = flag_in(limits::MAX_SPEED, "m/s"))]
    max_speed: f64,
    /// Linear acceleration limit, m/s², in (0, 100].
    #[arg(long, default_value_t = 1.0, value_parser = flag_in(ranges::ACCEL, "m/s²"))]
    accel: f64,
    /// Linear braking limit, m/s², in (0, 100] (default: --accel).
    #[arg(long, value_parser = flag_in(ranges::ACCEL, "m/s²"))]
    decel: Option<f64>,
    /// Top angular rate, rad/s, in (0, 100].
    #[arg(long, default_value_t = SimParams::default().max_turn_rate, value_parser = flag_in(ranges::TURN_RATE, "rad/s"))]
    max_turn_rate: f64,
    /// Angular acceleration limit, rad/s², in (0, 1000].
    #[arg(long, default_value_t = SimParams::default().turn_accel, value_parser = flag_in(ranges::TURN_ACCEL, "rad/s²"))]
    turn_accel: f64,
    /// First-order velocity lag, s, in (0, 10].
    #[arg(long, default_value_t = SimParams::default().lag, value_parser = flag_in(ranges::LAG, "s"))]
    lag: f64,
    /// Commands older than this stop the base, s, in (0, 5].
    #[arg(long, default_value_t = DEFAULT_CMD_TIMEOUT, value_parser = flag_in(limits::WATCHDOG, "s"))]
    cmd_timeout: f64,
    /// Initial x in the odometry frame, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(limits::COORDINATE, "m"))]
    x: f64,
    /// Initial y in the odometry frame, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(limits::COORDINATE, "m"))]
    y: f64,
    /// Initial heading in the odometry frame, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = flag_in(paracord_ros2::config::YAW, "rad"))]
    yaw: f64,
    /// Standard deviation of noise on the published position, m, on each of x and y, in
    /// [0, 0.3] (map-based lidar localisation: 1 to 5 cm); the message's covariance then
    /// states it (without noise: 1 cm).
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::NOISE, "m"))]
    noise: f64,
    /// Time constant of that noise, s, in [0, 60] (0: white; above 0: Gauss-Markov).
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::NOISE_TAU, "s"))]
    noise_tau: f64,
    /// Seed of the noise (default: one from the robot's name, so that robots started
    /// alike get noise of their own).
    #[arg(long)]
    seed: Option<u64>,
    /// Hold every received command and every odometry message this long, s, in [0, 10].
    #[arg(long, default_value_t = 0.0, value_parser = flag_in(ranges::DELAY, "s"))]
    delay: f64,
    /// The DDS domain, 0 to 232 (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain_id: Option<u16>,
    /// Write the true pose at every step to this CSV file (t_ns on the monotonic clock,
    /// x, y, yaw in the odometry frame, v, omega, timed_out; the last command applied,
    /// cmd_v and cmd_omega, and how many were applied so far, commands).
    #[arg(long)]
    trace: Option<std::path::PathBuf>,
    /// Write what was received to this JSON file at exit.
    #[arg(long)]
    summary: Option<std::path::PathBuf>,
    /// Stop after this many seconds, in (0, 86400] (default: run until a signal).
    #[arg(long, value_parser = flag_in(limits::WAIT, "s"))]
    duration: Option<f64>,
}

/// Physics step, ns.
const STEP_NS: u64 = 2_000_000;

/// A command as it arrived: when (monotonic and ROS clock) and what.
struct Arrival {
    mono_ns: u64,
    ros_ns: u64,
    cmd: Command,
}

/// Receives commands on a thread of their own, so that each one's arrival time is taken
/// when it arrives, not at the next physics step.
fn receiver(
    sub: CmdSubscription,
    stop: &'static std::sync::atomic::AtomicBool,
) -> mpsc::Receiver<Arrival> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let clock = MonotonicClock;
        let mut refused = 0;
        while !stop.load(Ordering::Relaxed) {
            let mut any = false;
            while let Some(cmd) = sub.next(&mut refused) {
                any = true;
                let a = Arrival {
                    mono_ns: clock.now_ns(),
                    ros_ns: ros_now_ns(),
                    cmd,
                };
                if tx.send(a).is_err() {
                    return;
                }
            }
            if !any {
                std::thread::sleep(Duration::from_micros(100));
            }
        }
    });
    rx
}

/// The odometry message of base `b`, stamped `stamp_ns`, its position off by `noise` (m)
/// whose standard deviation is `sigma` (0: none, and 1 cm stated).
fn odometry(
    b: &paracord_executor::sim::unicycle::Base,
    stamp_ns: u64,
    noise: Vec2,
    sigma: f64,
) -> Odometry {
    let mut pose_cov = [0.0; 36];
    let mut twist_cov = [0.0; 36];
    let stated = if sigma > 0.0 { sigma * sigma } else { 1e-4 };
    for k in [0, 7, 35] {
        pose_cov[k] = if k == 35 { 1e-4 } else { stated };
        twist_cov[k] = 1e-4;
    }
    Odometry {
        header: Header {
            stamp: Time::from_ns(stamp_ns),
            frame_id: "odom".into(),
        },
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose::planar(b.position.x + noise.x, b.position.y + noise.y, b.theta),
            covariance: pose_cov,
        },
        twist: TwistWithCovariance {
            twist: Twist::planar(b.v, b.omega),
            covariance: twist_cov,
        },
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

fn run(args: &Args) -> anyhow::Result<Exit> {
    let stop = stop_on_signals();
    let namespace = args
        .namespace
        .clone()
        .unwrap_or_else(|| format!("/{}", args.robot));
    let limits = Limits {
        max_speed: args.max_speed,
        accel: args.accel,
        decel: args.decel.unwrap_or(args.accel),
        max_turn_rate: args.max_turn_rate,
        turn_accel: args.turn_accel,
        lag: args.lag,
    };
    let domain = node::domain_id(args.domain_id)?;
    let mut ros = RosNode::start(domain, &namespace, "sim_base")?;
    let sub = ros.command_subscription(&namespace, &args.cmd_topic, args.cmd_type)?;
    let odom = ros.pose_publisher(&namespace, &args.odom_topic, args.pose_type)?;
    let commands = receiver(sub, stop);
    let mut trace = match &args.trace {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot write {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(t) = trace.as_mut() {
        writeln!(t, "t_ns,x,y,yaw,v,omega,timed_out,cmd_v,cmd_omega,commands")?;
    }
    eprintln!(
        "paracord-ros2-sim {}: {namespace}/{} ({:?}) -> {namespace}/{} ({:?}) at {} Hz, domain {domain}, cmd_vel timeout {} s",
        args.robot,
        args.cmd_topic,
        args.cmd_type,
        args.odom_topic,
        args.pose_type,
        args.rate,
        args.cmd_timeout
    );
    let clock = MonotonicClock;
    let mut base = CmdBase::new(args.x, args.y, args.yaw, limits, args.cmd_timeout);
    let delay = (args.delay * 1e9) as u64;
    let odom_period = (1e9 / args.rate).round() as u64;
    let start = clock.now_ns();
    let end = args.duration.map(|d| start + (d * 1e9) as u64);
    let mut pending: VecDeque<(u64, Command, u64)> = VecDeque::new();
    let mut outgoing: VecDeque<(u64, Odometry)> = VecDeque::new();
    let mut ages_ms: Vec<f64> = Vec::new();
    let mut last_stamp: Option<u64> = None;
    let (mut received, mut applied, mut published) = (0u64, 0u64, 0u64);
    let mut next_odom = start;
    let seed = args.seed.unwrap_or_else(|| {
        // FNV-1a of the name: stable across runs and platforms.
        args.robot.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
    });
    let mut rng = Gaussian::new(seed);
    let mut noise = PositionNoise::default();
    let mut last = start;
    let mut deadline = start;
    while !stop.load(Ordering::Relaxed) && end.is_none_or(|e| last < e) {
        let now = clock.now_ns();
        while let Ok(a) = commands.try_recv() {
            received += 1;
            pending.push_back((a.mono_ns + delay, a.cmd, a.ros_ns + delay));
        }
        while pending.front().is_some_and(|(due, _, _)| *due <= now) {
            if let Some((due, c, ros_applied)) = pending.pop_front() {
                base.command(c.v, c.omega, due);
                applied += 1;
                // The age of each setpoint when the base first takes a command of it
                // (with --delay, after it). The bridge repeats the newest setpoint's
                // command, with its stamp, at its rate: those repeats are older by design
                // and are not deliveries.
                if let Some(stamp) = c.stamp_ns.filter(|s| Some(*s) != last_stamp) {
                    ages_ms.push((ros_applied as f64 - stamp as f64) * 1e-6);
                    last_stamp = Some(stamp);
                }
            }
        }
        base.step(now, (now - last) as f64 * 1e-9);
        last = now;
        if let Some(t) = trace.as_mut() {
            let b = base.base();
            let (cv, cw) = base.last_command().map_or((0.0, 0.0), |(v, w, _)| (v, w));
            writeln!(
                t,
                "{now},{:.6},{:.6},{:.6},{:.6},{:.6},{},{cv:.6},{cw:.6},{applied}",
                b.position.x,
                b.position.y,
                b.theta,
                b.v,
                b.omega,
                base.timed_out(now) as u8
            )?;
        }
        if now >= next_odom {
            let off = noise.sample(&mut rng, args.noise, args.noise_tau, now);
            let m = odometry(base.base(), ros_now_ns(), off, args.noise);
            outgoing.push_back((now + delay, m));
            next_odom += odom_period;
            if next_odom < now {
                next_odom = now + odom_period;
            }
        }
        while outgoing.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, m)) = outgoing.pop_front() {
                if odom.publish(m) {
                    published += 1;
                }
            }
        }
        deadline += STEP_NS;
        if deadline < now {
            deadline = now;
        }
        clock.sleep_until(deadline);
    }
    if let Some(mut t) = trace {
        t.flush()?;
    }
    ages_ms.sort_by(f64::total_cmp);
    let b = *base.base();
    eprintln!(
        "paracord-ros2-sim {}: {received} commands, {published} odometry messages, {} timeouts, drove {:.3} m, at ({:.3}, {:.3}, {:.3} rad) v = {:.3} m/s",
        args.robot,
        base.timeouts(),
        base.driven(),
        b.position.x,
        b.position.y,
        b.theta,
        b.v
    );
    if !ages_ms.is_empty() {
        eprintln!(
            "paracord-ros2-sim {}: command age on arrival p50 {:.3} ms, p99 {:.3} ms ({} stamped)",
            args.robot,
            percentile(&ages_ms, 0.5),
            percentile(&ages_ms, 0.99),
            ages_ms.len()
        );
    }
    if let Some(p) = &args.summary {
        let json = format!(
            "{{\"robot\":{:?},\"accel\":{},\"decel\":{},\"cmd_timeout\":{},\"commands\":{received},\"odometry\":{published},\"timeouts\":{},\"driven\":{},\"stamped\":{},\"age_p50_ms\":{},\"age_p99_ms\":{},\"age_max_ms\":{},\"ages_ms\":[{}]}}\n",
            args.robot,
            limits.accel,
            limits.decel,
            args.cmd_timeout,
            base.timeouts(),
            base.driven(),
            ages_ms.len(),
            json_number(percentile(&ages_ms, 0.5)),
            json_number(percentile(&ages_ms, 0.99)),
            json_number(ages_ms.last().copied().unwrap_or(f64::NAN)),
            ages_ms
                .iter()
                .map(|a| format!("{a:.4}"))
                .collect::<Vec<_>>()
                .join(","),
        );
        std::fs::write(p, json).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(if stop.load(Ordering::Relaxed) {
        Exit::Stopped
    } else {
        Exit::Success
    })
}

fn json_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

fn main() -> ExitCode {
    let args: Args = match paracord_executor::runner::parse_args() {
        Ok(a) => a,
        Err(code) => return code,
    };
    match run(&args) {
        Ok(e) => ExitCode::from(e),
        Err(e) if stop_requested() => {
            eprintln!("paracord-ros2-sim {}: {e:#}", args.robot);
            ExitCode::from(Exit::Stopped)
        }
        Err(e) => {
            eprintln!("paracord-ros2-sim {}: error: {e:#}", args.robot);
            ExitCode::from(Exit::Input)
        }
    }
}
