//! What planning a scenario needs, estimated before anything is allocated: the pairwise
//! tables ([`crate::space::pairs`]), the roadmap ([`crate::methods::prm::roadmap`], with
//! its candidate edges, their checks and the searches' adjacency) and the rows of
//! `trajectory.csv`. A scenario whose estimate is above [`MAX_BYTES`] is refused with what
//! it would need, as the lattice of `--method grid` is
//! ([`crate::methods::grid::MAX_POINTS`]).
//!
//! The estimate covers what is laid out up front; the blocks of the pairwise tables that
//! the edge checks fill lazily come on top (4 KB each, only where two paths come near; the
//! planner reports them as "pair tables: ... MB" after the searches).

use std::fmt;

use paracord_shared::footprint::Placed;
use paracord_shared::geometry::Vec2;
use paracord_shared::safety::EstimatedPath;

use crate::methods::prm::roadmap::Edge;
use crate::space::pairs::BLOCK;
use crate::space::EdgeCost;

/// The most memory the planner lays out for one scenario, bytes (4 GB).
pub const MAX_BYTES: f64 = 4.0e9;

/// Bytes of one `trajectory.csv` row (a robot at one time), as text and as a state.
const ROW_BYTES: f64 = 120.0;

/// Rows of a `trajectory.csv` of `robots` robots over `makespan` s every `dt` s.
pub fn rows(robots: usize, dt: f64, makespan: f64) -> f64 {
    ((makespan / dt).ceil() + 1.0) * robots as f64
}

/// Bytes of `rows` trajectory rows.
pub fn row_bytes(rows: f64) -> f64 {
    rows * ROW_BYTES
}

/// The estimate of one scenario, bytes (floats: a bad scenario can ask for more than a
/// `usize` holds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Need {
    /// Grid points of the pairwise tables, over all robots.
    pub grid_points: f64,
    /// The pairwise tables' per-robot samples and, after [`Need::with_layout`], their rows
    /// and slots of near blocks.
    pub tables: f64,
    /// Roadmap vertices (samples, start, goal and the delay plan's knots).
    pub vertices: f64,
    /// Candidate edges, at most.
    pub candidates: f64,
    /// The roadmap, its candidate edges and checks, and the searches.
    pub roadmap: f64,
    /// Rows of each `trajectory.csv` (one per robot and period).
    pub rows: f64,
    /// The trajectory rows.
    pub trajectory: f64,
}

/// Which part of a scenario makes an estimate too large (to name the key to change).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Largest {
    /// The pairwise tables: `planner.step` or the path lengths.
    Tables,
    /// The roadmap: `planner.samples` or `planner.neighbours`.
    Roadmap,
    /// The trajectory rows: `dt` or the makespan.
    Trajectory,
}

impl Need {
    /// The estimate for robots with paths `lengths` (m) and top speeds `speeds` (m/s),
    /// planned at `step` with `samples` samples and `neighbours` neighbours, and rows every
    /// `dt` over a plan of at least `makespan` s.
    pub fn of(
        lengths: &[f64],
        step: f64,
        samples: usize,
        neighbours: usize,
        dt: f64,
        makespan: f64,
    ) -> Need {
        let m = lengths.len() as f64;
        let h = step / 2.0;
        let per_point =
            (size_of::<Placed>() + size_of::<EstimatedPath>() + size_of::<Vec2>()) as f64;
        let points: Vec<f64> = lengths.iter().map(|l| (l / h).ceil() + 1.0).collect();
        let chunks: Vec<f64> = points.iter().map(|p| (p / BLOCK as f64).ceil()).collect();
        let grid_points: f64 = points.iter().sum();
        let tables =
            grid_points * per_point + chunks.iter().sum::<f64>() * size_of::<(Vec2, f64)>() as f64;
        // The delay plan adds a knot where a robot sets off or arrives.
        let vertices = samples as f64 + 2.0 + 2.0 * m;
        let candidates = vertices * 2.0 * neighbours as f64;
        let per_vertex = 8.0 * m + 8.0 + 24.0 + 2.0 * 32.0;
        let per_candidate = 3.0 * 8.0
            + size_of::<std::sync::OnceLock<Option<EdgeCost>>>() as f64
            + size_of::<Edge>() as f64
            + 24.0;
        let roadmap = vertices * per_vertex + candidates * per_candidate;
        let rows = rows(lengths.len(), dt, makespan);
        Need {
            grid_points,
            tables,
            vertices,
            candidates,
            roadmap,
            rows,
            trajectory: row_bytes(rows),
        }
    }

