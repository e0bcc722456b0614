//! `paracord-exec`, `paracord-sim` and the flags `paracord hil` and `paracord demo` pass on
//! to them, with numbers out of their documented ranges: every case must exit
//! non-zero at once (never a panic, never a wait), naming the flag (or the file, line and
//! key) and the range. Each case waits for a schedule that never comes with a long
//! timeout, so a flag that slipped through shows as a process still running after 30 s.

use std::process::ExitStatus;
use std::time::Duration;

use paracord_tests::Proc;

/// How long a refused case may take to exit: far more than it needs.
const EXIT_WITHIN: Duration = Duration::from_secs(30);

/// A fleet name no other test (or test run) uses.
fn fleet(name: &str) -> String {
    format!("t-flags-{name}-{}", std::process::id())
}

/// Runs `proc` to its exit (at most [`EXIT_WITHIN`]) and returns its status and stderr.
fn finish(mut proc: Proc) -> (ExitStatus, String) {
    let status = proc.expect_exit(EXIT_WITHIN);
    proc.drain();
    (status, proc.stderr())
}

fn expect_refused(what: &str, status: ExitStatus, stderr: &str, wants: &[&str]) {
    assert!(!stderr.contains("panicked"), "{what}: panicked:\n{stderr}");
    assert_eq!(status.code(), Some(1), "{what}: {status}\n{stderr}");
    for w in wants {
        assert!(stderr.contains(w), "{what}: stderr lacks {w:?}:\n{stderr}");
    }
}

#[test]
fn paracord_exec_refuses_flags_out_of_range() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["--cpu", "1024"], &["--cpu", "1024", "not a CPU"]),
        (&["--cpu", "99999999999999999999"], &["--cpu"]),
        (&["--rate", "0.01"], &["--rate", "[1, 1000] Hz"]),
        (&["--rate", "1e-300"], &["--rate", "[1, 1000] Hz"]),
        (&["--rate", "1001"], &["--rate", "[1, 1000] Hz"]),
        (&["--rate", "nan"], &["--rate"]),
        (&["--priority", "0"], &["--priority"]),
        (&["--priority", "100"], &["--priority"]),
        (
            &["--lag-tolerance", "1e308"],
            &["--lag-tolerance", "(0, 10] m"],
        ),
        (
            &["--feedback-timeout", "1e308"],
            &["--feedback-timeout", "[0.002, 10] s"],
        ),
        (
            &["--driver-timeout", "1e308"],
            &["--driver-timeout", "(0, 86400] s"],
        ),
        (
            &["--driver-timeout=-1"],
            &["--driver-timeout", "(0, 86400] s"],
        ),
        (
            &["--max-seconds", "1e308"],
            &["--max-seconds", "(0, 86400] s"],
        ),
        (&["--max-seconds", "inf"], &["--max-seconds"]),
    ];
    for (i, (flags, wants)) in cases.iter().enumerate() {
        let f = fleet(&format!("exec{i}"));
        let mut args = vec!["--fleet", f.as_str(), "--schedule-timeout", "600"];
        args.extend_from_slice(flags);
        let what = format!("paracord-exec {}", flags.join(" "));
        let (status, stderr) = finish(Proc::exec(&what, &args));
        expect_refused(&what, status, &stderr, wants);
    }
    for t in ["1e308", "0", "-0", "nan"] {
        let f = fleet("exec-timeout");
        let flag = format!("--schedule-timeout={t}");
        let what = format!("paracord-exec {flag}");
        let (status, stderr) = finish(Proc::exec(&what, &["--fleet", &f, &flag]));
        expect_refused(
            &what,
            status,
            &stderr,
            &["--schedule-timeout", "(0, 86400] s"],
        );
    }
}

#[test]
fn paracord_exec_refuses_a_settings_file_out_of_range() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let cases = [
        (
            "gain = 2.0\nrate_hz = 0.01\n",
            ":2:11: rate_hz = 0.01 is out of range [1, 1000] Hz",
        ),
        ("rate_hz = 1e-300\n", ":1:11: rate_hz = 1e-300"),
        (
            "rate_hz = 100.0\nlag_tolerance = 1e308\n",
            ":2:17: lag_tolerance = 1e308 is out of range (0, 10] m",
        ),
        ("goal_tolerance = 1e308\n", ":1:18: goal_tolerance = 1e308"),
        (
            "lateral_tolerance = 1e308\n",
            ":1:21: lateral_tolerance = 1e308",
        ),
        (
            "feedback_timeout = 1e308\n",
            ":1:20: feedback_timeout = 1e308",
        ),
        ("[realtime]\ncpu = 1024\n", ":2:7: realtime.cpu = 1024"),
        (
            "[realtime]\npriority = 1000\n",
            ":2:12: realtime.priority = 1000",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("exec{i}.toml"));
        std::fs::write(&path, text).expect("write the settings");
        let f = fleet(&format!("settings{i}"));
        let file = path.to_str().expect("utf-8 path");
        let what = format!("paracord-exec --config {text:?}");
        let (status, stderr) = finish(Proc::exec(
            &what,
            &["--fleet", &f, "--schedule-timeout", "600", "--config", file],
        ));
        let want = format!("{}{want}", path.display());
        expect_refused(&what, status, &stderr, &[&want]);
    }
}

