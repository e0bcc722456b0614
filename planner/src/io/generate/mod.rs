//! Scenario generators behind `paracord gen`: warehouse grids, road intersections, stars of
//! crossing lines, crossing corridors and dense warehouses of any size, written as
//! ordinary scenario files.
//!
//! Every generated scenario is solvable: each robot's start and goal lie off every other
//! robot's path (by more than both footprints and the margin), so driving the robots one at
//! a time, the others waiting at their start or goal, is always collision-free. How much
//! better than that the planner does is what the scenarios are for. The layouts keep this
//! by construction up to 128 robots (the unit tests check it with each footprint's
//! circumscribed circle, the margin and 0.1 m to spare, which covers the planner's
//! inflation), and their paths stay well under 1000 m. (The pairwise tables are laid out
//! only where paths come near, so the dense layouts of 100 robots plan in 0.6 to 1.4 GB;
//! see BENCHMARKS.md.)
//!
//! - **warehouse**: `ceil(m / 2)` robots drive east along aisles 2.5 m apart and the others
//!   north along cross aisles 2.5 m apart, so every east-bound robot crosses every
//!   north-bound one. Starts are staggered (seeded), speeds and footprints vary. The robots
//!   barely interact: the stagger seldom brings two to a crossing at the same time.
//! - **intersection**: `ceil(m / 4)` four-way crossroads 40 m apart on a line, each crossed
//!   by up to four robots, east, west, north and south, keeping to the right-hand lane.
//!   Robots at different crossroads never meet.
//! - **star**: every robot on its own straight line through one central area. Line `n` of
//!   `m` points at `n π / m` plus a seeded jitter (at most 0.15 of the spacing) and passes
//!   the centre at a seeded offset within ±0.3 m, so the lines do not all meet in one
//!   point; each robot drives it either way (seeded). Each start and goal is as far from the
//!   centre as that robot's line needs to be clear of every other line (at distance `R`
//!   from the centre on line a, line b is at least `R |sin(a - b)|` less the offsets away,
//!   so the radius grows with `m`, about as `1 / sin(π / m)`; at least 3 m). The arrivals
//!   are staggered: in a seeded order, each robot would reach the centre at top speed 0.5
//!   to 1.5 s (seeded) after the one before, about the time a robot takes to cross it, so
//!   the robots must interleave there. Speeds 0.8 to 1.2 m/s, the two footprints of the
//!   warehouse.
//! - **crossing-corridors**: an `n` by `n` grid of narrow two-way corridors 6 m apart
//!   (`n` = 1, 2, 3, 4 for up to 4, 16, 48, 128 robots), one lane each way, 0.9 m between
//!   the lanes' centres, keeping to the right. Each robot enters a corridor at one of its
//!   ends from a parking bay beside the incoming lane, turns left or right (seeded) at a
//!   crossing (seeded) into the other corridor and leaves it at that end into a parking bay
//!   beside the outgoing lane; every corner, the bays' too, is rounded with a 0.8 m radius.
//!   The robots are spread evenly over the entries in use (a seeded choice: all `4 n` of
//!   them for one crossing, else enough for two robots each, so that robots queue in the
//!   lanes). The robots that turn at one crossing would reach it 0.5 to 1.5 s apart at top
//!   speed (seeded, in a seeded order): each bay lies where its robot must start for that,
//!   but at least 4 m beyond the grid and 2 m beyond the bay before it at the same entry.
//!   Bays are 1.6 m off their lane, and the exit bays 2 m apart from 4 m beyond the grid.
//!   Footprints include a larger AGV (0.9 m by 0.6 m) besides the two of the warehouse, so
//!   two robots side by side in opposite lanes have 0.3 to 0.4 m between them, and those
//!   that turn swing wider.
//! - **dense-warehouse**: the warehouse with aisles 1.6 m apart, timed so that crossings
//!   are contested. Each robot's pace (s/m) is graded across the grid: the middle pace of
//!   0.8 and 1.2 m/s plus one seeded gradient times its aisle's position (y for the
//!   east-bound, x for the north-bound), plus a small seeded spread. Its start is chosen so
//!   that it passes the middle of the grid at a time growing with its aisle's position at
//!   the middle pace, with a seeded jitter of ±0.5 s. Then the east-bound robot of aisle `y`
//!   and the north-bound robot of cross aisle `x` both reach their crossing at
//!   `base + pace (x + y) + gradient x y`, apart only by their jitters and spreads: within
//!   about a second, at top speed, at every crossing. One robot per aisle, starts at least
//!   2 m before the first cross aisle.
//!
//! Every robot gets the acceleration limits of a real AGV (seeded): 0.3 to 0.8 m/s² up,
//! braking 1.2 to 2 times harder, so its plan ramps.

