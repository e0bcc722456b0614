//! `Scenario::parse` on bad scenario text, in process: every error names the file, the
//! line (0 only for what concerns the whole file) and the key as a dotted path, and says
//! what is wrong; each documented range is refused just outside both of its ends (and for
//! NaN and infinities) and accepted at them. The end-to-end cases of
//! `tests/tests/bad_input.rs` (exit codes, nothing written) are covered here in process
//! too, with their positions and keys checked exactly.

use std::path::Path;

use paracord_planner::scenario::{Scenario, ScenarioError};

/// Every documented range, refused outside and accepted at its ends.
mod ranges;

/// The file name the errors must carry (never read: the text is given).
const FILE: &str = "cases/bad.toml";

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
const LINE_A: &str = "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }";
/// Far from `LINE_A`: no potential between the two.
const LINE_B: &str = "{ waypoints = [[0.0, 30.0], [5.0, 30.0]] }";

/// Two robots on parallel lines 30 m apart: a valid fleet to break one thing in.
fn two_robots() -> String {
    robot("A", DISC, LINE_A) + &robot("B", DISC, LINE_B)
}

/// `head` (top-level keys and tables) before the two robots.
fn with(head: &str) -> String {
    format!("{head}\n\n{}", two_robots())
}

/// Robot A with `footprint` and `path`, and robot B far away.
fn robot_a(footprint: &str, path: &str) -> String {
    robot("A", footprint, path) + &robot("B", DISC, LINE_B)
}

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, Path::new(FILE))
}

/// 1-based number of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("{needle:?} is not in the text:\n{text}"))
}

/// The error of `text`, which must be refused: it names [`FILE`], and its text starts with
/// the file, the line and the column when there is a line, and then the key.
fn refused(text: &str) -> ScenarioError {
    let e = match parse(text) {
        Ok(_) => panic!("accepted, but should be refused:\n{text}"),
        Err(e) => e,
    };
    assert_eq!(e.file, Path::new(FILE), "{e}");
    let shown = e.to_string();
    let mut head = FILE.to_string();
    if e.line > 0 {
        head += &format!(":{}", e.line);
        if e.column > 0 {
            head += &format!(":{}", e.column);
        }
    }
    if !e.key.is_empty() {
        head += &format!(": {}", e.key);
    }
    assert!(
        shown.starts_with(&format!("{head}: ")),
        "{shown:?} does not start with {head:?}"
    );
    assert!(!e.message.is_empty(), "{e}");
    e
}

/// `text` is refused at the line of `needle`, for `key`, saying `what`.
#[track_caller]
fn refused_at(text: &str, needle: &str, key: &str, what: &str) -> ScenarioError {
    let e = refused(text);
    assert_eq!(e.line, line_of(text, needle), "line of {needle:?}: {e}");
    assert!(e.column > 0, "no column: {e}");
    assert_eq!(e.key, key, "{e}");
    assert!(e.message.contains(what), "{e}\ndoes not say {what:?}");
    e
}

#[test]
fn the_fixtures_are_accepted() {
    // Every case below breaks one thing of these, so each error has that one cause.
    let sc = parse(&two_robots()).expect("two robots");
    assert_eq!(sc.name, "bad", "the name defaults to the file stem");
    assert_eq!(sc.robots.len(), 2);
    parse(&with(
        "name = \"x\"\ndt = 0.1\n\n[planner]\nsamples = 10\n\n[sim]\naccel = 1",
    ))
    .expect("with every table");
}

#[test]
fn unknown_keys_are_refused_where_they_are() {
    // The text, the key that is unknown, and a needle of its line.
    for (text, key, needle) in [
        (with("name = \"x\"\nbogus = 1"), "bogus", "bogus"),
        (with("[planner]\nsampels = 10"), "sampels", "sampels"),
        (with("[sim]\nturn_acel = 1.0"), "turn_acel", "turn_acel"),
        (
            two_robots().replacen(
                "max_speed = 1.0\n",
                "max_speed = 1.0\ncolour = \"red\"\n",
                1,
            ),
            "colour",
            "colour",
        ),
        (
            robot_a("{ radius = 0.3, colour = 1 }", LINE_A),
            "colour",
            "colour",
        ),
        (
            robot_a(DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]], speed = 1 }"),
            "speed",
            "speed = 1 }",
        ),
        (
            robot_a(
                DISC,
                "{ start = [0.0, 0.0], heading = 0, segments = [{ line = 1.0, curve = 2 }] }",
            ),
            "curve",
            "curve",
        ),
        (with("\"quoted key\" = 1"), "\"quoted key\"", "quoted key"),
    ] {
        let e = refused(&text);
        assert_eq!(e.line, line_of(&text, needle), "{e}");
        let bare = key.trim_matches('"');
        assert!(
            e.message.contains(&format!("unknown field `{bare}`")),
            "{e}"
        );
        // The key is the unknown one itself, not the key before it on its line.
        assert_eq!(e.key, key, "{e}");
    }
    // The message lists what is allowed there.
    let text = two_robots().replacen("max_speed = 1.0\n", "max_speed = 1.0\ncolour = 1\n", 1);
    let e = refused(&text);
    assert!(
        e.message.contains("max_speed") && e.message.contains("footprint"),
        "{e}"
    );
}

