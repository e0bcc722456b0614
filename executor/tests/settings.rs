//! The shipped runtime file documents the defaults: loading it gives exactly the defaults.

use paracord_executor::control::Config;
use paracord_executor::runner::RtSettings;
use paracord_executor::settings::load;

#[test]
fn shipped_executor_toml_holds_the_defaults() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/runtime/executor.toml"
    ));
    let (config, rt) = load(path).unwrap();
    assert_eq!(config, Config::default());
    assert_eq!(rt, RtSettings::default());
}

#[test]
fn left_out_the_feedback_timeout_is_at_least_two_control_periods() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    std::fs::write(&path, "rate_hz = 5\n").unwrap();
    assert_eq!(load(&path).unwrap().0.feedback_timeout, 0.4);
    std::fs::write(&path, "rate_hz = 50\n").unwrap();
    assert_eq!(load(&path).unwrap().0.feedback_timeout, 0.1);
}

#[test]
fn bad_runtime_files_name_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    for (text, want) in [
        ("rate_hz = 100\nbogus = 1\n", ":2:1: unknown field `bogus`"),
        (
            "rate_hz = 5000\n",
            ":1:11: rate_hz = 5000 is out of range [1, 1000] Hz",
        ),
        ("[realtime]\nlock_memory = 3\n", ":2:"),
        ("rate_hz = \n", ":1:"),
        ("stop_time = 0\n", "stop_time"),
        ("lateral_tolerance = -1\n", "lateral_tolerance"),
        ("pose_sigma = 0\n", "pose_sigma"),
        ("uncertainty_k = -1\n", "uncertainty_k"),
        // In range, but below two control periods: refused, with the reason.
        (
            "rate_hz = 100\nfeedback_timeout = 0.01\n",
            ":2:20: executor configuration: feedback_timeout = 0.01 s is below 2 control periods at rate_hz = 100 Hz (0.02 s)",
        ),
        (
            "feedback_timeout = 0.1\nrate_hz = 10\n",
            ":1:20: executor configuration: feedback_timeout = 0.1 s is below 2 control periods at rate_hz = 10 Hz (0.2 s)",
        ),
    ] {
        let path = dir.path().join("exec.toml");
        std::fs::write(&path, text).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.contains("exec.toml") && e.contains(want),
            "{text:?} gave {e}"
        );
    }
}

/// Out of range is refused (`rate_hz = 0.01` would sleep through SIGINT, tolerances of
/// 1e308 mean nothing): every key out of its range is an error naming file, line and key.
#[test]
fn every_key_out_of_range_names_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    let mut cases: Vec<(String, String)> = vec![
        ("rate_hz = 0.01\n".into(), ":1:11: rate_hz = 0.01".into()),
        (
            "rate_hz = 1e-300\n".into(),
            ":1:11: rate_hz = 1e-300".into(),
        ),
        (
            "gain = 1.0\nlag_tolerance = 1e308\n".into(),
            ":2:17: lag_tolerance = 1e308 is out of range (0, 10] m".into(),
        ),
        (
            "feedback_timeout = 1e308\n".into(),
            ":1:20: feedback_timeout".into(),
        ),
        (
            "[realtime]\npriority = 0\n".into(),
            ":2:12: realtime.priority".into(),
        ),
        (
            "[realtime]\npriority = 100\n".into(),
            ":2:12: realtime.priority".into(),
        ),
        (
            "[realtime]\ncpu = 1024\n".into(),
            ":2:7: realtime.cpu = 1024".into(),
        ),
        (
            "[realtime]\ncpu = -1\n".into(),
            ":2:7: realtime.cpu = -1".into(),
        ),
        (
            "[realtime]\ncpu = 1e308\n".into(),
            ":2:7: realtime.cpu".into(),
        ),
        ("gain = \"nan\"\n".into(), ":1:8: gain".into()),
    ];
    for &(key, _, _) in paracord_executor::control::RANGES.iter() {
        for bad in ["1e308", "-1e308", "nan", "inf", "-inf"] {
            cases.push((
                format!("# comment\n{key} = {bad}\n"),
                format!(":2:{}: {key} = ", key.len() + 4),
            ));
        }
    }
    for (text, want) in cases {
        std::fs::write(&path, &text).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&path.display().to_string()) && e.contains(&want),
            "{text:?} gave {e}, wanted {want:?}"
        );
    }
}

