//! Geometry, safety potential and limits shared by the paracord planner and executor.
//!
//! Everything here is `no_std` and allocation-free: paths are arc-length parameterised
//! sequences of line and arc [`path::Segment`]s held in fixed-capacity storage, footprints
//! are convex polygons of bounded size, and the collision and safety functions take slices
//! and return plain numbers. The planner uses these functions to build its roadmap; the
//! executor calls the very same functions on the robots' actual states, so what was
//! planned is exactly what is monitored.
//!
//! The crate builds for bare-metal targets, dependencies included (the iceoryx2 derive
//! macro and trait behind [`msg`]'s `ZeroCopySend` are `no_std` too), so a driver on a
//! microcontroller can decode the same messages and schedule bytes. CI checks it with
//! `cargo build -p paracord-shared --target thumbv7em-none-eabihf`
//! (`rustup target add thumbv7em-none-eabihf` first).
#![no_std]
#![deny(missing_docs)]

#[cfg(any(feature = "alloc", test))]
extern crate alloc;

pub mod body;
pub mod check;
pub mod estimate;
pub mod fleet;
pub mod footprint;
pub mod geometry;
pub mod limits;
pub mod msg;
pub mod path;
#[cfg(any(feature = "alloc", test))]
pub mod precedence;
pub mod projection;
pub mod rng;
pub mod safety;
pub mod stats;
pub mod text;
pub mod wire;

#[cfg(test)]
mod test_rng;

/// Largest fleet paracord coordinates. Scenarios with more robots are rejected.
pub const MAX_ROBOTS: usize = 128;
/// Largest number of line/arc segments in one robot's path.
pub const MAX_SEGMENTS: usize = 64;
/// Largest number of vertices of a footprint polygon.
pub const MAX_FOOTPRINT_VERTICES: usize = 32;
