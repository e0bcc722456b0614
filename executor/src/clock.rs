//! Time as an argument: the executor never reads a clock itself. [`MonotonicClock`] is the
//! real one (CLOCK_MONOTONIC, comparable between processes on one machine);
//! [`SimClock`] is advanced by hand, so a lockstep run is exactly repeatable.

use std::cell::Cell;

/// A source of time in nanoseconds that can also wait.
pub trait Clock {
    /// Now, ns.
    fn now_ns(&self) -> u64;
    /// Waits until `deadline_ns` (returns at once when it has passed).
    fn sleep_until(&self, deadline_ns: u64);
}

/// CLOCK_MONOTONIC, ns. The same clock in every process of the machine.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The real monotonic clock; waits with absolute deadlines (clock_nanosleep TIMER_ABSTIME),
/// so sleeping never accumulates drift.
#[derive(Clone, Copy, Debug, Default)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    fn sleep_until(&self, deadline_ns: u64) {
        let ts = libc::timespec {
            tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
            tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
        };
        loop {
            // SAFETY: a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
            let r = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            if r != libc::EINTR {
                break;
            }
        }
    }
}

/// A clock that moves only when told to.
#[derive(Debug, Default)]
pub struct SimClock {
    now: Cell<u64>,
}

impl SimClock {
    /// A clock at `start_ns`.
    pub fn new(start_ns: u64) -> SimClock {
        SimClock {
            now: Cell::new(start_ns),
        }
    }

    /// Moves the clock forward by `dt_ns`.
    pub fn advance(&self, dt_ns: u64) {
        self.now.set(self.now.get() + dt_ns);
    }
}

impl Clock for SimClock {
    fn now_ns(&self) -> u64 {
        self.now.get()
    }

    /// Jumps to the deadline: simulated time passes instantly.
    fn sleep_until(&self, deadline_ns: u64) {
        if deadline_ns > self.now.get() {
            self.now.set(deadline_ns);
        }
    }
}