mod corridors;
mod crossings;
#[cfg(test)]
mod tests;
mod warehouse;

use std::fmt::Write as _;

use crate::methods::prm::roadmap::Sampler;
use corridors::crossing_corridors;
use crossings::{intersection, star};
use warehouse::{dense_warehouse, warehouse};

/// Which layout to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Layout {
    /// A grid of aisles.
    Warehouse,
    /// A row of four-way crossroads.
    Intersection,
    /// Straight lines through one central area, arrivals staggered by about a crossing.
    Star,
    /// Narrow two-way corridors; every robot turns at a crossing, parks off the corridors.
    CrossingCorridors,
    /// A warehouse with tight aisles, timed so that robots meet at the crossings.
    DenseWarehouse,
}

impl Layout {
    /// The layout's name, as `paracord gen` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Warehouse => "warehouse",
            Layout::Intersection => "intersection",
            Layout::Star => "star",
            Layout::CrossingCorridors => "crossing-corridors",
            Layout::DenseWarehouse => "dense-warehouse",
        }
    }
}

/// Why no scenario was generated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GenerateError {
    /// Fewer than 2 or more than 128 robots.
    Robots(usize),
}

impl std::fmt::Display for GenerateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GenerateError::Robots(m) => write!(
                f,
                "{m} robots asked for; a scenario has 2 to {} robots",
                paracord_shared::MAX_ROBOTS
            ),
        }
    }
}

impl std::error::Error for GenerateError {}

/// A footprint as the scenario file writes it, and a bound on its reach: the largest
/// distance from the path point to any point of it (the polygon the planner uses included:
/// a circle becomes its circumscribed 16-gon).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Shape {
    toml: &'static str,
    reach: f64,
}

/// An AGV rectangle (reach `hypot(0.3, 0.25)`).
const RECTANGLE: Shape = Shape {
    toml: "{ length = 0.6, width = 0.5 }",
    reach: 0.3906,
};
/// A round base (reach `0.3 / cos(π / 16)`).
const ROUND: Shape = Shape {
    toml: "{ radius = 0.3 }",
    reach: 0.3059,
};
/// A larger AGV (reach `hypot(0.45, 0.3)`).
const LARGE_AGV: Shape = Shape {
    toml: "{ length = 0.9, width = 0.6 }",
    reach: 0.5409,
};

/// Footprint choices: an AGV rectangle and a round base, both within 0.4 m of the centre.
const FOOTPRINTS: [Shape; 2] = [RECTANGLE, ROUND];

/// The margin every generated scenario asks for (`planner.margin`), m.
const MARGIN: f64 = 0.05;
/// What the layouts keep free beyond both reaches and the margin, m: more than the
/// planner's inflation of two robots (`step / 2 · (1 + reach · curvature)` each, under
/// 0.045 m at the generated step and corner radii) and the rounding of the file's numbers.
const SLACK: f64 = 0.1;

/// The distance two robots' path points must keep for them to be clear, m.
fn clearance(a: Shape, b: Shape) -> f64 {
    a.reach + b.reach + MARGIN + SLACK
}

