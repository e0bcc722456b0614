//! The fixed-rate loop around [`Executor::cycle`]: absolute deadlines on a [`Clock`],
//! overruns counted and skipped (never caught up in a burst), cycle times recorded in a
//! preallocated histogram, and the real-time settings of the process.
//!
//! Between deadlines the loop also waits on the link's alarm (see
//! [`ExecutorLink::alarm_fd`]): when a driver reports a fault, it runs one extra cycle at
//! once, so the hold goes out within a wake-up and a cycle instead of up to a period later.
//! At most one such cycle runs between two deadlines, so a driver raising alarms without
//! end cannot take more than half the loop's time; further alarms in that period wait for
//! the deadline's cycle, which reads the same feedback.
//!
//! Nothing in [`Loop::run`]'s loop allocates: the feedback buffer, the histogram and every port
//! are set up before the first cycle.

use std::sync::atomic::{AtomicBool, Ordering};

use hdrhistogram::Histogram;
use paracord_shared::msg::Feedback;
use paracord_shared::MAX_ROBOTS;

use crate::clock::Clock;
use crate::control::Executor;
use crate::link::ExecutorLink;
use crate::trace::Trace;

/// The SCHED_FIFO priorities `realtime.priority` and `--priority` may take.
pub const PRIORITY: std::ops::RangeInclusive<i64> = 1..=99;

/// What the process asks of the operating system for real-time work.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RtSettings {
    /// Lock all memory (mlockall) so the loop never page-faults.
    pub lock_memory: bool,
    /// SCHED_FIFO priority (1 to 99), if any.
    pub priority: Option<i32>,
    /// Pin the process to this CPU, if any.
    pub cpu: Option<usize>,
}

/// Applies `rt` and returns one line per setting: granted, or why not.
pub fn apply_rt(rt: &RtSettings) -> Vec<String> {
    let mut out = Vec::new();
    let os_err = || std::io::Error::last_os_error();
    if rt.lock_memory {
        // SAFETY: mlockall takes flags only.
        let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        out.push(if r == 0 {
            "mlockall: granted".into()
        } else {
            format!("mlockall: not permitted ({}), going on", os_err())
        });
    }
    if let Some(p) = rt.priority {
        let param = libc::sched_param { sched_priority: p };
        // SAFETY: pid 0 is this process; param is a valid sched_param.
        let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        out.push(if r == 0 {
            format!("SCHED_FIFO {p}: granted")
        } else {
            format!("SCHED_FIFO {p}: not permitted ({}), going on", os_err())
        });
    }
    if let Some(cpu) = rt.cpu {
        if let Err(e) = check_cpu(cpu) {
            out.push(format!("pinning to CPU {cpu}: {e}, going on"));
            return out;
        }
        // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET writes within it (cpu is
        // below CPU_SETSIZE: check_cpu found it in the process's affinity set).
        let r = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        out.push(if r == 0 {
            format!("pinned to CPU {cpu}")
        } else {
            format!(
                "pinning to CPU {cpu}: not permitted ({}), going on",
                os_err()
            )
        });
    }
    out
}

/// The CPUs this process may run on (its affinity set), ascending.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity writes at most its
    // size into it, and CPU_ISSET reads indices below CPU_SETSIZE only.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        let size = 8 * std::mem::size_of::<libc::cpu_set_t>();
        (0..size).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
    }
}

/// Ok when `cpu` is one of the CPUs this process may run on ([`allowed_cpus`]); the error
/// says which those are.
pub fn check_cpu(cpu: usize) -> Result<(), String> {
    let allowed = allowed_cpus();
    if allowed.contains(&cpu) {
        return Ok(());
    }
    let list = match (allowed.first(), allowed.last()) {
        (Some(a), Some(b)) if b - a + 1 == allowed.len() => format!("{a}-{b}"),
        _ => allowed
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(","),
    };
    Err(format!(
        "not a CPU this process may run on (it may run on {} CPUs: {list})",
        allowed.len()
    ))
}

