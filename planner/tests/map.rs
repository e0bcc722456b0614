//! Route maps: the shipped ring cell's routes have the lengths their geometry gives, every
//! error names its file, line and key, and on random maps every route is the shortest
//! sequence of allowed lanes (checked against an exhaustive search), starts and ends at its
//! stations and never passes through one.

use std::path::{Path, PathBuf};

use paracord_planner::io::map::RouteMap;
use paracord_shared::rng::XorShift64Star;

fn ring() -> RouteMap {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/cells/ring-cell.map.toml");
    RouteMap::load(&file).expect("the ring cell's map loads")
}

/// A 90-degree corner of radius 0.6 m takes `2 r - r pi / 2` off the route.
const CORNER: f64 = 2.0 * 0.6 - 0.6 * std::f64::consts::FRAC_PI_2;

#[test]
fn ring_cell_routes_follow_the_ring_one_way() {
    let map = ring();
    assert_eq!(map.stations().len(), 8);
    let id = |n: &str| map.node(n).unwrap();
    // Downstream on the ring: down the spur, two lanes along, up the next spur.
    let r = map.route(id("P1"), id("P3")).unwrap();
    let names: Vec<&str> = r
        .nodes
        .iter()
        .map(|&i| map.nodes[i].name.as_str())
        .collect();
    assert_eq!(names, ["P1", "S1", "S2", "S3", "P3"]);
    assert!((r.path.length() - (1.5 + 6.0 + 1.5 - 2.0 * CORNER)).abs() < 1e-9);
    // Upstream: all the way round, ten ring lanes and six corners.
    let r = map.route(id("P3"), id("P1")).unwrap();
    assert_eq!(r.nodes.len(), 13);
    assert!((r.path.length() - (3.0 + 30.0 - 6.0 * CORNER)).abs() < 1e-9);
    // The path starts and ends at the stations, leaving and arriving along the spurs.
    let p0 = r.path.pose(0.0);
    let p1 = r.path.pose(r.path.length());
    assert!((p0.position - map.nodes[id("P3")].at).norm() < 1e-9);
    assert!((p1.position - map.nodes[id("P1")].at).norm() < 1e-9);
    assert!((r.start_heading() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert!((r.end_heading() + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
}

/// The error of map `text` (as file `bad.map.toml`), as printed.
fn error(text: &str) -> String {
    RouteMap::parse(text, Path::new("bad.map.toml"))
        .expect_err("the map is refused")
        .to_string()
}

const TWO: &str = "[[node]]\nname = \"A\"\nat = [0, 0]\nstation = true\n\
                   [[node]]\nname = \"B\"\nat = [4, 0]\nstation = true\n";

#[test]
fn errors_name_the_file_line_and_key() {
    let cases: &[(&str, &str)] = &[
        (
            "[[lane]]\nfrom = \"A\"\nto = \"C\"\n",
            "bad.map.toml:11:6: lane[0].to: there is no node named \"C\"",
        ),
        (
            "[[lane]]\nbetween = [\"A\", \"A\"]\n",
            "bad.map.toml:9:1: lane[0]: the lane from A to A has zero length",
        ),
        (
            "[[lane]]\nfrom = \"A\"\nto = \"B\"\n",
            "bad.map.toml:2:8: node[0].station: no lane reaches station A",
        ),
        (
            "[[lane]]\nbetween = [\"A\", \"B\"]\n[[lane]]\nfrom = \"B\"\nto = \"A\"\n",
            "lane[1]: the lane from B to A is given twice (also on line 9)",
        ),
        (
            "[[lane]]\nfrom = \"A\"\n",
            "lane[0]: a lane is from = \"A\", to = \"B\"",
        ),
        (
            "[[lane]]\nbetween = [\"A\", \"B\"]\ncolour = 1\n",
            "bad.map.toml:11:1: colour: unknown field",
        ),
    ];
    for (lanes, want) in cases {
        let got = error(&format!("{TWO}{lanes}"));
        assert!(got.contains(want), "{got}\n  should contain: {want}");
    }
    let got = error(&format!(
        "version = 2\n{TWO}[[lane]]\nbetween = [\"A\", \"B\"]\n"
    ));
    assert!(got.starts_with("bad.map.toml:1:11: version:"), "{got}");
    let got = error("[[node]]\nname = \"A\"\nat = [0, 0]\n[[node]]\nname = \"A\"\nat = [1, 0]\n");
    assert!(
        got.contains("node[1].name: the name \"A\" is already used by node[0]"),
        "{got}"
    );
    let got = error("[[node]]\nname = \"A\"\nat = [0, 0]\n[[node]]\nname = \"B\"\nat = [1, 0]\n[[lane]]\nbetween = [\"A\", \"B\"]\n");
    assert!(got.contains("the map has no station"), "{got}");
    let got = error("[[node]]\nname = \"A\"\nat = [0, 1e9]\nstation = true\n[[node]]\nname = \"B\"\nat = [1, 0]\n");
    assert!(
        got.contains("node[0].at (A).y: must be a finite number"),
        "{got}"
    );
}

#[test]
fn unreachable_stations_and_sharp_corners_are_named() {
    // A one-way dead end: C can be reached but not left towards A.
    let text = format!(
        "{TWO}[[node]]\nname = \"C\"\nat = [4, 4]\nstation = true\n\
         [[lane]]\nbetween = [\"A\", \"B\"]\n[[lane]]\nfrom = \"B\"\nto = \"C\"\n[[lane]]\nfrom = \"C\"\nto = \"B\"\n"
    );
    // Every route passes through station B, which routes never do.
    let got = error(&text);
    assert!(
        got.contains("no route from station A to station C"),
        "{got}"
    );
    // A corner of 150 degrees with radius 2 m needs 7.5 m of each 1 m lane.
    let text = "corner_radius = 2.0\n[[node]]\nname = \"A\"\nat = [0, 0]\nstation = true\n\
                [[node]]\nname = \"M\"\nat = [1, 0]\n[[node]]\nname = \"B\"\nat = [0.134, 0.5]\nstation = true\n\
                [[lane]]\nbetween = [\"A\", \"M\"]\n[[lane]]\nbetween = [\"M\", \"B\"]\n";
    let got = error(text);
    assert!(
        got.contains("no route from station A to station B"),
        "{got}"
    );
    assert!(
        got.contains("at M from A to B: needs 7.46 m of each lane"),
        "{got}"
    );
}

/// A random map: nodes on a jittered grid, lanes between grid neighbours in random
/// directions (most both ways, a few missing), stations at the ends of spurs off some grid
/// nodes and on a few grid nodes themselves (which routes may not pass through); it may
/// fail the check.
fn random_map(rng: &mut XorShift64Star) -> String {
    let (w, h) = (2 + rng.below(3) as usize, 2 + rng.below(3) as usize);
    let mut text = format!("corner_radius = {:.2}\n", 0.1 + 0.5 * rng.unit());
    let name = |x: usize, y: usize| format!("N{x}_{y}");
    let mut spurs = String::new();
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (
                3.0 * x as f64 + 0.6 * (rng.unit() - 0.5),
                3.0 * y as f64 + 0.6 * (rng.unit() - 0.5),
            );
            let station = rng.below(8) == 0;
            text.push_str(&format!(
                "[[node]]\nname = \"{}\"\nat = [{px:.3}, {py:.3}]\nstation = {station}\n",
                name(x, y)
            ));
            if rng.below(3) == 0 {
                let angle = std::f64::consts::TAU * rng.unit();
                let reach = 0.9 + 0.6 * rng.unit();
                text.push_str(&format!(
                    "[[node]]\nname = \"P{x}_{y}\"\nat = [{:.3}, {:.3}]\nstation = true\n",
                    px + reach * angle.cos(),
                    py + reach * angle.sin()
                ));
                spurs.push_str(&format!(
                    "[[lane]]\nbetween = [\"{}\", \"P{x}_{y}\"]\n",
                    name(x, y)
                ));
            }
        }
    }
    text.push_str(&spurs);
    for y in 0..h {
        for x in 0..w {
            for (dx, dy) in [(1, 0), (0, 1)] {
                let (u, v) = (x + dx, y + dy);
                if u >= w || v >= h || rng.below(10) == 0 {
                    continue;
                }
                let (a, b) = (name(x, y), name(u, v));
                text.push_str(&match rng.below(16) {
                    0 => format!("[[lane]]\nfrom = \"{a}\"\nto = \"{b}\"\n"),
                    1 => format!("[[lane]]\nfrom = \"{b}\"\nto = \"{a}\"\n"),
                    _ => format!("[[lane]]\nbetween = [\"{a}\", \"{b}\"]\n"),
                });
            }
        }
    }
    text
}

/// The shortest route length by exhaustive search over lane sequences without a repeated
/// lane, through the map's own corner rule (its `route` must agree).
fn shortest(map: &RouteMap, from: usize, to: usize) -> Option<f64> {
    fn walk(
        map: &RouteMap,
        lane: usize,
        to: usize,
        used: &mut Vec<bool>,
        best: &mut Option<f64>,
        points: &mut Vec<usize>,
    ) {
        let node = map.lanes[lane].to;
        points.push(node);
        if node == to {
            let pts: Vec<_> = points.iter().map(|&i| map.nodes[i].at).collect();
            // (A route of more segments than a path holds is no route.)
            if let Ok(path) = paracord_shared::path::Path::from_waypoints(&pts, map.corner_radius) {
                if best.is_none_or(|b| path.length() < b) {
                    *best = Some(path.length());
                }
            }
        } else {
            for b in 0..map.lanes.len() {
                if !used[b] && map.lanes[b].from == node && map.corner_allowed(lane, b) {
                    used[b] = true;
                    walk(map, b, to, used, best, points);
                    used[b] = false;
                }
            }
        }
        points.pop();
    }
    let mut best = None;
    for k in 0..map.lanes.len() {
        if map.lanes[k].from == from {
            let mut used = vec![false; map.lanes.len()];
            used[k] = true;
            let mut points = vec![from];
            walk(map, k, to, &mut used, &mut best, &mut points);
        }
    }
    best
}

#[test]
fn random_maps_route_shortest_between_their_stations() {
    let mut checked = 0;
    let mut refused = 0;
    for seed in 1..=300u64 {
        let mut rng = XorShift64Star::new(seed);
        let text = random_map(&mut rng);
        let map = match RouteMap::parse(&text, Path::new("random.map.toml")) {
            Ok(map) => map,
            Err(e) => {
                if std::env::var("SHOW").is_ok() {
                    eprintln!("{e}");
                }
                // A refusal names the file and a key.
                let shown = e.to_string();
                assert!(shown.starts_with("random.map.toml"), "{shown}");
                assert!(!e.key.is_empty(), "seed {seed}: {shown}");
                refused += 1;
                continue;
            }
        };
        let stations = map.stations();
        for &a in &stations {
            for &b in &stations {
                if a == b {
                    continue;
                }
                let r = map
                    .route(a, b)
                    .unwrap_or_else(|e| panic!("seed {seed}: the check passed but {e}\n{text}"));
                let want = shortest(&map, a, b).expect("an exhaustive search finds it too");
                assert!(
                    (r.path.length() - want).abs() < 1e-6,
                    "seed {seed}: {} vs {want}",
                    r.path.length()
                );
                assert_eq!(r.nodes[0], a);
                assert_eq!(*r.nodes.last().unwrap(), b);
                assert!(r.nodes[1..r.nodes.len() - 1]
                    .iter()
                    .all(|&n| !map.nodes[n].station));
                assert!((r.path.pose(0.0).position - map.nodes[a].at).norm() < 1e-9);
                assert!((r.path.pose(r.path.length()).position - map.nodes[b].at).norm() < 1e-9);
                checked += 1;
            }
        }
    }
    // Both outcomes were exercised.
    assert!(
        checked > 1000 && refused > 20,
        "checked {checked} routes, {refused} maps refused"
    );
}
