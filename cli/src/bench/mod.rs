//! `paracord bench`: the benchmarks, one module each.

pub mod delays;
pub mod latency;
pub mod methods;
pub mod planner;
pub mod ros2;
pub mod scale;
pub mod tracking;
