//! The crossing-corridors layout: an `n` by `n` grid of narrow two-way corridors, every
//! robot entering from a parking bay, turning at a crossing into the other corridor and
//! parking beyond the grid; the robots that turn at one crossing reach it 0.5 to 1.5 s
//! apart at top speed.

use crate::methods::prm::roadmap::Sampler;

use super::{along, shuffle, Robot, Shape, LARGE_AGV, RECTANGLE, ROUND};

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

/// The direction to the right of `d`.
fn right(d: (f64, f64)) -> (f64, f64) {
    (d.1, -d.0)
}

/// The compass name of the direction `d`.
fn heading(d: (f64, f64)) -> &'static str {
    match d {
        (x, _) if x > 0.5 => "east",
        (x, _) if x < -0.5 => "west",
        (_, y) if y > 0.5 => "north",
        _ => "south",
    }
}

/// A lane: a corridor (vertical or not, its index) and a direction of travel along it.
/// Its points are `offset + a d` for the coordinate `a` along `d`.
#[derive(Clone, Copy)]
struct Lane {
    vertical: bool,
    index: usize,
    d: (f64, f64),
}

/// The grid of `n` corridors each way, centred on the origin.
struct Grid {
    n: usize,
    /// The outermost corridors' centre lines from the origin, m.
    half: f64,
}

impl Grid {
    /// The grid for `m` robots: corridors each way, so that at most 8 robots share an
    /// entry at 128 robots.
    fn new(m: usize) -> Grid {
        let n = match m {
            0..=4 => 1,
            5..=16 => 2,
            17..=48 => 3,
            _ => 4,
        };
        Grid {
            n,
            half: (n as f64 - 1.0) / 2.0 * CORRIDOR_PITCH,
        }
    }

    /// The centre line of corridor `i` across its direction, m.
    fn centre(&self, i: usize) -> f64 {
        i as f64 * CORRIDOR_PITCH - self.half
    }

    /// The point of lane `l` at coordinate 0 along its direction.
    fn offset(&self, l: Lane) -> (f64, f64) {
        let across = if l.vertical {
            (self.centre(l.index), 0.0)
        } else {
            (0.0, self.centre(l.index))
        };
        along(across, LANE, right(l.d))
    }

    /// The number of lane `l` among the grid's `4 n`.
    fn key(&self, l: Lane) -> usize {
        (usize::from(l.vertical) * self.n + l.index) * 2 + usize::from(l.d.0 + l.d.1 < 0.0)
    }

    /// Beyond the grid's outermost lanes, in a lane's direction of travel (the grid is
    /// centred on the origin, so this is the same at both ends), m.
    fn edge(&self) -> f64 {
        self.half + LANE + BAY_START
    }
}

/// One robot's way through the grid.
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

/// The crossing-corridors robots: entries, routes, arrivals staggered at each crossing,
/// bays where the arrivals need them, and the paths.
pub(super) fn crossing_corridors(m: usize, rng: &mut Sampler) -> Vec<Robot> {
    let grid = Grid::new(m);
    let entries = entries(&grid, m, rng);
    let mut routes = routes(&grid, &entries, m, rng);
    stagger(&grid, &mut routes, rng);
    place_bays(&grid, &mut routes, entries.len());
    paths(&grid, &routes)
}

/// The entries in use, in a seeded order: all `4 n` lanes; with more than one corridor
/// each way, few enough that at least two robots queue at every entry in use.
fn entries(grid: &Grid, m: usize, rng: &mut Sampler) -> Vec<Lane> {
    let n = grid.n;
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
    if n > 1 {
        entries.truncate(m.div_ceil(2));
    }
    entries
}

/// Each robot's route, the entries taken in turn: a seeded crossing to turn at, left or
/// right, a speed and a footprint.
fn routes(grid: &Grid, entries: &[Lane], m: usize, rng: &mut Sampler) -> Vec<Route> {
    let n = grid.n;
    (0..m)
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
            let o = grid.offset(out);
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
        .collect()
}

/// At each crossing, the robots that turn there reach it 0.5 to 1.5 s apart at top speed
/// (seeded, in a seeded order), the first as soon as the nearest bay allows every one.
fn stagger(grid: &Grid, routes: &mut [Route], rng: &mut Sampler) {
    let (n, edge, m) = (grid.n, grid.edge(), routes.len());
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
}

/// Each bay where its robot must start to arrive then, moved out as far as it takes to
/// keep [`BAY_SPACING`] from the bay before it at the same entry (that robot arrives
/// later); the robots of entry `e` of `entries` are `e`, `e + entries`, ...
fn place_bays(grid: &Grid, routes: &mut [Route], entries: usize) {
    let (edge, m) = (grid.edge(), routes.len());
    for e in 0..entries {
        let mut at: Vec<usize> = (e..m).step_by(entries).collect();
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
}

/// The robots of `routes`: into the lane from a bay on its right, along it to the
/// crossing, along the other lane out of the grid and into a bay on its right (the exit
/// bays of a lane [`BAY_SPACING`] apart, in the order of the routes).
fn paths(grid: &Grid, routes: &[Route]) -> Vec<Robot> {
    let edge = grid.edge();
    let mut exits_taken = vec![0usize; 4 * grid.n];
    routes
        .iter()
        .map(|r| {
            let (lane, out, d) = (r.lane, r.out, r.lane.d);
            let exit_bay = exits_taken[grid.key(out)];
            exits_taken[grid.key(out)] += 1;
            let entry = along(grid.offset(lane), r.bay, d);
            let turn = along(grid.offset(lane), 1.0, grid.offset(out));
            let exit = along(
                grid.offset(out),
                edge + exit_bay as f64 * BAY_SPACING,
                out.d,
            );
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