#[test]
fn paracord_sim_refuses_flags_out_of_range() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["--watchdog", "inf"], &["--watchdog", "(0, 5] s"]),
        (&["--watchdog", "1e308"], &["--watchdog", "(0, 5] s"]),
        (&["--watchdog", "10"], &["--watchdog", "(0, 5] s"]),
        (&["--watchdog", "0"], &["--watchdog"]),
        (&["--timeout", "1e308"], &["--timeout", "(0, 86400] s"]),
        (&["--rate", "0"], &["--rate", "[1, 1000] Hz"]),
        (&["--rate", "1e9"], &["--rate", "[1, 1000] Hz"]),
        (&["--delay", "1e308"], &["--delay", "[0, 10] s"]),
        (&["--noise", "1e308"], &["--noise"]),
        (&["--heading-noise", "100"], &["--heading-noise"]),
        (&["--accel", "1e308"], &["--accel", "(0, 100]"]),
        (&["--accel-time", "1e308"], &["--accel-time"]),
        (&["--max-turn-rate", "1e308"], &["--max-turn-rate"]),
        (&["--turn-accel", "1e308"], &["--turn-accel"]),
        (&["--initial-lateral", "-1e308"], &["--initial-lateral"]),
        (&["--initial-heading", "1e308"], &["--initial-heading"]),
        (&["--drift", "1"], &["--drift"]),
        (&["--odometry-bias", "1"], &["--odometry-bias"]),
        (
            &["--odometry-bias-angle", "1e308"],
            &["--odometry-bias-angle"],
        ),
        (&["--lag", "1e308"], &["--lag"]),
        (&["--speed-factor", "3"], &["--speed-factor"]),
        (&["--stall-at", "1e308"], &["--stall-at"]),
        (&["--stall-for", "-1"], &["--stall-for"]),
    ];
    for (i, (flags, wants)) in cases.iter().enumerate() {
        let f = fleet(&format!("sim{i}"));
        // FLAG=VALUE, so that negative values are values.
        let flag = flags.join("=");
        let mut args = vec!["--fleet", f.as_str(), "--robot", "A1", flag.as_str()];
        if flags[0] != "--timeout" {
            args.extend_from_slice(&["--timeout", "600"]);
        }
        let what = format!("paracord-sim {}", flags.join(" "));
        let (status, stderr) = finish(Proc::sim(&what, &args));
        expect_refused(&what, status, &stderr, wants);
    }
}

#[test]
fn fault_scripts_out_of_range_are_refused_naming_file_line_and_key() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let cases = [
        (
            "[[fault]]\nkind = \"noise\"\nsigma = 0.01\nat_time = 1e308\n",
            ":4:11: fault[0]: at_time = 1e308 is out of range [0, 86400] s",
        ),
        (
            "[[fault]]\nkind = \"stall\"\nrobot = 1\nduration = 1e308\n",
            ":4:12: fault[0]: duration = 1e308 is out of range [0, 86400] s",
        ),
        (
            "[[fault]]\nkind = \"stall\"\nrobot = 4000000000\nduration = 1\n",
            ":3:9: fault[0]: robot = 4000000000 must be an index 0 to 127",
        ),
        (
            "[[fault]]\nkind = \"slow\"\nrobot = 1\nat_plan_time = 1e300\nfactor = 0.5\n",
            ":4:16: fault[0]: at_plan_time = 1e300",
        ),
        (
            "[[fault]]\nkind = \"delay\"\nseconds = -1e-308\n",
            ":3:11: fault[0]: seconds = -1e-308 is out of range [0, 10] s",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("fault{i}.toml"));
        std::fs::write(&path, text).expect("write the script");
        let file = path.to_str().expect("utf-8 path");
        let want = format!("{}{want}", path.display());
        // The driver of a lockstep run reads its script before it waits for the schedule.
        let f = fleet(&format!("faults{i}"));
        let what = format!("paracord-sim --lockstep --faults {text:?}");
        let (status, stderr) = finish(Proc::sim(
            &what,
            &[
                "--fleet",
                &f,
                "--robot",
                "A1",
                "--lockstep",
                "--timeout",
                "600",
                "--faults",
                file,
            ],
        ));
        expect_refused(&what, status, &stderr, &[&want]);
        // `paracord hil` reads it before it plans.
        let what = format!("paracord hil --faults {text:?}");
        let (status, stderr) = finish(Proc::paracord(
            &what,
            &["hil", "config/paper-experiment.toml", "--faults", file],
        ));
        expect_refused(&what, status, &stderr, &[&want]);
    }
}

#[test]
fn paracord_hil_and_demo_refuse_a_rate_out_of_range() {
    for rate in ["0.01", "1e-300", "5000", "nan"] {
        for sub in ["hil", "demo"] {
            let what = format!("paracord {sub} --rate {rate}");
            let f = fleet(&format!("{sub}-rate"));
            let mut args = vec![sub, "config/paper-experiment.toml", "--rate", rate];
            if sub == "demo" {
                args.extend_from_slice(&["--fleet", &f]);
            }
            let (status, stderr) = finish(Proc::paracord(&what, &args));
            assert!(!stderr.contains("panicked"), "{what}: panicked:\n{stderr}");
            assert!(!status.success(), "{what}: {status}\n{stderr}");
            for w in ["--rate", "[1, 1000] Hz"] {
                assert!(stderr.contains(w), "{what}: stderr lacks {w:?}:\n{stderr}");
            }
        }
    }
}
