//! The iceoryx2 link: the executor writes each robot's setpoint to that robot's blackboard
//! entry and each driver takes only its own, once, and only the newest; feedback and the
//! executor's status cross per robot. Fleet names are unique per test and process.

use std::time::{Duration, Instant};

mod common;

use common::{eventually, report};
use paracord_executor::transport::{DriverPorts, ExecutorPorts, StatusMonitor};
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};

/// The identity of the (pretend) schedule both ends follow.
const SCHEDULE_ID: u64 = 0x5eed;

fn fleet(tag: &str) -> common::FleetName {
    common::FleetName::new("transport", tag)
}

fn names(m: usize) -> Vec<String> {
    (0..m).map(|i| format!("R{i}")).collect()
}

/// The executor's ports of `fleet` with `m` robots, and every robot's driver ports, each
/// following the executor's run (a driver joins it on its first look at the setpoints).
fn open_fleet(fleet: &str, m: usize) -> (ExecutorPorts, Vec<DriverPorts>) {
    let names = names(m);
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let exec = ExecutorPorts::open(fleet, &refs, SCHEDULE_ID).expect("executor ports");
    let mut drivers: Vec<DriverPorts> = (0..m)
        .map(|i| DriverPorts::open(fleet, &names[i], i as u32, SCHEDULE_ID).expect("driver ports"))
        .collect();
    for d in &mut drivers {
        assert!(
            d.newest_setpoint().is_none(),
            "a setpoint before the first cycle"
        );
        assert_eq!(
            d.run_id(),
            Some(exec.run_id()),
            "the driver did not join the run"
        );
    }
    (exec, drivers)
}

fn setpoint(robot: u32, seq: u64) -> Setpoint {
    Setpoint {
        seq,
        plan_time: seq as f64 * 0.01,
        send_time_ns: 0,
        velocity: robot as f64 + seq as f64 / 100.0,
        reference_s: 0.0,
        mode: Mode::Run as u32,
        robot,
        run_id: 0,
        schedule_id: 0,
    }
}

fn cycle(m: usize, seq: u64) -> Vec<Setpoint> {
    (0..m as u32).map(|i| setpoint(i, seq)).collect()
}

#[test]
fn every_driver_gets_its_own_newest_setpoint_for_every_fleet_size() {
    for m in [1usize, 5, 8, 17, 32] {
        let fleet = fleet(&format!("sizes{m}"));
        let (mut exec, mut drivers) = open_fleet(&fleet, m);
        let mut status = ExecutorStatus::initial(m as u32);
        // Before the first cycle every slot has sequence number 0: nothing to take.
        assert!(drivers.iter_mut().all(|d| d.newest_setpoint().is_none()));
        for seq in 1..=3u64 {
            status.cycle = seq;
            exec.send(&cycle(m, seq), &status, 1000 + seq);
        }
        for (i, d) in drivers.iter_mut().enumerate() {
            let sp = d.newest_setpoint().expect("a new setpoint");
            assert_eq!(sp.robot, i as u32, "{m} robots");
            assert_eq!(sp.seq, 3, "only the newest");
            assert_eq!(sp.send_time_ns, 1003, "stamped by the executor");
            assert_eq!(sp.velocity, i as f64 + 0.03);
            assert!(d.newest_setpoint().is_none(), "taken once");
        }
        status.cycle = 4;
        exec.send(&cycle(m, 4), &status, 1004);
        for d in &mut drivers {
            assert_eq!(d.newest_setpoint().map(|s| s.seq), Some(4));
        }
    }
}

#[test]
fn a_driver_outside_the_fleet_gets_nothing() {
    let fleet = fleet("outside");
    let names = names(5);
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let mut exec = ExecutorPorts::open(&fleet, &refs, SCHEDULE_ID).expect("executor ports");
    // There is no entry 6 in a fleet of 5.
    let mut stray = DriverPorts::open(&fleet, "stray", 6, SCHEDULE_ID).expect("driver ports");
    let mut status = ExecutorStatus::initial(5);
    status.cycle = 1;
    exec.send(&cycle(5, 1), &status, 1);
    assert!(stray.newest_setpoint().is_none());
}

