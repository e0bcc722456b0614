//! The documented ranges of the scenario's numbers ([`paracord_shared::limits`] and
//! `paracord_planner::scenario::ranges`, listed in `config/README.md`), each refused just
//! outside its ends and for NaN and infinities, naming the key and the range, and accepted
//! at its ends.

use super::*;

/// Each documented range of a number: the key, the TOML that sets it (`{}` for the
/// value), the needle of its line, the range as the message writes it, the values just
/// outside, and the ends (or values just inside) that must be accepted.
struct Case {
    key: &'static str,
    set: fn(&str) -> String,
    needle: &'static str,
    range: &'static str,
    outside: &'static [&'static str],
    inside: &'static [&'static str],
}

fn top(key: &'static str) -> impl Fn(&str) -> String {
    move |v| with(&format!("{key} = {v}"))
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            key: "dt",
            set: |v| top("dt")(v),
            needle: "dt = ",
            range: "[0.001, 10] s",
            outside: &["0.000999", "10.000001", "0", "-1"],
            inside: &["0.001", "10"],
        },
        Case {
            key: "planner.step",
            set: |v| with(&format!("[planner]\nstep = {v}")),
            needle: "step = ",
            range: "[0.001, 1] m",
            outside: &["0.000999", "1.000001", "1e-308"],
            inside: &["0.001", "1.0"],
        },
        Case {
            key: "planner.eta",
            set: |v| with(&format!("[planner]\neta = {v}")),
            needle: "eta = ",
            range: "(0, 1000000]",
            outside: &["0", "-1", "1000001"],
            inside: &["1e-9", "1e6"],
        },
        Case {
            key: "planner.d_star",
            set: |v| with(&format!("[planner]\nd_star = {v}")),
            needle: "d_star = ",
            range: "(0, 100] m",
            outside: &["0", "100.1"],
            inside: &["1e-9", "100"],
        },
        Case {
            key: "planner.u_max",
            set: |v| with(&format!("[planner]\nu_max = {v}")),
            needle: "u_max = ",
            range: "(0, 1000000]",
            outside: &["0", "1000001"],
            inside: &["1e-9", "1e6"],
        },
        Case {
            key: "planner.mu",
            set: |v| with(&format!("[planner]\nmu = {v}")),
            needle: "mu = ",
            range: "[0, 1000000]",
            outside: &["-0.000001", "1000001"],
            inside: &["0", "1e6"],
        },
        Case {
            key: "planner.margin",
            set: |v| with(&format!("[planner]\nmargin = {v}")),
            needle: "margin = ",
            range: "[0, 1] m",
            outside: &["-0.01", "1.01"],
            inside: &["0", "1"],
        },
        Case {
            key: "sim.accel",
            set: |v| with(&format!("[sim]\naccel = {v}")),
            needle: "accel = ",
            range: "(0, 100] m/s²",
            outside: &["0", "100.5"],
            inside: &["1e-9", "100"],
        },
        Case {
            key: "sim.max_turn_rate",
            set: |v| with(&format!("[sim]\nmax_turn_rate = {v}")),
            needle: "max_turn_rate = ",
            range: "(0, 100] rad/s",
            outside: &["0", "-1.0", "100.5"],
            inside: &["1e-9", "100"],
        },
        Case {
            key: "sim.turn_accel",
            set: |v| with(&format!("[sim]\nturn_accel = {v}")),
            needle: "turn_accel = ",
            range: "(0, 1000] rad/s²",
            outside: &["0", "1e9"],
            inside: &["1e-9", "1000"],
        },
        Case {
            key: "robots[0].max_speed (A)",
            set: |v| robot_at_speed("A", v, DISC, LINE_A) + &robot("B", DISC, LINE_B),
            needle: "max_speed = ",
            range: "(0, 10] m/s",
            outside: &["0", "-2.5", "10.001", "1e6", "1e300"],
            inside: &["0.001", "10"],
        },
        Case {
            key: "robots[0].footprint (A).radius",
            set: |v| robot_a(&format!("{{ radius = {v} }}"), LINE_A),
            needle: "radius = ",
            range: "(0, 10] m",
            outside: &["0", "-0.3", "10.5"],
            inside: &["0.01", "10"],
        },
        Case {
            key: "robots[0].footprint (A).length",
            set: |v| robot_a(&format!("{{ length = {v}, width = 0.5 }}"), LINE_A),
            needle: "length = ",
            range: "(0, 10] m",
            outside: &["0", "10.5"],
            inside: &["0.01", "10"],
        },
        Case {
            key: "robots[0].footprint (A).width",
            set: |v| robot_a(&format!("{{ length = 0.5, width = {v} }}"), LINE_A),
            needle: "width = ",
            range: "(0, 10] m",
            outside: &["0", "10.5"],
            inside: &["0.01", "10"],
        },
        Case {
            key: "robots[0].footprint (A).polygon[1].x",
            set: |v| {
                robot_a(
                    &format!("{{ polygon = [[0.3, 0.0], [{v}, 0.2], [-0.2, -0.2]] }}"),
                    LINE_A,
                )
            },
            needle: "polygon = ",
            range: "[-10, 10] m",
            outside: &["-10.01"],
            inside: &["-10"],
        },
        Case {
            key: "robots[0].path (A).waypoints[1].y",
            set: |v| robot_a(DISC, &format!("{{ waypoints = [[0.0, 0.0], [5.0, {v}]] }}")),
            needle: "waypoints = ",
            range: "[-10000, 10000] m",
            outside: &["10000.5", "9223372036854775807"],
            inside: &["100"],
        },
        Case {
            key: "robots[0].path (A).start.x",
            set: |v| {
                robot_a(
                    DISC,
                    &format!(
                        "{{ start = [{v}, 0.0], heading = 0, segments = [{{ line = 5.0 }}] }}"
                    ),
                )
            },
            needle: "start = ",
            range: "[-10000, 10000] m",
            outside: &["-10000.5"],
            inside: &["-10000"],
        },
        Case {
            key: "robots[0].path (A).heading",
            set: |v| {
                robot_a(
                    DISC,
                    &format!(
                        "{{ start = [0.0, 0.0], heading = {v}, segments = [{{ line = 5.0 }}] }}"
                    ),
                )
            },
            needle: "heading = ",
            range: "[-360, 360] degrees",
            outside: &["-360.5", "361"],
            inside: &["-360", "360"],
        },
        Case {
            key: "robots[0].path (A).corner_radius",
            set: |v| {
                robot_a(
                    DISC,
                    &format!("{{ waypoints = [[0.0, 0.0], [5.0, 0.0]], corner_radius = {v} }}"),
                )
            },
            needle: "corner_radius = ",
            range: "[0, 1000] m",
            outside: &["-0.1", "1000.5"],
            inside: &["0", "1000"],
        },
        Case {
            key: "robots[0].path (A).segments[0].line",
            set: |v| {
                robot_a(
                    DISC,
                    &format!(
                        "{{ start = [0.0, 0.0], heading = 0, segments = [{{ line = {v} }}] }}"
                    ),
                )
            },
            needle: "line = ",
            range: "(0, 1000] m",
            outside: &["0", "-1", "1000.5", "1e6", "1e308"],
            inside: &["0.5", "1000"],
        },
        Case {
            key: "robots[0].path (A).segments[1].radius",
            set: |v| {
                robot_a(DISC, &format!("{{ start = [0.0, 0.0], heading = 0, segments = [{{ line = 1.0 }}, {{ radius = {v}, turn = 10 }}] }}"))
            },
            needle: "turn = 10",
            range: "(0, 1000] m",
            outside: &["0", "1000.5"],
            inside: &["0.5", "1000"],
        },
    ]
}

