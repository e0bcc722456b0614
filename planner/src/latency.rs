//! The latency benchmark behind `paracord bench latency`: between separate processes on
//! this machine, how fast setpoints reach drivers and how fast a hold reaches every robot,
//! against what the transport itself can do.
//!
//! - **floor**: raw iceoryx2 publish-subscribe ping-pong with the [`Setpoint`] type, the
//!   peer busy-polling or woken by an event through a WaitSet; the one-way time is the
//!   peer's receive stamp minus the send stamp (one monotonic clock for all processes).
//! - **delivery**: the executor's own loop ([`paracord_executor::runner::Loop`]) at 100 Hz
//!   or 1 kHz on a planned schedule of 2 to 32 robots, over iceoryx2, UDP on loopback or
//!   Unix datagram sockets ([`paracord_executor::link`]). One process hosts every robot's
//!   driver end and busy-polls them; the latency of a setpoint is its receive time minus
//!   the stamp the executor put on it when it began sending the cycle's setpoints.
//! - **in-run floor**: during each delivery run, a thread of the executor's process sends a
//!   raw iceoryx2 ping once per period, half a period after the cycles, which the drivers'
//!   process busy-polls along with the setpoints: the transport's floor in the same minutes
//!   as the delivery it is compared with.
//! - **hold reaction**: at intervals robot 0's driver reports a fault; the time from
//!   sending that feedback until every driver has received a hold setpoint sent after it.
//!   The fault raises the link's alarm, so the executor runs an extra cycle at once
//!   ([`paracord_executor::runner`]) rather than at its next deadline.
//! - **loop jitter**: the lateness of each cycle's start against its deadline, as
//!   cyclictest reports it, with the real-time settings the executor obtained.
//!
//! The executor runs on CPU 0 (SCHED_FIFO 80, mlockall, where granted) and the peer
//! busy-polls on CPU 1: two spinners on one core would starve each other.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use paracord_executor::clock::{monotonic_ns, Clock, MonotonicClock};
use paracord_executor::control::{Config, Executor};
use paracord_executor::link::{DriverLink, ExecutorLink};
use paracord_executor::runner::{apply_rt, Loop, RtSettings};
use paracord_executor::sim::{SimParams, SimRobot};
use paracord_executor::sockets::{Endpoint, SocketDriver, SocketExecutor};
use paracord_executor::transport::{DriverPorts, ExecutorPorts};
use paracord_shared::msg::{DriverStatus, Mode, Setpoint};
use paracord_shared::wire::Schedule;
use serde::{Deserialize, Serialize};

/// A latency distribution, microseconds.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Samples.
    pub samples: u64,
    /// Smallest.
    pub min_us: f64,
    /// Mean.
    pub mean_us: f64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest.
    pub max_us: f64,
}

/// A histogram of nanoseconds from 1 ns to 100 s at 3 significant digits.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("valid histogram bounds")
}

impl Summary {
    /// The summary of a histogram of nanoseconds.
    pub fn of(h: &Histogram<u64>) -> Summary {
        if h.is_empty() {
            return Summary::default();
        }
        let us = |ns: u64| ns as f64 / 1e3;
        Summary {
            samples: h.len(),
            min_us: us(h.min()),
            mean_us: h.mean() / 1e3,
            p50_us: us(h.value_at_quantile(0.5)),
            p99_us: us(h.value_at_quantile(0.99)),
            p999_us: us(h.value_at_quantile(0.999)),
            max_us: us(h.max()),
        }
    }
}

/// The transport under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Transport {
    /// iceoryx2 shared memory: the setpoint blackboard and feedback publish-subscribe.
    Iceoryx2,
    /// UDP datagrams on 127.0.0.1, postcard-encoded.
    Udp,
    /// Unix domain datagram sockets, postcard-encoded.
    Unix,
}

