//! The ROS 2 chain as a user runs it, `paracord demo --ros2`: the executor, the bridge
//! (`paracord-ros2`) and one simulated ROS 2 robot (`paracord-ros2-sim`) per robot, over
//! DDS. On loopback on two robots crossing (in the domain of `ROS_DOMAIN_ID`), and on
//! four robots across a real network link: the executor and the bridge in one network
//! namespace, the robots in another, joined by a veth pair, with 1% loss, a bandwidth limit
//! and a 50 ms delay each way throughout, a 30% burst of loss and a 2 s cut of the link.
//! Then the chain started by hand: the executor killed, the bridge killed (with robots that
//! publish PoseStamped and PoseWithCovarianceStamped), and a robot on Eclipse Cyclone DDS.
//!
//! Every claim is checked on the simulated robots' *true* poses (their traces, mapped from
//! their odometry frames into the world): the footprints keep their clearance, every robot
//! ends at its goal, during the cut every robot stops within its cmd_vel timeout plus its
//! braking time while the executor holds the fleet, and a robot whose bridge or executor is
//! gone stops.
//!
//! The namespace tests need root, iproute2 and nftables, the interop test Python's
//! `cyclonedds` (each installs what is missing: apt-get, pip); without them they fail and
//! say why, rather than pass.
//!
//! What the simulated robots truly did (their traces in the world frame, the least
//! clearance) is read in `truth`, a run of `paracord demo --ros2` started and checked in
//! `demo`, the chain started by hand in `chain`.

#[path = "ros2/chain.rs"]
mod chain;
#[path = "ros2/demo.rs"]
mod demo;
#[path = "ros2/truth.rs"]
mod truth;

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use paracord_executor::clock::monotonic_ns;
use paracord_executor::netns::NetnsPair;

use chain::{cyclone_available, wait_all_moving, Chain};
use demo::{check_safe_and_done, finish, scenario, start, wait_for_motion, Domain};
use truth::{least_clearance, TrueState};

/// The simulated robots' cmd_vel timeout (paracord-ros2-sim's default), s.
const CMD_TIMEOUT: f64 = 0.5;
/// The simulated robots' first-order lag (paracord-sim's default), s.
const LAG: f64 = 0.05;
/// Below this a robot stands, m/s.
const AT_REST: f64 = 0.01;

/// Real time: one test at a time.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// A number unique to this test process and call.
fn unique() -> u32 {
    static N: AtomicU32 = AtomicU32::new(0);
    (std::process::id() % 1000) * 10 + N.fetch_add(1, Ordering::Relaxed)
}

/// Two namespaces joined by a veth pair; fails the test, saying why, when they cannot be
/// made.
fn link() -> NetnsPair {
    // Installed when missing (paracord_tests::provision_nftables).
    paracord_tests::provision_nftables();
    NetnsPair::new(unique()).unwrap_or_else(|e| {
        panic!(
            "cannot make the network namespaces of this test (it needs root, iproute2 and nftables, which it installs with apt-get when missing): {e}"
        )
    })
}

#[test]
fn demo_ros2_finishes_over_loopback_in_the_domain_of_ros_domain_id() {
    let _serial = serial();
    // (The other runs give the domain as a flag; intersection-four runs across a link.)
    // crossing-short: the two robots of the paper's experiment crossing in a 10 s run.
    {
        let (name, domain_by) = ("crossing-short", Domain::Env);
        let (demo, out) = start(&scenario(name), None, "", domain_by);
        let ran = finish(demo, out);
        check_safe_and_done(&ran, name);
        // The domain reached every process: given as a flag, or read from ROS_DOMAIN_ID.
        let domain = ran
            .stderr
            .lines()
            .find_map(|l| l.split("in DDS domain ").nth(1))
            .and_then(|r| r.split(',').next())
            .unwrap_or_else(|| panic!("{name}: the bridge names no domain:\n{}", ran.stderr));
        let robots_domains = ran
            .stderr
            .lines()
            .filter(|l| {
                l.starts_with("paracord-ros2-sim") && l.contains(&format!("domain {domain},"))
            })
            .count();
        assert_eq!(
            robots_domains,
            ran.sched.robots.len(),
            "{name}: the robots' domains:\n{}",
            ran.stderr
        );
        // The bridge mapped every robot's odometry frame: the robots started at their
        // origins, far from the world's.
        assert!(ran.stderr.contains("odometry frame at"), "{}", ran.stderr);
        for r in &ran.sched.robots {
            let summary = std::fs::read_to_string(
                ran.out.path().join("ros2").join(format!("{}.json", r.name)),
            )
            .expect("a robot's summary");
            assert!(summary.contains("\"commands\":"), "{summary}");
        }
    }
}