#[test]
fn the_edges_of_every_range_load() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    for &(key, range, _) in paracord_executor::control::RANGES.iter() {
        let lo = if range.min_inclusive {
            range.min
        } else {
            range.min + 1e-9
        };
        // The timeout's least value is two periods at the highest rate.
        let rate = if key == "feedback_timeout" {
            "rate_hz = 1000.0\n"
        } else {
            ""
        };
        for x in [lo, range.max] {
            std::fs::write(&path, format!("{rate}{key} = {x:?}\n")).unwrap();
            load(&path).unwrap_or_else(|e| panic!("{key} = {x}: {e}"));
        }
    }
    let cpu = paracord_executor::runner::allowed_cpus()[0];
    std::fs::write(
        &path,
        format!("[realtime]\npriority = 1\ncpu = {cpu}\nlock_memory = true\n"),
    )
    .unwrap();
    let (_, rt) = load(&path).unwrap();
    assert_eq!((rt.priority, rt.cpu), (Some(1), Some(cpu)));
}

/// `[robots.NAME]` tables give a robot a noise of its own, each key in the fleet key's
/// range; bad ones name the file, the line and the key.
#[test]
fn a_robot_may_have_a_noise_of_its_own_and_bad_tables_name_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    std::fs::write(
        &path,
        "pose_sigma = 0.03\n[robots.A2]\npose_sigma = 0.01\n[robots.A1]\nheading_sigma = 0.2\n",
    )
    .unwrap();
    let config = load(&path).unwrap().0;
    let own: Vec<_> = config
        .robots
        .iter()
        .map(|r| (r.name.to_string(), r.pose_sigma, r.heading_sigma, r.line))
        .collect();
    assert_eq!(
        own,
        [
            ("A1".to_string(), None, Some(0.2), 4),
            ("A2".to_string(), Some(0.01), None, 2)
        ]
    );
    let long = "x".repeat(33);
    for (text, want) in [
        (
            "[robots.A1]\npose_sigma = 0\n".to_string(),
            ":2:14: robots.A1: pose_sigma = 0 is out of range".to_string(),
        ),
        (
            "[robots.A1]\nheading_sigma = 2\n".to_string(),
            ":2:17: robots.A1: heading_sigma = 2 is out of range".to_string(),
        ),
        (
            "[robots.A1]\npose_tau = 1\n".to_string(),
            ":2:1: unknown field `pose_tau`".to_string(),
        ),
        (
            format!("rate_hz = 100\n[robots.{long}]\npose_sigma = 0.01\n"),
            format!(":2: robots.{long}: a robot's name is at most 32 bytes"),
        ),
    ] {
        std::fs::write(&path, &text).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.contains("exec.toml") && e.contains(&want),
            "{text:?} gave {e}"
        );
    }
    let many: String = (0..33)
        .map(|k| format!("[robots.R{k}]\npose_sigma = 0.01\n"))
        .collect();
    std::fs::write(&path, many).unwrap();
    let e = load(&path).unwrap_err().to_string();
    assert!(e.contains("at most 32 robots"), "{e}");
}

/// The runtime file and the fault scripts carry an optional format `version`: 1 (or none)
/// is read, another is refused naming the file, its line and the key.
#[test]
fn a_format_version_other_than_the_one_read_is_refused_with_its_line() {
    use paracord_executor::faults;
    use paracord_executor::settings;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exec.toml");
    std::fs::write(&path, "version = 1\nrate_hz = 50\n").unwrap();
    assert_eq!(load(&path).unwrap().0.rate_hz, 50.0);
    std::fs::write(&path, "rate_hz = 50\nversion = 2\n").unwrap();
    let e = load(&path).unwrap_err().to_string();
    assert!(e.contains("exec.toml:2:"), "{e}");
    assert!(
        e.contains("version = 2: this paracord reads version 1"),
        "{e}"
    );
    assert_eq!(settings::VERSION, 1);
    let script = dir.path().join("f.toml");
    let text = "version = 1\n[[fault]]\nkind = \"stall\"\nrobot = 0\nduration = 1.0\n";
    assert_eq!(faults::parse(text, &script).unwrap().faults.len(), 1);
    let e = faults::parse("\n\nversion = 0\n", &script)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.toml:3:"), "{e}");
    assert!(
        e.contains("version = 0: this paracord reads version 1"),
        "{e}"
    );
}
