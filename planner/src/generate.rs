//! Scenario generators behind `paracord gen`: warehouse grids and road intersections of
//! any size, written as ordinary scenario files.
//!
//! Every generated scenario is solvable: each robot's start and goal lie off every other
//! robot's path (by more than both footprints and the margin), so driving the robots one at
//! a time, the others waiting at their start or goal, is always collision-free. How much
//! better than that the planner does is what the scenarios are for.
//!
//! - **warehouse**: `ceil(m / 2)` robots drive east along aisles 2.5 m apart and the others
//!   north along cross aisles 2.5 m apart, so every east-bound robot crosses every
//!   north-bound one. Starts are staggered (seeded), speeds and footprints vary.
//! - **intersection**: `ceil(m / 4)` four-way crossroads 40 m apart on a line, each crossed
//!   by up to four robots, east, west, north and south, keeping to the right-hand lane.
//!   Robots at different crossroads never meet.
//!
//! Every robot gets the acceleration limits of a real AGV (seeded): 0.3 to 0.8 m/s² up,
//! braking 1.2 to 2 times harder, so its plan ramps.

use std::fmt::Write as _;

use crate::roadmap::Sampler;

/// Which layout to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Layout {
    /// A grid of aisles.
    Warehouse,
    /// A row of four-way crossroads.
    Intersection,
}

impl Layout {
    /// The layout's name, as `paracord gen` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Warehouse => "warehouse",
            Layout::Intersection => "intersection",
        }
    }
}

/// Why no scenario was generated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GenerateError {
    /// Fewer than 2 or more than 32 robots.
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

struct Robot {
    name: String,
    speed: f64,
    footprint: &'static str,
    from: (f64, f64),
    to: (f64, f64),
}

/// Footprint choices: an AGV rectangle and a round base, both within 0.4 m of the centre.
const FOOTPRINTS: [&str; 2] = ["{ length = 0.6, width = 0.5 }", "{ radius = 0.3 }"];

fn warehouse(m: usize, rng: &mut Sampler) -> Vec<Robot> {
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
        robots.push(Robot {
            name: format!("E{}", k + 1),
            speed: 0.8 + 0.4 * rng.unit(),
            footprint: FOOTPRINTS[rng.below(2)],
            from: (-w / 2.0 - stagger, y),
            to: (w / 2.0 + 2.0, y),
        });
    }
    for k in 0..north {
        let x = -w / 2.0 + k as f64 * pitch;
        let stagger = 2.0 + 4.0 * rng.unit();
        robots.push(Robot {
            name: format!("N{}", k + 1),
            speed: 0.8 + 0.4 * rng.unit(),
            footprint: FOOTPRINTS[rng.below(2)],
            from: (x, -h / 2.0 - stagger),
            to: (x, h / 2.0 + 2.0),
        });
    }
    robots
}

fn intersection(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    let mut robots = Vec::with_capacity(m);
    for r in 0..m {
        let (cross, lane) = (r / 4, r % 4);
        let cx = cross as f64 * 40.0;
        // Start 6 to 10 m before the centre, end 7 m past it, in the right-hand lane.
        let before = 6.0 + 4.0 * rng.unit();
        let after = 7.0;
        let (name, from, to) = match lane {
            0 => ("east", (cx - before, -1.0), (cx + after, -1.0)),
            1 => ("north", (cx + 1.0, -before), (cx + 1.0, after)),
            2 => ("west", (cx + before, 1.0), (cx - after, 1.0)),
            _ => ("south", (cx - 1.0, before), (cx - 1.0, -after)),
        };
        robots.push(Robot {
            name: format!("X{}-{name}", cross + 1),
            speed: 0.8 + 0.4 * rng.unit(),
            footprint: FOOTPRINTS[rng.below(2)],
            from,
            to,
        });
    }
    robots
}

/// The scenario file text of a `layout` with `m` robots from `seed`.
pub fn scenario(layout: Layout, m: usize, seed: u64) -> Result<String, GenerateError> {
    if !(2..=paracord_shared::MAX_ROBOTS).contains(&m) {
        return Err(GenerateError::Robots(m));
    }
    let mut rng = Sampler::new(seed ^ 0x6e6e_7261_7465);
    let robots = match layout {
        Layout::Warehouse => warehouse(m, &mut rng),
        Layout::Intersection => intersection(m, &mut rng),
    };
    let name = format!("{}-{m}", layout.name());
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Generated by `paracord gen {} --robots {m} --seed {seed}`: see planner/src/generate.rs\n\
         # for the layout. Every start and goal lies off every other robot's path, so a plan exists.",
        layout.name()
    );
    let _ = writeln!(out, "name = \"{name}\"\ndt = 0.1\n");
    let _ = writeln!(
        out,
        "[planner]\nsamples = {}\nneighbours = 12\nstep = 0.05\neta = 10.0\nd_star = 2.0\nu_max = 10.0\nmu = 1.0\nseed = 1\nmargin = 0.05",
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
        let _ = writeln!(
            out,
            "\n[[robots]]\nname = \"{}\"\nmax_speed = {:.2}\nmax_accel = {accel:.2}\nmax_decel = {decel:.2}\nfootprint = {}\npath = {{ waypoints = [[{:.3}, {:.3}], [{:.3}, {:.3}]] }}",
            r.name, r.speed, r.footprint, r.from.0, r.from.1, r.to.0, r.to.1
        );
    }
    Ok(out)
}
