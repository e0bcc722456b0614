//! Cells (a fleet on a route map) and missions files: the shipped ring cell and its
//! missions load; every refusal names the file, the line and the key, and a station a
//! parked robot would block, or a station too near another, is refused with the figures.

use std::path::{Path, PathBuf};

use paracord_planner::io::cell::Cell;
use paracord_planner::io::missions;
use paracord_planner::io::scenario::Scenario;

fn cells() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/cells")
}

fn ring_text() -> String {
    std::fs::read_to_string(cells().join("ring-cell.toml")).unwrap()
}

/// The error of cell text `text` read as if it were `config/cells/edited.toml`.
fn cell_error(text: &str) -> String {
    Cell::parse(text, &cells().join("edited.toml"))
        .expect_err("the cell is refused")
        .to_string()
}

#[test]
fn the_ring_cell_and_its_missions_load() {
    let cell = Cell::load(&cells().join("ring-cell.toml")).unwrap();
    assert_eq!(cell.vehicles.len(), 6);
    let starts: Vec<&str> = cell
        .starts
        .iter()
        .map(|&n| cell.map.nodes[n].name.as_str())
        .collect();
    assert_eq!(starts, ["P1", "P2", "P3", "P5", "P6", "P7"]);
    let ms = missions::load(&cells().join("ring-cell.missions.toml"), &cell).unwrap();
    assert_eq!(ms.len(), 48);
    assert!(ms.windows(2).all(|w| w[0].at <= w[1].at));
    assert!(ms.last().unwrap().at <= 300.0);
    assert!(ms.iter().all(|m| cell.map.nodes[m.to].station));
}

#[test]
fn a_cell_is_not_a_batch_scenario_and_back() {
    let file = cells().join("ring-cell.toml");
    let e = Scenario::load(&file).unwrap_err().to_string();
    assert!(
        e.contains("ring-cell.toml:5:7: map: this scenario drives its robots on the route map"),
        "{e}"
    );
    let batch = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/intersection-four.toml");
    let e = Cell::load(&batch).unwrap_err().to_string();
    assert!(e.contains("map: this scenario has no map"), "{e}");
}

#[test]
fn cell_errors_name_the_file_line_and_key() {
    let ring = ring_text();
    let cases: Vec<(String, &str)> = vec![
        (
            ring.replace("map = \"ring-cell.map.toml\"", "map = \"nowhere.map.toml\""),
            "edited.toml:5:7: map: there is no route map file",
        ),
        (
            ring.replacen("start = \"P2\"", "start = \"S2\"", 1),
            "edited.toml:25:9: robots[1].start (r2): \"S2\" is not a station of the map ring-cell (its stations: P1, P2, P3, P4, P5, P6, P7, P8)",
        ),
        (
            ring.replacen("start = \"P2\"", "start = \"P1\"", 1),
            "robots[1].start (r2): robot r1 starts at P1 already",
        ),
        (
            ring.replacen("start = \"P2\"\n", "", 1),
            "robots[1].start (r2): give the robot the station it starts at",
        ),
        (
            ring.replacen("start = \"P2\"", "path = { waypoints = [[0, 0], [1, 0]] }", 1),
            "robots[1].path (r2): on a route map a robot has no fixed path",
        ),
        (
            ring.replacen("max_speed = 1.0", "max_speed = -1.0", 1),
            "robots[0].max_speed (r1): must be a finite number",
        ),
    ];
    for (text, want) in cases {
        let got = cell_error(&text);
        assert!(got.contains(want), "{got}\n  should contain: {want}");
    }
}

#[test]
fn stations_a_parked_robot_would_block_are_refused() {
    let dir = std::env::temp_dir().join(format!("paracord-cell-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = std::fs::read_to_string(cells().join("ring-cell.map.toml")).unwrap();
    let cases = [
        // P2's spur shortened to 0.7 m: a robot parked there reaches the ring.
        (
            map.replace(
                "name = \"P2\"\nat = [6.0, -1.5]",
                "name = \"P2\"\nat = [6.0, -0.7]",
            ),
            "a robot parked at station P2 would block the route from P1 to P3: it passes 0.700 m \
             from the station, and robots of this fleet need 0.850 m",
        ),
        // A ninth station beside P1, on a spur of its own from S1.
        (
            format!(
                "{map}\n[[node]]\nname = \"P9\"\nat = [3.5, -1.5]\nstation = true\n\
                 [[lane]]\nbetween = [\"S1\", \"P9\"]\n"
            ),
            "stations P1 and P9 are 0.500 m apart, too near for two parked robots",
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let map_file = dir.join(format!("m{k}.map.toml"));
        std::fs::write(&map_file, text).unwrap();
        let cell = ring_text().replace("ring-cell.map.toml", &format!("m{k}.map.toml"));
        let e = Cell::parse(&cell, &dir.join("cell.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell.toml:5:7: map: "), "{e}");
        assert!(e.contains(want), "{e}\n  should contain: {want}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missions_errors_name_the_file_line_and_key() {
    let cell = Cell::load(&cells().join("ring-cell.toml")).unwrap();
    let cases = [
        ("[[mission]]\nat = 1.0\nrobot = \"r9\"\nto = \"P3\"\n", "m.toml:3:9: mission[0].robot: the cell has no robot named \"r9\" (its robots: r1, r2, r3, r4, r5, r6)"),
        ("[[mission]]\nat = 1.0\nrobot = \"r1\"\nto = \"N2\"\n", "m.toml:4:6: mission[0].to: \"N2\" is not a station of the map ring-cell"),
        ("[[mission]]\nat = -1.0\nrobot = \"r1\"\nto = \"P2\"\n", "m.toml:2:6: mission[0].at: must be a finite number in [0, 100000] s, got -1"),
        ("[[mission]]\nat = 1.0\nrobot = \"r1\"\n", "m.toml:1:1: missing field `to`"),
        ("version = 3\n", "m.toml:1:11: version: version = 3"),
        ("", "m.toml: mission: the file has no [[mission]]"),
    ];
    for (text, want) in cases {
        let got = missions::parse(text, Path::new("m.toml"), &cell)
            .unwrap_err()
            .to_string();
        assert!(got.contains(want), "{got}\n  should contain: {want}");
    }
    // Equal times keep the file's order.
    let text = "[[mission]]\nat = 5\nrobot = \"r2\"\nto = \"P4\"\n[[mission]]\nat = 1\nrobot = \"r1\"\nto = \"P4\"\n[[mission]]\nat = 5\nrobot = \"r3\"\nto = \"P8\"\n";
    let ms = missions::parse(text, Path::new("m.toml"), &cell).unwrap();
    assert_eq!(ms.iter().map(|m| m.index).collect::<Vec<_>>(), [1, 0, 2]);
}
