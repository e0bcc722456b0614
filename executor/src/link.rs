//! The two ends of the setpoint and feedback exchange, as traits, so that the executor's
//! loop and the drivers run unchanged over any transport: iceoryx2 shared memory
//! ([`crate::transport`], the default) or datagram sockets ([`crate::sockets`], UDP on
//! loopback or Unix domain sockets with postcard encoding, for comparison).
//!
//! Implementations must not allocate in these methods: they run inside the real-time loop.

use paracord_shared::msg::{ExecutorStatus, Feedback, Setpoint};

/// The executor's end.
pub trait ExecutorLink {
    /// The newest feedback of each robot since the last call (`None`: nothing new).
    fn read_feedback(&mut self, out: &mut [Option<Feedback>]);
    /// Sends one setpoint per robot, stamped `send_time_ns`, and the executor's status.
    fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64);
}

/// A driver's end.
pub trait DriverLink {
    /// The newest setpoint, if the executor sent a new one since the last call.
    fn newest_setpoint(&mut self) -> Option<Setpoint>;
    /// Sends feedback; false when it could not be sent.
    fn send_feedback(&mut self, fb: Feedback) -> bool;
}
