//! `paracord` flags out of their documented ranges: exit code 1 (never a panic), the flag
//! and its range named, nothing written; `--help` states the ranges. (`paracord-exec`,
//! `paracord-sim` and the flags `hil` and `demo` pass on to them: `bad_flags.rs`.)

mod common;

use common::{assert_has, two_robots, Case};
use paracord_tests::paracord;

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
        // In range, but for the roadmap, which the default method does not build.
        (
            vec!["--samples", "300"],
            "--samples is a setting of the roadmap, which only --method prm builds",
        ),
        (
            vec!["--method", "grid", "--neighbours", "5"],
            "--neighbours is a setting of the roadmap",
        ),
        (vec!["--roadmap"], "--roadmap is a setting of the roadmap"),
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
        "--method",
        "prm",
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
        (vec!["gen", "warehouse", "--robots", "129"], "--robots"),
        (
            vec!["hil", "config/paper-experiment.toml", "--rate", "0.01"],
            "--rate must be a finite number in [1, 1000] Hz",
        ),
        (
            vec!["hil", "config/paper-experiment.toml", "--time-limit", "0"],
            "--time-limit must be a finite number in (0, 86400] s",
        ),
        (
            vec!["hil", "config/paper-experiment.toml", "--time-limit", "NaN"],
            "--time-limit must be a finite number in (0, 86400] s",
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
            vec!["bench", "scale", "--robots", "129", "--json", json],
            "--robots must be an integer from 2 to 128",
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
