//! The two binaries as a user first meets them: `--help` that explains, and bad input
//! refused before anything waits, naming the flag or the file, line and key. (Being
//! integration tests, these also have `cargo test` build both binaries, which the
//! cross-process tests in `tests/` run.)

use std::process::Command;

fn run(bin: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin)
        .args(args)
        .output()
        .expect("run the binary");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const BRIDGE: &str = env!("CARGO_BIN_EXE_paracord-ros2");
const SIM: &str = env!("CARGO_BIN_EXE_paracord-ros2-sim");

#[test]
fn the_bridge_explains_its_topics_its_timeouts_and_its_domain() {
    let (code, out, _) = run(BRIDGE, &["--help"]);
    assert_eq!(code, 0);
    for w in [
        "/ROBOT/cmd_vel",
        "/ROBOT/odom",
        "ROS_DOMAIN_ID",
        "cmd_vel timeout",
        "--config",
    ] {
        assert!(out.contains(w), "--help lacks {w:?}:\n{out}");
    }
}

#[test]
fn the_bridge_refuses_a_bad_file_naming_its_line_and_key_before_it_waits() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("rate_hz = 5000\n", ":1:11", "rate_hz"),
        (
            "[robot.A1]\nnamespace = \"A1\"\n",
            ":2:",
            "robot.A1.namespace",
        ),
        ("[robot.A1]\npose_type = \"gps\"\n", ":2:", "pose_type"),
        ("domain_id = 233\n", ":1:", "domain_id"),
        ("colour = \"red\"\n", ":1:", "colour"),
    ];
    for (i, (text, at, key)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bridge{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let file = path.to_str().unwrap();
        // A fleet nobody serves: a file that passed would make it wait 600 s.
        let (code, _, err) = run(
            BRIDGE,
            &[
                "--fleet",
                "no-such-fleet",
                "--timeout",
                "600",
                "--config",
                file,
            ],
        );
        assert_eq!(code, 1, "{text:?}: exit code {code}\n{err}");
        assert!(
            err.contains(&format!("{file}{at}")) && err.contains(key),
            "{text:?}: {err}"
        );
    }
    let (code, _, err) = run(BRIDGE, &["--config", "/no/such/file.toml"]);
    assert_eq!(code, 1);
    assert!(err.contains("/no/such/file.toml: cannot read"), "{err}");
}

#[test]
fn both_refuse_flags_out_of_range_naming_the_flag() {
    for (bin, args, want) in [
        (BRIDGE, vec!["--domain-id", "233"], "--domain-id"),
        (BRIDGE, vec!["--rate", "0"], "--rate"),
        (BRIDGE, vec!["--pose-timeout", "11"], "--pose-timeout"),
        (BRIDGE, vec!["--pose-type", "gps"], "--pose-type"),
        (
            SIM,
            vec!["--robot", "A1", "--cmd-timeout", "9"],
            "--cmd-timeout",
        ),
        (SIM, vec!["--robot", "A1", "--accel", "0"], "--accel"),
        (SIM, vec!["--robot", "A1", "--delay", "11"], "--delay"),
        (SIM, vec![], "--robot"),
    ] {
        let (code, _, err) = run(bin, &args);
        assert_eq!(code, 1, "{args:?}: exit code {code}\n{err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
