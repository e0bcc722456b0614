//! `paracord plan` on bad scenario files: every case must exit with code 1 (never a
//! panic), name the file, the line (and the key where there is one), say what is wrong and
//! write nothing. A scenario with no possible coordination must exit with code 3.

mod common;

use common::{assert_has, refused_at, robot, robot_at_speed, two_robots, Case, DISC};
use paracord_tests::paracord;

#[test]
fn valid_baseline_scenario_plans() {
    // The fixture the bad cases are derived from must itself be accepted, so that every
    // failure below is caused by the one thing each case breaks.
    let case = Case::new(&format!(
        "name = \"baseline\"\n\n[planner]\nsamples = 50\n\n{}",
        two_robots()
    ));
    let out = case.run();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr:\n{stderr}");
    assert!(case.schedule_written());
}

#[test]
fn unknown_top_level_key() {
    let case = Case::new(&format!("name = \"x\"\nbogus = 1\n\n{}", two_robots()));
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("bogus", 0)));
    assert_has(&stderr, "unknown field `bogus`");
}

#[test]
fn unknown_key_inside_a_robot() {
    let text = two_robots().replacen(
        "max_speed = 1.0\n",
        "max_speed = 1.0\ncolour = \"red\"\n",
        1,
    );
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("colour", 0)));
    assert_has(&stderr, "unknown field `colour`");
    // The message lists what is allowed there.
    assert_has(&stderr, "max_speed");
}

#[test]
fn toml_syntax_error_reports_line_and_column() {
    let case = Case::new(&format!(
        "name = \"x\"\ndt = 0.1\n[planner\nsamples = 10\n\n{}",
        two_robots()
    ));
    let stderr = case.expect_input_error();
    // `[planner` on line 3: the closing bracket is missing at column 9, the end of the line.
    assert_eq!(case.line_of("[planner", 0), 3);
    assert_has(&stderr, &format!("{}:3:9:", case.file.display()));
    assert_has(&stderr, "expected `]`");
}

#[test]
fn zero_max_speed() {
    let text = robot_at_speed("A", "0.0", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("max_speed = 0.0", 0)));
    assert_has(&stderr, "robots[0].max_speed (A)");
    assert_has(&stderr, "must be a finite number in (0, 10] m/s, got 0");
}

#[test]
fn negative_max_speed() {
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot_at_speed(
            "B",
            "-2.5",
            DISC,
            "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }",
        );
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("max_speed = -2.5", 0)));
    assert_has(&stderr, "robots[1].max_speed (B)");
    assert_has(&stderr, "must be a finite number in (0, 10] m/s, got -2.5");
}

#[test]
fn nan_max_speed() {
    let text = robot_at_speed("A", "nan", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("max_speed = nan", 0)));
    assert_has(&stderr, "robots[0].max_speed (A)");
    assert_has(&stderr, "must be a finite number in (0, 10] m/s, got NaN");
}

#[test]
fn infinite_planner_step() {
    let case = Case::new(&format!("[planner]\nstep = inf\n\n{}", two_robots()));
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("step = inf", 0)));
    assert_has(&stderr, "planner.step");
    assert_has(&stderr, "must be a finite number in [0.001, 1] m, got inf");
}

#[test]
fn bad_simulator_limits() {
    let case = Case::new(&format!(
        "[sim]\naccel = 0.3\nmax_turn_rate = -1.0\n\n{}",
        two_robots()
    ));
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("max_turn_rate = -1.0", 0)));
    assert_has(&stderr, "sim.max_turn_rate");
    assert_has(&stderr, "must be a finite number in (0, 100] rad/s, got -1");
    let case = Case::new(&format!("[sim]\nturn_acel = 1.0\n\n{}", two_robots()));
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("turn_acel", 0)));
    assert_has(&stderr, "unknown field `turn_acel`");
}

#[test]
fn nan_waypoint_coordinate() {
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, nan]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("nan", 0)));
    assert_has(&stderr, "robots[0].path (A).waypoints");
    assert_has(&stderr, "robots[0].path (A).waypoints[1].y");
    assert_has(
        &stderr,
        "must be a finite number in [-10000, 10000] m, got NaN",
    );
}