/// Wake-ups on the alarm that find nothing, per period, before the loop stops watching it
/// until the deadline (a descriptor that stays readable must not make the loop spin).
const MAX_EMPTY_WAKES: u32 = 4;

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Parses the command line of a paracord binary. A bad flag is reported and ends the
/// process with code 1, like every other bad input (clap's own 2 means "stopped by a
/// signal" for these binaries); `--help` and `--version` end it with 0.
pub fn parse_args<A: clap::Parser>() -> Result<A, std::process::ExitCode> {
    A::try_parse().map_err(|e| {
        let _ = e.print();
        if e.use_stderr() {
            crate::exit::Exit::Input.into()
        } else {
            std::process::ExitCode::SUCCESS
        }
    })
}

/// Installs SIGINT and SIGTERM handlers that ask the loop to stop; returns the flag.
///
/// Every wait of paracord's processes looks at the flag at least every [`STOP_SLICE_NS`]:
/// the loop between deadlines ([`Loop::run`], [`sleep_until_or_stop`]), the wait for a
/// schedule ([`crate::transport::receive_schedule`], which gives up with an error once
/// the flag is set: see [`stop_requested`]).
pub fn stop_on_signals() -> &'static AtomicBool {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    &STOP
}

/// True once SIGINT or SIGTERM arrived after [`stop_on_signals`] (never without it).
pub fn stop_requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// The longest a wait sleeps before it looks at the stop flag again, ns: a signal is
/// honoured within this (plus a cycle), whatever the control rate.
pub const STOP_SLICE_NS: u64 = 10_000_000;

/// Sleeps until `deadline_ns` in slices of at most [`STOP_SLICE_NS`]; returns early, with
/// true, once `stop` is set.
pub fn sleep_until_or_stop<C: Clock>(clock: &C, deadline_ns: u64, stop: &AtomicBool) -> bool {
    loop {
        if stop.load(Ordering::Relaxed) {
            return true;
        }
        let now = clock.now_ns();
        if now >= deadline_ns {
            return false;
        }
        clock.sleep_until(deadline_ns.min(now.saturating_add(STOP_SLICE_NS)));
    }
}

/// How long a run of a plan with makespan `makespan` (s) may last before it gives up and
/// holds the fleet, when nobody said: three times the makespan, room for slowing and holds,
/// plus 30 s for the drivers to start and the fleet to settle, s. The default of
/// `paracord-exec --max-seconds`, and the time after which a lockstep run ends
/// `timed out`.
pub fn time_limit(makespan: f64) -> f64 {
    3.0 * makespan + 30.0
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Every robot reached its goal.
    Finished,
    /// Stopped by a signal (hold setpoints were sent).
    Stopped,
    /// The run took longer than allowed (hold setpoints were sent).
    TimedOut,
}

/// Measurements of a run's loop.
pub struct LoopStats {
    /// How the run ended.
    pub ending: Ending,
    /// Cycle times (read, decide, write), ns.
    pub cycle_ns: Histogram<u64>,
    /// Lateness of each cycle's start against its deadline, ns.
    pub late_ns: Histogram<u64>,
    /// Wall time of the run, s.
    pub elapsed: f64,
    /// The trace, when one was recorded.
    pub trace: Option<Trace>,
    /// Deadlines missed.
    pub overruns: u64,
    /// Extra cycles run on a driver's alarm, between deadlines.
    pub alarm_cycles: u64,
    /// Alarms found pending at a deadline (raised while the loop was not waiting on them,
    /// or after this period's alarm cycle): that deadline's cycle read their feedback.
    pub alarms_at_deadline: u64,
    /// Wake-ups on the alarm's descriptor that found no alarm to take.
    pub empty_wakes: u64,
}

/// The loop's preallocated state.
pub struct Loop {
    feedback: [Option<Feedback>; MAX_ROBOTS],
    cycle_ns: Histogram<u64>,
    late_ns: Histogram<u64>,
    trace: Option<Trace>,
    start_ns: Option<u64>,
}

