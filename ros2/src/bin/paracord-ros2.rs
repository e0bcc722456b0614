//! `paracord-ros2`: the bridge between a paracord executor and ROS 2 robots.

use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use paracord_executor::clock::{Clock, MonotonicClock};
use paracord_executor::driver::Driver;
use paracord_executor::exit::Exit;
use paracord_executor::runner::{stop_on_signals, stop_requested};
use paracord_executor::settings::flag_in;
use paracord_ros2::bridge::{measured_at, RobotState};
use paracord_ros2::config::{self, BridgeConfig, CmdType, PoseType, POSE_TIMEOUT};
use paracord_ros2::msgs::ros_now_ns;
use paracord_ros2::node::{self, CmdPublisher, PoseSubscription, RosNode};
use paracord_shared::limits;

/// Connects ROS 2 robots to a paracord executor: a paracord driver for every robot of the
/// fleet's schedule (or those given with --robot) towards the executor, over iceoryx2, and
/// one ROS 2 node (`/paracord_bridge`) towards the robots.
///
/// Per robot it publishes geometry_msgs/msg/Twist on /ROBOT/cmd_vel: the forward speed
/// and turn rate that follow the robot's paracord path at the commanded speed from its
/// measured pose (paracord's Stanley path follower), on every new setpoint and at least at
/// --rate. It subscribes to nav_msgs/msg/Odometry on /ROBOT/odom, maps the pose from the
/// robot's odometry frame into the scenario's world frame and reports it to the executor.
/// Namespaces, topics, types (TwistStamped; PoseStamped, PoseWithCovarianceStamped) and
/// the odometry frames are set in the --config file (config/ros2/bridge.toml documents
/// every key).
///
/// Fail closed: a robot whose newest pose is older than the pose timeout is no longer
/// reported (the executor holds it: alone with passing orders, with the fleet on one plan
/// clock) and is commanded zero; setpoints older than the
/// setpoint timeout (the executor or its link gone) make every command zero, published at
/// --rate for as long as the bridge runs. If the bridge itself dies, the robot's own
/// cmd_vel timeout must stop it (0.5 s: see docs/ros2.md, "Fail closed, link by link").
///
/// The DDS domain is --domain-id, else the file's domain_id, else ROS_DOMAIN_ID, else 0.
///
/// Exit codes: 0 the run is over (every robot told to stop and at rest), 1 error, 2 stopped
/// by a signal (every robot is sent zero first).
#[derive(Parser)]
#[command(name = "paracord-ros2", version)]
struct Args {
    /// The fleet: services are named paracord/FLEET/...
    #[arg(long, default_value = "paracord")]
    fleet: String,
    /// The bridge's settings (config/ros2/bridge.toml documents every key; without one,
    /// every robot gets the defaults).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Bridge only these robots (repeat the flag; default: every robot of the schedule).
    #[arg(long = "robot")]
    robots: Vec<String>,
    /// The DDS domain, 0 to 232 (default: the file's, else ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain_id: Option<u16>,
    /// Command rate, Hz, in [1, 1000]: the least often a command (and a report) goes out
    /// (default: the file's rate_hz, else 50).
    #[arg(long, value_parser = flag_in(limits::RATE_HZ, "Hz"))]
    rate: Option<f64>,
    /// Pose timeout, s, in (0, 10] (default: the file's pose_timeout, else 0.25).
    #[arg(long, value_parser = flag_in(POSE_TIMEOUT, "s"))]
    pose_timeout: Option<f64>,
    /// Command type of every robot without its own in the file.
    #[arg(long, value_enum)]
    cmd_type: Option<CmdType>,
    /// Pose type of every robot without its own in the file.
    #[arg(long, value_enum)]
    pose_type: Option<PoseType>,
    /// How long to wait for the schedule, s, in (0, 86400].
    #[arg(long, default_value_t = 10.0, value_parser = flag_in(limits::WAIT, "s"))]
    timeout: f64,
}

/// The bridge's polling period: a new setpoint is passed on within this, ns.
const TICK_NS: u64 = 1_000_000;
/// Told to stop for this long (and at rest), a robot's run is over, ns.
const FINISH_AFTER_NS: u64 = 500_000_000;
/// Zero commands sent to every robot when the bridge stops, at the command rate.
const ZEROS_AT_EXIT: u32 = 5;

struct Link {
    state: RobotState,
    driver: Driver,
    cmd: CmdPublisher,
    pose: PoseSubscription,
}

fn settings(args: &Args) -> anyhow::Result<BridgeConfig> {
    let mut c = match &args.config {
        Some(p) => config::load(p)?,
        None => BridgeConfig::default(),
    };
    if let Some(r) = args.rate {
        c.rate_hz = r;
    }
    if let Some(t) = args.pose_timeout {
        c.pose_timeout = t;
    }
    if let Some(t) = args.cmd_type {
        c.cmd_type = t;
    }
    if let Some(t) = args.pose_type {
        c.pose_type = t;
    }
    if args.domain_id.is_some() {
        c.domain_id = args.domain_id;
    }
    Ok(c)
}

