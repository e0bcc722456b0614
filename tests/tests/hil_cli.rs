//! `paracord hil --time-limit`: a plan found within the limit runs, and when the limit cut
//! nothing short it is the very plan of a run without it (the same trace hash).

use paracord_tests::paracord;

/// The run's stdout, after checking that it exited 0.
fn hil(extra: &[&str]) -> String {
    let mut args = vec!["hil", "config/crossing-short.toml", "--method", "orders"];
    args.extend_from_slice(extra);
    let out = paracord(&args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn trace_hash(stdout: &str) -> &str {
    stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("trace hash "))
        .unwrap_or_else(|| panic!("no trace hash in\n{stdout}"))
}

#[test]
fn a_time_limit_that_cuts_nothing_runs_the_same_plan() {
    let free = hil(&[]);
    // Two robots plan in well under a second: 600 s cuts nothing on any machine.
    let limited = hil(&["--time-limit", "600"]);
    for out in [&free, &limited] {
        assert!(
            out.contains("planned crossing-short (2 robots, orders) in "),
            "{out}"
        );
        assert!(out.contains("all properties held"), "{out}");
    }
    assert!(!limited.contains("cut short"), "{limited}");
    assert_eq!(trace_hash(&free), trace_hash(&limited));
}

/// A fault aimed at a robot the scenario does not have did nothing, and hil printed "all
/// properties held": it is refused, naming the file, the line, the key and the robots.
#[test]
fn a_fault_aimed_at_no_robot_of_the_scenario_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (robot, shown) in [
        ("99", "robot = 99"),
        ("\"ZZ\"", "robot = \"ZZ\""),
        ("2", "robot = 2"),
    ] {
        let path = dir.path().join("f.toml");
        std::fs::write(
            &path,
            format!("name = \"x\"\n[[fault]]\nkind = \"stall\"\nrobot = {robot}\nduration = 3\n"),
        )
        .unwrap();
        let out = paracord(&[
            "hil",
            "config/crossing-short.toml",
            "--faults",
            path.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "robot = {robot}: {stderr}");
        let want =
            format!("f.toml:4:9: fault[0]: {shown} is no robot of this schedule: its robots are");
        assert!(stderr.contains(&want), "robot = {robot}: {stderr}");
    }
}

#[test]
fn a_runtime_file_giving_noise_to_no_robot_of_the_scenario_is_refused_before_planning() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    std::fs::write(&path, "rate_hz = 100\n[robots.ZZ]\npose_sigma = 0.02\n").unwrap();
    let out = paracord(&[
        "hil",
        "config/crossing-short.toml",
        "--config",
        path.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "exec.toml:2: executor configuration: robots.ZZ: the schedule has no robot named ZZ"
        ) && stderr.contains("(its robots are A1, A2)")
            && !stderr.contains("planning"),
        "{stderr}"
    );
    // The same table for a robot it has runs.
    std::fs::write(&path, "rate_hz = 100\n[robots.A2]\npose_sigma = 0.02\n").unwrap();
    let out = paracord(&[
        "hil",
        "config/crossing-short.toml",
        "--config",
        path.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
