//! The layouts of crossings: a row of four-way crossroads, and a star of straight lines
//! through one central area with the arrivals staggered by about a crossing.

use std::f64::consts::PI;

use crate::methods::prm::roadmap::Sampler;

use super::{clearance, shuffle, Robot, Shape, FOOTPRINTS};

/// Crossroads 40 m apart on a line, each crossed by up to four robots keeping to the
/// right-hand lane.
pub(super) fn intersection(m: usize, rng: &mut Sampler) -> Vec<Robot> {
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

/// Every robot on its own straight line through the centre, each start and goal as far
/// out as its line needs to be clear of the others, arrivals at the centre staggered.
pub(super) fn star(m: usize, rng: &mut Sampler) -> Vec<Robot> {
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
