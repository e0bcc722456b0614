//! Setpoint delivery: the executor's own loop on a planned schedule, over iceoryx2, UDP or
//! Unix sockets, with the in-run floor pinged beside it.

use super::ping as floor;
use super::*;

/// One delivery configuration.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DeliveryConfig {
    /// The transport.
    pub transport: Transport,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Robots.
    pub robots: usize,
    /// How long the executor runs, s.
    pub seconds: f64,
}

/// Every this many cycles the drivers' process polls one robot alone (see
/// [`DriverSide::own_poll`]); those cycles are left out of the other delivery figures.
pub const OWN_POLL_EVERY: u64 = 4;

/// What the drivers' process measured.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct DriverSide {
    /// Every setpoint of every robot, send stamp to receive.
    pub delivery: Summary,
    /// Robot 0's setpoints (written first in a cycle).
    pub first_robot: Summary,
    /// The last robot's setpoints (written last).
    pub last_robot: Summary,
    /// One driver's own view: every [`OWN_POLL_EVERY`]th cycle one robot (in turn) is
    /// polled alone until its setpoint arrives, as its own driver process would poll, so
    /// the single drivers' process does not add the polling of the others.
    #[serde(default)]
    pub own_poll: Summary,
    /// Setpoints received, counted also in the cycles left out of `delivery`.
    #[serde(default)]
    pub received: u64,
    /// The in-run floor: raw iceoryx2 pings (a [`Setpoint`], published and busy-polled
    /// like the floor's) that a thread of the executor's process sends once per period,
    /// half a period after the cycles, during this delivery run; one way. The same minutes
    /// of the same machine as the delivery figures, which the floors measured before the
    /// runs are not.
    #[serde(default)]
    pub in_run_floor: Summary,
    /// Fault feedback sent to every driver holding.
    pub hold_reaction: Summary,
    /// Setpoints whose send stamp was not newer than the previous one of the same robot
    /// although their sequence number was (a torn or reordered message; expected 0).
    pub stale_stamps: u64,
    /// Setpoints later than one control period (a driver that did not see a setpoint until
    /// the next one was on its way).
    pub over_one_period: u64,
}

/// An [`ExecutorLink`] that times its `send` (the executor's fan-out: writing every
/// robot's setpoint and the status).
struct TimedLink<'a> {
    inner: &'a mut dyn ExecutorLink,
    send_ns: Histogram<u64>,
}

impl ExecutorLink for TimedLink<'_> {
    fn read_feedback(&mut self, out: &mut [Option<paracord_shared::msg::Feedback>]) {
        self.inner.read_feedback(out)
    }

    fn send(
        &mut self,
        setpoints: &[Setpoint],
        status: &paracord_shared::msg::ExecutorStatus,
        send_time_ns: u64,
    ) {
        self.inner.send(setpoints, status, send_time_ns);
        let _ = self
            .send_ns
            .record(monotonic_ns().saturating_sub(send_time_ns).max(1));
    }

    fn alarm_fd(&self) -> Option<std::os::fd::RawFd> {
        self.inner.alarm_fd()
    }

    fn take_alarms(&mut self) -> bool {
        self.inner.take_alarms()
    }
}

/// One delivery run's results.
#[derive(Clone, Debug, Serialize)]
pub struct DeliveryResult {
    /// What ran.
    pub config: DeliveryConfig,
    /// The drivers' measurements.
    pub drivers: DriverSide,
    /// How long the executor took to send a cycle's setpoints and status, from the stamp.
    pub send: Summary,
    /// The executor's cycle time (read, decide, write).
    pub cycle: Summary,
    /// Lateness of cycle starts.
    pub jitter: Jitter,
    /// Deadlines missed.
    pub overruns: u64,
    /// Extra cycles the executor ran on a driver's alarm (one per hold trial, when the
    /// alarm gets there before the next deadline).
    pub alarm_cycles: u64,
    /// Alarms the executor found pending at a deadline instead (see
    /// [`crate::runner::LoopStats::alarms_at_deadline`]).
    pub alarms_at_deadline: u64,
    /// Wake-ups on the alarm that found none to take.
    pub empty_wakes: u64,
    /// What the executor asked of the OS and what it got.
    pub rt: Vec<String>,
}

pub(super) fn endpoint(t: Transport, base_port: u16, dir: &Path) -> Option<Endpoint> {
    match t {
        Transport::Iceoryx2 => None,
        Transport::Udp => Some(Endpoint::Udp(base_port)),
        Transport::Unix => Some(Endpoint::Unix(dir.to_path_buf())),
    }
}