#[test]
fn each_range_is_refused_outside_its_ends_and_for_nan_and_infinities() {
    for case in cases() {
        let outside = case.outside.iter().copied();
        let not_finite = ["nan", "inf", "-inf"].into_iter();
        for v in outside.chain(not_finite) {
            let text = (case.set)(v);
            let e = refused_at(&text, case.needle, case.key, "must be a finite number in ");
            assert!(e.message.contains(case.range), "{}: {v}: {e}", case.key);
        }
    }
    // The message shows what was written, exponential only when very large or small.
    let e = refused(&top("dt")("1e-308"));
    assert!(e.message.ends_with("got 1e-308"), "{e}");
    let e = refused(&top("dt")("nan"));
    assert!(e.message.ends_with("got NaN"), "{e}");
    let speed = cases()
        .into_iter()
        .find(|c| c.key.contains("max_speed"))
        .unwrap();
    let e = refused(&(speed.set)("-2.5"));
    assert!(e.message.ends_with("got -2.5"), "{e}");
}

#[test]
fn each_range_accepts_its_ends() {
    let mut refused = Vec::new();
    for case in cases() {
        for v in case.inside {
            if let Err(e) = parse(&(case.set)(v)) {
                refused.push(format!("{} = {v}: {e}", case.key));
            }
        }
    }
    assert!(
        refused.is_empty(),
        "refused in range:\n{}",
        refused.join("\n")
    );
}

#[test]
fn integer_keys_are_refused_outside_their_ranges() {
    for (head, key, range, needle) in [
        ("samples = -1", "planner.samples", "[0, 1000000]", "samples"),
        (
            "samples = 1000001",
            "planner.samples",
            "[0, 1000000]",
            "samples",
        ),
        (
            "samples = 9223372036854775807",
            "planner.samples",
            "[0, 1000000]",
            "samples",
        ),
        (
            "neighbours = 0",
            "planner.neighbours",
            "[1, 1000]",
            "neighbours",
        ),
        (
            "neighbours = 1001",
            "planner.neighbours",
            "[1, 1000]",
            "neighbours",
        ),
        (
            "seed = -1",
            "planner.seed",
            "[0, 9223372036854775807]",
            "seed",
        ),
    ] {
        let text = with(&format!("[planner]\n{head}"));
        let e = refused_at(&text, needle, key, "must be an integer in ");
        assert!(e.message.contains(range), "{e}");
        let got = head.split(" = ").nth(1).unwrap();
        assert!(e.message.ends_with(&format!("got {got}")), "{e}");
    }
    for head in [
        "samples = 0",
        "samples = 1000000",
        "neighbours = 1",
        "neighbours = 1000",
        "seed = 0",
        "seed = 9223372036854775807",
    ] {
        parse(&with(&format!("[planner]\n{head}"))).unwrap_or_else(|e| panic!("{head}: {e}"));
    }
}

#[test]
fn an_arc_turn_must_be_within_a_full_turn_either_way() {
    let arc = |turn: &str| {
        robot_a(DISC, &format!("{{ start = [0.0, 0.0], heading = 0, segments = [{{ line = 1.0 }}, {{ radius = 1.0, turn = {turn} }}] }}"))
    };
    for turn in ["0", "360.5", "-360.5", "1e300", "nan", "inf"] {
        refused_at(
            &arc(turn),
            "turn = ",
            "robots[0].path (A).segments[1].turn",
            "absolute value in (0, 360]",
        );
    }
    for turn in ["360", "-360", "0.5", "-90"] {
        parse(&arc(turn)).unwrap_or_else(|e| panic!("turn = {turn}: {e}"));
    }
}
