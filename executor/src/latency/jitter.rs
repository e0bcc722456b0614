//! Loop jitter: the lateness of cycle starts, as cyclictest reports it.

use super::*;

/// Loop jitter as cyclictest reports it.
#[derive(Clone, Debug, Serialize)]
pub struct Jitter {
    /// Cycles.
    pub cycles: u64,
    /// Smallest lateness, us.
    pub min_us: f64,
    /// Mean lateness, us.
    pub avg_us: f64,
    /// Largest lateness, us.
    pub max_us: f64,
    /// `(upper bound in us, cycles)` per bucket; the last bound is infinite.
    pub histogram: Vec<(f64, u64)>,
}

/// Upper bounds of the jitter histogram's buckets, us (a last bucket holds the rest).
pub(super) const BOUNDS_US: [f64; 8] = [5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0];

impl Jitter {
    pub(super) fn of(h: &Histogram<u64>) -> Jitter {
        // The buckets' upper bounds, the last one unbounded.
        let bounds: Vec<f64> = BOUNDS_US.iter().copied().chain([f64::INFINITY]).collect();
        let mut counts = vec![0u64; bounds.len()];
        for v in h.iter_recorded() {
            let us = v.value_iterated_to() as f64 / 1e3;
            let b = bounds
                .iter()
                .position(|&b| us < b)
                .unwrap_or(bounds.len() - 1);
            counts[b] += v.count_at_value();
        }
        Jitter {
            cycles: h.len(),
            min_us: h.min() as f64 / 1e3,
            avg_us: h.mean() / 1e3,
            max_us: h.max() as f64 / 1e3,
            histogram: bounds.iter().copied().zip(counts).collect(),
        }
    }
}