#[test]
fn a_toml_syntax_error_has_its_line_and_column() {
    let text = with("name = \"x\"\ndt = 0.1\n[planner\nsamples = 10");
    let e = refused(&text);
    // `[planner` on line 3: the closing bracket is missing at column 9, the end of the line.
    assert_eq!((e.line, e.column), (3, 9), "{e}");
    assert!(e.message.contains("expected `]`"), "{e}");
}

#[test]
fn values_of_the_wrong_type_name_their_key() {
    for (text, needle, key) in [
        (
            with("[planner]\nsamples = 1e308"),
            "samples = 1e308",
            "samples",
        ),
        (with("[planner]\nseed = 1.5"), "seed = 1.5", "seed"),
        (
            with("[planner]\nallow_reverse = 1"),
            "allow_reverse",
            "allow_reverse",
        ),
        (with("dt = \"fast\""), "dt = ", "dt"),
        (with("name = 5"), "name = 5", "name"),
        (
            robot_at_speed("A", "\"fast\"", DISC, LINE_A) + &robot("B", DISC, LINE_B),
            "\"fast\"",
            "max_speed",
        ),
        (robot_a("{ radius = \"big\" }", LINE_A), "big", "radius"),
        (
            robot_a(DISC, "{ waypoints = [[0.0, 0.0], [5.0, \"x\"]] }"),
            "\"x\"",
            "waypoints",
        ),
    ] {
        let e = refused(&text);
        assert_eq!(e.line, line_of(&text, needle), "{e}");
        assert_eq!(e.key, key, "{e}");
        assert!(e.message.contains("invalid type"), "{e}");
    }
}

#[test]
fn the_robots_must_be_two_to_a_hundred_and_twenty_eight() {
    // None at all: about the whole file, so no line.
    let e = refused("name = \"empty\"\n");
    assert_eq!((e.line, e.key.as_str()), (0, "robots"), "{e}");
    assert!(e.message.contains("no [[robots]]"), "{e}");
    let one = robot("A", DISC, LINE_A);
    refused_at(&one, "[[robots]]", "robots", "at least two robots");
    // 129 robots on parallel lines 10 m apart.
    let mut text = String::from("name = \"crowd\"\n\n");
    for i in 0..129 {
        let y = 10.0 * i as f64;
        text += &robot(
            &format!("R{i}"),
            DISC,
            &format!("{{ waypoints = [[0.0, {y:.1}], [5.0, {y:.1}]] }}"),
        );
    }
    refused_at(
        &text,
        "[[robots]]",
        "robots",
        "129 robots given; paracord coordinates at most 128",
    );
    // 128 are fine.
    let cut = text.match_indices("[[robots]]").nth(128).unwrap().0;
    assert_eq!(parse(&text[..cut]).expect("128 robots").robots.len(), 128);
}

#[test]
fn robot_names_must_be_unique_and_usable() {
    let text = robot("A", DISC, LINE_A) + &robot("A", DISC, LINE_B);
    let e = refused(&text);
    assert_eq!(
        e.line,
        line_of(&text, "name = ") + 6,
        "the second name: {e}"
    );
    assert_eq!(e.key, "robots[1].name", "{e}");
    assert!(
        e.message
            .contains("the name \"A\" is already used by robots[0]"),
        "{e}"
    );
    // Surrounding whitespace is trimmed, so " A " is A again.
    let text = robot("A", DISC, LINE_A) + &robot(" A ", DISC, LINE_B);
    assert_eq!(refused(&text).key, "robots[1].name");
    for (name, what) in [
        ("", "non-empty"),
        ("   ", "non-empty"),
        ("A,B", "no commas or quotes"),
        ("A\\\"B", "no commas or quotes"),
        ("A\\nB", "must be printable: U+000A at byte 1"),
        ("A\\tB", "must be printable: U+0009"),
        ("A\\u202EB", "must be printable: U+202E"),
        ("A\\u200BB", "must be printable: U+200B"),
    ] {
        let text = robot(name, DISC, LINE_A) + &robot("B", DISC, LINE_B);
        refused_at(&text, "name = ", "robots[0].name", what);
    }
    // At most 32 bytes, counted in UTF-8.
    for name in ["R".repeat(33), "\u{20AC}".repeat(11)] {
        let text = robot(&name, DISC, LINE_A) + &robot("B", DISC, LINE_B);
        refused_at(
            &text,
            "name = ",
            "robots[0].name",
            "at most 32 bytes (UTF-8), this one has 33",
        );
    }
    let text = robot(&"R".repeat(32), DISC, LINE_A) + &robot("B", DISC, LINE_B);
    parse(&text).expect("a 32-byte name");
}

