//! The errors of the executor's TOML files (`paracord_executor::input`) in process: a
//! [`ParseError`] names the file, line and column (in characters), the entry, the key of
//! the line a TOML error points at and a hint, each problem says what is wrong, a file
//! that cannot be read (missing, a folder, not UTF-8) is a [`LoadError`] naming it, and
//! offsets anywhere (past the end, inside a character) never panic.

use std::path::Path;

use paracord_executor::control::{out_of_range, range_of, ConfigError};
use paracord_executor::input::{LoadError, ParseError, Problem};
use paracord_executor::{faults, settings};

fn file() -> &'static Path {
    Path::new("f.toml")
}

/// The byte offset of the first `what` in `text`.
fn offset(text: &str, what: &str) -> usize {
    text.find(what)
        .unwrap_or_else(|| panic!("{what:?} not in {text:?}"))
}

#[test]
fn a_parse_error_names_the_file_the_line_and_column_the_entry_and_a_hint() {
    let text = "name = \"x\"\n[[fault]]\nkind = \"warp\"\n";
    let at = offset(text, "warp");
    let e = ParseError::at(file(), text, Some(at), Problem::UnknownKind("warp".into()));
    assert_eq!((e.line, e.column), (Some(3), Some(9)));
    assert_eq!(
        (e.entry.as_deref(), e.key.as_deref(), e.hint),
        (None, None, None)
    );
    let kinds = "stall, delay, dropout, noise, slow, kill-driver, kill-executor, jitter, overspeed, ignore-hold, drift, pose-jump, odometry-bias";
    assert_eq!(
        e.to_string(),
        format!("f.toml:3:9: unknown kind \"warp\": one of {kinds}")
    );
    // About a whole entry: its line only, the entry named, with advice.
    let e = e
        .line_only()
        .in_entry("fault[0]".into())
        .of_key("fault.kind")
        .with_hint("see config/faults/README.md");
    assert_eq!(
        e.to_string(),
        format!("f.toml:3: fault[0]: unknown kind \"warp\": one of {kinds}: see config/faults/README.md")
    );
    assert_eq!(e.key.as_deref(), Some("fault.kind"));
    // Nowhere in particular: the file alone.
    let e = ParseError::at(file(), text, None, Problem::Triggers);
    assert_eq!((e.line, e.column), (None, None));
    assert_eq!(
        e.to_string(),
        "f.toml: give at most one of at_time, at_plan_time, at_position"
    );
    // Columns count characters: "é" is two bytes, one column.
    let text = "é = 1\nab = é2\n";
    let e = ParseError::at(file(), text, Some(offset(text, "é2")), Problem::Triggers);
    assert_eq!((e.line, e.column), (Some(2), Some(6)));
    let e = ParseError::at(file(), text, Some(offset(text, "2\n")), Problem::Triggers);
    assert_eq!((e.line, e.column), (Some(2), Some(7)));
}

#[test]
fn offsets_past_the_end_or_inside_a_character_give_a_position_and_never_panic() {
    let text = "é = 1\nab = é2\n";
    for at in [0, 1, 3, text.len(), text.len() + 1, usize::MAX] {
        let e = ParseError::at(file(), text, Some(at), Problem::Triggers);
        assert!(
            e.line.is_some_and(|l| l >= 1) && e.column.is_some_and(|c| c >= 1),
            "offset {at}: {e:?}"
        );
        assert!(e.to_string().starts_with("f.toml:"), "offset {at}: {e}");
    }
    // Past the end: the end of the text, the line after its last newline.
    let e = ParseError::at(file(), text, Some(usize::MAX), Problem::Triggers);
    assert_eq!((e.line, e.column), (Some(3), Some(1)));
    let e = ParseError::at(file(), "", Some(5), Problem::Triggers);
    assert_eq!((e.line, e.column), (Some(1), Some(1)));
}

#[test]
fn every_problem_says_what_is_wrong() {
    let (lo, hi) = (
        paracord_executor::runner::PRIORITY.start(),
        paracord_executor::runner::PRIORITY.end(),
    );
    let (range, unit) = range_of("rate_hz").expect("rate_hz has a range");
    let rate = out_of_range("rate_hz", 0.0, range, unit).expect("0 Hz is out of range");
    let cases: Vec<(Problem, String)> = vec![
        (
            Problem::OutOfRange(rate),
            format!("rate_hz = 0 is out of range {range} Hz"),
        ),
        (
            Problem::Priority(150),
            format!("realtime.priority = 150 is out of range [{lo}, {hi}] (SCHED_FIFO)"),
        ),
        (
            Problem::Cpu {
                value: 7,
                why: "not a CPU this process may run on".into(),
            },
            "realtime.cpu = 7: not a CPU this process may run on".into(),
        ),
        (
            Problem::Config(ConfigError::EmptySchedule),
            "executor configuration: the schedule is empty".into(),
        ),
        (
            Problem::Missing {
                kind: "stall".into(),
                key: "duration",
            },
            "kind = \"stall\" needs duration".into(),
        ),
        (
            Problem::Unexpected {
                kind: "stall".into(),
                key: "rate",
            },
            "kind = \"stall\" takes no rate".into(),
        ),
        (
            Problem::NeedsRobot {
                kind: "stall".into(),
            },
            "kind = \"stall\" needs robot = NAME".into(),
        ),
        (
            Problem::DriftNeedsOne,
            "kind = \"drift\" needs exactly one of offset (m) and rate (m/s)".into(),
        ),
        (
            Problem::Robot("-1".into()),
            format!(
                "robot = -1 must be an index 0 to {} or a robot's name (1 to {} bytes, no control characters)",
                paracord_shared::MAX_ROBOTS - 1,
                paracord_shared::wire::MAX_NAME
            ),
        ),
        (
            Problem::UnknownRobot {
                robot: "R9".into(),
                names: "A1, A2, A3".into(),
            },
            "robot = R9 is no robot of this schedule: its robots are A1, A2, A3 (or an index 0 to 2)"
                .into(),
        ),
        (
            Problem::Invalid {
                key: "odom_to_world".into(),
                why: "not three numbers".into(),
            },
            "odom_to_world: not three numbers".into(),
        ),
    ];
    for (problem, want) in cases {
        let e = ParseError::at(file(), "", None, problem.clone());
        assert_eq!(e.to_string(), format!("f.toml: {want}"), "{problem:?}");
    }
}

