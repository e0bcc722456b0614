//! `paracord plan` on bad scenario files: every case must exit with code 1 (never a
//! panic), name the file, the line (and the key where there is one), say what is wrong and
//! write nothing. A scenario with no possible coordination must exit with code 3.

use std::path::PathBuf;
use std::process::Output;

use paracord_tests::paracord;
use tempfile::TempDir;

/// A scenario file written into its own temporary directory, with an output directory
/// next to it.
struct Case {
    _dir: TempDir,
    file: PathBuf,
    out: PathBuf,
    text: String,
}

impl Case {
    fn new(text: &str) -> Case {
        Case::named("scenario.toml", text)
    }

    fn named(name: &str, text: &str) -> Case {
        let dir = tempfile::tempdir().expect("temporary directory");
        let file = dir.path().join(name);
        std::fs::write(&file, text).expect("write the scenario");
        let out = dir.path().join("out");
        Case {
            _dir: dir,
            file,
            out,
            text: text.to_string(),
        }
    }

    /// Runs `paracord plan FILE --out DIR -q`.
    fn run(&self) -> Output {
        paracord(&[
            "plan",
            self.file.to_str().expect("utf-8 temp path"),
            "--out",
            self.out.to_str().expect("utf-8 temp path"),
            "-q",
        ])
    }

    /// 1-based line of the `nth` (0-based) line that contains `needle`.
    fn line_of(&self, needle: &str, nth: usize) -> usize {
        self.text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.contains(needle))
            .nth(nth)
            .map(|(i, _)| i + 1)
            .unwrap_or_else(|| panic!("{needle:?} (#{nth}) not in the scenario text"))
    }

    /// `FILE:LINE:` as the error messages print it.
    fn at(&self, line: usize) -> String {
        format!("{}:{line}:", self.file.display())
    }

    fn schedule_written(&self) -> bool {
        self.out.join("schedule.json").exists()
    }

    /// Runs the case, checks exit code 1, no panic and no schedule, and returns stderr.
    fn expect_input_error(&self) -> String {
        let out = self.run();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(
            out.status.code(),
            Some(1),
            "expected exit code 1 for {}\nstderr:\n{stderr}",
            self.file.display()
        );
        assert!(!stderr.contains("panicked"), "paracord panicked:\n{stderr}");
        assert!(
            !self.schedule_written(),
            "schedule.json was written for bad input"
        );
        assert!(
            stderr.contains(&self.file.display().to_string()),
            "stderr does not name the file {}:\n{stderr}",
            self.file.display()
        );
        stderr
    }
}

fn assert_has(stderr: &str, what: &str) {
    assert!(
        stderr.contains(what),
        "stderr does not contain {what:?}:\n{stderr}"
    );
}

/// A robot table with a top speed of 1 m/s.
fn robot(name: &str, footprint: &str, path: &str) -> String {
    robot_at_speed(name, "1.0", footprint, path)
}

fn robot_at_speed(name: &str, max_speed: &str, footprint: &str, path: &str) -> String {
    format!(
        "[[robots]]\nname = \"{name}\"\nmax_speed = {max_speed}\nfootprint = {footprint}\npath = {path}\n\n"
    )
}

const DISC: &str = "{ radius = 0.3 }";

/// Two robots on parallel lines 5 m apart: a valid fleet to break one thing in.
fn two_robots() -> String {
    robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }")
}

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
    // 33 robots on parallel lines 10 m apart; the robots start on line 3.
    let mut text = String::from("name = \"crowd\"\n\n");
    for i in 0..33 {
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
    assert_has(&stderr, "33 robots given; paracord coordinates at most 32");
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
    let out = case.run();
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

// Bounded inputs (issue 13): each of these panicked, aborted or hung before the ranges of
// `paracord_shared::limits` were checked; now each is refused with the file, the line, the
// key and the range.

/// Runs a case that must be refused at `needle`'s line, naming `key` and saying `what`.
fn refused_at(case: &Case, needle: &str, key: &str, what: &str) {
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of(needle, 0)));
    assert_has(&stderr, key);
    assert_has(&stderr, what);
}

