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

use std::f64::consts::PI;
use std::fmt::Write as _;

use crate::methods::prm::roadmap::Sampler;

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
        let speed = 0.8 + 0.4 * rng.unit();
        let shape = FOOTPRINTS[rng.below(2)];
        robots.push(Robot::line(
            format!("X{}-{name}", cross + 1),
            speed,
            shape,
            from,
            to,
        ));
    }
    robots
}

/// The star's smallest start and goal distance from the centre, m (room to speed up).
const STAR_MIN_RADIUS: f64 = 3.0;
/// How far each goal lies beyond the distance its line needs to be clear, m.
const STAR_RUN_OUT: f64 = 1.0;

fn star(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    struct Line {
        angle: f64,
        offset: f64,
        forward: bool,
        speed: f64,
        shape: Shape,
    }
    let spacing = PI / m as f64;
    let lines: Vec<Line> = (0..m)
        .map(|n| {
            let angle = (n as f64 + 0.3 * (rng.unit() - 0.5)) * spacing;
            let offset = 0.3 * (2.0 * rng.unit() - 1.0);
            let forward = rng.below(2) == 0;
            let speed = 0.8 + 0.4 * rng.unit();
            let shape = FOOTPRINTS[rng.below(2)];
            Line {
                angle,
                offset,
                forward,
                speed,
                shape,
            }
        })
        .collect();
    // The point at signed distance t along line a (unit direction u_a, unit normal n_a, at
    // offset o_a) is |o_a cos(a - b) + t sin(a - b) - o_b| from line b, so at least
    // |t| |sin(a - b)| - |o_a cos(a - b) - o_b|: clear of line b (and so of b's path, a
    // part of it) from |t| = (clearance + |o_a cos(a - b) - o_b|) / |sin(a - b)| on.
    let radius: Vec<f64> = (0..m)
        .map(|a| {
            (0..m)
                .filter(|&b| b != a)
                .map(|b| {
                    let (la, lb) = (&lines[a], &lines[b]);
                    let d = la.angle - lb.angle;
                    let off = (la.offset * d.cos() - lb.offset).abs();
                    (clearance(la.shape, lb.shape) + off) / d.sin().abs()
                })
                .fold(STAR_MIN_RADIUS, f64::max)
        })
        .collect();
    // The time each robot reaches the centre at top speed: in a seeded order, 0.5 to 1.5 s
    // after the one before, the first as late as the start farthest out (in time) needs.
    let mut order: Vec<usize> = (0..m).collect();
    shuffle(&mut order, rng);
    let mut t = (0..m)
        .map(|a| radius[a] / lines[a].speed)
        .fold(0.0, f64::max);
    let mut arrival = vec![0.0; m];
    for (i, &a) in order.iter().enumerate() {
        if i > 0 {
            t += 0.5 + rng.unit();
        }
        arrival[a] = t;
    }
    lines
        .iter()
        .enumerate()
        .map(|(n, l)| {
            let sign = if l.forward { 1.0 } else { -1.0 };
            let u = (sign * l.angle.cos(), sign * l.angle.sin());
            let c = (-l.angle.sin() * l.offset, l.angle.cos() * l.offset);
            let at = |t: f64| (c.0 + t * u.0, c.1 + t * u.1);
            Robot::line(
                format!("S{}", n + 1),
                l.speed,
                l.shape,
                at(-l.speed * arrival[n]),
                at(radius[n] + STAR_RUN_OUT),
            )
        })
        .collect()
}

/// Corridor centre lines apart, m.
const CORRIDOR_PITCH: f64 = 6.0;
/// A lane's centre from its corridor's centre line, m (the two lanes 0.9 m apart).
const LANE: f64 = 0.45;
/// A parking bay's distance from its lane, m.
const BAY_DEPTH: f64 = 1.6;
/// Bays apart along their lane, m.
const BAY_SPACING: f64 = 2.0;
/// The first bay's distance beyond the outermost lane of the grid, m.
const BAY_START: f64 = 4.0;
/// The radius of every corner of a corridor path, m.
const CORRIDOR_CORNER: f64 = 0.8;
/// Footprints in the corridors: the warehouse's two and a larger AGV.
const CORRIDOR_FOOTPRINTS: [Shape; 3] = [RECTANGLE, ROUND, LARGE_AGV];