impl Default for Loop {
    fn default() -> Self {
        Loop::new()
    }
}

impl Loop {
    /// Allocates everything the loop needs.
    pub fn new() -> Loop {
        // Bounds 1 ns to 100 s at 3 significant digits: recording never resizes.
        let h =
            || Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("valid histogram bounds");
        Loop {
            feedback: [None; MAX_ROBOTS],
            cycle_ns: h(),
            late_ns: h(),
            trace: None,
            start_ns: None,
        }
    }

    /// Records every cycle into `trace` (preallocated; see [`Trace`]).
    pub fn with_trace(mut self, trace: Trace) -> Loop {
        self.trace = Some(trace);
        self
    }

    /// One cycle: read the newest feedback, decide, write setpoints and status. Returns the
    /// time the cycle took, ns.
    pub fn cycle<C: Clock, L: ExecutorLink + ?Sized>(
        &mut self,
        exec: &mut Executor,
        ports: &mut L,
        clock: &C,
    ) -> u64 {
        let m = exec.schedule().dim();
        let start = clock.now_ns();
        ports.read_feedback(&mut self.feedback[..m]);
        let out = exec.cycle(start, &self.feedback[..m]);
        ports.send(&out.setpoints[..m], &out.status, clock.now_ns());
        let took = clock.now_ns().saturating_sub(start);
        let _ = self.cycle_ns.record(took.max(1));
        if let Some(trace) = &mut self.trace {
            let t0 = *self.start_ns.get_or_insert(start);
            trace.record(start.saturating_sub(t0) as f64 * 1e-9, exec);
        }
        took
    }

    /// Runs the fixed-rate loop until the run finishes, `stop` is set, or `max_seconds`
    /// pass. After a stop or a time-out it sends stop setpoints for a few cycles.
    pub fn run<C: Clock, L: ExecutorLink + ?Sized>(
        mut self,
        exec: &mut Executor,
        ports: &mut L,
        clock: &C,
        stop: &AtomicBool,
        max_seconds: f64,
    ) -> LoopStats {
        let period = exec.config().period_ns();
        let t0 = clock.now_ns();
        let mut deadline = t0 + period;
        let mut overruns = 0u64;
        let (mut alarm_cycles, mut alarms_at_deadline, mut empty_wakes) = (0u64, 0u64, 0u64);
        // Whether this period has had its alarm cycle, and its wake-ups that found none.
        let (mut alarm_spent, mut empty_in_period) = (false, 0u32);
        let ending = loop {
            let watch = !alarm_spent && empty_in_period < MAX_EMPTY_WAKES;
            let alarm = if watch { ports.alarm_fd() } else { None };
            // Waits in slices, so that a stop is seen within STOP_SLICE_NS at any rate.
            let slice_end = deadline.min(clock.now_ns().saturating_add(STOP_SLICE_NS));
            if clock.wait_until_or(slice_end, alarm) {
                if !ports.take_alarms() {
                    // A wake-up whose notification was already taken at the deadline
                    // (iceoryx2 marks the event before it sends the wake-up): keep
                    // watching, within bounds.
                    empty_wakes += 1;
                    empty_in_period += 1;
                } else if !exec.finished() {
                    alarm_spent = true;
                    alarm_cycles += 1;
                    self.cycle(exec, ports, clock);
                }
                continue;
            }
            let stopping = stop.load(Ordering::Relaxed);
            if clock.now_ns() < deadline {
                if !stopping {
                    continue;
                }
                // Stopped between deadlines: this is the last deadline.
                deadline = clock.now_ns();
            }
            (alarm_spent, empty_in_period) = (false, 0);
            let now = clock.now_ns();
            let _ = self.late_ns.record(now.saturating_sub(deadline).max(1));
            if now >= deadline + period {
                // Skip the missed deadlines instead of running them in a burst.
                let missed = (now - deadline) / period;
                overruns += missed;
                exec.count_overrun(missed);
                deadline += missed * period;
            }
            let timed_out = (now - t0) as f64 * 1e-9 > max_seconds;
            if stopping || timed_out {
                exec.stop();
                // Three stop cycles, at most STOP_SLICE_NS apart: at a low rate the process
                // still ends promptly (the drivers read the newest setpoint, which stays).
                let gap = period.min(STOP_SLICE_NS);
                for _ in 0..3 {
                    self.cycle(exec, ports, clock);
                    deadline += gap;
                    clock.sleep_until(deadline);
                }
                break if timed_out {
                    Ending::TimedOut
                } else {
                    Ending::Stopped
                };
            }
            // Alarms raised since the last cycle: this one reads their feedback.
            if ports.take_alarms() {
                alarms_at_deadline += 1;
            }
            self.cycle(exec, ports, clock);
            if exec.finished() {
                // Tell the drivers the run is over.
                self.cycle(exec, ports, clock);
                break Ending::Finished;
            }
            deadline += period;
        };
        LoopStats {
            ending,
            cycle_ns: self.cycle_ns,
            late_ns: self.late_ns,
            elapsed: (clock.now_ns() - t0) as f64 * 1e-9,
            overruns,
            alarm_cycles,
            alarms_at_deadline,
            empty_wakes,
            trace: self.trace,
        }
    }
}

