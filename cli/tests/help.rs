//! `paracord --help` lists what the command does, and the flags of `demo --ros2` are
//! refused without `--ros2`. (Being an integration test, this also has `cargo test` build
//! the `paracord` binary, which the cross-process tests in `tests/` run.)

use std::process::Command;

const PARACORD: &str = env!("CARGO_BIN_EXE_paracord");

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(PARACORD)
        .args(args)
        .output()
        .expect("run paracord");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn help_lists_every_subcommand_and_benchmark() {
    let (code, out, _) = run(&["--help"]);
    assert_eq!(code, 0);
    for w in [
        "plan",
        "report",
        "publish",
        "demo",
        "hil",
        "experiment",
        "gen",
        "bench",
        "cell",
    ] {
        assert!(out.contains(w), "--help lacks {w}:\n{out}");
    }
    let (code, out, _) = run(&["bench", "--help"]);
    assert_eq!(code, 0);
    for w in ["planner", "methods", "scale", "tracking", "latency", "ros2"] {
        assert!(out.contains(w), "bench --help lacks {w}:\n{out}");
    }
    let (code, out, _) = run(&["demo", "--help"]);
    assert_eq!(code, 0);
    for w in ["--ros2", "--domain-id", "--robot-netns", "--robot-args"] {
        assert!(out.contains(w), "demo --help lacks {w}:\n{out}");
    }
}

#[test]
fn the_ros2_flags_of_demo_need_ros2() {
    for flags in [
        vec!["--domain-id", "3"],
        vec!["--robot-netns", "x"],
        vec!["--robot-args=--delay 0.05"],
    ] {
        let mut args = vec!["demo", "config/paper-experiment.toml"];
        args.extend(flags.iter().copied());
        let (code, _, err) = run(&args);
        assert_ne!(code, 0, "{flags:?} was accepted");
        assert!(err.contains("--ros2"), "{flags:?}: {err}");
    }
}

#[test]
fn bench_methods_runs_side_by_side_and_refuses_what_it_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("methods.json");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let file = format!("{root}/config/crossing-short.toml");
    let (code, out, err) = run(&[
        "bench",
        "methods",
        &file,
        "--methods",
        "fcfs,orders",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for w in ["crossing-short", "fcfs", "orders", "(bound)", "yes"] {
        assert!(out.contains(w), "the table lacks {w}:\n{out}");
    }
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(runs[0]["results"].as_array().unwrap().len(), 2);
    for (args, what) in [
        (vec!["--gen", "nope:4"], "no layout"),
        (vec!["--gen", "star"], "LAYOUT:ROBOTS"),
        (vec!["--gen", "star:129"], "2 to 128"),
        (vec!["--methods", "fastest"], "no method"),
        (vec!["--seeds", "0"], "seeds"),
    ] {
        let mut a = vec!["bench", "methods"];
        a.extend(args.iter().copied());
        let (code, _, err) = run(&a);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
    }
}
