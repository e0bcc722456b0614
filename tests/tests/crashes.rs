//! The executor and its drivers as separate processes over iceoryx2 when one of them dies:
//! the drivers' watchdog when the executor dies, the drivers joining the next executor,
//! and the executor's hold when a driver dies (with one plan clock the fleet's, with
//! passing orders that robot's alone). Every process a test starts is ended and reaped by
//! a [`paracord_tests::Proc`] guard, also when the test fails.
//!
//! Timing bounds are those of the defaults: driver watchdog 0.5 s, simulated
//! acceleration time 0.5 s (standstill to top speed), executor feedback timeout 0.1 s.

mod fleet;

use std::time::{Duration, Instant};

use paracord_executor::clock::monotonic_ns;
use paracord_shared::msg::{DriverStatus, HoldKind, Mode};
use paracord_tests::{read_schedule, Proc};

use fleet::*;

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
    // Each driver's newest applied setpoint and the stamp of its first report of it (on
    // the driver's own clock): its watchdog counts from there, not from the kill.
    let mut applied: Vec<(u64, u64)> = (0..m)
        .map(|i| f.latest[i].map_or((0, killed), |fb| (fb.setpoint_seq, fb.time_ns)))
        .collect();
    let mut tripped_after: Vec<Option<f64>> = vec![None; m];
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(3) {
        for i in 0..m {
            if let Some(fb) = f.monitor.newest_feedback(i) {
                if fb.status != DriverStatus::Watchdog as u32 && fb.setpoint_seq != applied[i].0 {
                    applied[i] = (fb.setpoint_seq, fb.time_ns);
                }
                if fb.time_ns < killed {
                    continue;
                }
                let at = secs(fb.time_ns - killed);
                if fb.status == DriverStatus::Watchdog as u32 && watchdog_at[i].is_none() {
                    watchdog_at[i] = Some((at, fb.v));
                    tripped_after[i] = Some(secs(fb.time_ns.saturating_sub(applied[i].1)));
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
            "executor killed: {} at {:.3} m/s (top {}): watchdog after {} ({:.3} s after its last setpoint), at rest after {} (bound {:.3} s)",
            f.robots[i],
            v0[i],
            f.max_speeds[i],
            watchdog_at[i].map_or("never".into(), |(t, v)| format!("{t:.3} s at {v:.3} m/s")),
            tripped_after[i].unwrap_or(f64::NAN),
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
        let wd = tripped_after[i]
            .unwrap_or_else(|| panic!("{r}: the driver never reported its watchdog (status 2)"));
        // On the driver's stamps: from its first report of the last setpoint it applied
        // to its first report of the watchdog, the watchdog time within a report period
        // (10 ms) before and five after (the setpoint may have come just after a report,
        // the watchdog is checked and reported at the report rate).
        assert!(
            (WATCHDOG - 0.015..=WATCHDOG + 0.05).contains(&wd),
            "{r}: watchdog reported {wd:.3} s after its last setpoint, expected {WATCHDOG} s"
        );
        assert_eq!(
            f.latest[i].map(|fb| fb.status),
            Some(DriverStatus::Watchdog as u32),
            "{r}: status after stopping"
        );
    }
    shut_down(f);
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
    // At the executor's estimates, the margin its monitor keeps: the scenario's, which the
    // summary repeats, across the crash and the restart.
    let clearance = figure_after(&out, "min clearance ").expect("min clearance in the summary");
    let margin = paracord_planner::scenario::Scenario::load(
        &paracord_tests::workspace().join("config/crossing-short.toml"),
    )
    .expect("the scenario")
    .params
    .margin;
    let claimed: f64 = out
        .split("(margin ")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|x| x.parse().ok())
        .expect("the margin in the summary");
    assert!(
        (claimed - margin).abs() < 1e-9,
        "the summary's margin {claimed}, the scenario's {margin}"
    );
    assert!(
        clearance >= margin,
        "min clearance {clearance} m below the margin {margin} m: {out}"
    );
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
