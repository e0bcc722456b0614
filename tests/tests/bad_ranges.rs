//! `paracord plan` on numbers at and beyond the ends of their ranges. Each of
//! the first cases here panicked, aborted or hung before the ranges of
//! `paracord_shared::limits` were checked; now each is refused with the file, the line,
//! the key and the range. Every range end itself plans, and just outside each end is
//! refused.

mod common;

use common::{assert_has, refused_at, robot, robot_at_speed, two_robots, Case, DISC};
use paracord_tests::paracord;

#[test]
fn tiny_step_is_refused() {
    // Accepted, it would index past the pairwise tables (planner/src/space/pairs/).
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
    // Accepted, it would index past the pairwise tables (planner/src/space/pairs/).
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
    // Accepted, it would index past the pairwise tables (planner/src/space/pairs/).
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
    // Accepted, it would index past the pairwise tables (planner/src/space/pairs/).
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
    // Every number in range, but four 1000 m paths checked every millimetre: the pairwise
    // tables' samples alone would need about five gigabytes.
    let text = format!(
        "[planner]\nstep = 0.001\n\n{}{}{}{}",
        robot("A", DISC, "{ waypoints = [[0.0, 0.0], [1000.0, 0.0]] }"),
        robot("B", DISC, "{ waypoints = [[0.0, 5.0], [1000.0, 5.0]] }"),
        robot("C", DISC, "{ waypoints = [[0.0, 10.0], [1000.0, 10.0]] }"),
        robot("D", DISC, "{ waypoints = [[0.0, 15.0], [1000.0, 15.0]] }"),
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