#[test]
fn the_scenario_name_must_be_printable_and_short() {
    refused_at(
        &with("name = \"a\\rb\""),
        "name = ",
        "name",
        "must be printable: U+000D",
    );
    let long = with(&format!("name = \"{}\"", "n".repeat(129)));
    refused_at(
        &long,
        "name = ",
        "name",
        "at most 128 bytes, this one has 129",
    );
    let sc = parse(&with(&format!("name = \"{}\"", "n".repeat(128)))).expect("128 bytes");
    assert_eq!(sc.name.len(), 128);
}

#[test]
fn paths_that_cannot_be_built_are_refused() {
    let wp = "robots[0].path (A).waypoints";
    for (path, needle, key, what) in [
        ("{ waypoints = [[0.0, 0.0]] }", "waypoints", wp, "at least two waypoints"),
        ("{ waypoints = [] }", "waypoints", wp, "at least two waypoints"),
        ("{ waypoints = [[0.0, 0.0], [0.0, 0.0], [5.0, 0.0]] }", "waypoints", wp, "waypoint 1 repeats waypoint 0"),
        ("{ waypoints = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]] }", "waypoints", wp, "turns by 90.0 degrees at waypoint 1"),
        ("{ waypoints = [[0.0, 0.0], [3.0, 0.0], [0.0, 0.0]], corner_radius = 0.5 }", "waypoints", wp, "doubles back"),
        (
            "{ waypoints = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], corner_radius = 2.0 }",
            "waypoints",
            wp,
            "need 2.0000 m but the segment is 1.0000 m long; use a smaller corner_radius",
        ),
        ("{ waypoints = [[0.0, 0.0], [5.0, 0.0, 1.0]] }", "waypoints", "robots[0].path (A).waypoints[1]", "a point is [x, y], exactly two numbers; 3 given"),
        ("{ waypoints = [[0.0], [5.0, 0.0]] }", "waypoints", "robots[0].path (A).waypoints[0]", "exactly two numbers; 1 given"),
        ("{ start = [0.0, 0.0, 0.0], heading = 0, segments = [{ line = 5.0 }] }", "start", "robots[0].path (A).start", "a point is [x, y]"),
        ("{ start = [0.0, 0.0], heading = 0, segments = [] }", "segments", "robots[0].path (A).segments", "at least one segment"),
        ("{ start = [0.0, 0.0], segments = [{ line = 5.0 }] }", "path = ", "robots[0].path (A)", "segments need start = [x, y] and heading"),
        ("{ waypoints = [[0.0, 0.0], [5.0, 0.0]], heading = 0 }", "path = ", "robots[0].path (A)", "start and heading belong to segments"),
        ("{ start = [0.0, 0.0], heading = 0, segments = [{ line = 5.0 }], corner_radius = 1 }", "path = ", "robots[0].path (A)", "corner_radius belongs to waypoints"),
        ("{ corner_radius = 1 }", "path = ", "robots[0].path (A)", "give either waypoints"),
        (
            "{ waypoints = [[0.0, 0.0], [5.0, 0.0]], start = [0.0, 0.0], heading = 0, segments = [{ line = 5.0 }] }",
            "path = ",
            "robots[0].path (A)",
            "give either waypoints",
        ),
        ("{ start = [0.0, 0.0], heading = 0, segments = [{ line = 1.0, radius = 1.0 }] }", "segments", "robots[0].path (A).segments[0]", "a segment is { line = LENGTH } or { radius = R, turn = DEGREES }"),
        ("{ start = [0.0, 0.0], heading = 0, segments = [{ radius = 1.0 }] }", "segments", "robots[0].path (A).segments[0]", "a segment is"),
        (
            "{ start = [0.0, 0.0], heading = 0, segments = [{ line = 600.0 }, { line = 600.0 }] }",
            "path = ",
            "robots[0].path (A)",
            "the path is 1200.0000 m long; a path is at most 1000 m long",
        ),
    ] {
        refused_at(&robot_a(DISC, path), needle, key, what);
    }
    // At most 64 segments.
    let segments = |n: usize| vec!["{ line = 1.0 }"; n].join(", ");
    let path = |n: usize| {
        format!(
            "{{ start = [0.0, 0.0], heading = 0, segments = [{}] }}",
            segments(n)
        )
    };
    refused_at(
        &robot_a(DISC, &path(65)),
        "segments",
        "robots[0].path (A).segments",
        "at most 64 segments",
    );
    parse(&robot_a(DISC, &path(64))).expect("64 segments");
}