#[test]
fn tiny_step_is_refused() {
    // Panicked: index out of bounds at planner/src/pairs.rs:231.
    let case = Case::new(&format!("[planner]\nstep = 1e-308\n\n{}", two_robots()));
    refused_at(
        &case,
        "step = 1e-308",
        "planner.step",
        "must be a finite number in [0.001, 1] m, got 1e-308",
    );
}

#[test]
fn huge_line_is_refused() {
    // Panicked: index out of bounds at planner/src/pairs.rs:231.
    let text = robot(
        "A",
        DISC,
        "{ start = [0.0, 0.0], heading = 0, segments = [{ line = 1e308 }] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "line = 1e308",
        "robots[0].path (A).segments[0].line",
        "must be a finite number in (0, 1000] m, got 1e308",
    );
}

#[test]
fn huge_turn_is_refused() {
    // Panicked: index out of bounds at planner/src/pairs.rs:231.
    let text = robot(
        "A",
        DISC,
        "{ start = [0.0, 0.0], heading = 0, segments = [{ line = 1.0 }, { radius = 1.0, turn = 1e300 }] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "turn = 1e300",
        "robots[0].path (A).segments[1].turn",
        "absolute value in (0, 360]",
    );
}

#[test]
fn huge_waypoint_coordinate_is_refused() {
    // Panicked: index out of bounds at planner/src/pairs.rs:231.
    let text = robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot(
            "B",
            DISC,
            "{ waypoints = [[0.0, 5.0], [5.0, 9223372036854775807]] }",
        );
    let case = Case::new(&text);
    refused_at(
        &case,
        "9223372036854775807",
        "robots[1].path (B).waypoints[1].y",
        "must be a finite number in [-10000, 10000] m, got 9.223372036854776e18",
    );
}

#[test]
fn huge_sample_count_is_refused() {
    // Panicked: capacity overflow.
    let case = Case::new(&format!(
        "[planner]\nsamples = 9223372036854775807\n\n{}",
        two_robots()
    ));
    refused_at(
        &case,
        "samples =",
        "planner.samples",
        "must be an integer in [0, 1000000], got 9223372036854775807",
    );
}

#[test]
fn tiny_dt_is_refused() {
    // Aborted: memory allocation failed.
    let case = Case::new(&format!("dt = 1e-308\n\n{}", two_robots()));
    refused_at(
        &case,
        "dt = 1e-308",
        ": dt: ",
        "must be a finite number in [0.001, 10] s, got 1e-308",
    );
}

#[test]
fn million_metre_path_is_refused() {
    // Asked for 108 GB and aborted.
    let text = robot(
        "A",
        DISC,
        "{ start = [0.0, 0.0], heading = 0, segments = [{ line = 1e6 }] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "line = 1e6",
        "robots[0].path (A).segments[0].line",
        "must be a finite number in (0, 1000] m, got 1000000",
    );
    // Many lines that add up to more than a path may be long.
    let lines = ["{ line = 600.0 }"; 2].join(", ");
    let text = robot(
        "A",
        DISC,
        &format!("{{ start = [0.0, 0.0], heading = 0, segments = [{lines}] }}"),
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "line = 600.0",
        "robots[0].path (A)",
        "the path is 1200.0000 m long; a path is at most 1000 m long",
    );
}

#[test]
fn scenario_needing_too_much_memory_is_refused_with_what_it_needs() {
    // Every number in range, but 1000 m paths checked every millimetre: the pairwise
    // tables alone would need over a hundred gigabytes.
    let text = format!(
        "[planner]\nstep = 0.001\n\n{}{}",
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [1000.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[0.0, 5.0], [1000.0, 5.0]] }"),
    );
    let case = Case::new(&text);
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of("step = 0.001", 0)));
    assert_has(&stderr, "planner.step");
    assert_has(&stderr, "planning this would need about");
    assert_has(&stderr, "GB for the pairwise tables");
    assert_has(&stderr, "paracord plans within 4.000 GB");
    assert_has(&stderr, "use a larger planner.step or shorter paths");
}

