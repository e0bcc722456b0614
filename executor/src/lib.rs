//! The paracord executor: follows a planned schedule in real time.
//!
//! It takes the schedule from shared memory, streams time-indexed velocity setpoints to
//! the robots' driver processes over zero-copy IPC (iceoryx2), reads their feedback, and
//! monitors tracking error and risk at the robots' actual positions, slowing or holding the
//! fleet instead of letting robots meet.
//!
//! Layers, each in its own module: [`clock`] (time as an argument), [`control`] (the pure
//! per-cycle decision), [`sim`] (a simulated robot), [`link`] (the two ends of the
//! setpoint and feedback exchange as traits), [`transport`] (iceoryx2) and [`sockets`]
//! (UDP and Unix sockets, for comparison), and the loop around them ([`runner`]).

//!
//! With the default feature `harness`, also what runs paracord without real robots:
//! [`sim`] (the simulated robot), [`faults`] (fault scripts), [`lockstep`] (the
//! hardware-in-the-loop harness on a simulated clock), [`orchestrate`] (the demo's and
//! hardware-in-the-loop runs' child processes), [`netns`] (a network link between two
//! namespaces, with loss, cuts and a bandwidth limit) and [`latency`] (the latency
//! benchmark). A driver needs none of it: `default-features = false` leaves the driver API
//! ([`driver`], [`link`], and [`follower`], the path follower a differential-drive driver
//! steers its base with) and the transports.

pub mod clock;
pub mod control;
pub mod driver;
pub mod exit;
pub mod follower;
pub mod input;
pub mod isolation;
pub mod link;
pub mod record;
pub mod reschedule;
pub mod runner;
pub mod settings;
pub mod sockets;
pub mod trace;
pub mod transport;

#[cfg(feature = "harness")]
pub mod faults;
#[cfg(feature = "harness")]
pub mod latency;
#[cfg(feature = "harness")]
pub mod lockstep;
#[cfg(feature = "harness")]
pub mod netns;
#[cfg(feature = "harness")]
pub mod orchestrate;
#[cfg(feature = "harness")]
pub mod sim;
