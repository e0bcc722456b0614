//! The executor's control loop does not touch the heap once it is running: a counting
//! global allocator watches 10,000 cycles of `Loop::cycle` (read feedback, decide, send
//! setpoints and status) with 8 robots driven by simulated drivers on another thread, and
//! must see zero allocations, reallocations and frees. Over iceoryx2, and over the UDP and
//! Unix socket links the latency benchmark compares it with; and a fleet of
//! [`MAX_ROBOTS`] robots over iceoryx2, the largest the executor takes.
//!
//! Its own test binary, because a `#[global_allocator]` replaces the allocator of the whole
//! binary. Only the thread that sets `COUNTING` is counted, so the driver thread (which
//! stands in for other processes) does not disturb the count.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use paracord_executor::clock::{monotonic_ns, Clock, MonotonicClock};
use paracord_executor::control::{Config, Executor};
use paracord_executor::link::{DriverLink, ExecutorLink};
use paracord_executor::runner::Loop;
use paracord_executor::sim::{SimParams, SimRobot};
use paracord_executor::sockets::{Endpoint, SocketDriver, SocketExecutor};
use paracord_executor::transport::{DriverPorts, ExecutorPorts};
use paracord_shared::MAX_ROBOTS;

/// The identity of the (pretend) schedule both ends follow.
const SCHEDULE_ID: u64 = 0x5eed;

/// The counts are global: the tests of this binary take turns.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

const ROBOTS: usize = 8;
const COUNTED_CYCLES: usize = 10_000;
const WARMUP_CYCLES: usize = 500;
/// How long the drivers may take to start and report before the warm-up gives up: a
/// liveness bound, not a timing check (128 drivers on a loaded 2-core machine took over
/// 10 s once).
const WARMUP_LIMIT: Duration = Duration::from_secs(120);

/// Counts heap traffic of the threads that have `COUNTING` set.
struct CountingAlloc;

static ALLOCS: AtomicU64 = AtomicU64::new(0);
static REALLOCS: AtomicU64 = AtomicU64::new(0);
static FREES: AtomicU64 = AtomicU64::new(0);
static BYTES: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // Const-initialised and without a destructor: reading it never allocates and never
    // registers anything, so it is safe to use from inside the allocator.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn counting() -> bool {
    COUNTING.try_with(|c| c.get()).unwrap_or(false)
}

fn set_counting(on: bool) {
    COUNTING.with(|c| c.set(on));
}

fn reset_counts() {
    ALLOCS.store(0, Ordering::SeqCst);
    REALLOCS.store(0, Ordering::SeqCst);
    FREES.store(0, Ordering::SeqCst);
    BYTES.store(0, Ordering::SeqCst);
}