#[test]
fn feedback_and_status_cross_per_robot() {
    let fleet = fleet("feedback");
    let (mut exec, drivers) = open_fleet(&fleet, 3);
    let monitored = names(3);
    let refs: Vec<&str> = monitored.iter().map(|s| s.as_str()).collect();
    let mut monitor = StatusMonitor::open(&fleet, &refs).expect("monitor");
    for (i, d) in drivers.iter().enumerate() {
        let fb = Feedback {
            s: i as f64,
            ..report(i as u32, 1, DriverStatus::Ok)
        };
        // The publisher connects to the executor's subscriber on its first send or two.
        let _ = eventually(|| d.send_feedback(fb).then_some(()));
    }
    let mut got = [None; 3];
    let t0 = Instant::now();
    while got.iter().any(|g: &Option<Feedback>| g.is_none()) && t0.elapsed().as_secs() < 2 {
        let mut buf = [None; 3];
        exec.read_feedback(&mut buf);
        for (g, b) in got.iter_mut().zip(buf) {
            if b.is_some() {
                *g = b;
            }
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    for (i, g) in got.iter().enumerate() {
        assert_eq!(g.map(|f| f.s), Some(i as f64), "robot {i}");
    }
    let mut status = ExecutorStatus::initial(3);
    status.cycle = 9;
    exec.send(&cycle(3, 9), &status, 9);
    let st = eventually(|| monitor.newest_status()).expect("status");
    assert_eq!(st.cycle, 9);
}

/// Whether the executor's alarm becomes readable within `ms` milliseconds.
fn alarm_within(exec: &ExecutorPorts, ms: u64) -> bool {
    use paracord_executor::clock::{monotonic_ns, Clock, MonotonicClock};
    MonotonicClock.wait_until_or(monotonic_ns() + ms * 1_000_000, Some(exec.alarm_fd()))
}

#[test]
fn a_driver_whose_reports_turn_to_a_fault_raises_one_alarm() {
    let fleet = fleet("alarm");
    let (mut exec, drivers) = open_fleet(&fleet, 3);
    assert!(!exec.take_alarms(), "an alarm before any report");

    // Reports without a fault raise nothing.
    for (i, d) in drivers.iter().enumerate() {
        assert!(d.send_feedback(report(i as u32, 1, DriverStatus::Ok)));
        assert!(d.send_feedback(report(i as u32, 2, DriverStatus::Watchdog)));
    }
    assert!(!alarm_within(&exec, 50), "an alarm without a fault");
    assert!(!exec.take_alarms());

    // Robot 1 turns to a fault: one alarm, and its feedback is there to read.
    assert!(drivers[1].send_feedback(report(1, 3, DriverStatus::Fault)));
    assert!(alarm_within(&exec, 5_000), "no alarm on a fault");
    assert!(exec.take_alarms());
    assert!(!exec.take_alarms(), "an alarm is taken once");
    let mut fb = [None; 3];
    exec.read_feedback(&mut fb);
    assert_eq!(fb[1].map(|f| f.status), Some(DriverStatus::Fault as u32));

    // Still faulted: no new alarm for every report.
    assert!(drivers[1].send_feedback(report(1, 4, DriverStatus::Fault)));
    assert!(
        !alarm_within(&exec, 50),
        "a second alarm for the same fault"
    );
    assert!(!exec.take_alarms());

    // Cleared, then faulted again: a new alarm, from another robot too.
    assert!(drivers[1].send_feedback(report(1, 5, DriverStatus::Ok)));
    assert!(drivers[1].send_feedback(report(1, 6, DriverStatus::Fault)));
    assert!(drivers[2].send_feedback(report(2, 3, DriverStatus::Fault)));
    assert!(alarm_within(&exec, 5_000), "no alarm on a new fault");
    assert!(exec.take_alarms());
    assert!(!alarm_within(&exec, 50));
}