/// The end-of-run summary: elapsed against planned, tracking, risk, holds, timing.
pub fn summary(exec: &Executor, stats: &LoopStats) -> String {
    use std::fmt::Write as _;
    let sch = exec.schedule();
    let st = exec.stats();
    let mut s = String::new();
    let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 / 1e3;
    let _ = writeln!(
        s,
        "run {:?}: elapsed {:.2} s, planned makespan {:.2} s ({:+.1}%)",
        stats.ending,
        stats.elapsed,
        sch.makespan(),
        (stats.elapsed / sch.makespan() - 1.0) * 100.0
    );
    for i in 0..sch.dim() {
        let _ = writeln!(
            s,
            "  {:<12} max tracking error {:.4} m, max lateral error {:.4} m, achieves {:.0}% of its commands",
            sch.names[i].as_str(),
            st.max_error[i],
            st.max_lateral[i],
            exec.achieved(i) * 100.0
        );
    }
    let _ = writeln!(
        s,
        "  max U_rep at reported poses {:.4} (U_max {}), min clearance {:.4} m (margin {}), after stopping {:.4} m",
        st.max_u, sch.safety.u_max, st.min_clearance, sch.margin, st.min_stop_clearance
    );
    let _ = writeln!(
        s,
        "  holds {} ({} cycles), slowed {} cycles, plan time slowed for lag {} cycles, ahead of plan told to wait {} robot-cycles, braked to stop at a planned rest {} robot-cycles, recovery moves {} cycles",
        st.hold_count, st.hold_cycles, st.slow_cycles, st.lag_cycles, st.ahead_cycles, st.braked_cycles, st.recovery_cycles
    );
    for h in &st.holds {
        let _ = writeln!(
            s,
            "    at plan time {:.2} s for {} cycles: {}",
            h.plan_time,
            h.cycles,
            h.describe(&sch.names)
        );
    }
    if stats.alarm_cycles + stats.alarms_at_deadline > 0 {
        let _ = writeln!(
            s,
            "  alarm cycles {} (run at once on a driver's fault report), alarms found at a deadline {}",
            stats.alarm_cycles, stats.alarms_at_deadline
        );
    }
    let _ = writeln!(
        s,
        "  cycles {} at {} Hz, overruns {}, cycle time p50 {:.1} us p99 {:.1} us max {:.1} us, start lateness p99 {:.1} us",
        st.cycles,
        exec.config().rate_hz,
        stats.overruns,
        us(&stats.cycle_ns, 0.5),
        us(&stats.cycle_ns, 0.99),
        stats.cycle_ns.max() as f64 / 1e3,
        us(&stats.late_ns, 0.99)
    );
    s
}