/// (allocations, reallocations, frees, bytes requested).
fn counts() -> (u64, u64, u64, u64) {
    (
        ALLOCS.load(Ordering::SeqCst),
        REALLOCS.load(Ordering::SeqCst),
        FREES.load(Ordering::SeqCst),
        BYTES.load(Ordering::SeqCst),
    )
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting only touches
// atomics and a const thread-local, neither of which allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        }
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        }
        System.alloc_zeroed(layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            REALLOCS.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(new_size as u64, Ordering::Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if counting() {
            FREES.fetch_add(1, Ordering::Relaxed);
        }
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// The counter is really the allocator of this binary and really counts this thread.
fn prove_the_counter_is_active() {
    reset_counts();
    set_counting(true);
    let b = std::hint::black_box(Box::new([7u8; 64]));
    let mut v: Vec<u64> = std::hint::black_box(Vec::with_capacity(4));
    v.extend_from_slice(&[1, 2, 3, 4, 5]); // grows: a reallocation
    drop(std::hint::black_box(v));
    drop(std::hint::black_box(b));
    set_counting(false);
    let (allocs, reallocs, frees, bytes) = counts();
    assert!(
        allocs >= 2 && reallocs >= 1 && frees >= 2 && bytes >= 64,
        "the counting allocator is not active: {allocs} allocations, {reallocs} reallocations, \
         {frees} frees, {bytes} bytes"
    );
    // Another thread is not counted.
    reset_counts();
    set_counting(true);
    let other = std::thread::spawn(|| {
        let v = std::hint::black_box(vec![0u8; 1024]);
        v.len()
    });
    set_counting(false);
    assert_eq!(other.join().unwrap(), 1024);
    reset_counts();
}

/// Opens every robot's driver end (on the driver thread: iceoryx2 ports are not Send).
type OpenDrivers = Box<dyn FnOnce() -> Vec<Box<dyn DriverLink>> + Send>;

/// Simulated drivers of every robot on one thread, until `stop`; publishes each robot's
/// true s (f64 bits) to `s_bits`. Every robot reports with 1 cm of white noise, so that
/// every report goes through its position estimate. With `faults`, robot 0 reports a fault
/// for the first 5 ms of every 50 ms, raising an alarm each time, and robot 1's report is
/// 0.3 m off for 0.1 s from 0.3 s after the start, every 2 s (outliers, relocalisations
/// away and back).
fn drive(
    open: OpenDrivers,
    mut sims: Vec<SimRobot>,
    stop: Arc<AtomicBool>,
    s_bits: Arc<Vec<AtomicU64>>,
    faults: bool,
) {
    let mut ports = open();
    let start = monotonic_ns();
    while !stop.load(Ordering::Relaxed) {
        let now = monotonic_ns();
        for (i, (p, sim)) in ports.iter_mut().zip(sims.iter_mut()).enumerate() {
            if let Some(sp) = p.newest_setpoint() {
                sim.apply(now, &sp);
            }
            if faults && i == 1 {
                let phase = now.saturating_sub(start) % 2_000_000_000;
                let off = if (300_000_000..400_000_000).contains(&phase) {
                    0.3
                } else {
                    0.0
                };
                sim.set_pose_offset(off, 0.0);
            }
            sim.step(now);
            let mut fb = sim.feedback(now);
            if faults && i == 0 && now % 50_000_000 < 5_000_000 {
                fb.status = paracord_shared::msg::DriverStatus::Fault as u32;
            }
            p.send_feedback(fb);
            s_bits[i].store(sim.s().to_bits(), Ordering::Relaxed);
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// The executor's iceoryx2 ports of a fleet of `robots` robots (named `tag-PID`), and how to
/// open its drivers' ports.
fn iceoryx2_fleet(tag: &str, robots: usize) -> (common::FleetName, ExecutorPorts, OpenDrivers) {
    // Removed when the guard drops, after the ports (declared before them).
    let guard = common::FleetName::new("noalloc", tag);
    let fleet = guard.to_string();
    let names: Vec<String> = (0..robots).map(|i| format!("R{i}")).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let ports = ExecutorPorts::open(&fleet, &refs, SCHEDULE_ID).expect("executor ports");
    let open: OpenDrivers = Box::new(move || {
        names
            .iter()
            .enumerate()
            .map(|(i, r)| {
                Box::new(DriverPorts::open(&fleet, r, i as u32, SCHEDULE_ID).expect("driver ports"))
                    as Box<dyn DriverLink>
            })
            .collect()
    });
    (guard, ports, open)
}

/// The executor's socket at `ep` for `ROBOTS` robots, and how to open its drivers' sockets.
fn socket_fleet(ep: Endpoint) -> (SocketExecutor, OpenDrivers) {
    let link = SocketExecutor::open(&ep, ROBOTS).expect("executor socket");
    let open: OpenDrivers = Box::new(move || {
        (0..ROBOTS)
            .map(|i| {
                Box::new(SocketDriver::open(&ep, i as u32).expect("driver socket"))
                    as Box<dyn DriverLink>
            })
            .collect()
    });
    (link, open)
}

/// `m` robots on parallel lines 1 m apart, all driving their 10 m at once at `speed`: as
/// many robots as a crossing through one point cannot hold (their starts would overlap),
/// every pair of them watched by the monitor.
fn side_by_side(m: usize, speed: f64) -> Box<paracord_shared::wire::Schedule> {
    let starts: Vec<([f64; 2], f64)> = (0..m).map(|i| ([0.0, i as f64], 0.0)).collect();
    let knots = [(0.0, vec![0.0; m]), (10.0 / speed, vec![10.0; m])];
    common::lines(
        &starts,
        speed,
        &knots,
        common::Limits {
            margin: 0.02,
            u_max: 1e6,
            d_star: 1.0,
        },
    )
}

/// The test fleet: an executor of `robots` robots at 1 kHz, and their simulated drivers on
/// another thread (see [`drive`]).
struct Fleet {
    exec: Executor,
    stop: Arc<AtomicBool>,
    s_bits: Arc<Vec<AtomicU64>>,
    driver: Option<std::thread::JoinHandle<()>>,
}

impl Fleet {
    fn start(open: OpenDrivers, robots: usize, faults: bool) -> Fleet {
        let sch = if robots <= ROBOTS {
            common::crossing_one_by_one(robots, 1.0)
        } else {
            side_by_side(robots, 1.0)
        };
        let sims: Vec<SimRobot> = (0..robots)
            .map(|i| {
                SimRobot::new(
                    i as u32,
                    sch.paths[i].clone(),
                    sch.max_speeds[i],
                    SimParams {
                        noise: 0.01,
                        ..SimParams::default()
                    },
                )
            })
            .collect();
        let config = Config {
            rate_hz: 1000.0,
            ..Config::default()
        };
        let exec = Executor::new(sch, config).expect("executor");
        let stop = Arc::new(AtomicBool::new(false));
        let s_bits: Arc<Vec<AtomicU64>> =
            Arc::new((0..robots).map(|_| AtomicU64::new(0)).collect());
        let driver = {
            let (stop, s_bits) = (stop.clone(), s_bits.clone());
            std::thread::spawn(move || drive(open, sims, stop, s_bits, faults))
        };
        Fleet {
            exec,
            stop,
            s_bits,
            driver: Some(driver),
        }
    }

    /// Robot 0's true position along its path, m.
    fn s0(&self) -> f64 {
        f64::from_bits(self.s_bits[0].load(Ordering::Relaxed))
    }

    /// Stops the drivers and waits for their thread.
    fn stop_drivers(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(d) = self.driver.take() {
            d.join().expect("driver thread");
        }
    }
}

#[test]
fn ten_thousand_cycles_with_eight_robots_allocate_nothing() {
    let (_fleet, mut ports, open) = iceoryx2_fleet("eight", ROBOTS);
    counted_run("iceoryx2", &mut ports, open, ROBOTS, COUNTED_CYCLES);
}

#[test]
fn a_fleet_of_the_most_robots_allocates_nothing() {
    // Every robot's services, the monitor over all their pairs, the status of all of them.
    let (_fleet, mut ports, open) = iceoryx2_fleet("max", MAX_ROBOTS);
    counted_run("iceoryx2", &mut ports, open, MAX_ROBOTS, COUNTED_CYCLES / 5);
}

/// A UDP base port of this process's own: the two UDP tests use `base` and `base + 40`, and
/// each up to 34 ports from it (robots, and the alarm at `base + 33`), all below Linux's
/// ephemeral ports (32768 and up).
fn udp_base() -> u16 {
    20000 + (std::process::id() % 120) as u16 * 100
}

fn socket_run(label: &str, ep: Endpoint) {
    let (mut link, open) = socket_fleet(ep);
    counted_run(label, &mut link, open, ROBOTS, COUNTED_CYCLES);
}

#[test]
fn the_udp_link_allocates_nothing_either() {
    socket_run("udp", Endpoint::Udp(udp_base()));
}

#[test]
fn the_unix_socket_link_allocates_nothing_either() {
    let dir = tempfile::tempdir().expect("temporary directory");
    socket_run("unix", Endpoint::Unix(dir.path().to_path_buf()));
}

/// `counted` counted cycles of the loop over `ports` with `robots` robots, the drivers
/// opened by `open` on another thread.
fn counted_run(
    label: &str,
    ports: &mut dyn ExecutorLink,
    open: OpenDrivers,
    robots: usize,
    counted: usize,
) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    prove_the_counter_is_active();

    // Start-up: everything here may allocate.
    let mut fleet = Fleet::start(open, robots, false);
    // Recording as `--trace` and `--record` do: rows preallocated here, filled by the loop.
    let rows = 4 * (WARMUP_CYCLES + counted);
    let mut lp = Loop::new().with_trace(paracord_executor::trace::Trace::new(
        fleet.exec.schedule().dim(),
        rows,
    ));
    let clock = MonotonicClock;
    let pause = Duration::from_micros(100);

    // Warm-up (not counted): until every driver reports, then a few hundred cycles more so
    // every lazily made connection exists.
    let t0 = Instant::now();
    loop {
        lp.cycle(&mut fleet.exec, ports, &clock);
        if fleet.exec.hold().is_none() {
            break;
        }
        if t0.elapsed() > WARMUP_LIMIT {
            let (hold, silent) = (fleet.exec.hold(), fleet.exec.silent_robots(clock.now_ns()));
            fleet.stop_drivers();
            panic!(
                "no feedback from every driver after {WARMUP_LIMIT:?}: still holding ({hold:?}), silent robots {silent:?}"
            );
        }
        std::thread::sleep(pause);
    }
    for _ in 0..WARMUP_CYCLES {
        lp.cycle(&mut fleet.exec, ports, &clock);
        std::thread::sleep(pause);
    }
    let s0 = fleet.s0();
    let tau0 = fleet.exec.plan_time();
    let holds0 = fleet.exec.stats().hold_count;
    let cycles0 = fleet.exec.stats().cycles;

    // Counted: the real-time loop.
    reset_counts();
    set_counting(true);
    for _ in 0..counted {
        lp.cycle(&mut fleet.exec, ports, &clock);
        std::thread::sleep(pause);
    }
    set_counting(false);
    let (allocs, reallocs, frees, bytes) = counts();

    let hold = fleet.exec.hold();
    let fused: u64 = (0..robots)
        .map(|i| fleet.exec.innovations(i).accepted)
        .sum();
    let tau1 = fleet.exec.plan_time();
    let holds = fleet.exec.stats().hold_count - holds0;
    let cycles = fleet.exec.stats().cycles - cycles0;
    fleet.stop_drivers();
    let s1 = fleet.s0();
    println!(
        "no_alloc over {label}: {cycles} cycles with {robots} robots: {allocs} allocations, \
         {reallocs} reallocations, {frees} frees ({bytes} bytes); plan time {tau0:.3} -> \
         {tau1:.3} s, robot 0 s {s0:.3} -> {s1:.3} m, holds begun {holds}"
    );

    assert_eq!(cycles, counted as u64);
    assert!(
        fused as usize >= robots * counted / 2,
        "only {fused} reports reached the estimates"
    );
    assert_eq!(
        hold, None,
        "the fleet was holding at the end of the counted run"
    );
    assert!(tau1 > tau0, "plan time did not advance: {tau0} -> {tau1}");
    assert!(s1 > s0 + 0.1, "robot 0 did not move: s {s0} -> {s1}");
    assert!(
        allocs == 0 && reallocs == 0 && frees == 0,
        "the control loop over {label} touched the heap in {counted} cycles: {allocs} allocations, \
         {reallocs} reallocations, {frees} frees ({bytes} bytes)"
    );
}

/// The whole running loop, `Loop::run`, while robot 0's driver raises an alarm every 50 ms:
/// waiting on the deadline and the alarm, the extra cycles on alarms, and the stop at the
/// end allocate nothing either. Over iceoryx2 and both socket links.
#[test]
fn the_running_loop_and_its_alarm_cycles_allocate_nothing() {
    let (_fleet, mut ports, open) = iceoryx2_fleet("alarm", ROBOTS);
    alarm_run("iceoryx2", &mut ports, open);
}

#[test]
fn the_running_loop_with_alarms_over_sockets_allocates_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    for (label, ep) in [
        ("udp", Endpoint::Udp(udp_base() + 40)),
        ("unix", Endpoint::Unix(dir.path().to_path_buf())),
    ] {
        let (mut link, open) = socket_fleet(ep);
        alarm_run(label, &mut link, open);
    }
}

/// `Loop::run` for 1.5 s at 1 kHz over `ports`, counted, with alarming drivers.
fn alarm_run(label: &str, ports: &mut dyn ExecutorLink, open: OpenDrivers) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    prove_the_counter_is_active();
    let mut fleet = Fleet::start(open, ROBOTS, true);
    let mut lp = Loop::new();
    let clock = MonotonicClock;

    // Warm-up (not counted), waiting as the loop does, so every connection and the alarm
    // path exist: until an alarm has come and every driver has reported, and some more.
    let t0 = Instant::now();
    let (mut alarms, mut cycles) = (0u64, 0u64);
    while alarms < 3 || fleet.exec.hold().is_some() || cycles < WARMUP_CYCLES as u64 {
        assert!(
            t0.elapsed() < WARMUP_LIMIT,
            "warm-up over {label}: {alarms} alarms, hold {:?} after {WARMUP_LIMIT:?}",
            fleet.exec.hold()
        );
        if clock.wait_until_or(clock.now_ns() + 200_000, ports.alarm_fd()) && ports.take_alarms() {
            alarms += 1;
        }
        lp.cycle(&mut fleet.exec, ports, &clock);
        cycles += 1;
    }
    let holds0 = fleet.exec.stats().hold_count;

    // Counted: the real-time loop itself.
    let never = AtomicBool::new(false);
    reset_counts();
    set_counting(true);
    let stats = lp.run(&mut fleet.exec, ports, &clock, &never, 1.5);
    set_counting(false);
    let (allocs, reallocs, frees, bytes) = counts();
    let holds = fleet.exec.stats().hold_count - holds0;
    let jumped = *fleet.exec.innovations(1);
    fleet.stop_drivers();
    assert!(
        jumped.outliers > 0 && jumped.relocalisations > 0,
        "robot 1's jumps never reached its estimate: {jumped:?}"
    );
    println!(
        "no_alloc of Loop::run with alarms over {label}: {} alarm cycles, {} holds begun, \
         ending {:?}: {allocs} allocations, {reallocs} reallocations, {frees} frees ({bytes} bytes)",
        stats.alarm_cycles, holds, stats.ending
    );
    assert_eq!(stats.ending, paracord_executor::runner::Ending::TimedOut);
    assert!(stats.alarm_cycles > 0, "no alarm cycle ran over {label}");
    assert!(holds > 0, "the faults held nothing over {label}");
    assert!(
        allocs == 0 && reallocs == 0 && frees == 0,
        "Loop::run with alarms over {label} touched the heap: {allocs} allocations, \
         {reallocs} reallocations, {frees} frees ({bytes} bytes)"
    );
}

/// The monitor's own paths allocate nothing either: a lockstep case in which, with one
/// plan clock, plan time is slowed by the direction-aware lag check, a clearance hold fires
/// on the stopping distance, a recovery walk chooses a robot and moves it, and a robot
/// disobeys and is held for; with passing orders the same case in which a robot waits
/// for another at its bound. Only the executor's cycles are counted (the simulated robots
/// allocate nothing either, but are not under test).
#[test]
fn the_monitor_paths_allocate_nothing() {
    use paracord_executor::control::{Execution, HoldKind};
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    prove_the_counter_is_active();
    // The lag rule off, so that the stopping-distance hold and recovery are reached.
    let config = Config {
        lag_tolerance: 10.0,
        slack_horizon: 0.01,
        execution: Execution::Clock,
        clock_caps: false,
        ..Config::default()
    };
    let (causes, recovering, blocked) = monitor_case(config);
    assert!(causes.contains(&HoldKind::Clearance), "{causes:?}");
    assert!(causes.contains(&HoldKind::Disobeying), "{causes:?}");
    assert!(recovering, "no recovery was tried");
    assert_eq!(blocked, 0);
    let orders = Config {
        execution: Execution::Orders,
        clock_caps: true,
        ..config
    };
    let (causes, _, blocked) = monitor_case(orders);
    assert!(causes.contains(&HoldKind::Disobeying), "{causes:?}");
    assert!(blocked > 0, "no robot waited at its passing order");
}

/// The case of [`the_monitor_paths_allocate_nothing`] under `config`: the hold kinds
/// reached, whether a robot was moved to recover, and the robot-cycles blocked by a
/// passing order. Panics if a cycle touched the heap.
fn monitor_case(config: Config) -> (Vec<paracord_executor::control::HoldKind>, bool, u64) {
    use paracord_shared::msg::{Feedback, Setpoint};
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = Executor::new(sch.boxed_copy(), config).unwrap();
    let period = exec.config().period_ns();
    let mut robots: Vec<SimRobot> = (0..2)
        .map(|i| SimRobot::new(i as u32, sch.paths[i].clone(), 1.0, SimParams::unicycle()))
        .collect();
    let mut sp: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let (mut counted, mut causes, mut recovering) = (0u64, Vec::new(), false);
    for k in 0..3000u64 {
        let now = 1_000_000_000 + k * period;
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for (i, r) in robots.iter_mut().enumerate() {
            if let Some(s) = sp[i].take() {
                r.apply(now, &s);
            }
            // R0 stands still in the crossing from s = 4.9 m to t = 20 s.
            r.set_blocked(i == 0 && r.s() >= 4.9 && k < 2000);
            // R0 drives 30% fast and ignores standing orders from 0.5 to 2.5 s.
            let unruly = i == 0 && (50..250).contains(&k);
            r.set_speed_factor(if unruly { 1.3 } else { 1.0 });
            r.set_ignore_slowdown(unruly);
            r.step(now);
            fb[i] = Some(r.feedback(now));
        }
        reset_counts();
        set_counting(true);
        exec.cycle(now, &fb[..2]);
        set_counting(false);
        let (a, r, f, _) = counts();
        counted += a + r + f;
        for (i, slot) in sp.iter_mut().enumerate().take(2) {
            *slot = Some(exec.output().setpoints[i]);
        }
        if let Some(c) = exec.hold() {
            if !causes.contains(&c.kind()) {
                causes.push(c.kind());
            }
        }
        recovering |= exec.recovering().is_some();
        if exec.finished() {
            break;
        }
    }
    assert_eq!(
        counted, 0,
        "the monitor's cycles touched the heap ({:?})",
        config.execution
    );
    (causes, recovering, exec.stats().blocked_cycles)
}

/// Rescheduling allocates nothing in the loop either: asking for a decision (a snapshot
/// copied into the worker's one-slot channel), waiting for it and applying its flips.
/// Robot 1 stalls 12 s before the centre every path crosses, so robot 2 is let through
/// first.
#[test]
fn rescheduling_allocates_nothing_in_the_loop() {
    use paracord_executor::control::Execution;
    use paracord_shared::msg::{Feedback, Setpoint};
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    prove_the_counter_is_active();
    let sch = common::crossing_one_by_one(3, 1.0);
    let config = Config {
        execution: Execution::Reschedule,
        ..Config::default()
    };
    let mut exec = Executor::new(sch.boxed_copy(), config).unwrap();
    let period = exec.config().period_ns();
    let mut robots: Vec<SimRobot> = (0..3)
        .map(|i| SimRobot::new(i as u32, sch.paths[i].clone(), 1.0, SimParams::unicycle()))
        .collect();
    let mut sp: [Option<Setpoint>; MAX_ROBOTS] = [None; MAX_ROBOTS];
    let mut counted = 0u64;
    for k in 0..6000u64 {
        let now = 1_000_000_000 + k * period;
        let mut fb: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        for (i, r) in robots.iter_mut().enumerate() {
            if let Some(s) = sp[i].take() {
                r.apply(now, &s);
            }
            r.set_blocked(i == 1 && r.s() >= 0.5 && (1000..2250).contains(&k));
            r.step(now);
            fb[i] = Some(r.feedback(now));
        }
        reset_counts();
        set_counting(true);
        exec.cycle(now, &fb[..3]);
        set_counting(false);
        let (a, r, f, _) = counts();
        counted += a + r + f;
        for (i, slot) in sp.iter_mut().enumerate().take(3) {
            *slot = Some(exec.output().setpoints[i]);
        }
        if exec.finished() {
            break;
        }
    }
    assert!(exec.finished(), "the run did not finish");
    assert!(
        exec.stats().reschedule_count >= 1,
        "no decision changed an order"
    );
    assert_eq!(counted, 0, "rescheduling touched the heap in the loop");
}
