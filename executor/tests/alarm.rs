//! A driver's fault report wakes the executor's loop between deadlines: the hold goes out
//! at once, in an extra cycle, not at the next deadline. The loop runs at 2 Hz on the real
//! clock, so the next deadline is far (500 ms) from the fault and the extra cycle cannot be
//! mistaken for a periodic one.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::report_on;
use paracord_executor::clock::{monotonic_ns, MonotonicClock};
use paracord_executor::control::{Config, Executor, HoldCause};
use paracord_executor::runner::Loop;
use paracord_executor::transport::{DriverPorts, ExecutorPorts};
use paracord_shared::msg::{DriverStatus, Mode, Setpoint};

/// The identity of the (pretend) schedule both ends follow.
const SCHEDULE_ID: u64 = 0x5eed;

const RATE_HZ: f64 = 2.0;
const PERIOD_NS: u64 = 500_000_000;

/// Both drivers report `status` every 10 ms until robot 0 gets a setpoint that `wanted`
/// accepts (up to 10 s).
fn drive(
    drivers: &mut [DriverPorts],
    seq: &mut u64,
    status: [DriverStatus; 2],
    wanted: impl Fn(&Setpoint) -> bool,
) -> Option<Setpoint> {
    let sch = common::crossing_one_by_one(2, 1.0);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        *seq += 1;
        for (i, d) in drivers.iter().enumerate() {
            d.send_feedback(report_on(&sch, i as u32, *seq, status[i]));
        }
        for _ in 0..10 {
            // Every driver takes its setpoints (so it follows the executor's run).
            for d in drivers[1..].iter_mut() {
                let _ = d.newest_setpoint();
            }
            if let Some(sp) = drivers[0].newest_setpoint().filter(|sp| wanted(sp)) {
                return Some(sp);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    None
}

#[test]
fn a_fault_report_is_held_at_once_not_at_the_next_deadline() {
    let fleet = format!("alarm-loop-{}", std::process::id());
    let names: Vec<String> = (0..2).map(|i| format!("R{i}")).collect();
    let stop = Arc::new(AtomicBool::new(false));
    // The executor on its own thread (iceoryx2 ports are not Send: opened there), until
    // the test has seen the hold (30 s at most).
    let executor = {
        let (fleet, names, stop) = (fleet.clone(), names.clone(), Arc::clone(&stop));
        std::thread::spawn(move || {
            let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
            let mut ports =
                ExecutorPorts::open(&fleet, &refs, SCHEDULE_ID).expect("executor ports");
            let config = Config {
                rate_hz: RATE_HZ,
                feedback_timeout: 5.0,
                ..Config::default()
            };
            let mut exec =
                Executor::new(common::crossing_one_by_one(2, 1.0), config).expect("executor");
            let stats = Loop::new().run(&mut exec, &mut ports, &MonotonicClock, &stop, 30.0);
            (
                stats.alarm_cycles,
                exec.stats()
                    .holds
                    .iter()
                    .map(|h| h.cause)
                    .collect::<Vec<_>>(),
            )
        })
    };
    let mut drivers: Vec<DriverPorts> = (0..2)
        .map(|i| DriverPorts::open(&fleet, &names[i], i as u32, SCHEDULE_ID).expect("driver ports"))
        .collect();
    let mut seq = 0;
    let ok = [DriverStatus::Ok; 2];
    // Robot 0 reports a fault well inside a period: within a quarter of it after a running
    // cycle's setpoint was sent, judged on that setpoint's stamp (the executor's clock, the
    // same monotonic clock). Should this test's thread come too late for that (a loaded
    // machine), it waits for the next running cycle instead of faulting late.
    let mut tries = 0;
    let (running, fault_ns) = loop {
        let running = drive(&mut drivers, &mut seq, ok, |sp| sp.mode == Mode::Run as u32)
            .expect("the executor never ran the fleet");
        std::thread::sleep(Duration::from_millis(20));
        let fault_ns = monotonic_ns();
        if fault_ns < running.send_time_ns + PERIOD_NS / 4 {
            break (running, fault_ns);
        }
        tries += 1;
        assert!(
            tries < 20,
            "this test's thread came more than a quarter period after 20 running setpoints"
        );
        eprintln!(
            "came {} ms after the running setpoint: waiting for the next",
            (fault_ns - running.send_time_ns) / 1_000_000
        );
    };
    let faulted = [DriverStatus::Fault, DriverStatus::Ok];
    let held = drive(&mut drivers, &mut seq, faulted, |sp| {
        sp.mode == Mode::Hold as u32
    })
    .expect("the executor never held the fleet");
    stop.store(true, Ordering::Relaxed);
    let (alarm_cycles, holds) = executor.join().expect("executor thread");

    assert!(
        held.send_time_ns > fault_ns,
        "the hold was sent before the fault"
    );
    assert_eq!(
        held.seq,
        running.seq + 1,
        "the hold is not the cycle right after the running one"
    );
    // The next deadline is a period after the running cycle's (which its setpoint was sent
    // just after): a hold at the deadline would be stamped a period after the running one,
    // less that cycle's lateness. The hold came at once, well before: within half a period
    // of the fault, which came within a quarter period of the running setpoint.
    assert!(
        held.send_time_ns < running.send_time_ns + 3 * PERIOD_NS / 4,
        "the hold waited for the deadline: sent {} ms after the last running setpoint",
        (held.send_time_ns - running.send_time_ns) / 1_000_000
    );
    assert_eq!(alarm_cycles, 1, "one alarm, one extra cycle");
    assert!(holds.contains(&HoldCause::DriverFault(0)), "{holds:?}");
    drop(drivers);
    let _ = paracord_executor::transport::remove_fleet(&fleet);
}
