//! The warehouse layouts: a grid of aisles, every east-bound robot crossing every
//! north-bound one; the dense warehouse's aisles 1.6 m apart, timed so that robots meet at
//! the crossings.

use crate::methods::prm::roadmap::Sampler;

use super::{Robot, Shape, FOOTPRINTS};

/// The warehouse: `ceil(m / 2)` robots east along aisles 2.5 m apart, the others north
/// along cross aisles 2.5 m apart, starts staggered.
pub(super) fn warehouse(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    let east = m.div_ceil(2);
    let north = m - east;
    let pitch = 2.5;
    // Aisles centred on the origin.
    let span = |count: usize| (count.max(1) as f64 - 1.0) * pitch;
    let (w, h) = (span(north), span(east));
    let mut robots = Vec::with_capacity(m);
    for k in 0..east {
        let y = -h / 2.0 + k as f64 * pitch;
        let stagger = 2.0 + 4.0 * rng.unit();
        let speed = 0.8 + 0.4 * rng.unit();
        let shape = FOOTPRINTS[rng.below(2)];
        robots.push(Robot::line(
            format!("E{}", k + 1),
            speed,
            shape,
            (-w / 2.0 - stagger, y),
            (w / 2.0 + 2.0, y),
        ));
    }
    for k in 0..north {
        let x = -w / 2.0 + k as f64 * pitch;
        let stagger = 2.0 + 4.0 * rng.unit();
        let speed = 0.8 + 0.4 * rng.unit();
        let shape = FOOTPRINTS[rng.below(2)];
        robots.push(Robot::line(
            format!("N{}", k + 1),
            speed,
            shape,
            (x, -h / 2.0 - stagger),
            (x, h / 2.0 + 2.0),
        ));
    }
    robots
}

/// Aisles apart in the dense warehouse, m.
const DENSE_PITCH: f64 = 1.6;
/// The dense warehouse's middle pace, s/m: halfway between those of 1.2 and 0.8 m/s.
const DENSE_PACE: f64 = (1.0 / 1.2 + 1.0 / 0.8) / 2.0;
/// Every start at least this far before the first cross aisle, every goal this far past
/// the last, m.
const DENSE_CLEAR: f64 = 2.0;

/// The dense warehouse: the warehouse's aisles 1.6 m apart, each robot's pace graded
/// across the grid and its start timed so that it reaches every crossing about when the
/// robot of the other aisle does.
pub(super) fn dense_warehouse(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    let east = m.div_ceil(2);
    let north = m - east;
    let span = |count: usize| (count.max(1) as f64 - 1.0) * DENSE_PITCH;
    let (w, h) = (span(north), span(east));
    let reach = (w.max(h) / 2.0).max(DENSE_PITCH);
    // Paces (s/m) graded across the grid: a robot on the aisle at `across` (its y if it
    // drives east, its x if north) has the pace `DENSE_PACE + grade across` plus a little
    // `spread`, within those of 0.8 to 1.2 m/s. One seeded grade for both directions.
    let grade = (0.05 + 0.1 * rng.unit()) / reach * if rng.below(2) == 0 { 1.0 } else { -1.0 };
    let spread = (0.02f64).min(0.2 / reach);
    struct Draw {
        across: f64,
        half: f64,
        pace: f64,
        shape: Shape,
        jitter: f64,
    }
    let draws: Vec<Draw> = (0..m)
        .map(|r| {
            // The aisle's coordinate and the half-width of the grid it crosses.
            let (across, half) = if r < east {
                (-h / 2.0 + r as f64 * DENSE_PITCH, w / 2.0)
            } else {
                (-w / 2.0 + (r - east) as f64 * DENSE_PITCH, h / 2.0)
            };
            let pace = DENSE_PACE + grade * across + spread * (2.0 * rng.unit() - 1.0);
            let shape = FOOTPRINTS[rng.below(2)];
            let jitter = rng.unit() - 0.5;
            Draw {
                across,
                half,
                pace,
                shape,
                jitter,
            }
        })
        .collect();
    // Each robot passes the middle of the grid (its crossing with the middle cross aisle,
    // x = 0 or y = 0) at `base + DENSE_PACE across + jitter`. Then the east-bound robot of
    // aisle y reaches the cross aisle x at `base + DENSE_PACE (x + y) + grade x y` and the
    // north-bound robot of x reaches y at the same time, but for the jitters and the
    // spreads times the distances from the middle. `base` puts every start at least
    // DENSE_CLEAR before the first cross aisle.
    let middle = |d: &Draw| DENSE_PACE * d.across + d.jitter;
    let base = draws
        .iter()
        .map(|d| (d.half + DENSE_CLEAR) * d.pace - middle(d))
        .fold(f64::NEG_INFINITY, f64::max);
    draws
        .iter()
        .enumerate()
        .map(|(r, d)| {
            let before = (base + middle(d)) / d.pace;
            let after = d.half + DENSE_CLEAR;
            let speed = 1.0 / d.pace;
            if r < east {
                Robot::line(
                    format!("E{}", r + 1),
                    speed,
                    d.shape,
                    (-before, d.across),
                    (after, d.across),
                )
            } else {
                Robot::line(
                    format!("N{}", r - east + 1),
                    speed,
                    d.shape,
                    (d.across, -before),
                    (d.across, after),
                )
            }
        })
        .collect()
}
