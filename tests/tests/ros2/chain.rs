//! The ROS 2 chain started by hand, process by process (the schedule on offer, the
//! simulated robots or a robot on Cyclone DDS, the bridge, the executor), and waiting for
//! its robots to move.

use std::process::Command;
use std::time::{Duration, Instant};

use paracord_tests::{read_schedule, ros2_bins, workspace, Proc, ScheduleFile};

use super::truth::{true_states, TrueState};
use super::unique;

/// The chain started by hand on crossing-short (two robots, A1 and A2): the schedule on offer, one
/// simulated ROS 2 robot per robot (each switched on at the start of its path, so that
/// its odometry frame is the world frame, the bridge's default), the bridge and the
/// executor. Every process ends with its guard.
pub struct Chain {
    pub dir: tempfile::TempDir,
    pub sched: ScheduleFile,
    _publish: Proc,
    pub robots: Vec<Proc>,
    pub bridge: Proc,
    pub exec: Proc,
}

impl Chain {
    /// Every robot publishing `pose_type` (a `--pose-type` value), the bridge reading it.
    pub fn start(pose_type: &str) -> Chain {
        Chain::start_with(&[], pose_type)
    }

    /// With the robots named in `cyclone` on Cyclone DDS (tests/interop/cyclone_robot.py,
    /// which publishes Odometry) instead of paracord-ros2-sim.
    pub fn start_with(cyclone: &[&str], pose_type: &str) -> Chain {
        ros2_bins();
        // Two robots, A1 and A2, crossing in a 10 s plan.
        let dir = paracord_tests::plan("config/crossing-short.toml");
        let sched = read_schedule(&dir.path().join("schedule.json"));
        let n = unique();
        let fleet = format!("t-ros2-chain-{n}");
        let domain = (100 + n % 100).to_string();
        let out = dir.path().to_str().expect("utf-8").to_string();
        let publish = Proc::paracord("paracord publish", &["publish", &out, "--fleet", &fleet]);
        std::fs::create_dir_all(dir.path().join("ros2")).expect("a directory");
        let robots = sched
            .robots
            .iter()
            .map(|r| {
                let start = r.rebuild_path().pose(0.0);
                let on_cyclone = cyclone.contains(&r.name.as_str());
                let mut cmd = if on_cyclone {
                    let mut c = Command::new("python3");
                    c.arg(workspace().join("tests/interop/cyclone_robot.py"));
                    c
                } else {
                    let mut c = Command::new(ros2_bins().join("paracord-ros2-sim"));
                    c.args(["--pose-type", pose_type]);
                    c
                };
                cmd.args(["--robot", &r.name, "--domain-id", &domain])
                    .args(["--max-speed", &r.max_speed.to_string(), "--accel", "0.3"])
                    .arg(format!("--x={}", start.position.x))
                    .arg(format!("--y={}", start.position.y))
                    .arg(format!("--yaw={}", start.heading))
                    .arg("--trace")
                    .arg(dir.path().join("ros2").join(format!("{}.csv", r.name)));
                let what = if on_cyclone {
                    "cyclone_robot.py"
                } else {
                    "paracord-ros2-sim"
                };
                Proc::spawn(&format!("{what} {}", r.name), cmd)
            })
            .collect();
        let mut cmd = Command::new(ros2_bins().join("paracord-ros2"));
        cmd.args(["--fleet", &fleet, "--domain-id", &domain])
            .args(["--pose-type", pose_type]);
        let bridge = Proc::spawn("paracord-ros2", cmd);
        let exec = Proc::exec("paracord-exec", &["--fleet", &fleet]);
        Chain {
            dir,
            sched,
            _publish: publish,
            robots,
            bridge,
            exec,
        }
    }

    pub fn stderr(&self) -> String {
        let mut s = format!(
            "exec:\n{}\nbridge:\n{}\n",
            self.exec.stderr(),
            self.bridge.stderr()
        );
        for r in &self.robots {
            s += &format!("{}:\n{}\n", r.name(), r.stderr());
        }
        s
    }

    /// Ends the robots (their traces are flushed at exit) and reads their rows: the true
    /// state (identity frames) with the last command applied and how many were applied.
    pub fn robot_rows(&mut self) -> Vec<Vec<(TrueState, f64, u64, bool)>> {
        for r in &self.robots {
            r.signal(libc::SIGTERM);
        }
        for r in &mut self.robots {
            r.expect_exit(Duration::from_secs(5));
        }
        self.sched
            .robots
            .iter()
            .map(|r| {
                let p = self.dir.path().join("ros2").join(format!("{}.csv", r.name));
                let states = true_states(self.dir.path(), &r.name, [0.0, 0.0, 0.0]);
                let text = std::fs::read_to_string(&p).expect("a trace");
                states
                    .into_iter()
                    .zip(text.lines().skip(1))
                    .map(|(st, l)| {
                        let f: Vec<&str> = l.split(',').collect();
                        (
                            st,
                            f[7].parse().expect("cmd_v"),
                            f[9].parse().expect("commands"),
                            f[6] == "1",
                        )
                    })
                    .collect()
            })
            .collect()
    }
}

/// Waits until every robot of `chain` drives faster than `v` (its trace), up to 60 s.
pub fn wait_all_moving(chain: &mut Chain, v: f64) {
    let t0 = Instant::now();
    loop {
        let moving = chain.sched.robots.iter().all(|r| {
            let p = chain
                .dir
                .path()
                .join("ros2")
                .join(format!("{}.csv", r.name));
            std::fs::read_to_string(p)
                .unwrap_or_default()
                .lines()
                .skip(1)
                .any(|l| {
                    l.split(',')
                        .nth(4)
                        .and_then(|x| x.parse::<f64>().ok())
                        .is_some_and(|x| x > v)
                })
        });
        if moving {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60) && chain.exec.try_wait().is_none(),
            "the robots did not all move:\n{}",
            chain.stderr()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// True when this machine's Python has Cyclone DDS.
pub fn cyclone_available() -> Result<(), String> {
    let out = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
    }
}
