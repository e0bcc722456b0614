//! The executor and its drivers as separate processes over iceoryx2, as a user runs them:
//! `paracord demo` on every shipped scenario (all at once) and the executor's refusals (a malformed
//! schedule, missing drivers, a schedule planned for other robots). Every process a test
//! starts is ended and reaped by a [`paracord_tests::Proc`] guard, also when the test
//! fails. (When a process dies: tests/crashes.rs.)

mod fleet;

use std::time::{Duration, Instant};

use paracord_executor::transport::{
    clean_stale_resources, receive_schedule, SchedulePublisher, StatusMonitor,
};
use paracord_planner::scenario::Scenario;
use paracord_shared::wire::Schedule;
use paracord_tests::{plan, read_schedule, shipped_scenarios, Proc};

use fleet::*;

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

/// `paracord demo` on every shipped scenario, all at once (each its own fleet, its own
/// executor and drivers: the runs are independent, and at about a sixth of a core each
/// they leave the machine's two cores free enough that their summaries are those of runs
/// one after another; one after another took 2.5 minutes): every run finishes on its
/// plan, is recorded, keeps the scenario's margin and is never held.
#[test]
fn demo_completes_on_every_shipped_scenario() {
    let _serial = serial();
    build();
    let scenarios = shipped_scenarios();
    assert!(!scenarios.is_empty());
    let runs: Vec<(String, tempfile::TempDir, Proc)> = scenarios
        .iter()
        .map(|scenario| {
            let stem = scenario.file_stem().unwrap().to_string_lossy().to_string();
            let out = tempfile::tempdir().expect("temporary directory");
            let fleet = fleet(&format!("demo-{stem}"));
            let demo = Proc::paracord(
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
            (stem, out, demo)
        })
        .collect();
    for ((stem, out, mut demo), scenario) in runs.into_iter().zip(&scenarios) {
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
        // The summary's clearance is the smallest between footprints at the executor's
        // estimates of the reported poses, every cycle (`control::Executor::cycle`), the
        // poses its monitor keeps the margin at: the scenario's [planner] margin, which
        // the schedule claims and the summary repeats.
        let margin = Scenario::load(scenario)
            .unwrap_or_else(|e| panic!("{stem}: {e}"))
            .params
            .margin;
        let clearance_line = stdout
            .lines()
            .find(|l| l.contains("min clearance "))
            .unwrap_or_else(|| panic!("{stem}: no clearance in the summary:\n{stdout}"));
        let clearance = number_after(clearance_line, "min clearance ");
        let claimed = number_after(clearance_line, "(margin ");
        assert!(
            (claimed - margin).abs() < 1e-9,
            "{stem}: the summary's margin {claimed} m, the scenario's {margin} m"
        );
        assert!(
            clearance >= margin,
            "{stem}: min clearance {clearance} m below the margin {margin} m\n{stdout}"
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
        eprintln!(
            "{stem}: min clearance {clearance} m (margin {margin} m), {}",
            holds_line.trim()
        );
    }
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

#[test]
fn a_runtime_file_naming_a_robot_the_schedule_has_not_is_refused_at_its_line() {
    // `[robots.A9]` in a two-robot fleet: paracord-exec exits 1 once it has the schedule,
    // naming the file, the line and the robots it has, before it opens a port.
    let _serial = serial();
    build();
    let dir = plan("config/paper-experiment.toml");
    let name = fleet("unknown-robot");
    let config = dir.path().join("exec.toml");
    std::fs::write(&config, "rate_hz = 100\n\n[robots.A9]\npose_sigma = 0.02\n").unwrap();
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &name],
    );
    let mut exec = Proc::exec("paracord-exec", &["--fleet", &name, "--config", s(&config)]);
    let status = exec.expect_exit(Duration::from_secs(20));
    exec.drain();
    let stderr = exec.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    let want = format!(
        "{}:3: executor configuration: robots.A9: the schedule has no robot named A9; name one of its robots or remove the table (its robots are A1, A2)",
        config.display()
    );
    assert!(
        stderr.contains(&want) && stderr.contains("no robot was moved"),
        "{stderr}"
    );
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
