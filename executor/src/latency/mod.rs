//! The latency benchmark behind `paracord bench latency`: between separate processes on
//! this machine, how fast setpoints reach drivers and how fast a hold reaches every robot,
//! against what the transport itself can do.
//!
//! - **floor**: raw iceoryx2 publish-subscribe ping-pong with the [`Setpoint`] type, the
//!   peer busy-polling or woken by an event through a WaitSet; the one-way time is the
//!   peer's receive stamp minus the send stamp (one monotonic clock for all processes).
//! - **delivery**: the executor's own loop ([`crate::runner::Loop`]) at 100 Hz
//!   or 1 kHz on a planned schedule of 2 to 128 robots, over iceoryx2, UDP on loopback or
//!   Unix datagram sockets ([`crate::link`]). One process hosts every robot's
//!   driver end and busy-polls them; the latency of a setpoint is its receive time minus
//!   the stamp the executor put on it when it began sending the cycle's setpoints.
//! - **in-run floor**: during each delivery run, a thread of the executor's process sends a
//!   raw iceoryx2 ping once per period, half a period after the cycles, which the drivers'
//!   process busy-polls along with the setpoints: the transport's floor in the same minutes
//!   as the delivery it is compared with.
//! - **hold reaction**: at intervals robot 0's driver reports a fault; the time from
//!   sending that feedback until every driver has received a hold setpoint sent after it.
//!   The fault raises the link's alarm, so the executor runs an extra cycle at once
//!   ([`crate::runner`]) rather than at its next deadline.
//! - **loop jitter**: the lateness of each cycle's start against its deadline, as
//!   cyclictest reports it, with the real-time settings the executor obtained.
//!
//! The executor runs on CPU 0 (SCHED_FIFO 80, mlockall, where granted) and the peer
//! busy-polls on CPU 1: two spinners on one core would starve each other.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::clock::{monotonic_ns, Clock, MonotonicClock};
use crate::control::{Config, ConfigError, Executor};
use crate::link::{DriverLink, ExecutorLink};
use crate::runner::{apply_rt, Loop, RtSettings};
use crate::sim::{SimParams, SimRobot};
use crate::sockets::{Endpoint, SocketDriver, SocketExecutor};
use crate::transport::{DriverPorts, ExecutorPorts, Iceoryx2Error, TransportError};
use hdrhistogram::Histogram;
use paracord_shared::msg::{DriverStatus, Mode, Setpoint};
use paracord_shared::wire::{Schedule, WireError};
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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
}

/// How the floor's peer waits for a ping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum Wake {
    /// Spins on `receive`.
    #[value(name = "busy-poll")]
    Busy,
    /// Sleeps in a WaitSet until an event notification arrives.
    #[value(name = "waitset")]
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

/// A benchmark failure, with what was being done; the error it came from is its source.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A file, directory or process could not be made, read, written or waited for.
    #[error("{what}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: std::io::Error,
    },
    /// The ports of a transport could not be opened.
    #[error("{what}")]
    Transport {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: TransportError,
    },
    /// iceoryx2 refused (the floor's own ports).
    #[error("{what}")]
    Iceoryx2 {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: Iceoryx2Error,
    },
    /// The drivers' results did not parse.
    #[error("{what}")]
    Json {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: serde_json::Error,
    },
    /// The benchmark's schedule did not decode.
    #[error("{what}")]
    Schedule {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: WireError,
    },
    /// The executor refused its settings or the schedule.
    #[error("{what}")]
    Config {
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: ConfigError,
    },
    /// The peer process ended with an error.
    #[error("the peer process failed: {0}")]
    PeerFailed(ExitStatus),
    /// The peer process did not end in time.
    #[error("the peer process did not finish")]
    PeerDidNotFinish,
    /// The peer process did not write its ready file in time.
    #[error("the peer process did not get ready ({} missing)", .0.display())]
    PeerNotReady(PathBuf),
    /// The floor's peer had no ping for 30 s.
    #[error("no ping for 30 s")]
    NoPing,
    /// No pong came for a ping.
    #[error("no pong for ping {0} within 5 s")]
    NoPong(u64),
    /// The thread sending in-run pings did not start.
    #[error("the in-run pinger did not start")]
    PingerDidNotStart,
    /// The thread sending in-run pings panicked.
    #[error("the in-run pinger panicked")]
    PingerPanicked,
}

/// An error a benchmark step can fail with, made a [`BenchError`] with what was being done.
trait Because {
    fn because(self, what: &'static str) -> BenchError;
}

macro_rules! because {
    ($($source:ty => $variant:ident),* $(,)?) => {
        $(impl Because for $source {
            fn because(self, what: &'static str) -> BenchError {
                BenchError::$variant { what, source: self }
            }
        })*
    };
}

because!(
    std::io::Error => Io,
    TransportError => Transport,
    Iceoryx2Error => Iceoryx2,
    serde_json::Error => Json,
    WireError => Schedule,
    ConfigError => Config,
);

/// `map_err` for a step doing `what`.
fn fail<E: Because>(what: &'static str) -> impl FnOnce(E) -> BenchError {
    move |e| e.because(what)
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
                Ok(Some(st)) => return Err(BenchError::PeerFailed(st)),
                Ok(None) if t0.elapsed() > timeout => return Err(BenchError::PeerDidNotFinish),
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(fail("cannot wait for the peer")(e)),
            }
        }
    }
}

/// Waits until `file` exists (the peer's sign that it is ready).
fn wait_for(file: &Path, timeout: Duration) -> Result<(), BenchError> {
    let t0 = Instant::now();
    while !file.exists() {
        if t0.elapsed() > timeout {
            return Err(BenchError::PeerNotReady(file.to_path_buf()));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

mod delivery;
mod drivers;
mod floor;
mod jitter;
mod ping;
pub mod tables;

pub use delivery::*;
pub use drivers::*;
pub use floor::*;
pub use jitter::*;
