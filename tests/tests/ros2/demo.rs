//! A run of `paracord demo --ros2`: started on a scenario (over loopback or across a
//! network link, in a DDS domain chosen by flag or by environment), waited for and read
//! back, and checked for clearance and goals on the robots' true poses.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use paracord_executor::clock::monotonic_ns;
use paracord_executor::netns::NetnsPair;
use paracord_tests::{paracord_bin, read_schedule, ros2_bins, workspace, Proc, ScheduleFile};

use super::truth::{frames, least_clearance, true_states, TrueState};
use super::unique;

/// What a run of `paracord demo --ros2` left.
pub struct Ran {
    pub out: tempfile::TempDir,
    pub stdout: String,
    pub stderr: String,
    pub sched: ScheduleFile,
    pub states: Vec<Vec<TrueState>>,
}

/// How a run chooses its DDS domain.
#[derive(Clone, Copy, PartialEq)]
pub enum Domain {
    /// `paracord demo --domain-id N`, passed on to the bridge and the robots.
    Flag,
    /// `ROS_DOMAIN_ID=N` in the environment, which every process reads by itself.
    Env,
}

/// Starts `paracord demo --ros2` on `scenario` (across `link` when given: the executor and
/// the bridge in its namespace `a`, the robots in `b`), passing `robot_args` on to the
/// robots, in a DDS domain of its own chosen as `domain_by` says.
pub fn start(
    scenario: &str,
    link: Option<&NetnsPair>,
    robot_args: &str,
    domain_by: Domain,
) -> (Proc, tempfile::TempDir) {
    ros2_bins();
    let out = tempfile::tempdir().expect("a temporary directory");
    let n = unique();
    let fleet = format!("t-ros2-{n}");
    // A domain of its own: a loopback run shares the machine's network with other tests.
    let domain = (100 + n % 100).to_string();
    let out_dir = out.path().to_str().expect("utf-8").to_string();
    let mut args: Vec<String> = [
        "demo", scenario, "--out", &out_dir, "--fleet", &fleet, "--ros2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if domain_by == Domain::Flag {
        args.push("--domain-id".into());
        args.push(domain.clone());
    }
    if link.is_some() {
        // A cut link silences every robot: with one plan clock the fleet's hold is the
        // executor's trace to check (each robot on its own clock would be held alone).
        args.push("--execution".into());
        args.push("clock".into());
    }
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
    if domain_by == Domain::Env {
        cmd.env("ROS_DOMAIN_ID", &domain);
    } else {
        cmd.env_remove("ROS_DOMAIN_ID");
    }
    (
        Proc::spawn(&format!("paracord demo --ros2 {scenario}"), cmd),
        out,
    )
}

/// Waits for the demo to end and reads what it left; asserts the run finished.
pub fn finish(mut demo: Proc, out: tempfile::TempDir) -> Ran {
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
pub fn check_safe_and_done(ran: &Ran, what: &str) -> f64 {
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
pub fn wait_for_motion(out: &Path, demo: &mut Proc, v: f64) -> u64 {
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

pub fn scenario(name: &str) -> String {
    workspace()
        .join("config")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}