#[test]
fn a_path_shorter_than_the_step_or_too_slow_to_drive_is_refused() {
    let text = format!(
        "[planner]\nstep = 0.5\n\n{}{}",
        robot("A", DISC, LINE_A),
        robot("B", DISC, "{ waypoints = [[0.0, 30.0], [0.2, 30.0]] }"),
    );
    refused_at(
        &text,
        "[0.2, 30.0]",
        "robots[1].path (B)",
        "shorter than planner.step = 0.5 m",
    );
    // A top speed in range that takes longer than a schedule may last.
    let text = robot_at_speed("A", "1e-300", DISC, LINE_A) + &robot("B", DISC, LINE_B);
    refused_at(
        &text,
        "max_speed = ",
        "robots[0].max_speed (A)",
        "a schedule lasts at most 100000 s",
    );
}

#[test]
fn footprints_must_be_one_shape() {
    let fp = "robots[0].footprint (A)";
    for (footprint, key, what) in [
        (
            "{ radius = 0.3, length = 1.0, width = 0.5 }",
            fp,
            "give exactly one shape",
        ),
        (
            "{ radius = 0.3, polygon = [[0.3, 0.0], [-0.2, 0.2], [-0.2, -0.2]] }",
            fp,
            "give exactly one shape",
        ),
        ("{}", fp, "give exactly one shape"),
        (
            "{ length = 1.0 }",
            fp,
            "a rectangle needs both length and width",
        ),
        (
            "{ width = 1.0 }",
            fp,
            "a rectangle needs both length and width",
        ),
        (
            "{ polygon = [[0.3, 0.0], [-0.2, 0.2, 0.0], [-0.2, -0.2]] }",
            "robots[0].footprint (A).polygon[1]",
            "a point is [x, y]",
        ),
    ] {
        refused_at(&robot_a(footprint, LINE_A), "footprint = ", key, what);
    }
    // Shapes the footprint itself refuses: too few vertices, not convex.
    for polygon in [
        "[[0.3, 0.0], [-0.2, 0.2]]",
        "[[1.0, 0.0], [0.0, 0.1], [-1.0, 0.0], [0.0, 1.0]]",
    ] {
        let e = refused(&robot_a(&format!("{{ polygon = {polygon} }}"), LINE_A));
        assert_eq!(e.key, fp, "{e}");
        assert_eq!(
            e.line,
            line_of(&robot_a(DISC, LINE_A), "footprint = "),
            "{e}"
        );
    }
}

#[test]
fn robots_that_collide_or_are_forbidden_at_their_ends_are_refused() {
    // C starts at (0.2, 0.3), on top of A at the origin: reported at C's table.
    let text = robot("A", DISC, LINE_A)
        + &robot("B", DISC, "{ waypoints = [[0.0, 10.0], [5.0, 10.0]] }")
        + &robot("C", DISC, "{ waypoints = [[0.2, 0.3], [0.2, -5.0]] }");
    let e = refused(&text);
    let third = text.match_indices("[[robots]]").nth(2).unwrap().0;
    assert_eq!(e.line, text[..third].lines().count() + 1, "{e}");
    assert_eq!(e.key, "robots", "{e}");
    assert!(
        e.message
            .contains("robots A and C are too close at their starts"),
        "{e}"
    );
    assert!(e.message.contains("move their starts apart"), "{e}");
    // B ends on top of where A ends.
    let text =
        robot("A", DISC, LINE_A) + &robot("B", DISC, "{ waypoints = [[5.2, 5.0], [5.2, 0.3]] }");
    let e = refused(&text);
    assert_eq!(e.key, "robots", "{e}");
    assert!(
        e.message
            .contains("robots A and B are too close at their goals"),
        "{e}"
    );
    // Apart, but so near a possible collision point that the start is forbidden.
    // B starts 3 m short of A's path, heading for it.
    let text = "[planner]\nu_max = 0.001\nd_star = 50\n\n".to_string()
        + &robot("A", DISC, LINE_A)
        + &robot("B", DISC, "{ waypoints = [[3.0, -3.0], [3.0, -1.0]] }");
    let e = refused(&text);
    assert_eq!(e.key, "robots", "{e}");
    assert!(
        e.message
            .contains("too near a possible collision point at their starts"),
        "{e}"
    );
}