#[test]
fn demo_ros2_with_2_cm_of_localisation_noise_finishes_and_blames_no_robot() {
    // The simulated ROS 2 robots publish their position with 2 cm of white noise on x and
    // y, stated in the Odometry's covariance; the bridge passes it on, the executor's
    // estimates average it: the run finishes and keeps the margin at the robots' true
    // poses, and no hold names a robot as lost, relocalised, disobeying or off its path.
    // (crossing-short's plan leaves 1 cm after stopping, less than the monitor's allowance
    // for the noise: a clearance hold where the two pass is the monitor doing its job, and
    // on the real clock over DDS it comes in some runs and not in others.)
    let _serial = serial();
    let name = "crossing-short";
    let (demo, out) = start(&scenario(name), None, "--noise 0.02", Domain::Flag);
    let ran = finish(demo, out);
    check_safe_and_done(&ran, name);
    for line in ran
        .stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("at plan time"))
    {
        assert!(
            line.contains("clearance after stopping below the margin"),
            "a hold that blames a robot: {line}\n{}",
            ran.stdout
        );
    }
    // The noise reached the executor: the reported positions (trace.csv, each report
    // once) jump from report to report by more than motion at these speeds can.
    let trace = std::fs::read_to_string(ran.out.path().join("trace.csv")).expect("trace.csv");
    for r in &ran.sched.robots {
        let mut s: Vec<f64> = Vec::new();
        for line in trace.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            if f.get(3) == Some(&r.name.as_str()) {
                let v: f64 = f[4].parse().expect("s");
                if s.last() != Some(&v) {
                    s.push(v);
                }
            }
        }
        let second: Vec<f64> = s.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
        let rms = (second.iter().map(|d| d * d).sum::<f64>() / second.len().max(1) as f64).sqrt();
        // White noise of 2 cm along the path: second differences of about sqrt(6) x 2 cm.
        assert!(
            second.len() > 200 && rms > 0.02,
            "{}: {} reports, second differences' RMS {rms:.4} m",
            r.name,
            s.len()
        );
    }
}

#[test]
fn across_a_link_with_loss_a_delay_a_burst_and_a_cut_the_fleet_holds_and_finishes_apart() {
    let _serial = serial();
    let link = link();
    // Throughout: 1% loss each way, 4 Mbit/s (four robots send about 1.9), 50 ms each way.
    link.loss(1).expect("1% loss");
    link.bandwidth("4mbit").expect("a bandwidth limit");
    let delay = 0.05;
    let (mut demo, out) = start(
        &scenario("intersection-four"),
        Some(&link),
        &format!("--delay {delay}"),
        Domain::Flag,
    );
    let moving = wait_for_motion(out.path(), &mut demo, 0.05);
    // A 30% burst of loss for 3 s, 2 s at 1%, then the link cut for 2 s.
    std::thread::sleep(Duration::from_secs(2));
    link.loss(30).expect("30% loss");
    std::thread::sleep(Duration::from_secs(3));
    link.loss(1).expect("1% loss");
    std::thread::sleep(Duration::from_secs(2));
    let cut_at = monotonic_ns();
    link.cut().expect("a cut");
    std::thread::sleep(Duration::from_secs(2));
    link.loss(1).expect("1% loss");
    let cut_end = monotonic_ns();
    assert!(cut_at > moving);
    let ran = finish(demo, out);
    check_safe_and_done(
        &ran,
        "intersection-four, 1% loss, 4 Mbit/s, 50 ms each way, a 30% burst and a 2 s cut",
    );
    // During the cut every robot stopped within its cmd_vel timeout and its braking time,
    // and stood until the link returned.
    // Each simulated robot's braking limit, as its summary has it.
    let decel = |name: &str| -> f64 {
        let p = ran.out.path().join("ros2").join(format!("{name}.json"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).expect("a robot's summary"))
                .expect("JSON");
        v["decel"].as_f64().expect("decel in the summary")
    };
    for (r, states) in ran.sched.robots.iter().zip(&ran.states) {
        let at_cut = states
            .iter()
            .find(|s| s.t_ns >= cut_at)
            .unwrap_or_else(|| panic!("{}: no trace at the cut", r.name));
        // (Commands already in the robot's delay stage still arrive after the cut.)
        let bound = delay + CMD_TIMEOUT + at_cut.v.abs() / decel(&r.name) + 3.0 * LAG + 0.1;
        let stopped_by = cut_at + (bound * 1e9) as u64;
        let moving_late: Vec<&TrueState> = states
            .iter()
            .filter(|s| s.t_ns >= stopped_by && s.t_ns <= cut_end && s.v.abs() > AT_REST)
            .collect();
        assert!(
            moving_late.is_empty(),
            "{}: still at {:.3} m/s {:.2} s into the cut (bound {bound:.2} s)",
            r.name,
            moving_late[0].v,
            (moving_late[0].t_ns - cut_at) as f64 * 1e-9
        );
    }
    // The executor held the fleet for the cut (its trace: mode "hold" for most of 2 s).
    let trace = std::fs::read_to_string(ran.out.path().join("trace.csv")).expect("trace.csv");
    let mut longest = 0.0f64;
    let mut since: Option<f64> = None;
    for l in trace.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let t: f64 = f[0].parse().unwrap();
        if f[2] == "hold" {
            let s = *since.get_or_insert(t);
            longest = longest.max(t - s);
        } else {
            since = None;
        }
    }
    assert!(
        longest >= 1.5,
        "the executor's longest hold is {longest:.2} s; the link was cut for 2 s\n{}",
        ran.stdout
    );
}

