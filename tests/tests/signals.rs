//! SIGINT and SIGTERM end `paracord-exec` and `paracord-sim` at any point: while
//! they wait for a schedule that never comes (with a timeout of 600 s), while the
//! executor waits for its drivers at a low rate, and while a driver waits for its
//! executor. The executor exits with code 2, and so does the simulated driver (its
//! documented code for a signal). A process that has not exited 30 s after the signal
//! fails the test; nothing else is timed. Every process is ended and reaped by a [`Proc`]
//! guard, also when a test fails.

use std::path::Path;
use std::time::{Duration, Instant};

use paracord_executor::transport::{clean_stale_resources, StatusMonitor};
use paracord_tests::{exec_bin, sim_bin, Proc};

/// How long a signalled process may take to exit: far more than it needs.
const EXIT_WITHIN: Duration = Duration::from_secs(30);

/// A fleet name no other test (or test run) uses.
fn fleet(name: &str) -> String {
    format!("t-sig-{name}-{}", std::process::id())
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// True once the process catches both SIGINT and SIGTERM (its handlers are installed:
/// `SigCgt` in /proc/PID/status), so that a signal is not taken by the default action.
fn catches_stop_signals(pid: u32) -> bool {
    let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) else {
        return false;
    };
    let Some(mask) = status
        .lines()
        .find_map(|l| l.strip_prefix("SigCgt:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
    else {
        return false;
    };
    let bit = |sig: libc::c_int| 1u64 << (sig - 1);
    mask & bit(libc::SIGINT) != 0 && mask & bit(libc::SIGTERM) != 0
}

/// Waits until `proc` has installed its handlers and then (up to 30 s) until its stderr
/// contains `ready` (when given); panics if it exits first.
fn wait_ready(proc: &mut Proc, ready: Option<&str>) {
    let t0 = Instant::now();
    loop {
        if let Some(st) = proc.try_wait() {
            panic!(
                "{} exited with {st} before it was signalled:\n{}",
                proc.name(),
                proc.stderr()
            );
        }
        let handlers = catches_stop_signals(proc.id());
        if handlers && ready.is_none_or(|r| proc.stderr().contains(r)) {
            break;
        }
        assert!(
            t0.elapsed() < EXIT_WITHIN,
            "{} not ready after 30 s (handlers {handlers}):\n{}",
            proc.name(),
            proc.stderr()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Well into its wait.
    std::thread::sleep(Duration::from_millis(300));
}

/// Sends `sig` and expects exit code `code` within [`EXIT_WITHIN`]; returns stderr.
fn signal_and_expect(proc: &mut Proc, sig: libc::c_int, code: i32) -> String {
    proc.signal(sig);
    let status = proc.expect_exit(EXIT_WITHIN);
    proc.drain();
    let stderr = proc.stderr();
    assert!(
        !stderr.contains("panicked"),
        "{}: panicked:\n{stderr}",
        proc.name()
    );
    assert_eq!(
        status.code(),
        Some(code),
        "{} after signal {sig}: {status}\n{stderr}",
        proc.name()
    );
    stderr
}

#[test]
fn paracord_exec_waiting_for_a_schedule_ends_on_sigterm_and_sigint() {
    exec_bin();
    for (name, sig) in [("term", libc::SIGTERM), ("int", libc::SIGINT)] {
        let f = fleet(&format!("exec-wait-{name}"));
        let mut exec = Proc::exec(
            &format!("paracord-exec ({name})"),
            &["--fleet", &f, "--schedule-timeout", "600"],
        );
        wait_ready(&mut exec, None);
        let stderr = signal_and_expect(&mut exec, sig, 2);
        assert!(
            stderr.contains("stopped by a signal while waiting for a schedule"),
            "{stderr}"
        );
    }
}

#[test]
fn paracord_sim_waiting_for_a_schedule_ends_on_sigterm_and_sigint() {
    sim_bin();
    for lockstep in [false, true] {
        for (name, sig) in [("term", libc::SIGTERM), ("int", libc::SIGINT)] {
            let f = fleet(&format!("sim-wait-{name}-{lockstep}"));
            let mut args = vec!["--fleet", f.as_str(), "--robot", "A1", "--timeout", "600"];
            if lockstep {
                args.push("--lockstep");
            }
            let mut sim = Proc::sim(
                &format!("paracord-sim ({name}, lockstep {lockstep})"),
                &args,
            );
            wait_ready(&mut sim, None);
            let stderr = signal_and_expect(&mut sim, sig, 2);
            assert!(
                stderr.contains("stopped by a signal while waiting for a schedule"),
                "{stderr}"
            );
        }
    }
}

#[test]
fn signals_end_the_wait_for_drivers_and_for_the_executor_and_publish_exits_0() {
    exec_bin();
    sim_bin();
    let dir = paracord_tests::plan("config/paper-experiment.toml");
    let f = fleet("drivers");
    let mut publish = Proc::paracord(
        "paracord publish",
        &["publish", s(dir.path()), "--fleet", &f],
    );
    wait_ready(&mut publish, Some("offering"));
    // The executor at 1 Hz (a period of a second) waits for drivers that never come.
    let mut exec = Proc::exec(
        "paracord-exec --rate 1",
        &["--fleet", &f, "--rate", "1", "--driver-timeout", "600"],
    );
    wait_ready(&mut exec, Some("schedule of 2 robots"));
    let stderr = signal_and_expect(&mut exec, libc::SIGTERM, 2);
    assert!(
        stderr.contains("stopped by a signal while waiting for the drivers"),
        "{stderr}"
    );
    // A driver at 1 Hz that has its schedule waits for an executor that never comes; on
    // SIGINT it brings its robot to rest (it stands at the start) and exits with 2.
    let mut sim = Proc::sim(
        "paracord-sim A1 --rate 1",
        &["--fleet", &f, "--robot", "A1", "--rate", "1"],
    );
    // Connected once it reports.
    let monitor = StatusMonitor::open(&f, &["A1"]).expect("open a monitor");
    let t0 = Instant::now();
    while monitor.newest_feedback(0).is_none() {
        assert!(t0.elapsed() < EXIT_WITHIN, "no feedback:\n{}", sim.stderr());
        assert!(sim.try_wait().is_none(), "exited:\n{}", sim.stderr());
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(catches_stop_signals(sim.id()));
    let stderr = signal_and_expect(&mut sim, libc::SIGINT, 2);
    assert!(
        stderr.contains("stopped by a signal at s = 0.0000 m, v = 0.0000 m/s"),
        "{stderr}"
    );
    let stderr = signal_and_expect(&mut publish, libc::SIGTERM, 0);
    assert!(!stderr.contains("error"), "{stderr}");
    clean_stale_resources(&f);
    let _ = paracord_executor::transport::remove_fleet(&f);
}