#[test]
fn corner_radius_does_not_fit() {
    // A 90 degree corner with radius 2 needs 2 m of each 1 m leg.
    let text = robot(
        "A",
        DISC,
        "{ waypoints = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], corner_radius = 2.0 }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("corner_radius = 2.0", 0)));
    assert_has(&stderr, "robots[0].path (A).waypoints");
    assert_has(&stderr, "the corner radius does not fit the segment");
    assert_has(&stderr, "need 2.0000 m but the segment is 1.0000 m long");
    assert_has(&stderr, "use a smaller corner_radius");
}

#[test]
fn sharp_corner_without_corner_radius() {
    let text = robot(
        "A",
        DISC,
        "{ waypoints = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("[3.0, 3.0]", 0)));
    assert_has(&stderr, "robots[0].path (A).waypoints");
    assert_has(&stderr, "turns by 90.0 degrees at waypoint 1");
    assert_has(&stderr, "give corner_radius > 0");
}

#[test]
fn path_shorter_than_step() {
    let text = format!(
        "[planner]\nstep = 0.5\n\n{}{}",
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[0.0, 5.0], [0.2, 5.0]] }"),
    );
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("[0.2, 5.0]", 0)));
    assert_has(&stderr, "robots[1].path (B)");
    assert_has(&stderr, "shorter than planner.step = 0.5 m");
    assert_has(&stderr, "lengthen the path or lower planner.step");
}

#[test]
fn too_many_robots() {
    // 129 robots on parallel lines 10 m apart; the robots start on line 3.
    let mut text = String::from("name = \"crowd\"\n\n");
    for i in 0..129 {
        let y = 10.0 * i as f64;
        text += &robot(
            &format!("R{i}"),
            DISC,
            &format!("{{ waypoints = [[0.0, {y:.1}], [5.0, {y:.1}]] }}"),
        );
    }
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("[[robots]]", 0)));
    assert_has(&stderr, ": robots: ");
    assert_has(
        &stderr,
        "129 robots given; paracord coordinates at most 128",
    );
}

#[test]
fn robots_overlap_at_their_starts() {
    // C starts at (0.2, 0.3), right on top of A at the origin, and drives south.
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 10.0], [5.0, 10.0]] }")
        + &robot("C", DISC, "{ waypoints = [[0.2, 0.3], [0.2, -5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    // Reported at the second robot of the pair.
    assert_has(&stderr, &case.at(case.line_of("[[robots]]", 2)));
    assert_has(&stderr, ": robots: ");
    assert_has(&stderr, "robots A and C are too close at their starts");
    assert_has(
        &stderr,
        "no coordination can exist: move their starts apart",
    );
}

#[test]
fn robots_overlap_at_their_goals() {
    // B ends at (5.2, 0.3), on top of where A ends, (5, 0).
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[5.2, 5.0], [5.2, 0.3]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("[[robots]]", 1)));
    assert_has(&stderr, ": robots: ");
    assert_has(&stderr, "robots A and B are too close at their goals");
    assert_has(&stderr, "move their goals apart");
}