#[test]
fn very_fast_robot_is_refused() {
    // Hung in seed::delays, ignoring --time-limit.
    for speed in ["1e6", "1e300"] {
        let text = robot_at_speed("A", speed, DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
            + &robot("B", DISC, "{ waypoints = [[5.0, -3.0], [5.0, 5.0]] }");
        let case = Case::new(&text);
        refused_at(
            &case,
            &format!("max_speed = {speed}"),
            "robots[0].max_speed (A)",
            "must be a finite number in (0, 10] m/s",
        );
    }
}

#[test]
fn very_slow_robot_is_refused() {
    // A top speed that never gets there: no schedule lasts that long.
    let text = robot_at_speed(
        "A",
        "1e-300",
        DISC,
        "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }",
    ) + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }");
    let case = Case::new(&text);
    refused_at(
        &case,
        "max_speed = 1e-300",
        "robots[0].max_speed (A)",
        "a schedule lasts at most 100000 s",
    );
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

/// One scenario per case: each a range end (or a value just inside), and each must plan.
#[test]
fn range_ends_are_accepted_and_plan() {
    let far = |a: &str, b: &str| {
        format!(
            "{}{}",
            robot("A", a, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }"),
            robot("B", b, "{ waypoints = [[0.0, 30.0], [5.0, 30.0]] }")
        )
    };
    let disc_far = far(DISC, DISC);
    let with = |head: &str| format!("{head}\n\n{disc_far}");
    let mut cases: Vec<(&str, String)> = vec![
        ("dt min", with("dt = 0.001")),
        ("dt max", with("dt = 10")),
        ("step min", with("[planner]\nstep = 0.001")),
        ("step max", with("[planner]\nstep = 1.0")),
        ("eta max", with("[planner]\neta = 1e6")),
        ("d_star max", with("[planner]\nd_star = 100")),
        ("u_max max", with("[planner]\nu_max = 1e6")),
        ("mu min", with("[planner]\nmu = 0")),
        ("mu max", with("[planner]\nmu = 1e6")),
        ("margin min", with("[planner]\nmargin = 0")),
        ("margin max", with("[planner]\nmargin = 1")),
        ("samples min", with("[planner]\nsamples = 0")),
        (
            "neighbours min",
            with("[planner]\nsamples = 20\nneighbours = 1"),
        ),
        (
            "neighbours max",
            with("[planner]\nsamples = 20\nneighbours = 1000"),
        ),
        ("seed max", with("[planner]\nseed = 9223372036854775807")),
        (
            "sim max",
            with("[sim]\naccel = 100\nmax_turn_rate = 100\nturn_accel = 1000"),
        ),
        ("radius max", far("{ radius = 10 }", DISC)),
        ("rectangle max", far("{ length = 10, width = 10 }", DISC)),
        (
            "polygon vertex ends",
            far(
                "{ polygon = [[10.0, 0.0], [-10.0, 10.0], [-10.0, -10.0]] }",
                DISC,
            ),
        ),
    ];
    cases.push((
        "max_speed max",
        robot_at_speed("A", "10", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
            + &robot("B", DISC, "{ waypoints = [[0.0, 30.0], [5.0, 30.0]] }"),
    ));
    cases.push((
        "coordinate ends",
        robot(
            "A",
            DISC,
            "{ waypoints = [[-10000.0, -10000.0], [-9995.0, -10000.0]] }",
        ) + &robot(
            "B",
            DISC,
            "{ waypoints = [[9995.0, 10000.0], [10000.0, 10000.0]] }",
        ),
    ));
    cases.push((
        "line of the longest path",
        "[planner]\nsamples = 20\n\n".to_string()
            + &robot(
                "A",
                DISC,
                "{ start = [0.0, 0.0], heading = -360, segments = [{ line = 1000 }] }",
            )
            + &robot("B", DISC, "{ waypoints = [[0.0, 30.0], [5.0, 30.0]] }"),
    ));
    cases.push((
        "arc ends",
        "[planner]\nsamples = 20\n\n".to_string()
            + &robot(
                "A",
                DISC,
                "{ start = [0.0, 0.0], heading = 360, segments = [{ radius = 1000, turn = 0.5 }, { radius = 1.0, turn = -360 }, { radius = 1.0, turn = 360 }] }",
            )
            + &robot("B", DISC, "{ waypoints = [[0.0, -30.0], [5.0, -30.0]] }"),
    ));
    cases.push((
        "corner radius max",
        "[planner]\nsamples = 20\n\n".to_string()
            + &robot(
                "A",
                DISC,
                "{ waypoints = [[0.0, 0.0], [400.0, 0.0], [800.0, 10.0]], corner_radius = 1000 }",
            )
            + &robot("B", DISC, "{ waypoints = [[0.0, 60.0], [5.0, 60.0]] }"),
    ));
    let mut failed = Vec::new();
    for (what, text) in &cases {
        let case = Case::new(text);
        let out = paracord(&[
            "plan",
            case.file.to_str().unwrap(),
            "--out",
            case.out.to_str().unwrap(),
            "-q",
            "--no-figures",
            "--time-limit",
            "60",
        ]);
        if out.status.code() != Some(0) || !case.schedule_written() {
            failed.push(format!(
                "{what}: exit {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "range ends refused:\n{}",
        failed.join("\n")
    );
}

/// Just outside each end: refused, naming the key.
#[test]
fn just_outside_the_range_ends_is_refused() {
    let disc_far = format!(
        "{}{}",
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[0.0, 30.0], [5.0, 30.0]] }")
    );
    for (head, key) in [
        ("dt = 0.000999", "dt"),
        ("dt = 10.000001", "dt"),
        ("[planner]\nstep = 1.000001", "planner.step"),
        ("[planner]\neta = 0", "planner.eta"),
        ("[planner]\nd_star = 100.1", "planner.d_star"),
        ("[planner]\nu_max = 1000001", "planner.u_max"),
        ("[planner]\nmu = -0.000001", "planner.mu"),
        ("[planner]\nmargin = 1.01", "planner.margin"),
        ("[planner]\nsamples = -1", "planner.samples"),
        ("[planner]\nsamples = 1000001", "planner.samples"),
        ("[planner]\nneighbours = 0", "planner.neighbours"),
        ("[planner]\nneighbours = 1001", "planner.neighbours"),
        ("[planner]\nseed = -1", "planner.seed"),
        ("[sim]\naccel = 100.5", "sim.accel"),
        ("[sim]\nmax_turn_rate = 0", "sim.max_turn_rate"),
        ("[sim]\nturn_accel = 1e9", "sim.turn_accel"),
    ] {
        let case = Case::new(&format!("{head}\n\n{disc_far}"));
        let stderr = case.expect_input_error();
        let line = head.lines().last().unwrap();
        assert_has(&stderr, &case.at(case.line_of(line, 0)));
        assert_has(&stderr, &format!(": {key}: must be"));
    }
}

/// `paracord plan` flags out of range: exit code 1, the flag and its range named, nothing
/// written.
#[test]
fn plan_flags_out_of_range_are_refused() {
    let case = Case::new(&format!("[planner]\nsamples = 20\n\n{}", two_robots()));
    for (flags, what) in [
        (
            vec!["--samples", "9223372036854775807"],
            "--samples must be an integer from 0 to 1000000",
        ),
        (
            vec!["--dt", "1e-308"],
            "--dt must be a finite number in [0.001, 10] s, got 1e-308",
        ),
        (
            vec!["--dt", "inf"],
            "--dt must be a finite number in [0.001, 10] s, got inf",
        ),
        (
            vec!["--mu=-1"],
            "--mu must be a finite number in [0, 1000000], got -1",
        ),
        (vec!["--mu", "NaN"], "--mu must be a finite number"),
        (
            vec!["--neighbours", "0"],
            "--neighbours must be an integer from 1 to 1000",
        ),
        (
            vec!["--neighbours", "100000"],
            "--neighbours must be an integer from 1 to 1000",
        ),
        (
            vec!["--time-limit", "1e308"],
            "--time-limit must be a finite number in (0, 86400] s",
        ),
        (
            vec!["--time-limit=-1"],
            "--time-limit must be a finite number in (0, 86400] s",
        ),
        (
            vec!["--method", "grid", "--time-limit", "5"],
            "--time-limit is for --method prm",
        ),
    ] {
        let mut args = vec![
            "plan",
            case.file.to_str().unwrap(),
            "--out",
            case.out.to_str().unwrap(),
            "-q",
            "--no-figures",
        ];
        args.extend(&flags);
        let out = paracord(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flags:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_has(&stderr, what);
        assert!(!case.schedule_written(), "{flags:?} wrote a schedule");
    }
    // In range but too much together: the memory estimate after the overrides.
    let out = paracord(&[
        "plan",
        case.file.to_str().unwrap(),
        "--out",
        case.out.to_str().unwrap(),
        "-q",
        "--samples",
        "1000000",
        "--neighbours",
        "1000",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_has(&stderr, &case.file.display().to_string());
    assert_has(
        &stderr,
        "with the command-line overrides: planning this would need about",
    );
    assert_has(&stderr, "use fewer planner.samples or planner.neighbours");
}

#[test]
fn other_subcommand_flags_out_of_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let json = json.to_str().unwrap();
    for (args, what) in [
        (vec!["gen", "warehouse", "--robots", "1"], "--robots"),
        (vec!["gen", "warehouse", "--robots", "33"], "--robots"),
        (
            vec!["hil", "config/paper-experiment.toml", "--rate", "0.01"],
            "--rate must be a finite number in [1, 1000] Hz",
        ),
        (
            vec!["demo", "config/paper-experiment.toml", "--rate", "1e-300"],
            "--rate must be a finite number in [1, 1000] Hz",
        ),
        (
            vec!["bench", "planner", "--samples", "0", "--json", json],
            "--samples must be an integer from 1 to 1000000",
        ),
        (
            vec!["bench", "planner", "--seeds", "0", "--json", json],
            "--seeds must be an integer from 1 to 1000",
        ),
        (
            vec!["bench", "planner", "--neighbours", "0", "--json", json],
            "--neighbours must be an integer from 1 to 1000",
        ),
        (
            vec![
                "bench",
                "scale",
                "--samples",
                "9223372036854775807",
                "--json",
                json,
            ],
            "--samples must be an integer from 1 to 1000000",
        ),
        (
            vec!["bench", "scale", "--robots", "64", "--json", json],
            "--robots must be an integer from 2 to 32",
        ),
        (
            vec!["bench", "latency", "--rates", "0.01", "--json", json],
            "--rates must be a finite number in [1, 1000] Hz",
        ),
        (
            vec!["bench", "latency", "--max-seconds", "1e308", "--json", json],
            "--max-seconds must be a finite number in (0, 3600] s",
        ),
    ] {
        let out = paracord(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_has(&stderr, what);
    }
}

#[test]
fn help_states_the_ranges() {
    let out = paracord(&["plan", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for range in [
        "0 to 1000000",
        "1 to 1000",
        "[0.001, 10]",
        "[0, 1000000]",
        "(0, 86400]",
        "0 to 2^64 - 1",
    ] {
        assert!(text.contains(range), "plan --help lacks {range}:\n{text}");
    }
}
