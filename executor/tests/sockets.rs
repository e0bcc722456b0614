//! The socket links (UDP on loopback and Unix datagram sockets): setpoints reach the right
//! driver and only the newest is taken, feedback reaches the executor per robot, and
//! anything that is not a well-formed message of a known robot is counted and dropped,
//! never trusted.

mod common;

use common::eventually;
use paracord_executor::link::{DriverLink, ExecutorLink};
use paracord_executor::sockets::{Endpoint, SocketDriver, SocketExecutor};
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};

fn setpoint(robot: u32, seq: u64, v: f64) -> Setpoint {
    Setpoint {
        seq,
        plan_time: seq as f64 * 0.01,
        send_time_ns: 0,
        velocity: v,
        reference_s: 0.0,
        mode: Mode::Run as u32,
        robot,
        run_id: 0,
        schedule_id: 0,
    }
}

fn feedback(robot: u32, seq: u64, s: f64) -> Feedback {
    Feedback {
        seq,
        time_ns: seq,
        s,
        v: 0.1,
        ..Feedback::at_start(robot, DriverStatus::Ok)
    }
}

fn exchange(ep: Endpoint, raw_to_executor: impl Fn(&[u8])) {
    let mut exec = SocketExecutor::open(&ep, 2).expect("executor socket");
    let mut d0 = SocketDriver::open(&ep, 0).expect("driver 0");
    let mut d1 = SocketDriver::open(&ep, 1).expect("driver 1");
    let status = ExecutorStatus::initial(2);
    // Two cycles: each driver takes only the newest, stamped by the executor.
    exec.send(&[setpoint(0, 1, 0.5), setpoint(1, 1, 0.7)], &status, 11);
    exec.send(&[setpoint(0, 2, 0.6), setpoint(1, 2, 0.8)], &status, 22);
    let got0 = eventually(|| d0.newest_setpoint()).expect("robot 0 gets a setpoint");
    let got1 = eventually(|| d1.newest_setpoint()).expect("robot 1 gets a setpoint");
    // Both datagrams may not have arrived at the first poll; the newest wins in the end.
    let newest0 = if got0.seq == 2 {
        got0
    } else {
        eventually(|| d0.newest_setpoint()).expect("robot 0 gets the newer setpoint")
    };
    let newest1 = if got1.seq == 2 {
        got1
    } else {
        eventually(|| d1.newest_setpoint()).expect("robot 1 gets the newer setpoint")
    };
    assert_eq!((newest0.robot, newest0.seq, newest0.velocity), (0, 2, 0.6));
    assert_eq!((newest1.robot, newest1.seq, newest1.velocity), (1, 2, 0.8));
    assert_eq!(newest0.send_time_ns, 22);
    assert!(d0.newest_setpoint().is_none(), "a setpoint is taken once");

    // Feedback: newest per robot.
    assert!(d0.send_feedback(feedback(0, 1, 1.0)));
    assert!(d0.send_feedback(feedback(0, 2, 2.0)));
    assert!(d1.send_feedback(feedback(1, 5, 5.0)));
    let mut out = [None; 2];
    let mut seen = [None; 2];
    eventually(|| {
        exec.read_feedback(&mut out);
        for (s, o) in seen.iter_mut().zip(out) {
            if o.is_some() {
                *s = o;
            }
        }
        (seen[0].is_some_and(|f: Feedback| f.seq == 2) && seen[1].is_some()).then_some(())
    })
    .expect("feedback of both robots");
    assert_eq!(seen[0].unwrap().s, 2.0);
    assert_eq!(seen[1].unwrap().s, 5.0);

    // Garbage, a truncated message and a robot the executor does not know are dropped.
    let before = exec.rejected;
    raw_to_executor(&[0xff; 7]);
    let mut bytes = [0u8; 128];
    let enc = postcard::to_slice(&feedback(0, 9, 9.0), &mut bytes).unwrap();
    raw_to_executor(&enc[..enc.len() / 2]);
    let mut unknown = [0u8; 128];
    raw_to_executor(postcard::to_slice(&feedback(7, 1, 1.0), &mut unknown).unwrap());
    eventually(|| {
        exec.read_feedback(&mut out);
        assert!(
            out.iter().all(Option::is_none),
            "a bad datagram became feedback: {out:?}"
        );
        (exec.rejected >= before + 3).then_some(())
    })
    .expect("three bad datagrams counted as rejected");

    alarms_once_per_fault(&mut exec, &mut d1);
}