#[test]
fn when_the_executor_dies_the_bridge_commands_zero_at_its_rate_and_keeps_doing_so() {
    let _serial = serial();
    // The robots publish only their poses (a localisation's PoseStamped): the bridge
    // estimates their speeds.
    let mut chain = Chain::start("pose-stamped");
    wait_all_moving(&mut chain, 0.05);
    // The traces are written in blocks: let a second pass so the kill lands mid-motion.
    std::thread::sleep(Duration::from_secs(1));
    let killed = monotonic_ns();
    chain.exec.kill();
    std::thread::sleep(Duration::from_secs(3));
    assert!(
        chain.bridge.try_wait().is_none(),
        "the bridge ended:\n{}",
        chain.stderr()
    );
    let rows = chain.robot_rows();
    // The bridge's setpoint timeout (0.5 s) and a command period (20 ms) later, every
    // command is zero; they keep coming at 50 Hz, so the robot's own timeout never trips.
    let zero_from = killed + 600_000_000;
    for (r, rows) in chain.sched.robots.iter().zip(&rows) {
        let after: Vec<_> = rows.iter().filter(|x| x.0.t_ns >= zero_from).collect();
        assert!(!after.is_empty(), "{}: no trace after the kill", r.name);
        let moving: Vec<_> = after.iter().filter(|x| x.1 != 0.0).collect();
        assert!(
            moving.is_empty(),
            "{}: commanded {} m/s {:.2} s after the executor died",
            r.name,
            moving[0].1,
            (moving[0].0.t_ns - killed) as f64 * 1e-9
        );
        let (first, last) = (after[0], after[after.len() - 1]);
        let seconds = (last.0.t_ns - first.0.t_ns) as f64 * 1e-9;
        let got = last.2 - first.2;
        assert!(
            got as f64 >= 0.8 * 50.0 * seconds,
            "{}: {got} commands in {seconds:.2} s after the executor died (50 Hz expected)",
            r.name
        );
        assert!(
            after.iter().all(|x| !x.3),
            "{}: its cmd_vel timeout tripped: the zeros stopped",
            r.name
        );
        assert!(last.0.v.abs() < AT_REST, "{}: at {} m/s", r.name, last.0.v);
        eprintln!(
            "executor killed: {} got {got} zero commands in {seconds:.2} s, at rest",
            r.name
        );
    }
}