    /// The same estimate with the pairwise tables' rows and slots of near blocks, `bytes`
    /// ([`crate::space::pairs::layout_bytes`], which needs the paths; worth computing only
    /// when the rest fits).
    pub fn with_layout(mut self, bytes: f64) -> Need {
        self.tables += bytes;
        self
    }

    /// Everything, bytes.
    pub fn total(&self) -> f64 {
        self.tables + self.roadmap + self.trajectory
    }

    /// The largest part.
    pub fn largest(&self) -> Largest {
        if self.tables >= self.roadmap && self.tables >= self.trajectory {
            Largest::Tables
        } else if self.roadmap >= self.trajectory {
            Largest::Roadmap
        } else {
            Largest::Trajectory
        }
    }

    /// `Err` with what would be needed when the total is above [`MAX_BYTES`] (or not a
    /// number at all).
    pub fn check(&self) -> Result<(), TooLarge> {
        let total = self.total();
        if total.is_finite() && total <= MAX_BYTES {
            Ok(())
        } else {
            Err(TooLarge(*self))
        }
    }
}

/// A scenario that would need more than [`MAX_BYTES`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooLarge(pub Need);

fn gb(bytes: f64) -> String {
    format!("{:.3} GB", bytes / 1e9)
}

impl fmt::Display for TooLarge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = &self.0;
        write!(
            f,
            "planning this would need about {} ({} for the pairwise tables of {:.3e} grid points, \
             {} for a roadmap of {:.3e} vertices and {:.3e} candidate edges, {} for {:.3e} \
             trajectory rows); paracord plans within {}: ",
            gb(n.total()),
            gb(n.tables),
            n.grid_points,
            gb(n.roadmap),
            n.vertices,
            n.candidates,
            gb(n.trajectory),
            n.rows,
            gb(MAX_BYTES)
        )?;
        f.write_str(match n.largest() {
            Largest::Tables => "use a larger planner.step or shorter paths",
            Largest::Roadmap => "use fewer planner.samples or planner.neighbours",
            Largest::Trajectory => "use a larger dt (rows of trajectory.csv every dt)",
        })
    }
}

impl std::error::Error for TooLarge {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_sizes_are_small_and_huge_ones_are_refused() {
        // Two 5 m paths at the default step: a few hundred grid points.
        let small = Need::of(&[5.0, 5.0], 0.05, 1000, 10, 0.1, 5.0);
        assert!(small.check().is_ok(), "{small:?}");
        assert!(small.total() < 1e8);
        // A 1e6 m path: the pairwise tables alone would take far more than 4 GB.
        let huge = Need::of(&[1e6, 1e6], 0.05, 1000, 10, 0.1, 1e6);
        let e = huge.check().unwrap_err();
        assert_eq!(huge.largest(), Largest::Tables);
        assert!(e.to_string().contains("planner.step"), "{e}");
        // Many samples and neighbours: the roadmap.
        let dense = Need::of(&[5.0, 5.0], 0.05, 1_000_000, 1000, 0.1, 5.0);
        assert_eq!(dense.largest(), Largest::Roadmap);
        assert!(dense.check().is_err());
        // Rows every millisecond over a day.
        let rows = Need::of(&[5.0; 32], 0.05, 100, 10, 0.001, 1e5);
        assert_eq!(rows.largest(), Largest::Trajectory);
        assert!(rows.check().is_err());
        // NaN is never within the limit.
        assert!(Need::of(&[5.0, 5.0], f64::NAN, 1, 1, 0.1, 5.0)
            .check()
            .is_err());
    }
}