/// Whether the executor's alarm socket becomes readable within `ms` milliseconds.
fn alarm_within(exec: &SocketExecutor, ms: u64) -> bool {
    use paracord_executor::clock::{monotonic_ns, Clock, MonotonicClock};
    MonotonicClock.wait_until_or(monotonic_ns() + ms * 1_000_000, exec.alarm_fd())
}

/// A driver whose reports turn to a fault raises one alarm; a cleared and new fault another.
fn alarms_once_per_fault(exec: &mut SocketExecutor, d1: &mut SocketDriver) {
    assert!(exec.alarm_fd().is_some());
    assert!(!exec.take_alarms(), "an alarm without a fault");
    let report = |seq, status: DriverStatus| Feedback {
        status: status as u32,
        ..feedback(1, seq, 1.0)
    };
    assert!(d1.send_feedback(report(10, DriverStatus::Fault)));
    assert!(alarm_within(exec, 5_000), "no alarm on a fault");
    assert!(exec.take_alarms());
    assert!(!exec.take_alarms(), "an alarm is taken once");
    // The alarm brought the fault report with it.
    let mut out = [None; 2];
    exec.read_feedback(&mut out);
    assert_eq!(
        out[1].map(|f| (f.seq, f.status)),
        Some((10, DriverStatus::Fault as u32))
    );
    assert!(d1.send_feedback(report(11, DriverStatus::Fault)));
    assert!(!alarm_within(exec, 50), "a second alarm for the same fault");
    assert!(d1.send_feedback(report(12, DriverStatus::Ok)));
    assert!(d1.send_feedback(report(13, DriverStatus::Fault)));
    assert!(alarm_within(exec, 5_000), "no alarm on a new fault");
    assert!(exec.take_alarms());
}

#[test]
fn udp_link_delivers_newest_and_rejects_bad_datagrams() {
    let base = 30000 + (std::process::id() % 800) as u16 * 3;
    let probe = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    exchange(Endpoint::Udp(base), |b| {
        probe.send_to(b, ("127.0.0.1", base)).unwrap();
    });
}

#[test]
fn a_fault_report_gets_through_with_its_alarm_when_the_feedback_queue_is_full() {
    // A Unix datagram socket queues few datagrams (net.unix.max_dgram_qlen, 10 by default):
    // robot 0 fills the executor's queue, and robot 1's fault report still arrives.
    let dir = tempfile::tempdir().unwrap();
    let ep = Endpoint::Unix(dir.path().to_path_buf());
    let mut exec = SocketExecutor::open(&ep, 2).expect("executor socket");
    let mut d0 = SocketDriver::open(&ep, 0).expect("driver 0");
    let mut d1 = SocketDriver::open(&ep, 1).expect("driver 1");
    let mut seq = 0;
    while d0.send_feedback(feedback(0, seq, 0.0)) {
        seq += 1;
        assert!(seq < 100_000, "the feedback queue never filled");
    }
    let fault = Feedback {
        status: DriverStatus::Fault as u32,
        ..feedback(1, 1, 3.0)
    };
    assert!(!d1.send_feedback(fault), "the feedback queue is full");
    assert!(exec.take_alarms(), "no alarm");
    let mut out = [None; 2];
    exec.read_feedback(&mut out);
    assert_eq!(out[1].map(|f| f.status), Some(DriverStatus::Fault as u32));
}

#[test]
fn unix_link_delivers_newest_and_rejects_bad_datagrams() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.sock");
    let probe = std::os::unix::net::UnixDatagram::unbound().unwrap();
    exchange(Endpoint::Unix(dir.path().to_path_buf()), |b| {
        probe.send_to(b, &path).unwrap();
    });
}