/// The point `p + k q`.
fn along(p: (f64, f64), k: f64, q: (f64, f64)) -> (f64, f64) {
    (p.0 + k * q.0, p.1 + k * q.1)
}

fn crossing_corridors(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    // Corridors each way; at most 8 robots share an entry at 128 robots.
    let n = match m {
        0..=4 => 1,
        5..=16 => 2,
        17..=48 => 3,
        _ => 4,
    };
    let half = (n as f64 - 1.0) / 2.0 * CORRIDOR_PITCH;
    let centre = |i: usize| i as f64 * CORRIDOR_PITCH - half;
    // A lane: a corridor (vertical or not, its index) and a direction of travel along it.
    // Its points are `offset + a d` for the coordinate `a` along `d`.
    #[derive(Clone, Copy)]
    struct Lane {
        vertical: bool,
        index: usize,
        d: (f64, f64),
    }
    let right = |d: (f64, f64)| (d.1, -d.0);
    let offset = |l: Lane| {
        let across = if l.vertical {
            (centre(l.index), 0.0)
        } else {
            (0.0, centre(l.index))
        };
        along(across, LANE, right(l.d))
    };
    let key =
        |l: Lane| (usize::from(l.vertical) * n + l.index) * 2 + usize::from(l.d.0 + l.d.1 < 0.0);
    let heading = |d: (f64, f64)| match d {
        (x, _) if x > 0.5 => "east",
        (x, _) if x < -0.5 => "west",
        (_, y) if y > 0.5 => "north",
        _ => "south",
    };
    let mut entries: Vec<Lane> = Vec::with_capacity(4 * n);
    for vertical in [false, true] {
        for index in 0..n {
            for sign in [1.0, -1.0] {
                let d = if vertical { (0.0, sign) } else { (sign, 0.0) };
                entries.push(Lane { vertical, index, d });
            }
        }
    }
    shuffle(&mut entries, rng);
    // With more than one corridor each way, at least two robots queue at every entry in
    // use (a seeded choice of entries).
    if n > 1 {
        entries.truncate(m.div_ceil(2));
    }
    // Beyond the grid's outermost lanes, in a lane's direction of travel (the grid is
    // centred on the origin, so this is the same at both ends).
    let edge = half + LANE + BAY_START;
    struct Route {
        lane: Lane,
        out: Lane,
        /// The crossing it turns at, `h n + v` for horizontal corridor h and vertical v.
        crossing: usize,
        /// The coordinate of its turn along its lane.
        turn: f64,
        speed: f64,
        shape: Shape,
        /// When it reaches its turn at top speed, s.
        arrival: f64,
        /// The coordinate of its bay along its lane, and the bay's number from the grid.
        bay: f64,
        number: usize,
    }
    let mut routes: Vec<Route> = (0..m)
        .map(|r| {
            let lane = entries[r % entries.len()];
            let turn_at = rng.below(n);
            let turn_right = rng.below(2) == 0;
            let d = lane.d;
            let out = Lane {
                vertical: !lane.vertical,
                index: turn_at,
                d: if turn_right { right(d) } else { (-d.1, d.0) },
            };
            let crossing = if lane.vertical {
                turn_at * n + lane.index
            } else {
                lane.index * n + turn_at
            };
            // The lanes of two crossing corridors meet at the sum of their offsets, and
            // the lane's own offset is across its direction.
            let o = offset(out);
            let turn = o.0 * d.0 + o.1 * d.1;
            let speed = 0.8 + 0.4 * rng.unit();
            let shape = CORRIDOR_FOOTPRINTS[rng.below(3)];
            Route {
                lane,
                out,
                crossing,
                turn,
                speed,
                shape,
                arrival: 0.0,
                bay: 0.0,
                number: 0,
            }
        })
        .collect();
    // At each crossing, the robots that turn there reach it 0.5 to 1.5 s apart at top speed
    // (seeded, in a seeded order), the first as soon as the nearest bay allows every one.
    let soonest = |r: &Route| (BAY_DEPTH + r.turn + edge) / r.speed;
    for c in 0..n * n {
        let mut at: Vec<usize> = (0..m).filter(|&r| routes[r].crossing == c).collect();
        shuffle(&mut at, rng);
        let mut t = at.iter().map(|&r| soonest(&routes[r])).fold(0.0, f64::max);
        for (i, &r) in at.iter().enumerate() {
            if i > 0 {
                t += 0.5 + rng.unit();
            }
            routes[r].arrival = t;
        }
    }
    // Each bay where its robot must start to arrive then, moved out as far as it takes to
    // keep BAY_SPACING from the bay before it at the same entry (that robot arrives later).
    for e in 0..entries.len() {
        let mut at: Vec<usize> = (e..m).step_by(entries.len()).collect();
        let wanted = |r: &Route| r.turn + BAY_DEPTH - r.speed * r.arrival;
        at.sort_by(|&a, &b| wanted(&routes[b]).total_cmp(&wanted(&routes[a])));
        let mut limit = -edge;
        for (number, &r) in at.iter().enumerate() {
            let bay = wanted(&routes[r]).min(limit);
            routes[r].bay = bay;
            routes[r].number = number;
            limit = bay - BAY_SPACING;
        }
    }
    let mut exits_taken = vec![0usize; 4 * n];
    routes
        .iter()
        .map(|r| {
            let (lane, out, d) = (r.lane, r.out, r.lane.d);
            let exit_bay = exits_taken[key(out)];
            exits_taken[key(out)] += 1;
            // Into the lane from a bay on its right, along it to the crossing, along the
            // other lane out of the grid and into a bay on its right.
            let entry = along(offset(lane), r.bay, d);
            let turn = along(offset(lane), 1.0, offset(out));
            let exit = along(offset(out), edge + exit_bay as f64 * BAY_SPACING, out.d);
            Robot {
                name: format!(
                    "{}{}-{}-{}",
                    if lane.vertical { 'V' } else { 'H' },
                    lane.index + 1,
                    heading(d),
                    r.number + 1
                ),
                speed: r.speed,
                shape: r.shape,
                waypoints: vec![
                    along(entry, BAY_DEPTH, right(d)),
                    entry,
                    turn,
                    exit,
                    along(exit, BAY_DEPTH, right(out.d)),
                ],
                corner_radius: CORRIDOR_CORNER,
            }
        })
        .collect()
}

