//! The paracord executor: follows a planned schedule in real time.
//!
//! It takes the schedule from shared memory, streams time-indexed velocity setpoints to
//! the robots' driver processes over zero-copy IPC (iceoryx2), reads their feedback, and
//! monitors tracking error and risk at the robots' actual positions, slowing or holding the
//! fleet instead of letting robots meet.
//!
//! Layers, each in its own module: [`clock`] (time as an argument), [`control`] (the pure
//! per-cycle decision), [`sim`] (a simulated robot), and the transport and loop around
//! them.

pub mod clock;
pub mod control;
pub mod driver;
pub mod faults;
pub mod lockstep;
pub mod runner;
pub mod settings;
pub mod sim;
pub mod trace;
pub mod transport;
