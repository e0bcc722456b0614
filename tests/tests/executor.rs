//! The executor and its drivers as separate processes over iceoryx2, as a user runs them:
//! `paracord demo` on every shipped scenario, the drivers' watchdog when the executor dies,
//! the executor's hold when a driver dies, and the executor's refusals (a malformed
//! schedule, missing drivers). Every process a test starts is ended and reaped by a
//! [`Proc`] guard, also when the test fails.
//!
//! Timing bounds are those of the defaults: driver watchdog 0.5 s, simulated
//! acceleration time 0.5 s (standstill to top speed), executor feedback timeout 0.1 s.

use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use paracord_executor::clock::monotonic_ns;
use paracord_executor::transport::{
    clean_stale_resources, receive_schedule, SchedulePublisher, StatusMonitor,
};
use paracord_shared::msg::{DriverStatus, Feedback, HoldKind, Mode};
use paracord_shared::wire::Schedule;
use paracord_tests::{exec_bin, plan, read_schedule, shipped_scenarios, sim_bin, Proc};
use tempfile::TempDir;

/// Driver watchdog of `paracord-sim` (its default), s.
const WATCHDOG: f64 = 0.5;
/// Time of `paracord-sim` from standstill to top speed (its default), s.
const ACCEL_TIME: f64 = 0.5;
/// Feedback timeout of `paracord-exec` (its default), s.
const FEEDBACK_TIMEOUT: f64 = 0.1;
/// Below this a robot stands still, m/s.
const AT_REST: f64 = 1e-3;