/// Aisles apart in the dense warehouse, m.
const DENSE_PITCH: f64 = 1.6;
/// The dense warehouse's middle pace, s/m: halfway between those of 1.2 and 0.8 m/s.
const DENSE_PACE: f64 = (1.0 / 1.2 + 1.0 / 0.8) / 2.0;
/// Every start at least this far before the first cross aisle, every goal this far past
/// the last, m.
const DENSE_CLEAR: f64 = 2.0;

fn dense_warehouse(m: usize, rng: &mut Sampler) -> Vec<Robot> {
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
        "# Generated by `paracord gen {} --robots {m} --seed {seed}`: see planner/src/generate.rs\n\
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

#[cfg(test)]
mod tests {
    use super::*;

    type Point = (f64, f64);

    fn sub(a: Point, b: Point) -> Point {
        (a.0 - b.0, a.1 - b.1)
    }

    fn norm(a: Point) -> f64 {
        a.0.hypot(a.1)
    }

    fn cross(a: Point, b: Point) -> f64 {
        a.0 * b.1 - a.1 * b.0
    }

    /// The path as the parser makes it (every interior corner a tangent arc of
    /// `corner_radius`), as a polyline with 32 chords per arc (within 1 mm of it).
    fn polyline(r: &Robot) -> Vec<Point> {
        let w = &r.waypoints;
        let mut out = vec![w[0]];
        for k in 1..w.len() - 1 {
            let (p0, p1, p2) = (w[k - 1], w[k], w[k + 1]);
            let u0 = along((0.0, 0.0), 1.0 / norm(sub(p1, p0)), sub(p1, p0));
            let u1 = along((0.0, 0.0), 1.0 / norm(sub(p2, p1)), sub(p2, p1));
            let turn = cross(u0, u1).atan2(u0.0 * u1.0 + u0.1 * u1.1);
            if turn.abs() < 1e-9 {
                out.push(p1);
                continue;
            }
            let cut = r.corner_radius * (turn.abs() / 2.0).tan();
            assert!(
                r.corner_radius > 0.0,
                "{}: a turn needs a corner radius",
                r.name
            );
            let a = along(p1, -cut, u0);
            let left = (-u0.1, u0.0);
            let centre = along(a, r.corner_radius * turn.signum(), left);
            let from = sub(a, centre).1.atan2(sub(a, centre).0);
            for i in 0..=32 {
                let t = from + turn * i as f64 / 32.0;
                out.push(along(centre, r.corner_radius, (t.cos(), t.sin())));
            }
        }
        out.push(w[w.len() - 1]);
        out
    }

    fn to_segment(p: Point, a: Point, b: Point) -> f64 {
        let ab = sub(b, a);
        let t = ((p.0 - a.0) * ab.0 + (p.1 - a.1) * ab.1) / (ab.0 * ab.0 + ab.1 * ab.1);
        norm(sub(p, along(a, t.clamp(0.0, 1.0), ab)))
    }

    fn to_path(p: Point, path: &[Point]) -> f64 {
        path.windows(2)
            .map(|s| to_segment(p, s[0], s[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Every robot's start and goal is farther from every other robot's path than both
    /// reaches, the margin and [`SLACK`] (less 3 mm for the chords and the file's
    /// rounding); every path is under 1000 m, inside the coordinate range, and its corners
    /// fit their legs. Returns the longest path.
    fn check(layout: Layout, m: usize, seed: u64) -> f64 {
        let mut rng = Sampler::new(seed);
        let robots = robots(layout, m, &mut rng);
        assert_eq!(robots.len(), m);
        let paths: Vec<Vec<Point>> = robots.iter().map(polyline).collect();
        let what = |i: usize| format!("{} of {m} (seed {seed}): {}", layout.name(), robots[i].name);
        let mut longest: f64 = 0.0;
        for (i, a) in robots.iter().enumerate() {
            let length: f64 = paths[i].windows(2).map(|s| norm(sub(s[1], s[0]))).sum();
            assert!(length < 1000.0, "{}: {length} m", what(i));
            longest = longest.max(length);
            assert!(a.speed >= 0.8 && a.speed <= 1.2, "{}", what(i));
            let w = &a.waypoints;
            assert!(w
                .iter()
                .all(|p| p.0.abs() < 10_000.0 && p.1.abs() < 10_000.0));
            for k in 0..w.len() - 1 {
                // A leg loses `corner_radius` (corners of 90 degrees) at each inner end.
                let inner = usize::from(k > 0) + usize::from(k + 2 < w.len());
                let leg = norm(sub(w[k + 1], w[k]));
                assert!(
                    leg > inner as f64 * a.corner_radius + 0.05,
                    "{}: leg {k}",
                    what(i)
                );
            }
            for end in [w[0], w[w.len() - 1]] {
                for (j, b) in robots.iter().enumerate().filter(|&(j, _)| j != i) {
                    let d = to_path(end, &paths[j]);
                    let need = clearance(a.shape, b.shape) - 0.003;
                    assert!(
                        d > need,
                        "{}: an end is {d:.3} m from the path of {} (needs {need:.3})",
                        what(i),
                        b.name
                    );
                }
            }
        }
        longest
    }

    const NEW: [Layout; 3] = [
        Layout::Star,
        Layout::CrossingCorridors,
        Layout::DenseWarehouse,
    ];

    #[test]
    fn starts_and_goals_are_clear_of_every_other_path_up_to_128_robots() {
        for layout in NEW
            .into_iter()
            .chain([Layout::Warehouse, Layout::Intersection])
        {
            for m in [2, 3, 4, 5, 7, 8, 16, 17, 31, 32, 48, 49, 64, 127, 128] {
                for seed in 0..4 {
                    let longest = check(layout, m, seed);
                    if seed == 0 && [2, 32, 128].contains(&m) {
                        eprintln!("{} of {m}: longest path {longest:.1} m", layout.name());
                    }
                }
            }
        }
    }

    /// The edge cases, over more seeds: two robots, as many as a scenario has, and 128.
    #[test]
    fn two_robots_and_the_most_are_clear_over_many_seeds() {
        for layout in NEW {
            for m in [2, paracord_shared::MAX_ROBOTS, 128] {
                for seed in 0..40 {
                    check(layout, m, 1000 + seed);
                }
            }
        }
    }

    /// The reaches bound the footprints the scenario files write.
    #[test]
    fn reaches_bound_the_footprints() {
        use paracord_shared::footprint::Footprint;
        let r = |f: Footprint| f.radius();
        assert!(RECTANGLE.reach >= r(Footprint::rectangle(0.6, 0.5).unwrap()));
        assert!(ROUND.reach >= r(Footprint::circle(0.3).unwrap()));
        assert!(LARGE_AGV.reach >= r(Footprint::rectangle(0.9, 0.6).unwrap()));
        for s in [RECTANGLE, ROUND, LARGE_AGV] {
            assert!(s.reach < 0.0001 + r(Footprint::rectangle(0.9, 0.6).unwrap()));
        }
    }

    /// The star's arrivals at the centre (at top speed) come 0.5 to 1.5 s apart.
    #[test]
    fn star_arrivals_are_staggered_by_about_a_crossing() {
        for m in [2, 6, 32, 128] {
            let robots = star(m, &mut Sampler::new(7));
            let mut t: Vec<f64> = robots
                .iter()
                .map(|r| norm(r.waypoints[0]) / r.speed)
                .collect();
            t.sort_by(f64::total_cmp);
            for g in t.windows(2) {
                // Within the offsets' 0.3 m of the centre, at 0.8 m/s or more.
                assert!(
                    g[1] - g[0] > 0.5 - 0.8 && g[1] - g[0] < 1.5 + 0.8,
                    "{m}: {g:?}"
                );
            }
        }
    }

    /// In the dense warehouse the east-bound and the north-bound robot of each crossing
    /// reach it within about a second of each other, at top speed.
    #[test]
    fn dense_warehouse_robots_meet_at_the_crossings() {
        for m in [2, 4, 8, 16, 32, 64, 128] {
            for seed in 0..8 {
                let robots = dense_warehouse(m, &mut Sampler::new(seed));
                let (east, north) = robots.split_at(m.div_ceil(2));
                let mut gaps = Vec::new();
                for e in east {
                    for n in north {
                        let (ex, ey) = e.waypoints[0];
                        let (nx, ny) = n.waypoints[0];
                        gaps.push(((nx - ex) / e.speed - (ey - ny) / n.speed).abs());
                    }
                }
                gaps.sort_by(f64::total_cmp);
                let (median, worst) = (gaps[gaps.len() / 2], gaps[gaps.len() - 1]);
                if seed == 0 {
                    eprintln!("dense-warehouse of {m}: median {median:.2} s, worst {worst:.2} s");
                }
                // The jitters (1 s apart at most) and the spreads (0.2 s each at most).
                assert!(worst < 1.4 + 1e-9, "{m}, seed {seed}: {worst} s");
                assert!(m < 8 || median < 0.6, "{m}, seed {seed}: median {median} s");
            }
        }
    }

    /// Every corridor path turns into its lane, at its crossing and into its bay.
    #[test]
    fn corridor_paths_turn_at_every_corner() {
        for m in [2, 16, 128] {
            for r in crossing_corridors(m, &mut Sampler::new(5)) {
                assert_eq!(r.waypoints.len(), 5, "{}", r.name);
                for k in 1..4 {
                    let (a, b) = (
                        sub(r.waypoints[k], r.waypoints[k - 1]),
                        sub(r.waypoints[k + 1], r.waypoints[k]),
                    );
                    assert!(cross(a, b).abs() > 0.5, "{}: corner {k}", r.name);
                }
            }
        }
    }
}
