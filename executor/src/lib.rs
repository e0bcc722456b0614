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

pub mod clock;
pub mod control;
pub mod driver;
pub mod faults;
pub mod isolation;
pub mod link;
pub mod lockstep;
pub mod runner;
pub mod settings;
pub mod sim;
pub mod sockets;
pub mod trace;
pub mod transport;
