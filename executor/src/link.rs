//! The two ends of the setpoint and feedback exchange, as traits, so that the executor's
//! loop and the drivers run unchanged over any transport: iceoryx2 shared memory
//! ([`crate::transport`], the default) or datagram sockets ([`crate::sockets`], UDP on
//! loopback or Unix domain sockets with postcard encoding, for comparison).
//!
//! Implementations must not allocate in these methods: they run inside the real-time loop.
//!
//! A link may also carry **alarms**: a driver whose reports turn to a fault wakes the
//! executor at once, so the hold goes out before the next cycle would have started. Over
//! iceoryx2 that is an event service; over sockets, a datagram to a second socket of the
//! executor.

use std::os::fd::RawFd;

use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Setpoint};

/// The executor's end.
pub trait ExecutorLink {
    /// The newest feedback of each robot since the last call (`None`: nothing new).
    fn read_feedback(&mut self, out: &mut [Option<Feedback>]);
    /// Sends one setpoint per robot, stamped `send_time_ns`, and the executor's status.
    fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64);
    /// A file descriptor that becomes readable when a driver raises an alarm, for the loop
    /// to wait on along with its deadline; `None` (the default) when the link has no alarms.
    fn alarm_fd(&self) -> Option<RawFd> {
        None
    }
    /// Consumes every pending alarm; true when there was at least one.
    fn take_alarms(&mut self) -> bool {
        false
    }
}

/// A driver's end.
pub trait DriverLink {
    /// The newest setpoint, if the executor sent a new one since the last call.
    fn newest_setpoint(&mut self) -> Option<Setpoint>;
    /// Sends feedback; false when it could not be sent. A link with alarms raises one when
    /// this robot's reports turn to [`DriverStatus::Fault`].
    fn send_feedback(&mut self, fb: Feedback) -> bool;
}

/// A driver end's alarm rule, the same on every link: raise the alarm when this robot's
/// reports turn to a fault, once per fault, and again on the next fault report if raising it
/// failed.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultEdge {
    raised: bool,
}

impl FaultEdge {
    /// For the report `fb` about to go out: calls `raise` (true when the alarm went out) if
    /// `fb` is a fault whose alarm has not been raised yet.
    pub fn report(&mut self, fb: &Feedback, raise: impl FnOnce() -> bool) {
        let fault = fb.status == DriverStatus::Fault as u32;
        self.raised = fault && (self.raised || raise());
    }
}
