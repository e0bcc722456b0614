//! What a lifelong run achieved: missions completed, throughput, and each mission's time
//! over the same drive alone.

use super::Lifelong;

/// The figures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Missions that arrived.
    pub completed: usize,
    /// Missions in all.
    pub total: usize,
    /// Completed missions per hour of the run, over `duration`.
    pub per_hour: f64,
    /// Mission time over free drive (from when the robot could start the mission to its
    /// arrival, over the same drive alone): median.
    pub over_free_p50: f64,
    /// The same, 95th percentile.
    pub over_free_p95: f64,
    /// The same, worst.
    pub over_free_max: f64,
    /// Missions that waited for their station, with why.
    pub waits: Vec<String>,
}

/// The `q`-quantile of sorted `xs` (nearest rank), or NaN.
fn quantile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let k = ((q * xs.len() as f64).ceil() as usize).clamp(1, xs.len()) - 1;
    xs[k]
}

impl Lifelong {
    /// The figures of the run so far, `duration` s of run time long.
    pub fn summary(&self, duration: f64) -> Summary {
        let mut ratios: Vec<f64> = self
            .missions
            .iter()
            .filter(|r| r.free_drive > 0.0)
            .filter_map(|r| Some((r.arrived? - r.ready?) / r.free_drive))
            .collect();
        ratios.sort_by(f64::total_cmp);
        let completed = self.missions.iter().filter(|r| r.arrived.is_some()).count();
        Summary {
            completed,
            total: self.missions.len(),
            per_hour: if duration > 0.0 {
                completed as f64 * 3600.0 / duration
            } else {
                0.0
            },
            over_free_p50: quantile(&ratios, 0.5),
            over_free_p95: quantile(&ratios, 0.95),
            over_free_max: ratios.last().copied().unwrap_or(f64::NAN),
            waits: self
                .missions
                .iter()
                .filter_map(|r| r.waited.clone())
                .collect(),
        }
    }
}