#[test]
fn a_scenario_needing_too_much_memory_is_refused_at_the_key_that_sets_it() {
    let text = format!(
        "[planner]\nstep = 0.001\n\n{}{}{}{}",
        // Four 1000 m paths checked every millimetre, 2e6 grid points a robot: the samples
        // alone (the tables are laid out only where paths come near) pass the limit.
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [1000.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[0.0, 5.0], [1000.0, 5.0]] }"),
        robot("C", DISC, "{ waypoints = [[0.0, 10.0], [1000.0, 10.0]] }"),
        robot("D", DISC, "{ waypoints = [[0.0, 15.0], [1000.0, 15.0]] }"),
    );
    let e = refused_at(
        &text,
        "step = 0.001",
        "planner.step",
        "planning this would need about",
    );
    assert!(
        e.message
            .contains("use a larger planner.step or shorter paths"),
        "{e}"
    );
    let text = with("[planner]\nsamples = 1000000\nneighbours = 1000");
    refused_at(
        &text,
        "samples = ",
        "planner.samples",
        "use fewer planner.samples or planner.neighbours",
    );
}

#[test]
fn the_whole_file_is_refused_when_too_large_or_unreadable() {
    let big = format!("{}# {}\n", two_robots(), "x".repeat(1 << 20));
    let e = refused(&big);
    assert_eq!((e.line, e.key.as_str()), (0, ""), "{e}");
    assert!(e.message.contains("at most 1048576 bytes"), "{e}");
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-scenario.toml");
    let e = Scenario::load(&missing).expect_err("no such file");
    assert_eq!(e.file, missing);
    assert_eq!(e.line, 0, "{e}");
    assert!(e.message.contains("cannot read the file"), "{e}");
}

#[test]
fn a_key_given_twice_is_refused_at_its_second_place() {
    let text = with("dt = 0.1\nname = \"x\"\ndt = 0.2");
    let e = refused(&text);
    assert_eq!(e.line, 3, "{e}");
    assert_eq!(e.key, "dt", "{e}");
    assert!(e.message.contains("duplicate key"), "{e}");
}

/// Robot A with acceleration keys `extra` (one `key = value` per line) after its top speed.
fn robot_a_with(extra: &str) -> String {
    format!(
        "[[robots]]\nname = \"A\"\nmax_speed = 1.0\n{extra}\nfootprint = {DISC}\npath = {LINE_A}\n\n{}",
        robot("B", DISC, LINE_B)
    )
}

#[test]
fn acceleration_limits_must_be_finite_and_positive() {
    for bad in ["0.0", "-1.0", "nan", "inf", "-inf", "100.5"] {
        for key in ["max_accel", "max_decel"] {
            // max_decel needs max_accel: give a good one beside the bad max_decel.
            let extra = if key == "max_decel" {
                format!("max_accel = 0.5\nmax_decel = {bad}")
            } else {
                format!("max_accel = {bad}")
            };
            let text = robot_a_with(&extra);
            refused_at(
                &text,
                &format!("{key} = {bad}"),
                &format!("robots[0].{key} (A)"),
                "must be",
            );
        }
    }
    // max_decel alone would leave speeding up unlimited.
    let text = robot_a_with("max_decel = 0.5");
    refused_at(
        &text,
        "max_decel = 0.5",
        "robots[0].max_decel (A)",
        "needs max_accel",
    );
    // A limit so low that the robot never reaches its top speed on its path is fine.
    let sc = parse(&robot_a_with("max_accel = 0.01")).unwrap();
    assert_eq!(sc.robots[0].max_accel, Some(0.01));
    assert_eq!(
        sc.robots[0].max_decel,
        Some(0.01),
        "max_decel defaults to max_accel"
    );
    assert_eq!(
        sc.robots[1].max_accel, None,
        "without the keys, speeds may jump"
    );
    let sc = parse(&robot_a_with("max_accel = 2.0\nmax_decel = 100.0")).unwrap();
    assert_eq!(
        (sc.robots[0].max_accel, sc.robots[0].max_decel),
        (Some(2.0), Some(100.0))
    );
}