/// A generated robot, as its scenario file writes it.
struct Robot {
    name: String,
    speed: f64,
    shape: Shape,
    /// At least two points; consecutive legs turn only where `corner_radius > 0`.
    waypoints: Vec<(f64, f64)>,
    corner_radius: f64,
}

impl Robot {
    /// A robot on the straight line from `from` to `to`.
    fn line(name: String, speed: f64, shape: Shape, from: (f64, f64), to: (f64, f64)) -> Robot {
        Robot {
            name,
            speed,
            shape,
            waypoints: vec![from, to],
            corner_radius: 0.0,
        }
    }
}

/// Shuffles `v` in place (Fisher-Yates).
fn shuffle<T>(v: &mut [T], rng: &mut Sampler) {
    for i in (1..v.len()).rev() {
        v.swap(i, rng.below(i + 1));
    }
}

/// The point `p + k q`.
fn along(p: (f64, f64), k: f64, q: (f64, f64)) -> (f64, f64) {
    (p.0 + k * q.0, p.1 + k * q.1)
}

/// The robots of `layout` with `m` robots (any number, even above the scenario limit).
fn robots(layout: Layout, m: usize, rng: &mut Sampler) -> Vec<Robot> {
    match layout {
        Layout::Warehouse => warehouse(m, rng),
        Layout::Intersection => intersection(m, rng),
        Layout::Star => star(m, rng),
        Layout::CrossingCorridors => crossing_corridors(m, rng),
        Layout::DenseWarehouse => dense_warehouse(m, rng),
    }
}

/// The scenario file text of a `layout` with `m` robots from `seed`.
pub fn scenario(layout: Layout, m: usize, seed: u64) -> Result<String, GenerateError> {
    if !(2..=paracord_shared::MAX_ROBOTS).contains(&m) {
        return Err(GenerateError::Robots(m));
    }
    Ok(text(layout, m, seed))
}

/// The file of [`scenario`], for any number of robots.
fn text(layout: Layout, m: usize, seed: u64) -> String {
    let mut rng = Sampler::new(seed ^ 0x6e6e_7261_7465);
    let robots = robots(layout, m, &mut rng);
    let name = format!("{}-{m}", layout.name());
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Generated by `paracord gen {} --robots {m} --seed {seed}`: see docs/planning.md\n\
         # for the layout. Every start and goal lies off every other robot's path, so a plan exists.",
        layout.name()
    );
    let _ = writeln!(out, "name = \"{name}\"\ndt = 0.1\n");
    let _ = writeln!(
        out,
        "[planner]\nsamples = {}\nneighbours = 12\nstep = 0.05\neta = 10.0\nd_star = 2.0\nu_max = 10.0\nmu = 1.0\nseed = 1\nmargin = {MARGIN}",
        // Random samples help little once a dozen robots cross (the delay plan carries the
        // search there) and cost a pass over every pair each: fewer for larger fleets.
        match m {
            0..=4 => 1000,
            5..=8 => 300,
            _ => 100,
        }
    );
    for r in robots {
        // Acceleration limits of real AGVs and mobile bases: 0.3 to 0.8 m/s² up, braking
        // 1.2 to 2 times harder (drawn after the layout, so that a seed's geometry is the
        // same as before the limits were).
        let accel = 0.3 + 0.5 * rng.unit();
        let decel = accel * (1.2 + 0.8 * rng.unit());
        let points: Vec<String> = r
            .waypoints
            .iter()
            .map(|p| format!("[{:.3}, {:.3}]", p.0, p.1))
            .collect();
        let corner = if r.corner_radius > 0.0 {
            format!(", corner_radius = {}", r.corner_radius)
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "\n[[robots]]\nname = \"{}\"\nmax_speed = {:.2}\nmax_accel = {accel:.2}\nmax_decel = {decel:.2}\nfootprint = {}\npath = {{ waypoints = [{}]{corner} }}",
            r.name,
            r.speed,
            r.shape.toml,
            points.join(", ")
        );
    }
    out
}
