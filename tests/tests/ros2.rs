//! The ROS 2 chain as a user runs it, `paracord demo --ros2`: the executor, the bridge
//! (`paracord-ros2`) and one simulated ROS 2 robot (`paracord-ros2-sim`) per robot, over
//! DDS. On loopback on the paper's experiment and a four-robot scenario, and across a real
//! network link: the executor and the bridge in one network namespace, the robots in
//! another, joined by a veth pair, with 1% loss, a bandwidth limit and a 50 ms delay each
//! way, and with a 30% burst of loss and a 2 s cut of the link.
//!
//! Every claim is checked on the simulated robots' *true* poses (their traces, mapped from
//! their odometry frames into the world): the footprints keep their clearance, every robot
//! ends at its goal, and during the cut every robot stops within its cmd_vel timeout plus
//! its braking time while the executor holds the fleet.
//!
//! The namespace tests need root, iproute2 and nftables (`.ci/run` installs nftables); when
//! namespaces cannot be made they fail and say why, rather than pass.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use paracord_executor::clock::monotonic_ns;
use paracord_shared::footprint::{clearance, Footprint};
use paracord_shared::geometry::{vec2, wrap_angle, Pose};
use paracord_tests::{paracord_bin, read_schedule, ros2_bins, workspace, Proc, ScheduleFile};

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

