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
    for w in ["plan", "report", "publish", "demo", "hil", "gen", "bench"] {
        assert!(out.contains(w), "--help lacks {w}:\n{out}");
    }
    let (code, out, _) = run(&["bench", "--help"]);
    assert_eq!(code, 0);
    for w in ["planner", "scale", "tracking", "latency", "ros2"] {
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