#[test]
fn footprint_with_two_shapes() {
    let text = robot(
        "A",
        "{ radius = 0.3, length = 1.0, width = 0.5 }",
        "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("length = 1.0", 0)));
    assert_has(&stderr, "robots[0].footprint (A)");
    assert_has(&stderr, "give exactly one shape");
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let file = dir.path().join("does-not-exist.toml");
    let out_dir = dir.path().join("out");
    let out = paracord(&[
        "plan",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "-q",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "paracord panicked:\n{stderr}");
    assert_has(&stderr, &file.display().to_string());
    assert_has(&stderr, "cannot read the file");
    assert!(!out_dir.join("schedule.json").exists());
}

#[test]
fn head_on_on_one_line_has_no_coordination() {
    // A drives from (0, 0) to (8, 0), B from (10, 0) to (2, 0): they would have to pass
    // through each other.
    let text = format!(
        "name = \"head-on\"\n\n[planner]\nsamples = 200\nallow_reverse = false\n\n{}{}",
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [8.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[10.0, 0.0], [2.0, 0.0]] }"),
    );
    let case = Case::new(&text);
    // The default method, passing orders: no order works.
    let out = case.run();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "paracord panicked:\n{stderr}");
    assert!(!case.schedule_written(), "schedule.json was written");
    assert_has(&stderr, "no order of passing works for A, B");
    assert_has(&stderr, "change a path");
    // The roadmap: no path through it, and why.
    let out = case.run_with(&["--method", "prm"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "paracord panicked:\n{stderr}");
    assert!(!case.schedule_written(), "schedule.json was written");
    assert_has(&stderr, "no collision-free coordination of A, B was found");
    assert!(
        stderr.contains("start and goal are in different components")
            || stderr.contains("only through edges that move some robot backwards"),
        "stderr does not say why:\n{stderr}"
    );
    assert_has(&stderr, "try: more samples");
    assert_has(&stderr, "planner.allow_reverse = true");
    assert_has(&stderr, "change a path");
}

#[test]
fn name_with_a_newline_is_refused() {
    // Split the rows of trajectory.csv.
    let text = robot("A\\nB", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("C", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "name = \"A\\nB\"",
        "robots[0].name",
        "must be printable: U+000A at byte 1",
    );
    // And other invisible characters: a tab, a bidirectional override.
    for bad in ["A\\tB", "A\\u202EB"] {
        let text = robot(bad, DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
            + &robot("C", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
        let case = Case::new(&text);
        refused_at(&case, bad, "robots[0].name", "must be printable");
    }
    // The scenario's own name too.
    let case = Case::new(&format!("name = \"a\\rb\"\n\n{}", two_robots()));
    refused_at(&case, "name = ", ": name: ", "must be printable");
}

#[test]
fn name_over_32_bytes_is_refused_at_plan_time() {
    // Passed `plan` and failed `publish`.
    let long = "R".repeat(33);
    let text = robot(&long, DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        &long,
        "robots[0].name",
        "a robot name has at most 32 bytes (UTF-8), this one has 33",
    );
    // Bytes, not characters: 11 three-byte characters are 33 bytes.
    let wide = "\u{20AC}".repeat(11);
    let text = robot(&wide, DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    refused_at(
        &Case::new(&text),
        &wide,
        "robots[0].name",
        "this one has 33",
    );
    // Exactly 32 bytes plans (and publishes).
    let text = robot(
        &"R".repeat(32),
        DISC,
        "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    let out = case.run();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn waypoint_with_three_coordinates_is_refused() {
    // Was silently truncated to [x, y].
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0, 1.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "[5.0, 0.0, 1.0]",
        "robots[0].path (A).waypoints[1]",
        "a point is [x, y], exactly two numbers; 3 given",
    );
    // The same for a start, a polygon vertex and a point of one coordinate.
    for (path, footprint, needle, key) in [
        (
            "{ start = [0.0, 0.0, 0.0], heading = 0, segments = [{ line = 5.0 }] }",
            DISC,
            "start = [0.0, 0.0, 0.0]",
            "robots[0].path (A).start",
        ),
        (
            "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }",
            "{ polygon = [[0.3, 0.0], [-0.2, 0.2, 0.0], [-0.2, -0.2]] }",
            "polygon",
            "robots[0].footprint (A).polygon[1]",
        ),
        (
            "{ waypoints = [[0.0], [5.0, 0.0]] }",
            DISC,
            "[[0.0], [5.0, 0.0]]",
            "robots[0].path (A).waypoints[0]",
        ),
    ] {
        let text = robot("A", footprint, path)
            + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
        refused_at(&Case::new(&text), needle, key, "a point is [x, y]");
    }
}

#[test]
fn values_of_the_wrong_type_name_their_key() {
    let case = Case::new(&format!("[planner]\nsamples = 1e308\n\n{}", two_robots()));
    refused_at(&case, "samples = 1e308", "samples", "invalid type");
}

#[test]
fn a_scenario_of_another_format_version_is_refused_with_its_line() {
    // Version 1, the one this paracord reads, plans; left out it is taken as 1.
    let ok = Case::new(&format!("version = 1\n\n{}", two_robots()));
    let out = ok.run();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let case = Case::new(&format!("version = 2\n\n{}", two_robots()));
    refused_at(
        &case,
        "version = 2",
        "version",
        "this paracord reads version 1 of scenario files",
    );
}
