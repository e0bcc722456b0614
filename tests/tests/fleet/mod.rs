//! The processes of one fleet as a user runs them (`paracord publish`, one `paracord-sim`
//! per robot, `paracord-exec`) and the helpers the tests across processes share.

#![allow(dead_code)]

use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use paracord_executor::transport::{clean_stale_resources, StatusMonitor};
use paracord_shared::msg::Feedback;
use paracord_tests::{exec_bin, plan, read_schedule, sim_bin, Proc};
use tempfile::TempDir;

/// Driver watchdog of `paracord-sim` (its default), s.
pub const WATCHDOG: f64 = 0.5;
/// Time of `paracord-sim` from standstill to top speed (its default), s.
pub const ACCEL_TIME: f64 = 0.5;
/// Feedback timeout of `paracord-exec` (its default), s.
pub const FEEDBACK_TIMEOUT: f64 = 0.1;
/// Below this a robot stands still, m/s.
pub const AT_REST: f64 = 1e-3;

/// These tests measure real-time behaviour: run them one at a time even without
/// `--test-threads=1`.
pub fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// A fleet name no other test (or test run) uses.
pub fn fleet(name: &str) -> String {
    format!("t-{name}-{}", std::process::id())
}

pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

pub fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// Builds every binary before a test starts its clocks.
pub fn build() {
    assert!(exec_bin().exists() && sim_bin().exists());
}

/// A planned scenario on offer (`paracord publish`), one `paracord-sim` per robot, the
/// executor, and a monitor of the executor's status and the robots' feedback.
pub struct Fleet {
    pub _dir: TempDir,
    pub name: String,
    pub robots: Vec<String>,
    pub max_speeds: Vec<f64>,
    pub monitor: StatusMonitor,
    // Fields drop in order: the executor first, then the drivers, then the publisher.
    pub exec: Proc,
    pub sims: Vec<Proc>,
    pub _publish: Proc,
    /// Newest feedback seen per robot.
    pub latest: Vec<Option<Feedback>>,
}

impl Fleet {
    pub fn start(test: &str, scenario: &str) -> Fleet {
        Fleet::start_with(test, scenario, &[])
    }

    /// As [`Fleet::start`], with `exec_args` for paracord-exec.
    pub fn start_with(test: &str, scenario: &str, exec_args: &[&str]) -> Fleet {
        build();
        let dir = plan(scenario);
        let sch = read_schedule(&dir.path().join("schedule.json"));
        let robots: Vec<String> = sch.robots.iter().map(|r| r.name.clone()).collect();
        let max_speeds = sch.robots.iter().map(|r| r.max_speed).collect();
        let name = fleet(test);
        let refs: Vec<&str> = robots.iter().map(|r| r.as_str()).collect();
        let monitor = StatusMonitor::open(&name, &refs).expect("open a status monitor");
        let publish = Proc::paracord(
            "paracord publish",
            &["publish", s(dir.path()), "--fleet", &name],
        );
        let sims = robots
            .iter()
            .map(|r| {
                Proc::sim(
                    &format!("paracord-sim {r}"),
                    &["--fleet", &name, "--robot", r],
                )
            })
            .collect();
        let mut args = vec!["--fleet", name.as_str()];
        args.extend_from_slice(exec_args);
        let exec = Proc::exec("paracord-exec", &args);
        Fleet {
            _dir: dir,
            latest: vec![None; robots.len()],
            name,
            robots,
            max_speeds,
            monitor,
            exec,
            sims,
            _publish: publish,
        }
    }

    /// Takes the newest feedback of every robot.
    pub fn poll(&mut self) {
        for i in 0..self.robots.len() {
            if let Some(fb) = self.monitor.newest_feedback(i) {
                self.latest[i] = Some(fb);
            }
        }
    }

    pub fn speeds(&self) -> Vec<f64> {
        self.latest
            .iter()
            .map(|f| f.map(|f| f.v).unwrap_or(0.0))
            .collect()
    }

    /// What every process wrote on stderr so far.
    pub fn stderr(&self) -> String {
        let mut out = format!("{}:\n{}", self.exec.name(), self.exec.stderr());
        for p in &self.sims {
            out += &format!("{}:\n{}", p.name(), p.stderr());
        }
        out + &format!("publish:\n{}", self._publish.stderr())
    }

    /// Waits (up to 20 s) until every robot drives faster than 0.5 m/s (in
    /// paper-two-robots A1 waits for A2 until about 9 s into the plan).
    pub fn wait_until_moving(&mut self) {
        let t0 = Instant::now();
        loop {
            self.poll();
            if self.speeds().iter().all(|v| *v > 0.5) {
                return;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "fleet {}: not every robot faster than 0.5 m/s after 20 s (speeds {:?})\n{}",
                self.name,
                self.speeds(),
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// Ends every process of `fleet`, then removes what the killed ones left in shared
/// memory.
pub fn shut_down(fleet: Fleet) {
    let name = fleet.name.clone();
    drop(fleet);
    clean_stale_resources(&name);
    let _ = paracord_executor::transport::remove_fleet(&name);
}

/// The number after `label` in `text` (`min clearance 0.1234 m` -> 0.1234).
pub fn figure_after(text: &str, label: &str) -> Option<f64> {
    let rest = &text[text.find(label)? + label.len()..];
    rest.split_whitespace()
        .next()?
        .trim_end_matches(',')
        .parse()
        .ok()
}
