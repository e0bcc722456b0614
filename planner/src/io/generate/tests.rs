//! The generators' tests: starts and goals clear of every other path (by each
//! footprint's circumscribed circle, the margin and 0.1 m), reach bounds, the star's
//! staggered arrivals, the dense warehouse's meetings, the corridors' corners.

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