/// These tests measure real-time behaviour: run them one at a time even without
/// `--test-threads=1`.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// A fleet name no other test (or test run) uses.
fn fleet(name: &str) -> String {
    format!("t-{name}-{}", std::process::id())
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// Builds every binary before a test starts its clocks.
fn build() {
    assert!(exec_bin().exists() && sim_bin().exists());
}

/// The number after `key` in `line` (e.g. `"elapsed "` in `"elapsed 12.3 s"`).
fn number_after(line: &str, key: &str) -> f64 {
    let rest = &line[line
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in {line:?}"))
        + key.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("no number after {key:?} in {line:?}: {e}"))
}

#[test]
fn demo_completes_on_every_shipped_scenario() {
    let _serial = serial();
    build();
    let scenarios = shipped_scenarios();
    assert!(!scenarios.is_empty());
    for scenario in &scenarios {
        let stem = scenario.file_stem().unwrap().to_string_lossy().to_string();
        let out = tempfile::tempdir().expect("temporary directory");
        let fleet = fleet(&format!("demo-{stem}"));
        let mut demo = Proc::paracord(
            &format!("paracord demo {stem}"),
            &[
                "demo",
                s(scenario),
                "--out",
                s(out.path()),
                "--fleet",
                &fleet,
            ],
        );
        let status = demo.expect_exit(Duration::from_secs(240));
        demo.drain();
        let (stdout, stderr) = (demo.stdout(), demo.stderr());
        assert_eq!(
            status.code(),
            Some(0),
            "{stem}: demo ended with {status}\nstdout:\n{stdout}\nstderr:\n{stderr}"
        );
        let line = stdout
            .lines()
            .find(|l| l.starts_with("run "))
            .unwrap_or_else(|| panic!("{stem}: no summary on stdout:\n{stdout}\n{stderr}"));
        eprintln!("{stem}: {line}");
        assert!(
            line.starts_with("run Finished:"),
            "{stem}: {line}\n{stdout}"
        );
        let elapsed = number_after(line, "elapsed ");
        let makespan = number_after(line, "planned makespan ");
        let planned = read_schedule(&out.path().join("schedule.json"))
            .metrics
            .makespan;
        assert!(
            (makespan - planned).abs() < 0.01,
            "{stem}: the executor ran a makespan of {makespan} s, the plan has {planned} s"
        );
        assert!(
            (elapsed - makespan).abs() <= 0.3 * makespan + 2.0,
            "{stem}: elapsed {elapsed} s against a makespan of {makespan} s\n{stdout}"
        );
        // The run recorded for Foxglove: every cycle's status, the robots' reports.
        let mcap_bytes = std::fs::read(out.path().join("run.mcap"))
            .unwrap_or_else(|e| panic!("{stem}: run.mcap: {e}\n{stderr}"));
        let (mut statuses, mut reports) = (0usize, 0usize);
        for m in mcap::MessageStream::new(&mcap_bytes).expect("an MCAP file") {
            let m = m.expect("a readable message");
            statuses += usize::from(m.channel.topic == "/paracord/status");
            reports += usize::from(m.channel.topic.ends_with("/feedback"));
        }
        let cycles = number_after(
            stdout
                .lines()
                .find(|l| l.trim_start().starts_with("cycles "))
                .unwrap_or(""),
            "cycles ",
        ) as usize;
        assert_eq!(
            statuses, cycles,
            "{stem}: {statuses} statuses of {cycles} cycles"
        );
        assert!(reports > 0, "{stem}: no reports recorded");
        let clearance_line = stdout
            .lines()
            .find(|l| l.contains("min clearance "))
            .unwrap_or_else(|| panic!("{stem}: no clearance in the summary:\n{stdout}"));
        let clearance = number_after(clearance_line, "min clearance ");
        assert!(
            clearance > 0.0,
            "{stem}: min clearance {clearance} m\n{stdout}"
        );
        let holds_line = stdout
            .lines()
            .find(|l| l.trim_start().starts_with("holds "))
            .unwrap_or_else(|| panic!("{stem}: no holds in the summary:\n{stdout}"));
        // No hold, but for the monitor's anticipation: in real time on a loaded machine a
        // robot can lag enough that the clearance the fleet would keep if it stopped now
        // dips to the margin (crossing-short's plan keeps 2 cm over it with robots that
        // brake at 0.5 m/s²), and holding then is the safe reaction, not a failure.
        let causes: Vec<&str> = stdout
            .lines()
            .filter(|l| l.trim_start().starts_with("at plan time "))
            .collect();
        let anticipated = |l: &&str| l.contains("clearance after stopping below the margin");
        assert!(
            number_after(holds_line, "holds ") == 0.0
                || (!causes.is_empty() && causes.iter().all(anticipated)),
            "{stem}: the fleet was held\n{stdout}"
        );
        eprintln!("{stem}: min clearance {clearance} m, {}", holds_line.trim());
    }
}

/// A planned scenario on offer (`paracord publish`), one `paracord-sim` per robot, the
/// executor, and a monitor of the executor's status and the robots' feedback.
struct Fleet {
    _dir: TempDir,
    name: String,
    robots: Vec<String>,
    max_speeds: Vec<f64>,
    monitor: StatusMonitor,
    // Fields drop in order: the executor first, then the drivers, then the publisher.
    exec: Proc,
    sims: Vec<Proc>,
    _publish: Proc,
    /// Newest feedback seen per robot.
    latest: Vec<Option<Feedback>>,
}

impl Fleet {
    fn start(test: &str, scenario: &str) -> Fleet {
        Fleet::start_with(test, scenario, &[])
    }

    /// As [`Fleet::start`], with `exec_args` for paracord-exec.
    fn start_with(test: &str, scenario: &str, exec_args: &[&str]) -> Fleet {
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
    fn poll(&mut self) {
        for i in 0..self.robots.len() {
            if let Some(fb) = self.monitor.newest_feedback(i) {
                self.latest[i] = Some(fb);
            }
        }
    }

    fn speeds(&self) -> Vec<f64> {
        self.latest
            .iter()
            .map(|f| f.map(|f| f.v).unwrap_or(0.0))
            .collect()
    }

    /// What every process wrote on stderr so far.
    fn stderr(&self) -> String {
        let mut out = format!("{}:\n{}", self.exec.name(), self.exec.stderr());
        for p in &self.sims {
            out += &format!("{}:\n{}", p.name(), p.stderr());
        }
        out + &format!("publish:\n{}", self._publish.stderr())
    }

    /// Waits (up to 20 s) until every robot drives faster than 0.5 m/s (in
    /// paper-two-robots A1 waits for A2 until about 9 s into the plan).
    fn wait_until_moving(&mut self) {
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
fn shut_down(fleet: Fleet) {
    let name = fleet.name.clone();
    drop(fleet);
    clean_stale_resources(&name);
    let _ = paracord_executor::transport::remove_fleet(&name);
}

#[test]
fn killing_the_executor_makes_drivers_stop_within_the_watchdog() {
    let _serial = serial();
    let mut f = Fleet::start("kill-exec", "config/paper-two-robots.toml");
    f.wait_until_moving();
    f.poll();
    let m = f.robots.len();
    let v0 = f.speeds();
    let killed = monotonic_ns();
    f.exec.kill();
    // Until its watchdog trips a driver follows the last setpoint (a robot may still
    // accelerate), then ramps down at the acceleration limit: the bound per robot is
    // watchdog + (speed at the trip / top speed) x acceleration time + 0.3 s slack.
    let mut watchdog_at: Vec<Option<(f64, f64)>> = vec![None; m];
    let mut rest_at: Vec<Option<f64>> = vec![None; m];
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(3) {
        for i in 0..m {
            if let Some(fb) = f.monitor.newest_feedback(i) {
                if fb.time_ns < killed {
                    continue;
                }
                let at = secs(fb.time_ns - killed);
                if fb.status == DriverStatus::Watchdog as u32 {
                    watchdog_at[i].get_or_insert((at, fb.v));
                }
                if fb.v.abs() < AT_REST {
                    rest_at[i].get_or_insert(at);
                } else {
                    rest_at[i] = None;
                }
                f.latest[i] = Some(fb);
            }
        }
        if rest_at.iter().all(|r| r.is_some()) && watchdog_at.iter().all(|w| w.is_some()) {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let bound = |i: usize| {
        let v = watchdog_at[i].map_or(0.0, |w| w.1).abs().max(v0[i].abs());
        WATCHDOG + (v / f.max_speeds[i]).min(1.0) * ACCEL_TIME + 0.3
    };
    for i in 0..m {
        eprintln!(
            "executor killed: {} at {:.3} m/s (top {}): watchdog after {}, at rest after {} (bound {:.3} s)",
            f.robots[i],
            v0[i],
            f.max_speeds[i],
            watchdog_at[i].map_or("never".into(), |(t, v)| format!("{t:.3} s at {v:.3} m/s")),
            rest_at[i].map_or("never".into(), |t| format!("{t:.3} s")),
            bound(i)
        );
    }
    for i in 0..m {
        let r = &f.robots[i];
        let rest = rest_at[i].unwrap_or_else(|| {
            panic!(
                "{r} still moves {:.2} s after the executor was killed (v = {:?})\n{}",
                t0.elapsed().as_secs_f64(),
                f.latest[i].map(|fb| fb.v),
                f.stderr()
            )
        });
        assert!(
            rest <= bound(i),
            "{r} came to rest {rest:.3} s after the executor was killed, bound {:.3} s",
            bound(i)
        );
        let (wd, _) = watchdog_at[i]
            .unwrap_or_else(|| panic!("{r}: the driver never reported its watchdog (status 2)"));
        assert!(
            (WATCHDOG - 0.05..=WATCHDOG + 0.1).contains(&wd),
            "{r}: watchdog reported {wd:.3} s after the kill, expected {WATCHDOG} s"
        );
        assert_eq!(
            f.latest[i].map(|fb| fb.status),
            Some(DriverStatus::Watchdog as u32),
            "{r}: status after stopping"
        );
    }
    shut_down(f);
}

/// The number after `label` in `text` (`min clearance 0.1234 m` -> 0.1234).
fn figure_after(text: &str, label: &str) -> Option<f64> {
    let rest = &text[text.find(label)? + label.len()..];
    rest.split_whitespace()
        .next()?
        .trim_end_matches(',')
        .parse()
        .ok()
}

#[test]
fn after_an_executor_crash_the_drivers_stop_and_join_the_next_executor() {
    let _serial = serial();
    let mut f = Fleet::start("rejoin", "config/crossing-short.toml");
    // Well into the run, before the crossing is done: SIGKILL the executor.
    let t0 = Instant::now();
    loop {
        if f.monitor
            .newest_status()
            .is_some_and(|st| st.plan_time > 3.0)
        {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the run never reached plan time 3 s\n{}",
            f.stderr()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    f.exec.kill();
    // The drivers' watchdogs stop the robots, part way along their paths.
    let t1 = Instant::now();
    loop {
        f.poll();
        let at_rest = f.latest.iter().all(|fb| {
            fb.is_some_and(|fb| fb.v.abs() < AT_REST && fb.status == DriverStatus::Watchdog as u32)
        });
        if at_rest {
            break;
        }
        assert!(
            t1.elapsed() < Duration::from_secs(5),
            "the robots did not stop after the executor died: {:?}",
            f.latest
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    let stood: Vec<f64> = f
        .latest
        .iter()
        .map(|fb| fb.map_or(0.0, |fb| fb.s))
        .collect();
    assert!(
        stood.iter().all(|&s| s > 0.2),
        "the robots had hardly moved before the kill: {stood:?}"
    );
    for (i, sim) in f.sims.iter_mut().enumerate() {
        assert!(
            sim.try_wait().is_none(),
            "the driver of {} exited when the executor died",
            f.robots[i]
        );
    }
    // A new executor for the fleet, with the same drivers, which were not restarted.
    f.exec = Proc::exec("paracord-exec (second)", &["--fleet", &f.name]);
    let status = f.exec.expect_exit(Duration::from_secs(120));
    f.exec.drain();
    let (out, err) = (f.exec.stdout(), f.exec.stderr());
    assert!(
        status.success(),
        "the second executor: {status}\n{out}\n{err}\n{}",
        f.stderr()
    );
    assert!(
        err.contains("resuming at plan time"),
        "the second executor did not resume part way: {err}"
    );
    assert!(out.starts_with("run Finished"), "{out}");
    let clearance = figure_after(&out, "min clearance ").expect("min clearance in the summary");
    assert!(clearance > 0.0, "the robots touched: {out}");
    // Every driver followed the second run to the end of its path and then stopped.
    let sch = read_schedule(&f._dir.path().join("schedule.json"));
    for (i, sim) in f.sims.iter_mut().enumerate() {
        let st = sim.expect_exit(Duration::from_secs(10));
        sim.drain();
        let said = sim.stderr();
        let s = figure_after(&said, "stopped at s = ").expect("the driver's last position");
        let length = sch.robots[i].rebuild_path().length();
        assert!(
            st.success() && (s - length).abs() < 0.05,
            "{} ended {st} at s = {s} of {length} m after joining the second run:\n{said}",
            f.robots[i]
        );
    }
    eprintln!(
        "executor killed at plan time > 3 s with the robots at {stood:?}; the next executor resumed and finished, min clearance {clearance} m"
    );
    shut_down(f);
}

/// Waits for the executor's status to name A2 (index 1) held for stale feedback after its
/// driver was killed at `killed`, with the fleet held (`fleet`) or A2 alone; returns how
/// long after the kill, s.
fn stale_hold_of_a2(f: &mut Fleet, killed: u64, bound: f64, fleet: bool) -> f64 {
    let t0 = Instant::now();
    let mut last = None;
    loop {
        if let Some(st) = f.monitor.newest_status() {
            if st.time_ns >= killed
                && st.hold_robot == 1
                && st.hold_cause == HoldKind::StaleFeedback.code()
            {
                let held = st.mode == Mode::Hold as u32;
                assert_eq!(
                    held, fleet,
                    "the fleet held: {held}, expected {fleet}: {st:?}"
                );
                return secs(st.time_ns - killed);
            }
            last = Some(st);
        }
        assert!(
            t0.elapsed() < Duration::from_secs_f64(bound + 1.0),
            "no hold for A2's stale feedback {:.2} s after killing its driver; last status {last:?}\n{}",
            t0.elapsed().as_secs_f64(),
            f.stderr()
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn with_passing_orders_killing_a_driver_holds_it_alone_and_the_other_drives_on() {
    let _serial = serial();
    let mut f = Fleet::start("kill-alone", "config/paper-two-robots.toml");
    f.wait_until_moving();
    let _ = f.monitor.newest_status(); // drain
    let killed = monotonic_ns();
    f.sims[1].kill();
    // The status names A2 (index 1), stale, while the fleet runs on.
    let bound = FEEDBACK_TIMEOUT + 0.2;
    let held_at = stale_hold_of_a2(&mut f, killed, bound, false);
    assert!(held_at <= bound, "A2 held {held_at:.3} s after the kill");
    // A1 (which in paper-two-robots goes once A2 has passed) drives on: at least 0.5 m in
    // the next 3 s, or to its goal.
    let sch = read_schedule(&f._dir.path().join("schedule.json"));
    let length = sch.robots[0].rebuild_path().length();
    let from = f
        .monitor
        .newest_feedback(0)
        .or(f.latest[0])
        .map_or(0.0, |fb| fb.s);
    let t1 = Instant::now();
    let mut s = from;
    while t1.elapsed() < Duration::from_secs(3) {
        if let Some(fb) = f.monitor.newest_feedback(0) {
            assert_eq!(fb.status, DriverStatus::Ok as u32, "{fb:?}");
            s = fb.s;
        }
        if let Some(st) = f.monitor.newest_status() {
            assert_ne!(st.mode, Mode::Hold as u32, "the fleet was held: {st:?}");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    eprintln!("driver of A2 killed: A2 held alone after {held_at:.3} s; A1 drove from {from:.2} m to {s:.2} m (of {length:.2}) in 3 s");
    assert!(
        s > from + 0.5 || (length - s).abs() < 0.05,
        "A1 stood at {s} m (from {from} m) while A2 was held alone\n{}",
        f.stderr()
    );
    f.exec.signal(libc::SIGINT);
    let status = f.exec.expect_exit(Duration::from_secs(5));
    f.exec.drain();
    assert_eq!(status.code(), Some(2), "{}", f.exec.stderr());
    let summary = f.exec.stdout();
    assert!(
        summary.contains("feedback from A2 too old") && summary.contains("held alone"),
        "the summary does not name A2's hold:\n{summary}"
    );
    shut_down(f);
}

#[test]
fn with_one_clock_killing_a_driver_holds_the_others() {
    let _serial = serial();
    let mut f = Fleet::start_with(
        "kill-sim",
        "config/paper-two-robots.toml",
        &["--execution", "clock"],
    );
    assert_eq!(f.robots, ["A1", "A2"]);
    f.wait_until_moving();
    let _ = f.monitor.newest_status(); // drain
    f.poll();
    let v0 = f.speeds();
    let killed = monotonic_ns();
    f.sims[1].kill();
    // The executor's status: Hold naming A2 (index 1) for stale feedback.
    let bound = FEEDBACK_TIMEOUT + 0.2;
    let held_at = stale_hold_of_a2(&mut f, killed, bound, true);
    let held_ns = killed + (held_at * 1e9) as u64;
    // A1 is held to a stop by the executor's setpoints, not by its watchdog.
    let mut rest_at = None;
    let mut a1 = None;
    let t1 = Instant::now();
    while rest_at.is_none() && t1.elapsed() < Duration::from_secs(3) {
        if let Some(fb) = f.monitor.newest_feedback(0) {
            if fb.time_ns >= held_ns {
                assert_eq!(
                    fb.status,
                    DriverStatus::Ok as u32,
                    "A1 should be held by setpoints, its watchdog must not trip: {fb:?}"
                );
                if fb.v.abs() < AT_REST {
                    rest_at = Some(secs(fb.time_ns - held_ns));
                }
            }
            a1 = Some(fb);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    eprintln!(
        "driver of A2 killed (A1 at {:.3} m/s, A2 at {:.3} m/s): hold (A2, stale feedback) after {held_at:.3} s (bound {bound:.3} s); A1 at rest {} after the hold",
        v0[0],
        v0[1],
        rest_at.map_or("never".into(), |t| format!("{t:.3} s"))
    );
    assert!(
        held_at <= bound,
        "hold {held_at:.3} s after the kill, bound {bound:.3} s"
    );
    let rest = rest_at
        .unwrap_or_else(|| panic!("A1 still moves 3 s after the hold: {a1:?}\n{}", f.stderr()));
    assert!(
        rest <= 1.5,
        "A1 came to rest {rest:.3} s after the hold, bound 1.5 s"
    );
    // The executor still holds; SIGINT ends it with code 2 and a summary naming the hold.
    let st = f.monitor.newest_status();
    assert!(
        st.is_none_or(
            |st| st.mode == Mode::Hold as u32 && st.hold_cause == HoldKind::StaleFeedback.code()
        ),
        "the executor no longer holds: {st:?}"
    );
    f.exec.signal(libc::SIGINT);
    let status = f.exec.expect_exit(Duration::from_secs(5));
    f.exec.drain();
    assert_eq!(
        status.code(),
        Some(2),
        "paracord-exec after SIGINT: {status}\n{}",
        f.exec.stderr()
    );
    let summary = f.exec.stdout();
    assert!(
        summary.starts_with("run Stopped:"),
        "summary after SIGINT:\n{summary}"
    );
    assert!(
        summary.contains("feedback from A2 too old"),
        "the summary does not name the hold:\n{summary}"
    );
    shut_down(f);
}

/// xorshift64*: deterministic garbage.
fn garbage(n: usize, seed: u64) -> Vec<u8> {
    let mut x = seed | 1;
    (0..n)
        .map(|_| {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 56) as u8
        })
        .collect()
}

/// The wire bytes of `scenario`'s plan, as `paracord publish` offers them.
fn valid_wire(scenario: &str) -> Vec<u8> {
    let dir = plan(scenario);
    let fleet = fleet("source");
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &fleet],
    );
    receive_schedule(&fleet, "test", Duration::from_secs(10)).expect("the published schedule")
}

/// Offers `bytes` on a new fleet and runs the executor and a driver against it: both
/// must refuse, and the executor must never publish a status (it would once it runs: the
/// status lives on the setpoint blackboard it creates only after decoding the schedule).
fn reject(case: &str, bytes: &[u8]) {
    let fleet = fleet(&format!("bad-{case}"));
    let mut monitor = StatusMonitor::open(&fleet, &[]).expect("open a status monitor");
    let offer = SchedulePublisher::offer(&fleet, bytes).expect("offer the bytes");
    let mut exec = Proc::exec(
        "paracord-exec",
        &["--fleet", &fleet, "--schedule-timeout", "5"],
    );
    let mut sim = Proc::sim(
        "paracord-sim A1",
        &["--fleet", &fleet, "--robot", "A1", "--timeout", "5"],
    );
    let t0 = Instant::now();
    let mut statuses = 0;
    let (status, sim_status) = loop {
        offer.serve();
        if monitor.newest_status().is_some() {
            statuses += 1;
        }
        if let (Some(a), Some(b)) = (exec.try_wait(), sim.try_wait()) {
            break (a, b);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "{case}: paracord-exec or paracord-sim still runs after 15 s\n{}\n{}",
            exec.stderr(),
            sim.stderr()
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    exec.drain();
    sim.drain();
    let sim_stderr = sim.stderr();
    assert_eq!(
        sim_status.code(),
        Some(1),
        "{case}: paracord-sim: {sim_status}\n{sim_stderr}"
    );
    assert!(
        sim_stderr.contains("schedule is invalid"),
        "{case}: the driver does not say the schedule is invalid:\n{sim_stderr}"
    );
    if monitor.newest_status().is_some() {
        statuses += 1;
    }
    let stderr = exec.stderr();
    drop((offer, monitor, exec, sim));
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    eprintln!(
        "{case} ({} bytes): paracord-exec {status} after {:.2} s: {}\n  paracord-sim {sim_status}: {}",
        bytes.len(),
        t0.elapsed().as_secs_f64(),
        stderr.trim(),
        sim_stderr.trim()
    );
    assert_eq!(status.code(), Some(1), "{case}: {status}\n{stderr}");
    assert!(
        stderr.contains("rejected the schedule"),
        "{case}: stderr does not say the schedule was rejected:\n{stderr}"
    );
    assert!(
        !stderr.contains("no schedule on"),
        "{case}: the executor did not receive the offer:\n{stderr}"
    );
    assert_eq!(statuses, 0, "{case}: the executor published a status");
}

#[test]
fn a_malformed_schedule_is_rejected_and_no_robot_moves() {
    let _serial = serial();
    build();
    let valid = valid_wire("config/paper-experiment.toml");
    let mut check = Schedule::boxed();
    check
        .decode_from(&valid)
        .expect("the published schedule decodes");
    let half = &valid[..valid.len() / 2];
    assert!(check.decode_from(half).is_err());
    let mut noise = b"PCSC".to_vec();
    noise.extend(garbage(500, 7));
    assert!(check.decode_from(&noise).is_err());
    reject("magic-then-noise", &noise);
    reject("truncated", half);
    reject("noise", &garbage(300, 11));
    paracord_executor::transport::clean_all_stale_resources();
}

/// Watches the first `robots` robots' feedback until `exec` exits (at most 20 s): its exit
/// status, how many reports were seen, and the farthest any robot was from the start of
/// its path or the fastest it moved (m or m/s).
fn until_exit(
    exec: &mut Proc,
    monitor: &StatusMonitor,
    robots: usize,
) -> (std::process::ExitStatus, u32, f64) {
    let t0 = Instant::now();
    let (mut reports, mut farthest) = (0u32, 0.0f64);
    loop {
        for i in 0..robots {
            if let Some(fb) = monitor.newest_feedback(i) {
                reports += 1;
                farthest = farthest.max(fb.s.abs()).max(fb.v.abs());
            }
        }
        if let Some(st) = exec.try_wait() {
            return (st, reports, farthest);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "{} still runs",
            exec.name()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_driver_missing_at_the_start_moves_no_robot_and_the_others_are_told_to_stop() {
    // A1's driver runs, A2's never starts: while the executor waits every setpoint is a
    // hold (A1 never moves), and when it gives up it sends stop setpoints first, so A1's
    // driver ends as at the end of a run (exit 0), not on its watchdog.
    let _serial = serial();
    build();
    let dir = plan("config/paper-experiment.toml");
    let name = fleet("one-driver");
    let monitor = StatusMonitor::open(&name, &["A1", "A2"]).expect("open a status monitor");
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &name],
    );
    let mut sim = Proc::sim("paracord-sim A1", &["--fleet", &name, "--robot", "A1"]);
    let mut exec = Proc::exec(
        "paracord-exec",
        &["--fleet", &name, "--driver-timeout", "2"],
    );
    let (status, reports, farthest) = until_exit(&mut exec, &monitor, 1);
    exec.drain();
    let stderr = exec.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no feedback from A2") && stderr.contains("told to stop"),
        "{stderr}"
    );
    assert!(reports > 0, "no feedback of A1 seen");
    assert!(
        farthest < 1e-6,
        "A1 moved while the executor waited: {farthest}"
    );
    let sim_status = sim.expect_exit(Duration::from_secs(5));
    sim.drain();
    assert_eq!(
        sim_status.code(),
        Some(0),
        "paracord-sim A1:\n{}",
        sim.stderr()
    );
    drop(monitor);
    clean_stale_resources(&name);
    let _ = paracord_executor::transport::remove_fleet(&name);
}

/// Runs crossing-short's plan, with `key` of every robot in its schedule.json set to
/// `value`, against drivers
/// that declare the scenario's real bodies (0.4 x 0.3 m, 0.5 and 0.4 m/s, 0.3 m/s² up and
/// 0.5 down): the executor
/// must refuse before anything moves, naming the robot and the field `want`.
fn refused_for_the_real_bodies(case: &str, key: &str, value: serde_json::Value, want: &str) {
    let dir = plan("config/crossing-short.toml");
    let file = dir.path().join("schedule.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    for r in json["robots"].as_array_mut().unwrap() {
        r[key] = value.clone();
    }
    std::fs::write(&file, json.to_string()).unwrap();
    let name = fleet(case);
    let monitor = StatusMonitor::open(&name, &["A1", "A2"]).expect("open a status monitor");
    // The edited schedule passes the shared checker: publish offers it.
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &name],
    );
    let mut sims: Vec<Proc> = [("A1", "0.5"), ("A2", "0.4")]
        .iter()
        .map(|(r, v)| {
            Proc::sim(
                &format!("paracord-sim {r}"),
                &[
                    "--fleet",
                    &name,
                    "--robot",
                    r,
                    "--footprint",
                    "0.4x0.3",
                    "--max-speed",
                    v,
                    "--accel",
                    "0.3",
                    "--decel",
                    "0.5",
                ],
            )
        })
        .collect();
    let mut exec = Proc::exec(
        "paracord-exec",
        &["--fleet", &name, "--driver-timeout", "10"],
    );
    let (status, _, farthest) = until_exit(&mut exec, &monitor, 2);
    exec.drain();
    let stderr = exec.stderr();
    eprintln!("{case}: {}", stderr.lines().last().unwrap_or(""));
    assert_eq!(status.code(), Some(1), "{case}: {stderr}");
    assert!(
        stderr.contains("does not fit robot A") && stderr.contains(want),
        "{case}: {stderr}"
    );
    assert!(farthest < 1e-6, "{case}: a robot moved: {farthest}");
    for sim in &mut sims {
        let st = sim.expect_exit(Duration::from_secs(5));
        assert_eq!(st.code(), Some(0), "{}: {}", sim.name(), sim.stderr());
    }
    drop(monitor);
    clean_stale_resources(&name);
    let _ = paracord_executor::transport::remove_fleet(&name);
}

#[test]
fn a_schedule_planned_for_smaller_or_faster_robots_is_refused_before_anything_moves() {
    let _serial = serial();
    build();
    // Every footprint shrunk to a 2 cm square (the plan then passes the checker).
    let square = [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]];
    refused_for_the_real_bodies(
        "shrunk",
        "footprint",
        serde_json::json!(square),
        "footprint: the schedule's footprint is smaller than the robot's",
    );
    // Top speeds raised to 10 m/s.
    refused_for_the_real_bodies(
        "faster",
        "max_speed",
        serde_json::json!(10.0),
        "max_speed: the schedule's 10 m/s is above the robot's",
    );
    // Acceleration limits raised.
    refused_for_the_real_bodies(
        "harder",
        "max_accel",
        serde_json::json!(5.0),
        "max_accel: the schedule's 5 m/s² is above the robot's 0.3 m/s²",
    );
}

#[test]
fn executor_names_missing_drivers() {
    let _serial = serial();
    build();
    let dir = plan("config/paper-experiment.toml");
    let fleet = fleet("no-drivers");
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &fleet],
    );
    let mut exec = Proc::exec(
        "paracord-exec",
        &["--fleet", &fleet, "--driver-timeout", "1"],
    );
    let status = exec.expect_exit(Duration::from_secs(15));
    exec.drain();
    let stderr = exec.stderr();
    let error = stderr
        .lines()
        .find(|l| l.contains("error"))
        .unwrap_or_else(|| panic!("no error on stderr:\n{stderr}"));
    eprintln!("no drivers: paracord-exec {status}: {error}");
    assert_eq!(status.code(), Some(1), "{status}\n{stderr}");
    for r in ["A1", "A2"] {
        assert!(error.contains(r), "the error does not name {r}: {error}");
    }
    assert!(
        error.contains("paracord-sim"),
        "the error does not say how to start a driver: {error}"
    );
}