impl Transport {
    /// Its name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Transport::Iceoryx2 => "iceoryx2",
            Transport::Udp => "udp",
            Transport::Unix => "unix",
        }
    }

    /// The transport of a name.
    pub fn parse(s: &str) -> Option<Transport> {
        [Transport::Iceoryx2, Transport::Udp, Transport::Unix]
            .into_iter()
            .find(|t| t.name() == s)
    }
}

/// How the floor's peer waits for a ping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Wake {
    /// Spins on `receive`.
    Busy,
    /// Sleeps in a WaitSet until an event notification arrives.
    WaitSet,
}

impl Wake {
    /// Its name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Wake::Busy => "busy-poll",
            Wake::WaitSet => "waitset",
        }
    }
}

/// A benchmark failure, with what was being done.
#[derive(Debug)]
pub struct BenchError(pub String);

impl std::fmt::Display for BenchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BenchError {}

fn fail<E: std::fmt::Display>(what: &str) -> impl FnOnce(E) -> BenchError + '_ {
    move |e| BenchError(format!("{what}: {e}"))
}

/// A child process that is killed and reaped when dropped (so no zombie holds iceoryx2's
/// node lock).
struct Peer(Child);

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Peer {
    fn spawn(exe: &Path, args: &[String]) -> Result<Peer, BenchError> {
        Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map(Peer)
            .map_err(fail("cannot start the benchmark's peer process"))
    }

    /// Waits for the peer to end by itself, up to `timeout`.
    fn finish(mut self, timeout: Duration) -> Result<(), BenchError> {
        let t0 = Instant::now();
        loop {
            match self.0.try_wait() {
                Ok(Some(st)) if st.success() => return Ok(()),
                Ok(Some(st)) => return Err(BenchError(format!("the peer process failed: {st}"))),
                Ok(None) if t0.elapsed() > timeout => {
                    return Err(BenchError("the peer process did not finish".into()))
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(BenchError(format!("cannot wait for the peer: {e}"))),
            }
        }
    }
}

/// Waits until `file` exists (the peer's sign that it is ready).
fn wait_for(file: &Path, timeout: Duration) -> Result<(), BenchError> {
    let t0 = Instant::now();
    while !file.exists() {
        if t0.elapsed() > timeout {
            return Err(BenchError(format!(
                "the peer process did not get ready ({} missing)",
                file.display()
            )));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The floor: raw iceoryx2 ping-pong.

mod floor {
    use super::*;
    use iceoryx2::port::publisher::Publisher;
    use iceoryx2::port::subscriber::Subscriber;
    use iceoryx2::prelude::*;

    type Pub = Publisher<ipc::Service, Setpoint, ()>;
    type Sub = Subscriber<ipc::Service, Setpoint, ()>;

    pub(super) struct Ends {
        pub(super) publisher: Pub,
        pub(super) subscriber: Sub,
        pub(super) notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
        pub(super) listener: iceoryx2::port::listener::Listener<ipc::Service>,
        pub(super) _node: Node<ipc::Service>,
    }

    fn name(tag: &str, tail: &str) -> Result<ServiceName, BenchError> {
        ServiceName::new(&format!("paracord-bench/{tag}/{tail}"))
            .map_err(|e| BenchError(format!("invalid service name: {e:?}")))
    }

    fn e<X: std::fmt::Debug>(what: &'static str) -> impl FnOnce(X) -> BenchError {
        move |x| BenchError(format!("{what}: {x:?}"))
    }

    /// The ends of one side: publish on `out`, subscribe to `inp`, notify `out`'s event,
    /// listen on `inp`'s.
    pub(super) fn open(tag: &str, out: &str, inp: &str) -> Result<Ends, BenchError> {
        // The fleet's own directory and prefix, never a configuration file, as every
        // paracord node (the floor's services live in the fleet `floor-TAG`).
        let node = paracord_executor::transport::node(&format!("floor-{tag}"), "floor")
            .map_err(e("node"))?;
        let service = |tail: &str| -> Result<_, BenchError> {
            node.service_builder(&name(tag, tail)?)
                .publish_subscribe::<Setpoint>()
                .subscriber_max_buffer_size(4)
                .enable_safe_overflow(true)
                .open_or_create()
                .map_err(e("pub-sub service"))
        };
        let event = |tail: &str| -> Result<_, BenchError> {
            node.service_builder(&name(tag, &format!("{tail}-event"))?)
                .event()
                .open_or_create()
                .map_err(e("event service"))
        };
        let publisher = service(out)?
            .publisher_builder()
            .create()
            .map_err(e("publisher"))?;
        let subscriber = service(inp)?
            .subscriber_builder()
            .buffer_size(4)
            .create()
            .map_err(e("subscriber"))?;
        let notifier = event(out)?
            .notifier_builder()
            .create()
            .map_err(e("notifier"))?;
        let listener = event(inp)?
            .listener_builder()
            .create()
            .map_err(e("listener"))?;
        Ok(Ends {
            publisher,
            subscriber,
            notifier,
            listener,
            _node: node,
        })
    }

    pub(super) fn send(ends: &Ends, sp: Setpoint, notify: bool) {
        if let Ok(s) = ends.publisher.loan_uninit() {
            let _ = s.write_payload(sp).send();
        }
        if notify {
            let _ = ends.notifier.notify();
        }
    }

    /// The next sample, busy-polling, up to `timeout`.
    pub(super) fn receive(ends: &Ends, timeout: Duration) -> Option<Setpoint> {
        let t0 = Instant::now();
        loop {
            if let Ok(Some(s)) = ends.subscriber.receive() {
                return Some(*s.payload());
            }
            if t0.elapsed() > timeout {
                return None;
            }
        }
    }

    /// The peer's loop: answers each ping as it arrives, busy-polling or asleep in a
    /// WaitSet until the ping's event, until `answer` says to stop.
    pub(super) fn serve(
        ends: &Ends,
        wake: Wake,
        mut answer: impl FnMut(Setpoint) -> bool,
    ) -> Result<(), BenchError> {
        match wake {
            Wake::Busy => loop {
                let Some(sp) = receive(ends, Duration::from_secs(30)) else {
                    return Err(BenchError("no ping for 30 s".into()));
                };
                if !answer(sp) {
                    return Ok(());
                }
            },
            Wake::WaitSet => {
                let ws = WaitSetBuilder::new()
                    .create::<ipc::Service>()
                    .map_err(e("waitset"))?;
                let guard = ws
                    .attach_notification(&ends.listener)
                    .map_err(e("waitset attachment"))?;
                let mut going = true;
                while going {
                    ws.wait_and_process_once_with_timeout(
                        |id| {
                            if id.has_event_from(&guard) {
                                let _ = ends.listener.try_wait(|_| {});
                            }
                            while let Ok(Some(s)) = ends.subscriber.receive() {
                                if !answer(*s.payload()) {
                                    going = false;
                                }
                            }
                            CallbackProgression::Stop
                        },
                        Duration::from_secs(30),
                    )
                    .map_err(e("waitset wait"))?;
                }
                Ok(())
            }
        }
    }
}

/// The floor's measurements.
#[derive(Clone, Debug, Serialize)]
pub struct FloorResult {
    /// How the peer waited.
    pub wake: Wake,
    /// Pings sent at this rate, Hz (like the executor's cycles), or back to back.
    pub paced_hz: Option<f64>,
    /// One way, send stamp to the peer's receive stamp.
    pub one_way: Summary,
    /// Round trip.
    pub round_trip: Summary,
}

/// Runs the floor with `samples` pings (and a warm-up), spawning `exe` as the peer. With
/// `paced_hz` the pings go at that rate, each at an absolute deadline as the executor's
/// cycles do, so the floor meets the same background noise as a delivery run of the same
/// length; otherwise back to back.
pub fn floor(
    exe: &Path,
    wake: Wake,
    samples: usize,
    tag: &str,
    paced_hz: Option<f64>,
) -> Result<FloorResult, BenchError> {
    let dir = tempfile::tempdir().map_err(fail("cannot make a temporary directory"))?;
    let ready = dir.path().join("ready");
    let peer = Peer::spawn(
        exe,
        &[
            "bench".into(),
            "latency-peer".into(),
            "floor".into(),
            "--tag".into(),
            tag.into(),
            "--wake".into(),
            wake.name().into(),
            "--ready".into(),
            ready.display().to_string(),
        ],
    )?;
    wait_for(&ready, Duration::from_secs(10))?;
    // The same CPU every run (the delivery runs leave this thread pinned to CPU 0).
    let _ = apply_rt(&RtSettings {
        cpu: Some(0),
        ..RtSettings::default()
    });
    let ends = floor::open(tag, "ping", "pong")?;
    let notify = wake == Wake::WaitSet;
    let (mut one, mut rtt) = (histogram(), histogram());
    let warm = match paced_hz {
        Some(hz) => (hz as usize).clamp(10, 1000),
        None => samples / 10 + 100,
    };
    let period_ns = paced_hz.map(|hz| (1e9 / hz) as u64);
    let mut deadline = monotonic_ns();
    let mut seq = 0u64;
    // One ping-pong: the send stamp, the peer's receive stamp and the pong's arrival.
    let mut exchange = || -> Result<(u64, u64, u64), BenchError> {
        seq += 1;
        let k = seq;
        let t0 = monotonic_ns();
        let mut sp = Setpoint::hold(0);
        sp.seq = k;
        sp.send_time_ns = t0;
        floor::send(&ends, sp, notify);
        // A pong for this ping (older ones, should any be late, are skipped).
        let pong = loop {
            match floor::receive(&ends, Duration::from_secs(5)) {
                Some(p) if p.seq == k => break p,
                Some(_) => continue,
                None => return Err(BenchError(format!("no pong for ping {k} within 5 s"))),
            }
        };
        Ok((t0, pong.plan_time as u64, monotonic_ns()))
    };
    for k in 1..=warm + samples {
        if let Some(p) = period_ns {
            deadline += p;
            MonotonicClock.sleep_until(deadline);
            // The executor's caches are warm when it sends (it has just run its control
            // step); so are ours after one unmeasured exchange.
            exchange()?;
        }
        let (t0, got, t1) = exchange()?;
        if k > warm {
            let _ = one.record(got.saturating_sub(t0).max(1));
            let _ = rtt.record(t1.saturating_sub(t0).max(1));
        }
    }
    let mut bye = Setpoint::hold(0);
    bye.seq = u64::MAX;
    floor::send(&ends, bye, notify);
    peer.finish(Duration::from_secs(5))?;
    drop(ends);
    let _ = paracord_executor::transport::remove_fleet(&format!("floor-{tag}"));
    Ok(FloorResult {
        wake,
        paced_hz,
        one_way: Summary::of(&one),
        round_trip: Summary::of(&rtt),
    })
}

/// The floor's peer: answers every ping with a pong carrying its receive stamp (in
/// `plan_time`, ns) until the ping with sequence number `u64::MAX`.
pub fn floor_peer(tag: &str, wake: Wake, ready: &Path) -> Result<(), BenchError> {
    let _ = apply_rt(&RtSettings {
        cpu: Some(1),
        ..RtSettings::default()
    });
    let ends = floor::open(tag, "pong", "ping")?;
    std::fs::write(ready, b"ready").map_err(fail("cannot signal readiness"))?;
    let notify = wake == Wake::WaitSet;
    floor::serve(&ends, wake, |mut sp| {
        let t = monotonic_ns();
        if sp.seq == u64::MAX {
            return false;
        }
        sp.plan_time = t as f64;
        floor::send(&ends, sp, notify);
        true
    })
}

// ---------------------------------------------------------------------------------------
// Delivery, hold reaction and jitter: the executor's own loop.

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

/// Loop jitter as cyclictest reports it.
#[derive(Clone, Debug, Serialize)]
pub struct Jitter {
    /// Cycles.
    pub cycles: u64,
    /// Smallest lateness, us.
    pub min_us: f64,
    /// Mean lateness, us.
    pub avg_us: f64,
    /// Largest lateness, us.
    pub max_us: f64,
    /// `(upper bound in us, cycles)` per bucket; the last bound is infinite.
    pub histogram: Vec<(f64, u64)>,
}

impl Jitter {
    fn of(h: &Histogram<u64>) -> Jitter {
        let bounds = [
            5.0,
            10.0,
            20.0,
            50.0,
            100.0,
            200.0,
            500.0,
            1000.0,
            f64::INFINITY,
        ];
        let mut counts = vec![0u64; bounds.len()];
        for v in h.iter_recorded() {
            let us = v.value_iterated_to() as f64 / 1e3;
            let b = bounds
                .iter()
                .position(|&b| us < b)
                .unwrap_or(bounds.len() - 1);
            counts[b] += v.count_at_value();
        }
        Jitter {
            cycles: h.len(),
            min_us: h.min() as f64 / 1e3,
            avg_us: h.mean() / 1e3,
            max_us: h.max() as f64 / 1e3,
            histogram: bounds.iter().copied().zip(counts).collect(),
        }
    }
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
    /// [`paracord_executor::runner::LoopStats::alarms_at_deadline`]).
    pub alarms_at_deadline: u64,
    /// Wake-ups on the alarm that found none to take.
    pub empty_wakes: u64,
    /// What the executor asked of the OS and what it got.
    pub rt: Vec<String>,
}

fn endpoint(t: Transport, base_port: u16, dir: &Path) -> Option<Endpoint> {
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
    let mut schedule = Box::new(Schedule::new());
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
    let config = Config {
        rate_hz: cfg.rate_hz,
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
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    let _ = paracord_executor::transport::remove_fleet(&format!("floor-{fleet}"));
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
                        let _ = ready_tx.send(Err(BenchError(e.0.clone())));
                        return Err(e);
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
            .map_err(|_| BenchError("the in-run pinger did not start".into()))??;
        Ok(InRunPinger { stop, thread })
    }

    fn stop(self) -> Result<(), BenchError> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread
            .join()
            .map_err(|_| BenchError("the in-run pinger panicked".into()))?
    }
}

/// Arguments of the drivers' process.
pub struct DriversArgs {
    /// Transport.
    pub transport: Transport,
    /// Fleet (iceoryx2 services).
    pub fleet: String,
    /// UDP base port.
    pub base_port: u16,
    /// Directory of Unix sockets.
    pub dir: PathBuf,
    /// The encoded schedule.
    pub schedule: PathBuf,
    /// The executor's rate, Hz (sets the interval between hold trials).
    pub rate_hz: f64,
    /// How long the executor runs, s.
    pub seconds: f64,
    /// Created when the driver ends are open.
    pub ready: PathBuf,
    /// Where the results go (JSON).
    pub out: PathBuf,
}

enum Trial {
    /// The next trial starts at this time, ns.
    Idle(u64),
    /// Robot 0 reported a fault at this time; which robots have received a hold since.
    Waiting {
        fault_ns: u64,
        held: u32,
        last_ns: u64,
    },
}

/// The drivers' process: every robot's driver end, busy-polled on CPU 1.
pub fn drivers_peer(a: &DriversArgs) -> Result<(), BenchError> {
    let _ = apply_rt(&RtSettings {
        cpu: Some(1),
        ..RtSettings::default()
    });
    let bytes = std::fs::read(&a.schedule).map_err(fail("cannot read the schedule"))?;
    let mut schedule = Box::new(Schedule::new());
    schedule
        .decode_from(&bytes)
        .map_err(fail("the schedule does not decode"))?;
    let m = schedule.dim();
    let mut links: Vec<Box<dyn DriverLink>> = Vec::with_capacity(m);
    for i in 0..m {
        links.push(match endpoint(a.transport, a.base_port, &a.dir) {
            None => Box::new(
                DriverPorts::open(
                    &a.fleet,
                    schedule.names[i].as_str(),
                    i as u32,
                    paracord_shared::wire::digest(&bytes),
                )
                .map_err(fail("cannot open a driver's ports"))?,
            ),
            Some(ep) => Box::new(
                SocketDriver::open(&ep, i as u32).map_err(fail("cannot open a driver's socket"))?,
            ),
        });
    }
    let mut sims: Vec<SimRobot> = (0..m)
        .map(|i| {
            SimRobot::new(
                i as u32,
                schedule.paths[i].clone(),
                schedule.max_speeds[i],
                SimParams::default(),
            )
        })
        .collect();
    let in_run = floor::open(&a.fleet, "in-run-pong", "in-run-ping")?;
    let mut in_run_floor = histogram();
    // Called in every spin loop below, so a ping waits for no setpoint.
    let mut poll_ping = || {
        while let Ok(Some(s)) = in_run.subscriber.receive() {
            let t = monotonic_ns();
            let stamp = s.payload().send_time_ns;
            // Stamp 0: the pinger's unmeasured warm-up ping.
            if stamp > 0 {
                let _ = in_run_floor.record(t.saturating_sub(stamp).max(1));
            }
        }
    };
    std::fs::write(&a.ready, b"ready").map_err(fail("cannot signal readiness"))?;
    let (mut all, mut first, mut last, mut hold) =
        (histogram(), histogram(), histogram(), histogram());
    let t0 = monotonic_ns();
    let end = t0 + ((a.seconds + 3.0) * 1e9) as u64;
    // A trial every 25 periods, at least 0.1 s apart, after a second of warm-up.
    let gap_ns = ((25.0 / a.rate_hz).max(0.1) * 1e9) as u64;
    let mut trial = Trial::Idle(t0 + 1_000_000_000);
    let all_held = if m >= 32 { u32::MAX } else { (1u32 << m) - 1 };
    let mut faulted = false;
    let mut stopped = 0usize;
    let mut arrived: Vec<Option<(Setpoint, u64)>> = vec![None; m];
    let mut previous: Vec<(u64, u64)> = vec![(0, 0); m];
    let (mut stale_stamps, mut over_one_period) = (0u64, 0u64);
    let (mut own, mut received, mut round) = (histogram(), 0u64, 0u64);
    // The phase of each trial within the control period, from a fixed-seed generator, so
    // that faults arrive at every point of the executor's cycle.
    let period_ns = (1e9 / a.rate_hz) as u64;
    let mut phase = 0x9e37_79b9_7f4a_7c15u64;
    let mut next_phase = || {
        phase ^= phase << 13;
        phase ^= phase >> 7;
        phase ^= phase << 17;
        phase % period_ns.max(1)
    };
    loop {
        poll_ping();
        let now = monotonic_ns();
        if now > end || stopped == m {
            break;
        }
        if let Trial::Idle(at) = trial {
            if now >= at {
                faulted = true;
                let mut fb = sims[0].feedback(now);
                fb.status = DriverStatus::Fault as u32;
                let sent = monotonic_ns();
                links[0].send_feedback(fb);
                trial = Trial::Waiting {
                    fault_ns: sent,
                    held: 0,
                    last_ns: sent,
                };
            }
        }
        // Poll every robot until each has its setpoint of this cycle (or 100 us have
        // passed since the first arrived), then simulate and answer. One process stands
        // in for m independent drivers: receive times must not wait for the answers.
        arrived.iter_mut().for_each(|a| *a = None);
        let mut first_at: Option<u64> = None;
        let mut count = 0;
        // Every OWN_POLL_EVERY-th cycle, one robot in turn is polled alone first, as its own
        // driver process would, unless a hold trial is due soon (its fault must come at a
        // random phase of the cycle, not just after a setpoint arrived).
        let focus = match trial {
            Trial::Idle(at)
                if m > 1
                    && at > now + 2 * period_ns
                    && round % OWN_POLL_EVERY == OWN_POLL_EVERY - 1 =>
            {
                Some(((round / OWN_POLL_EVERY) % m as u64) as usize)
            }
            _ => None,
        };
        if let Some(f) = focus {
            let give_up = now + 2 * period_ns;
            loop {
                if let Some(sp) = links[f].newest_setpoint() {
                    let t = monotonic_ns();
                    arrived[f] = Some((sp, t));
                    first_at = Some(t);
                    count = 1;
                    break;
                }
                if monotonic_ns() > give_up {
                    break;
                }
                poll_ping();
            }
        }
        loop {
            for i in 0..m {
                if arrived[i].is_none() {
                    if let Some(sp) = links[i].newest_setpoint() {
                        let t = monotonic_ns();
                        arrived[i] = Some((sp, t));
                        first_at.get_or_insert(t);
                        count += 1;
                    }
                }
            }
            poll_ping();
            match first_at {
                None => break,
                Some(t) if count == m || monotonic_ns().saturating_sub(t) > 100_000 => break,
                Some(_) => {}
            }
        }
        if first_at.is_some() {
            round += 1;
        }
        for i in 0..m {
            let Some((sp, got)) = arrived[i] else {
                continue;
            };
            let lat = got.saturating_sub(sp.send_time_ns).max(1);
            received += 1;
            match focus {
                None => {
                    let _ = all.record(lat);
                    if i == 0 {
                        let _ = first.record(lat);
                    }
                    if i == m - 1 {
                        let _ = last.record(lat);
                    }
                }
                Some(f) if f == i => {
                    let _ = own.record(lat);
                }
                Some(_) => {}
            }
            let (prev_seq, prev_stamp) = previous[i];
            if sp.seq > prev_seq && prev_seq > 0 && sp.send_time_ns <= prev_stamp {
                stale_stamps += 1;
            }
            previous[i] = (sp.seq, sp.send_time_ns);
            if lat > period_ns {
                over_one_period += 1;
            }
            let mode = Mode::from_code(sp.mode);
            if mode == Some(Mode::Stop) {
                stopped += 1;
            }
            if let Trial::Waiting {
                fault_ns,
                held,
                last_ns,
            } = &mut trial
            {
                if mode == Some(Mode::Hold) && sp.send_time_ns > *fault_ns {
                    *held |= 1 << i;
                    *last_ns = (*last_ns).max(got);
                }
            }
            sims[i].apply(got, &sp);
            sims[i].step(got);
            let mut fb = sims[i].feedback(got);
            if i == 0 && faulted {
                fb.status = DriverStatus::Fault as u32;
            }
            links[i].send_feedback(fb);
        }
        if let Trial::Waiting {
            fault_ns,
            held,
            last_ns,
        } = trial
        {
            if held & all_held == all_held {
                let _ = hold.record(last_ns.saturating_sub(fault_ns).max(1));
                faulted = false;
                trial = Trial::Idle(last_ns + gap_ns + next_phase());
            }
        }
    }
    let side = DriverSide {
        delivery: Summary::of(&all),
        first_robot: Summary::of(&first),
        last_robot: Summary::of(&last),
        own_poll: Summary::of(&own),
        received,
        in_run_floor: Summary::of(&in_run_floor),
        hold_reaction: Summary::of(&hold),
        stale_stamps,
        over_one_period,
    };
    let text = serde_json::to_string(&side).unwrap_or_default();
    std::fs::write(&a.out, text).map_err(fail("cannot write the results"))?;
    Ok(())
}