fn run(cmd: &[&str]) -> Result<(), String> {
    let out = Command::new(cmd[0])
        .args(&cmd[1..])
        .output()
        .map_err(|e| format!("{}: {e}", cmd.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{} failed: {}",
            cmd.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// Two network namespaces joined by a veth pair (10.231.N.1 and .2), deleted on drop.
struct Link {
    a: String,
    b: String,
    dev_a: String,
    dev_b: String,
}

impl Link {
    fn new() -> Link {
        let n = unique();
        let link = Link {
            a: format!("pc-{n}-exec"),
            b: format!("pc-{n}-robots"),
            dev_a: format!("pc{n}a"),
            dev_b: format!("pc{n}b"),
        };
        let subnet = n % 250;
        let (a, b, da, db) = (&link.a, &link.b, &link.dev_a, &link.dev_b);
        let addr_a = format!("10.231.{subnet}.1/24");
        let addr_b = format!("10.231.{subnet}.2/24");
        let steps: Vec<Vec<&str>> = vec![
            vec!["ip", "netns", "add", a],
            vec!["ip", "netns", "add", b],
            vec!["ip", "link", "add", da, "type", "veth", "peer", "name", db],
            vec!["ip", "link", "set", da, "netns", a],
            vec!["ip", "link", "set", db, "netns", b],
            vec!["ip", "-n", a, "addr", "add", &addr_a, "dev", da],
            vec!["ip", "-n", b, "addr", "add", &addr_b, "dev", db],
            vec!["ip", "-n", a, "link", "set", "lo", "up"],
            vec!["ip", "-n", b, "link", "set", "lo", "up"],
            vec!["ip", "-n", a, "link", "set", da, "up"],
            vec!["ip", "-n", b, "link", "set", db, "up"],
            // DDS discovers its peers by multicast.
            vec!["ip", "-n", a, "route", "add", "224.0.0.0/4", "dev", da],
            vec!["ip", "-n", b, "route", "add", "224.0.0.0/4", "dev", db],
        ];
        for s in &steps {
            if let Err(e) = run(s) {
                panic!(
                    "cannot make the network namespaces of this test (it needs root and iproute2): {e}"
                );
            }
        }
        for (ns, dev) in [(a, da), (b, db)] {
            for cmd in [
                vec![
                    "ip", "netns", "exec", ns, "nft", "add", "table", "inet", "impair",
                ],
                vec![
                    "ip",
                    "netns",
                    "exec",
                    ns,
                    "nft",
                    "add",
                    "chain",
                    "inet",
                    "impair",
                    "out",
                    "{ type filter hook output priority 0; }",
                ],
            ] {
                if let Err(e) = run(&cmd) {
                    panic!(
                        "cannot set up nftables in namespace {ns} for {dev} (install nftables: apt-get install nftables; .ci/run does): {e}"
                    );
                }
            }
        }
        link
    }

    /// Every packet leaving either end: dropped with probability `percent` / 100.
    fn loss(&self, percent: u32) {
        self.clear();
        for (ns, dev) in [(&self.a, &self.dev_a), (&self.b, &self.dev_b)] {
            let p = percent.to_string();
            run(&[
                "ip", "netns", "exec", ns, "nft", "add", "rule", "inet", "impair", "out",
                "oifname", dev, "numgen", "random", "mod", "100", "<", &p, "drop",
            ])
            .expect("an nft loss rule");
        }
    }

    /// Every packet leaving either end dropped: the link is cut.
    fn cut(&self) {
        self.clear();
        for (ns, dev) in [(&self.a, &self.dev_a), (&self.b, &self.dev_b)] {
            run(&[
                "ip", "netns", "exec", ns, "nft", "add", "rule", "inet", "impair", "out",
                "oifname", dev, "drop",
            ])
            .expect("an nft drop rule");
        }
    }

    /// No loss.
    fn clear(&self) {
        for ns in [&self.a, &self.b] {
            run(&[
                "ip", "netns", "exec", ns, "nft", "flush", "chain", "inet", "impair", "out",
            ])
            .expect("flush the nft chain");
        }
    }

    /// Both ends limited to `rate` (tc tbf).
    fn bandwidth(&self, rate: &str) {
        for (ns, dev) in [(&self.a, &self.dev_a), (&self.b, &self.dev_b)] {
            run(&["ip", "-n", ns, "link", "show", dev]).expect("the veth end");
            run(&[
                "ip", "netns", "exec", ns, "tc", "qdisc", "add", "dev", dev, "root", "tbf", "rate",
                rate, "burst", "32kbit", "latency", "100ms",
            ])
            .expect("a tbf qdisc");
        }
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        // The veth pair goes with its namespaces.
        let _ = run(&["ip", "netns", "del", &self.a]);
        let _ = run(&["ip", "netns", "del", &self.b]);
    }
}

/// One row of a simulated robot's trace, in the world frame.
#[derive(Clone, Copy, Debug)]
struct TrueState {
    t_ns: u64,
    pose: Pose,
    v: f64,
}

/// A robot's odometry frame as the demo's bridge file has it.
fn frames(out: &Path) -> Vec<(String, [f64; 3])> {
    let text = std::fs::read_to_string(out.join("bridge.toml")).expect("bridge.toml");
    let mut v = Vec::new();
    let mut name = None;
    for line in text.lines() {
        if let Some(n) = line
            .strip_prefix("[robot.")
            .and_then(|l| l.strip_suffix(']'))
        {
            name = Some(n.to_string());
        } else if let Some(rest) = line.strip_prefix("odom_to_world = [") {
            let nums: Vec<f64> = rest
                .trim_end_matches(']')
                .split(',')
                .map(|x| x.trim().parse().expect("a number"))
                .collect();
            v.push((
                name.clone().expect("a robot table"),
                [nums[0], nums[1], nums[2]],
            ));
        }
    }
    v
}

/// Robot `name`'s true states from its trace, mapped into the world by `frame`.
fn true_states(out: &Path, name: &str, frame: [f64; 3]) -> Vec<TrueState> {
    let path = out.join("ros2").join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (s, c) = frame[2].sin_cos();
    text.lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            let (x, y) = (f[1], f[2]);
            TrueState {
                t_ns: f[0] as u64,
                pose: Pose::new(
                    vec2(frame[0] + c * x - s * y, frame[1] + s * x + c * y),
                    wrap_angle(frame[2] + f[3]),
                ),
                v: f[4],
            }
        })
        .collect()
}

/// The least clearance between any two robots' footprints over the run, on their true
/// poses (each robot's sample against the others' samples nearest in time).
fn least_clearance(sched: &ScheduleFile, states: &[Vec<TrueState>]) -> (f64, String) {
    let fps: Vec<Footprint> = sched.robots.iter().map(|r| r.rebuild_footprint()).collect();
    let mut least = (f64::INFINITY, String::new());
    for i in 0..states.len() {
        for j in i + 1..states.len() {
            let mut k = 0;
            for a in states[i].iter().step_by(5) {
                while k + 1 < states[j].len() && states[j][k + 1].t_ns <= a.t_ns {
                    k += 1;
                }
                let b = &states[j][k];
                let d = clearance(&fps[i].place(&a.pose), &fps[j].place(&b.pose));
                if d < least.0 {
                    least = (
                        d,
                        format!(
                            "{} and {} at t = {:.2} s",
                            sched.robots[i].name,
                            sched.robots[j].name,
                            (a.t_ns - states[i][0].t_ns) as f64 * 1e-9
                        ),
                    );
                }
            }
        }
    }
    least
}

/// What a run of `paracord demo --ros2` left.
struct Ran {
    out: tempfile::TempDir,
    stdout: String,
    stderr: String,
    sched: ScheduleFile,
    states: Vec<Vec<TrueState>>,
}

/// Starts `paracord demo --ros2` on `scenario` (in namespace `exec_ns`, with the robots in
/// `robot_ns`, when given).
fn start(scenario: &str, link: Option<&Link>, robot_args: &str) -> (Proc, tempfile::TempDir) {
    ros2_bins();
    let out = tempfile::tempdir().expect("a temporary directory");
    let n = unique();
    let fleet = format!("t-ros2-{n}");
    // A domain of its own: a loopback run shares the machine's network with other tests.
    let domain = (100 + n % 100).to_string();
    let out_dir = out.path().to_str().expect("utf-8").to_string();
    let mut args: Vec<String> = [
        "demo",
        scenario,
        "--out",
        &out_dir,
        "--fleet",
        &fleet,
        "--ros2",
        "--domain-id",
        &domain,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if !robot_args.is_empty() {
        args.push(format!("--robot-args={robot_args}"));
    }
    let mut cmd = match link {
        Some(l) => {
            args.push("--robot-netns".into());
            args.push(l.b.clone());
            let mut c = Command::new("ip");
            c.args(["netns", "exec", &l.a]).arg(paracord_bin());
            c
        }
        None => Command::new(paracord_bin()),
    };
    cmd.args(&args);
    (
        Proc::spawn(&format!("paracord demo --ros2 {scenario}"), cmd),
        out,
    )
}

/// Waits for the demo to end and reads what it left; asserts the run finished.
fn finish(mut demo: Proc, out: tempfile::TempDir) -> Ran {
    let status = demo.expect_exit(Duration::from_secs(240));
    demo.drain();
    let (stdout, stderr) = (demo.stdout(), demo.stderr());
    assert_eq!(
        status.code(),
        Some(0),
        "the demo ended with {status}\nstdout:\n{stdout}\nstderr:\n{stderr}"
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("run "))
        .unwrap_or_else(|| panic!("no summary on stdout:\n{stdout}\n{stderr}"));
    assert!(
        line.starts_with("run Finished:"),
        "{line}\n{stdout}\n{stderr}"
    );
    let sched = read_schedule(&out.path().join("schedule.json"));
    let frames = frames(out.path());
    let states: Vec<Vec<TrueState>> = sched
        .robots
        .iter()
        .map(|r| {
            let f = frames
                .iter()
                .find(|(n, _)| *n == r.name)
                .unwrap_or_else(|| panic!("no frame of {} in bridge.toml", r.name))
                .1;
            true_states(out.path(), &r.name, f)
        })
        .collect();
    Ran {
        out,
        stdout,
        stderr,
        sched,
        states,
    }
}

/// Every robot at its goal (true pose within 5 cm of its path's end) and every pair of
/// footprints apart by at least the plan's margin, on the true poses.
fn check_safe_and_done(ran: &Ran, what: &str) -> f64 {
    for (r, states) in ran.sched.robots.iter().zip(&ran.states) {
        let path = r.rebuild_path();
        let goal = path.pose(path.length()).position;
        let last = states
            .last()
            .unwrap_or_else(|| panic!("{what}: {} has no trace", r.name));
        let off = (last.pose.position - goal).norm();
        assert!(
            off < 0.05,
            "{what}: {} ended {off:.3} m from its goal\n{}\n{}",
            r.name,
            ran.stdout,
            ran.stderr
        );
    }
    let (least, at) = least_clearance(&ran.sched, &ran.states);
    let margin = ran.sched.planner.margin;
    eprintln!("{what}: least clearance on the true poses {least:.4} m ({at}), margin {margin} m");
    assert!(
        least >= margin,
        "{what}: the footprints came within {least:.4} m ({at}), under the margin {margin} m\n{}",
        ran.stdout
    );
    least
}

/// When the first robot's true speed first exceeded `v`, ns (monotonic), polling its
/// trace while the demo runs.
fn wait_for_motion(out: &Path, demo: &mut Proc, v: f64) -> u64 {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        assert!(
            demo.try_wait().is_none(),
            "the demo ended before the robots moved:\n{}\n{}",
            demo.stdout(),
            demo.stderr()
        );
        if let Ok(dir) = std::fs::read_dir(out.join("ros2")) {
            for e in dir.flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "csv") {
                    let text = std::fs::read_to_string(&p).unwrap_or_default();
                    let moving = text.lines().skip(1).any(|l| {
                        l.split(',')
                            .nth(4)
                            .and_then(|x| x.parse::<f64>().ok())
                            .is_some_and(|x| x > v)
                    });
                    if moving {
                        return monotonic_ns();
                    }
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("no robot moved within 60 s:\n{}", demo.stderr());
}

fn scenario(name: &str) -> String {
    workspace()
        .join("config")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}

#[test]
fn demo_ros2_finishes_on_the_paper_experiment_and_four_robots_over_loopback() {
    let _serial = serial();
    for name in ["paper-experiment", "intersection-four"] {
        let (demo, out) = start(&scenario(name), None, "");
        let ran = finish(demo, out);
        check_safe_and_done(&ran, name);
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
fn across_a_link_with_loss_a_bandwidth_limit_and_a_delay_the_run_finishes_apart() {
    let _serial = serial();
    let link = Link::new();
    link.loss(1);
    link.bandwidth("4mbit");
    let (demo, out) = start(&scenario("intersection-four"), Some(&link), "--delay 0.05");
    let ran = finish(demo, out);
    check_safe_and_done(&ran, "intersection-four, 1% loss, 4 Mbit/s, 50 ms each way");
}

#[test]
fn across_a_link_a_burst_of_loss_and_a_cut_hold_the_fleet_and_the_run_resumes() {
    let _serial = serial();
    let link = Link::new();
    let (mut demo, out) = start(&scenario("paper-experiment"), Some(&link), "");
    let moving = wait_for_motion(out.path(), &mut demo, 0.05);
    // A 30% burst of loss for 3 s, 2 s of a clean link, then the link cut for 2 s.
    std::thread::sleep(Duration::from_secs(2));
    link.loss(30);
    std::thread::sleep(Duration::from_secs(3));
    link.clear();
    std::thread::sleep(Duration::from_secs(2));
    let cut_at = monotonic_ns();
    link.cut();
    std::thread::sleep(Duration::from_secs(2));
    link.clear();
    let cut_end = monotonic_ns();
    assert!(cut_at > moving);
    let ran = finish(demo, out);
    check_safe_and_done(&ran, "paper-experiment, a 30% burst and a 2 s cut");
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
        let bound = CMD_TIMEOUT + at_cut.v.abs() / decel(&r.name) + 3.0 * LAG + 0.1;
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