#[test]
fn when_the_bridge_dies_each_robot_stops_by_its_own_timeout_and_the_executor_holds() {
    let _serial = serial();
    // Poses as AMCL publishes them.
    let mut chain = Chain::start("pose-with-covariance-stamped");
    wait_all_moving(&mut chain, 0.05);
    std::thread::sleep(Duration::from_secs(1));
    let killed = monotonic_ns();
    chain.bridge.kill();
    std::thread::sleep(Duration::from_secs(3));
    let rows = chain.robot_rows();
    // Judged on each robot's own trace: every 2 ms step's time (its clock), the commands
    // applied so far and whether its cmd_vel timeout has tripped (`base.timed_out`: more
    // than CMD_TIMEOUT since the last command was applied). The test's clock only says
    // which part of the trace follows the kill.
    let timeout_ns = (CMD_TIMEOUT * 1e9) as u64;
    // paracord-ros2-sim's step, ns.
    const STEP_NS: u64 = 2_000_000;
    for (r, rows) in chain.sched.robots.iter().zip(&rows) {
        let t = |k: usize| rows[k].0.t_ns;
        // The bridge died: the robot's last command is the last it ever applied.
        let last = rows
            .last()
            .unwrap_or_else(|| panic!("{}: no trace", r.name))
            .2;
        let applied = rows
            .iter()
            .position(|x| x.2 == last)
            .expect("the row of the last command");
        assert!(applied > 0, "{}: no command before the kill", r.name);
        let trip = (applied..rows.len())
            .find(|&k| rows[k].3)
            .unwrap_or_else(|| panic!("{}: its cmd_vel timeout never tripped", r.name));
        assert!(
            t(trip) >= killed,
            "{}: its timeout tripped before the bridge died",
            r.name
        );
        // The command was applied after the step before its row and by its row; the
        // timeout tripped after the step before the trip's row and by that row. (Less a
        // step: a command stamped on arrival between a step's clock reading and its read
        // of the commands is applied a step later.)
        let after = |a: usize, b: usize| (t(b) - t(a)) as f64 * 1e-9;
        assert!(
            t(trip - 1) - t(applied) <= timeout_ns
                && t(trip) - t(applied - 1) + STEP_NS > timeout_ns,
            "{}: cmd_vel timeout between {:.3} and {:.3} s after its last command, not {CMD_TIMEOUT} s",
            r.name,
            after(applied, trip - 1),
            after(applied - 1, trip)
        );
        // From the trip it brakes at 0.3 m/s² (--accel 0.3) to rest, through its
        // first-order lag.
        let v = rows[trip].0.v.abs();
        let stop = v / 0.3 + 3.0 * LAG;
        let rest_by = t(trip) + (stop * 1e9) as u64;
        let late = rows
            .iter()
            .find(|x| x.0.t_ns >= rest_by && x.0.v.abs() > AT_REST);
        assert!(
            late.is_none(),
            "{}: still at {:.3} m/s {:.2} s after its timeout tripped at {v:.3} m/s",
            r.name,
            late.map_or(0.0, |x| x.0.v),
            late.map_or(0.0, |x| (x.0.t_ns - t(trip)) as f64 * 1e-9)
        );
        eprintln!(
            "bridge killed: {} tripped {:.3} s after its last command, {:.3} s after the kill, at {v:.3} m/s, at rest within {:.2} s",
            r.name,
            after(applied, trip),
            (t(trip) - killed) as f64 * 1e-9,
            stop
        );
    }
    // The executor lost every report and held the fleet.
    chain.exec.signal(libc::SIGINT);
    chain.exec.expect_exit(Duration::from_secs(10));
    chain.exec.drain();
    let out = chain.exec.stdout();
    assert!(
        out.contains("too old") && !out.contains("run Finished"),
        "the executor did not hold on the lost reports:\n{out}\n{}",
        chain.stderr()
    );
}

#[test]
fn a_robot_on_cyclone_dds_is_driven_through_the_bridge_to_its_goal() {
    let _serial = serial();
    paracord_tests::provision_cyclonedds();
    if let Err(e) = cyclone_available() {
        panic!(
            "this test drives a robot on Eclipse Cyclone DDS: it needs Python's binding, which it installs with pip when missing (pip install cyclonedds): {e}"
        );
    }
    // A1 on Cyclone DDS (another DDS, ROS 2's wire format written by hand), A2 on RustDDS.
    let mut chain = Chain::start_with(&["A1"], "odometry");
    let status = chain.exec.expect_exit(Duration::from_secs(120));
    chain.exec.drain();
    let out = chain.exec.stdout();
    assert!(
        status.success() && out.contains("run Finished"),
        "the run did not finish with A1 on Cyclone DDS:\n{out}\n{}",
        chain.stderr()
    );
    let rows = chain.robot_rows();
    for (r, rows) in chain.sched.robots.iter().zip(&rows) {
        let path = r.rebuild_path();
        let goal = path.pose(path.length()).position;
        let last = rows
            .last()
            .unwrap_or_else(|| panic!("{}: no trace", r.name));
        let off = (last.0.pose.position - goal).norm();
        assert!(off < 0.05, "{}: ended {off:.3} m from its goal", r.name);
        assert!(last.2 > 100, "{}: took only {} commands", r.name, last.2);
    }
    let ran_states: Vec<Vec<TrueState>> = rows
        .iter()
        .map(|r| r.iter().map(|x| x.0).collect())
        .collect();
    let (least, at) = least_clearance(&chain.sched, &ran_states);
    assert!(
        least >= chain.sched.planner.margin,
        "the footprints came within {least:.4} m ({at})"
    );
}