#[test]
fn a_toml_error_names_the_key_of_its_line_unless_its_message_does() {
    // A value of the wrong type, in a table: the dotted key, at the value.
    let text = "rate_hz = 100\n\n[realtime]\ncpu = \"x\"\n";
    let e = settings::parse(text, file()).expect_err("a string for a CPU");
    assert!(matches!(*e.problem, Problem::Toml(_)), "{e:?}");
    assert_eq!(e.key.as_deref(), Some("realtime.cpu"));
    assert_eq!((e.line, e.column), (Some(4), Some(7)));
    assert!(
        e.to_string().starts_with("f.toml:4:7: realtime.cpu: "),
        "{e}"
    );
    // An unknown key: the message names it, and it is not said twice.
    let e = settings::parse("bogus = 1\n", file()).expect_err("an unknown key");
    let text = e.to_string();
    assert!(
        text.starts_with("f.toml:1:1: ") && text.contains("bogus"),
        "{text}"
    );
    assert_eq!(text.matches("bogus").count(), 1, "{text}");
    // Not TOML at all, straight from the parser: the key of the line it points at.
    let text = "a = 1\n[t]\nb = = 2\n";
    let toml_error = toml::from_str::<toml::Table>(text).expect_err("not TOML");
    let e = ParseError::toml(file(), text, toml_error);
    assert_eq!(e.line, Some(3));
    assert_eq!(e.key.as_deref(), Some("t.b"));
    // A line whose key is quoted (not a bare key) names none.
    let text = "\"a b\" = = 1\n";
    let toml_error = toml::from_str::<toml::Table>(text).expect_err("not TOML");
    let e = ParseError::toml(file(), text, toml_error);
    assert_eq!((e.line, e.key.as_deref()), (Some(1), None));
}

#[test]
fn every_kind_the_unknown_kind_message_lists_is_a_fault_kind() {
    let e = faults::parse("[[fault]]\nkind = \"warp\"\n", file()).expect_err("no such kind");
    assert!(
        matches!(&*e.problem, Problem::UnknownKind(k) if k == "warp"),
        "{e:?}"
    );
    let message = e.to_string();
    let list = message
        .split("one of ")
        .nth(1)
        .unwrap_or_else(|| panic!("no list in {message}"));
    let kinds: Vec<&str> = list.split(", ").collect();
    assert!(kinds.len() >= 13, "{kinds:?}");
    for kind in kinds {
        // The kind alone may lack its parameters or a robot, but it is a kind.
        let r = faults::parse(&format!("[[fault]]\nkind = \"{kind}\"\n"), file());
        if let Err(e) = r {
            assert!(
                !matches!(*e.problem, Problem::UnknownKind(_)),
                "{kind} is listed but unknown: {e}"
            );
        }
    }
}

#[test]
fn a_file_that_cannot_be_read_is_a_load_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    let not_utf8 = dir.path().join("latin1.toml");
    std::fs::write(&not_utf8, b"name = \"caf\xe9\"\n").unwrap();
    for path in [&missing, &dir.path().to_path_buf(), &not_utf8] {
        for e in [
            settings::load(path).map(|_| ()).expect_err("unreadable"),
            faults::load(path).map(|_| ()).expect_err("unreadable"),
        ] {
            match &e {
                LoadError::Read { file, source } => {
                    assert_eq!(file, path);
                    assert_eq!(e.to_string(), format!("{}: cannot read", path.display()));
                    let why = std::error::Error::source(&e).map(|s| s.to_string());
                    assert_eq!(why, Some(source.to_string()));
                }
                other => panic!("{}: {other:?}", path.display()),
            }
        }
    }
    // Read, but not right: the parse error, as it is.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "rate_hz = 0\n").unwrap();
    match settings::load(&bad) {
        Err(LoadError::Parse(e)) => {
            assert_eq!(e.file, bad);
            assert_eq!((e.line, e.key.as_deref()), (Some(1), Some("rate_hz")));
            assert!(matches!(*e.problem, Problem::OutOfRange(_)), "{e:?}");
        }
        other => panic!("rate_hz = 0: {other:?}"),
    }
}