/// Runs one delivery configuration: this process is the executor, `exe` the drivers.
pub fn delivery(
    exe: &Path,
    schedule_bytes: &[u8],
    cfg: &DeliveryConfig,
    tag: &str,
    base_port: u16,
) -> Result<DeliveryResult, BenchError> {
    let dir = tempfile::tempdir().map_err(fail("cannot make a temporary directory"))?;
    let schedule_file = dir.path().join("schedule.bin");
    std::fs::write(&schedule_file, schedule_bytes).map_err(fail("cannot write the schedule"))?;
    let ready = dir.path().join("ready");
    let out = dir.path().join("drivers.json");
    let mut schedule = Schedule::boxed();
    schedule
        .decode_from(schedule_bytes)
        .map_err(fail("the benchmark's schedule does not decode"))?;
    let names: Vec<String> = schedule.names.iter().map(|n| n.to_string()).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let fleet = format!("bench-{tag}");
    let peer = Peer::spawn(
        exe,
        &[
            "bench".into(),
            "latency-peer".into(),
            "drivers".into(),
            "--transport".into(),
            cfg.transport.name().into(),
            "--fleet".into(),
            fleet.clone(),
            "--base-port".into(),
            base_port.to_string(),
            "--dir".into(),
            dir.path().display().to_string(),
            "--schedule".into(),
            schedule_file.display().to_string(),
            "--rate".into(),
            cfg.rate_hz.to_string(),
            "--seconds".into(),
            cfg.seconds.to_string(),
            "--ready".into(),
            ready.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ],
    )?;
    wait_for(&ready, Duration::from_secs(10))?;
    let mut link: Box<dyn ExecutorLink> = match endpoint(cfg.transport, base_port, dir.path()) {
        None => Box::new(
            ExecutorPorts::open(&fleet, &refs, paracord_shared::wire::digest(schedule_bytes))
                .map_err(fail("cannot open the executor's ports"))?,
        ),
        Some(ep) => Box::new(
            SocketExecutor::open(&ep, names.len())
                .map_err(fail("cannot open the executor's socket"))?,
        ),
    };
    // One plan clock: a hold trial (robot 0's driver reports a fault) measures the time
    // until every robot is told to hold (with passing orders robot 0 would be held alone).
    let config = Config {
        rate_hz: cfg.rate_hz,
        execution: crate::control::Execution::Clock,
        ..Config::default()
    };
    let mut exec = Executor::new(schedule, config).map_err(fail("invalid executor settings"))?;
    let rt = apply_rt(&RtSettings {
        lock_memory: true,
        priority: Some(80),
        cpu: Some(0),
    });
    let stop = std::sync::atomic::AtomicBool::new(false);
    let mut timed = TimedLink {
        inner: link.as_mut(),
        send_ns: histogram(),
    };
    let period_ns = (1e9 / cfg.rate_hz) as u64;
    let pinger = InRunPinger::start(&fleet, monotonic_ns() + period_ns / 2, period_ns)?;
    let stats = Loop::new().run(&mut exec, &mut timed, &MonotonicClock, &stop, cfg.seconds);
    pinger.stop()?;
    let send = Summary::of(&timed.send_ns);
    // Back to normal scheduling before waiting for the peer (the thread stays on CPU 0,
    // where the floor runs too).
    // SAFETY: SCHED_OTHER with priority 0 is always valid for this process.
    unsafe {
        let p = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &p);
    }
    drop(link);
    peer.finish(Duration::from_secs(10))?;
    // The run's fleets are this benchmark's own: leave nothing of them in shared memory.
    let _ = crate::transport::remove_fleet(&fleet);
    let _ = crate::transport::remove_fleet(&format!("floor-{fleet}"));
    let text = std::fs::read_to_string(&out).map_err(fail("the drivers wrote no results"))?;
    let drivers: DriverSide =
        serde_json::from_str(&text).map_err(fail("the drivers' results do not parse"))?;
    Ok(DeliveryResult {
        config: cfg.clone(),
        drivers,
        send,
        cycle: Summary::of(&stats.cycle_ns),
        jitter: Jitter::of(&stats.late_ns),
        overruns: stats.overruns,
        alarm_cycles: stats.alarm_cycles,
        alarms_at_deadline: stats.alarms_at_deadline,
        empty_wakes: stats.empty_wakes,
        rt,
    })
}

/// How long the in-run pinger runs after waking before it stamps a ping: about the
/// executor's control step at 1 kHz (its cycle time p50 is 10 to 60 us here).
const AWAKE_BEFORE_STAMP_NS: u64 = 20_000;

/// The thread of the executor's process that sends the in-run floor's pings: one per
/// period at `first_ns + k * period_ns`, on CPU 0 with the executor's priority.
struct InRunPinger {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Result<(), BenchError>>,
}

impl InRunPinger {
    fn start(fleet: &str, first_ns: u64, period_ns: u64) -> Result<InRunPinger, BenchError> {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = {
            let (stop, fleet) = (stop.clone(), fleet.to_string());
            std::thread::spawn(move || {
                // iceoryx2 ports are not Send: opened on this thread.
                let ends = match floor::open(&fleet, "in-run-ping", "in-run-pong") {
                    Ok(e) => e,
                    Err(e) => {
                        // Told through the channel; the thread ends there.
                        let _ = ready_tx.send(Err(e));
                        return Ok(());
                    }
                };
                let _ = apply_rt(&RtSettings {
                    lock_memory: false,
                    priority: Some(80),
                    cpu: Some(0),
                });
                let _ = ready_tx.send(Ok(()));
                let mut deadline = first_ns;
                let mut seq = 0;
                while !stop.load(Ordering::Relaxed) {
                    MonotonicClock.sleep_until(deadline);
                    deadline += period_ns;
                    // The executor stamps after its control step, tens of microseconds
                    // after waking; the pinger runs as long before it stamps, then sends an
                    // unmeasured ping (stamp 0), so that its caches are as warm.
                    let awake = monotonic_ns();
                    while monotonic_ns() < awake + AWAKE_BEFORE_STAMP_NS {
                        std::hint::spin_loop();
                    }
                    for stamp in [None, Some(())] {
                        seq += 1;
                        let mut sp = Setpoint::hold(0);
                        sp.seq = seq;
                        sp.send_time_ns = stamp.map_or(0, |()| monotonic_ns());
                        floor::send(&ends, sp, false);
                    }
                }
                Ok(())
            })
        };
        ready_rx
            .recv()
            .map_err(|_| BenchError::PingerDidNotStart)??;
        Ok(InRunPinger { stop, thread })
    }

    fn stop(self) -> Result<(), BenchError> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().map_err(|_| BenchError::PingerPanicked)?
    }
}
