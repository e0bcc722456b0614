//! `paracord bench`: the benchmarks, one module each.

pub mod latency;
pub mod planner;
pub mod scale;
pub mod tracking;
