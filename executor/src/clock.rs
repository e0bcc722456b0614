//! Time as an argument: the executor never reads a clock itself. [`MonotonicClock`] is the
//! real one (CLOCK_MONOTONIC, comparable between processes on one machine);
//! [`SimClock`] is advanced by hand, so a lockstep run is exactly repeatable.

use std::cell::Cell;
use std::os::fd::RawFd;

/// A source of time in nanoseconds that can also wait.
pub trait Clock {
    /// Now, ns.
    fn now_ns(&self) -> u64;
    /// Waits until `deadline_ns` (returns at once when it has passed).
    fn sleep_until(&self, deadline_ns: u64);
    /// Waits until `deadline_ns` or until `alarm`, a file descriptor, becomes readable,
    /// whichever comes first; true when the alarm ended the wait. The default ignores the
    /// alarm and sleeps to the deadline (a simulated clock has no real waiting, so a lockstep
    /// run stays exactly repeatable).
    fn wait_until_or(&self, deadline_ns: u64, alarm: Option<RawFd>) -> bool {
        let _ = alarm;
        self.sleep_until(deadline_ns);
        false
    }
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

    /// ppoll on `alarm` with the time left as its timeout: nanosecond resolution (an hrtimer,
    /// with no timer slack for a SCHED_FIFO thread), where epoll waits in whole milliseconds.
    fn wait_until_or(&self, deadline_ns: u64, alarm: Option<RawFd>) -> bool {
        let Some(fd) = alarm else {
            self.sleep_until(deadline_ns);
            return false;
        };
        loop {
            let now = monotonic_ns();
            if now >= deadline_ns {
                return false;
            }
            let left = deadline_ns - now;
            let ts = libc::timespec {
                tv_sec: (left / 1_000_000_000) as libc::time_t,
                tv_nsec: (left % 1_000_000_000) as libc::c_long,
            };
            let mut pfd = libc::pollfd {
                fd,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd we own, a valid timespec and no signal mask.
            let r = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
            if r > 0 && pfd.revents & libc::POLLIN != 0 {
                return true;
            }
            if r > 0 {
                // POLLERR, POLLHUP or POLLNVAL: the alarm is broken; never spin on it.
                self.sleep_until(deadline_ns);
                return false;
            }
            if r < 0 && std::io::Error::last_os_error().raw_os_error() != Some(libc::EINTR) {
                self.sleep_until(deadline_ns);
                return false;
            }
            // Timed out (the loop checks the deadline) or interrupted by a signal.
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A pipe's two ends, closed when dropped.
    struct Pipe {
        read: RawFd,
        write: Option<RawFd>,
    }

    impl Pipe {
        fn new() -> Pipe {
            let mut fds = [0; 2];
            // SAFETY: pipe writes two descriptors into the array we own.
            assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0, "pipe");
            Pipe {
                read: fds[0],
                write: Some(fds[1]),
            }
        }

        fn poke(&self) {
            let fd = self.write.expect("write end open");
            // SAFETY: one byte from a valid buffer to a descriptor we own.
            assert_eq!(unsafe { libc::write(fd, [1u8].as_ptr().cast(), 1) }, 1);
        }

        fn close_write(&mut self) {
            if let Some(fd) = self.write.take() {
                // SAFETY: a descriptor we own, closed once.
                unsafe { libc::close(fd) };
            }
        }
    }

    impl Drop for Pipe {
        fn drop(&mut self) {
            self.close_write();
            // SAFETY: a descriptor we own, closed once.
            unsafe { libc::close(self.read) };
        }
    }

    #[test]
    fn a_readable_alarm_ends_the_wait_before_the_deadline() {
        let pipe = Pipe::new();
        pipe.poke();
        let deadline = monotonic_ns() + 60_000_000_000;
        assert!(MonotonicClock.wait_until_or(deadline, Some(pipe.read)));
        assert!(monotonic_ns() < deadline);
    }

    #[test]
    fn without_an_alarm_the_wait_lasts_to_the_deadline() {
        let pipe = Pipe::new();
        for alarm in [Some(pipe.read), None] {
            let deadline = monotonic_ns() + 20_000_000;
            assert!(!MonotonicClock.wait_until_or(deadline, alarm));
            assert!(monotonic_ns() >= deadline, "woke early with {alarm:?}");
        }
    }

    #[test]
    fn a_broken_alarm_is_not_taken_for_one_and_never_spun_on() {
        // The write end closed: the read end reports a hang-up at once, every time.
        let mut pipe = Pipe::new();
        pipe.close_write();
        let cpu0 = thread_cpu_ns();
        let deadline = monotonic_ns() + 100_000_000;
        assert!(!MonotonicClock.wait_until_or(deadline, Some(pipe.read)));
        assert!(monotonic_ns() >= deadline);
        // Spinning on the hang-up would burn most of the 100 ms; sleeping takes microseconds.
        let cpu = thread_cpu_ns() - cpu0;
        assert!(cpu < 20_000_000, "the wait used {cpu} ns of CPU");
    }

    fn thread_cpu_ns() -> u64 {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes into the timespec we own.
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    }

    #[test]
    fn a_simulated_clock_jumps_to_the_deadline_and_ignores_alarms() {
        let pipe = Pipe::new();
        pipe.poke();
        let clock = SimClock::new(5);
        assert!(!clock.wait_until_or(1_000, Some(pipe.read)));
        assert_eq!(clock.now_ns(), 1_000);
    }
}