fn connect(args: &Args, c: &BridgeConfig) -> anyhow::Result<(RosNode, Vec<Link>)> {
    let wait = Duration::from_secs_f64(args.timeout);
    // The schedule's robots (every driver checks the schedule again when it connects).
    let bytes = paracord_executor::transport::receive_schedule(&args.fleet, "ros2-bridge", wait)
        .context("cannot get the fleet's schedule")?;
    let mut schedule = paracord_shared::wire::Schedule::boxed();
    schedule
        .decode_from(&bytes)
        .context("the fleet's schedule is invalid")?;
    let known: Vec<String> = schedule.names.iter().map(|n| n.to_string()).collect();
    let names = if args.robots.is_empty() {
        known.clone()
    } else {
        args.robots.clone()
    };
    if let Some(r) = names.iter().find(|r| !known.contains(r)) {
        anyhow::bail!(
            "robot {r:?} is not in the schedule (it has {})",
            known.join(", ")
        );
    }
    c.check_robots(&known)?;
    let domain = node::domain_id(c.domain_id)?;
    let mut ros = RosNode::start(domain, "/", "paracord_bridge")?;
    let mut links = Vec::new();
    for name in &names {
        let t = c.topics(name);
        // The robot's body as its table states it, else the schedule's (unchecked).
        let driver = match &t.body {
            Some(body) => Driver::connect_as(&args.fleet, name, body, wait),
            None => Driver::connect(&args.fleet, name, wait),
        }
        .with_context(|| format!("cannot connect robot {name}"))?;
        let cmd = ros.command_publisher(&t.namespace, &t.cmd_topic, t.cmd_type, &t.base_frame)?;
        let pose = ros.pose_subscription(&t.namespace, &t.pose_topic, t.pose_type)?;
        eprintln!(
            "paracord-ros2: {name}: {}/{} ({:?}) <- {}/{} ({:?}), odometry frame at ({}, {}, {} rad) of the world",
            t.namespace.trim_end_matches('/'),
            t.cmd_topic,
            t.cmd_type,
            t.namespace.trim_end_matches('/'),
            t.pose_topic,
            t.pose_type,
            t.odom_to_world.x,
            t.odom_to_world.y,
            t.odom_to_world.yaw
        );
        let mut driver = driver;
        driver.set_watchdog(c.setpoint_timeout);
        links.push(Link {
            state: RobotState::new(name, t),
            driver,
            cmd,
            pose,
        });
    }
    eprintln!(
        "paracord-ros2: fleet {}: {} robots in DDS domain {domain}, commands at least at {} Hz, pose timeout {} s",
        args.fleet,
        links.len(),
        c.rate_hz,
        c.pose_timeout
    );
    Ok((ros, links))
}

/// Publishes `(v, omega)` on `link`, stamped on the ROS clock with `stamp_mono` moved
/// onto it.
fn publish(link: &Link, v: f64, omega: f64, stamp_mono: u64, now_mono: u64) {
    let ros_now = ros_now_ns();
    let stamp = ros_now.saturating_sub(now_mono.saturating_sub(stamp_mono));
    link.cmd.publish(v, omega, stamp);
}

fn run(args: &Args) -> anyhow::Result<Exit> {
    let c = settings(args)?;
    let stop = stop_on_signals();
    let (ros, mut links) = connect(args, &c)?;
    let clock = MonotonicClock;
    let period = (1e9 / c.rate_hz).round() as u64;
    let pose_timeout = (c.pose_timeout * 1e9) as u64;
    let mut deadline = clock.now_ns();
    let mut matched_logged = vec![false; links.len()];
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let now = clock.now_ns();
        for (i, l) in links.iter_mut().enumerate() {
            let mut new_pose = false;
            if let Some(p) = l.pose.newest(&mut l.state.refused) {
                let measured = measured_at(p.stamp_ns, now, ros_now_ns(), now);
                l.state.take_pose(&p, measured, now);
                new_pose = true;
            }
            let was_stale = l.state.stale_since;
            if let Some((v, w, stamp)) =
                l.state
                    .cycle(&mut l.driver, now, pose_timeout, period, new_pose)
            {
                publish(l, v, w, stamp, now);
            }
            match (was_stale, l.state.stale_since) {
                (Some(t), None) if l.state.poses > 1 => eprintln!(
                    "paracord-ros2: {}: poses again after {:.2} s",
                    l.state.name,
                    (now - t) as f64 * 1e-9
                ),
                (None, Some(_)) if l.state.poses > 0 => eprintln!(
                    "paracord-ros2: {}: no pose for {} s: not reported, commanded zero",
                    l.state.name, c.pose_timeout
                ),
                _ => {}
            }
            if !matched_logged[i] && l.state.poses > 0 && l.cmd.matched(&ros.node) > 0 {
                matched_logged[i] = true;
                eprintln!("paracord-ros2: {}: robot connected", l.state.name);
            }
        }
        if links
            .iter()
            .all(|l| l.state.finished(now, FINISH_AFTER_NS, pose_timeout))
        {
            break;
        }
        deadline += TICK_NS;
        let now = clock.now_ns();
        if deadline < now {
            deadline = now;
        }
        clock.sleep_until(deadline);
    }
    // Zero to every robot, a few times (a lost sample must not leave one moving).
    for _ in 0..ZEROS_AT_EXIT {
        let now = clock.now_ns();
        for l in &links {
            publish(l, 0.0, 0.0, now, now);
        }
        std::thread::sleep(Duration::from_nanos(period.min(20_000_000)));
    }
    for l in &links {
        eprintln!(
            "paracord-ros2: {}: {} poses ({} refused), {} commands",
            l.state.name, l.state.poses, l.state.refused, l.state.commands
        );
    }
    Ok(if stop.load(Ordering::Relaxed) {
        Exit::Stopped
    } else {
        Exit::Success
    })
}

fn main() -> ExitCode {
    let args: Args = match paracord_executor::runner::parse_args() {
        Ok(a) => a,
        Err(code) => return code,
    };
    match run(&args) {
        Ok(e) => ExitCode::from(e),
        Err(e) if stop_requested() => {
            eprintln!("paracord-ros2: {e:#}");
            ExitCode::from(Exit::Stopped)
        }
        Err(e) => {
            eprintln!("paracord-ros2: error: {e:#}");
            ExitCode::from(Exit::Input)
        }
    }
}
