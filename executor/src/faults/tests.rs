//! The fault scripts' tests: every kind parses, every number out of range and every
//! misplaced key names the file, its line and the key, and the shipped scripts load.

use super::*;

fn one(body: &str) -> Result<Kind, String> {
    let text = format!("[[fault]]\n{body}\n");
    parse(&text, Path::new("f.toml"))
        .map(|s| s.faults[0].kind)
        .map_err(|e| e.to_string())
}

#[test]
fn the_new_kinds_parse() {
    assert_eq!(
        one("kind = \"overspeed\"\nrobot = 1\nfactor = 1.3"),
        Ok(Kind::Overspeed { factor: 1.3 })
    );
    assert_eq!(
        one("kind = \"ignore-hold\"\nrobot = 1\nduration = 3"),
        Ok(Kind::IgnoreHold { duration: 3.0 })
    );
    assert_eq!(
        one("kind = \"drift\"\nrate = -0.02"),
        Ok(Kind::Drift {
            offset: 0.0,
            rate: -0.02
        })
    );
    assert_eq!(
        one("kind = \"drift\"\noffset = 0.1"),
        Ok(Kind::Drift {
            offset: 0.1,
            rate: 0.0
        })
    );
    assert_eq!(
        one("kind = \"pose-jump\"\ndx = 0.3\ndy = -0.1"),
        Ok(Kind::PoseJump {
            dx: 0.3,
            dy: -0.1,
            duration: None
        })
    );
    assert_eq!(
        one("kind = \"pose-jump\"\ndx = 0.3\ndy = 0\nduration = 2"),
        Ok(Kind::PoseJump {
            dx: 0.3,
            dy: 0.0,
            duration: Some(2.0)
        })
    );
    assert_eq!(
        one("kind = \"noise\"\nsigma = 0.3\ntau = 0.5"),
        Ok(Kind::Noise {
            sigma: 0.3,
            tau: 0.5,
            stated: None
        })
    );
    assert_eq!(
        one("kind = \"noise\"\nsigma = 0.3\nstated = 0.02"),
        Ok(Kind::Noise {
            sigma: 0.3,
            tau: 0.0,
            stated: Some(0.02)
        })
    );
    assert_eq!(
        one("kind = \"report-rate\"\nhz = 10"),
        Ok(Kind::ReportRate { hz: 10.0 })
    );
    assert_eq!(
        one("kind = \"odometry-bias\"\nfraction = 0.02"),
        Ok(Kind::OdometryBias { fraction: 0.02 })
    );
}

#[test]
fn out_of_range_and_misplaced_parameters_name_the_file_and_line() {
    let cases = [
        (
            "kind = \"overspeed\"\nrobot = 1\nfactor = 1.0",
            "out of range (1, 2]",
        ),
        (
            "kind = \"overspeed\"\nrobot = 1\nfactor = 2.5",
            "out of range (1, 2]",
        ),
        ("kind = \"overspeed\"\nfactor = 1.2", "needs robot"),
        (
            "kind = \"ignore-hold\"\nrobot = 1\nduration = 61",
            "out of range [0, 60]",
        ),
        ("kind = \"drift\"\nrate = 0.3", "out of range [-0.2, 0.2]"),
        (
            "kind = \"drift\"\noffset = -0.6",
            "out of range [-0.5, 0.5]",
        ),
        (
            "kind = \"drift\"\noffset = 0.1\nrate = 0.01",
            "exactly one of offset",
        ),
        ("kind = \"drift\"", "exactly one of offset"),
        (
            "kind = \"pose-jump\"\ndx = 2.5\ndy = 0",
            "out of range [-2, 2]",
        ),
        ("kind = \"pose-jump\"\ndx = 0.1", "needs dy"),
        (
            "kind = \"odometry-bias\"\nfraction = 0.2",
            "out of range [0, 0.1]",
        ),
        ("kind = \"noise\"\nsigma = 0.31", "out of range [0, 0.3]"),
        (
            "kind = \"noise\"\nsigma = 0.01\ntau = -1",
            "tau = -1 is out of range [0, 60]",
        ),
        (
            "kind = \"report-rate\"\nhz = 0.5",
            "hz = 0.5 is out of range [1, 1000] Hz",
        ),
        ("kind = \"report-rate\"", "needs hz"),
        ("kind = \"stall\"\nrobot = 0\nduration = 1\ntau = 1", "tau"),
        (
            "kind = \"noise\"\nsigma = 0.01\nfactor = 2",
            "takes no factor",
        ),
    ];
    for (body, expected) in cases {
        let e = one(body).expect_err(body);
        assert!(
            e.starts_with("f.toml:") && e.contains(": fault[0]: "),
            "{body}: {e}"
        );
        assert!(e.contains(expected), "{body}: {e}");
    }
}

/// Triggers, durations and robot indices have upper bounds (at_time = 1e308 must not
/// run); every number out of range names the line and column of its key.
#[test]
fn out_of_range_triggers_durations_and_robots_name_the_key_and_its_line() {
    let cases = [
        (
            "kind = \"noise\"\nsigma = 0.01\nat_time = 1e308",
            "f.toml:4:11: fault[0]: at_time = 1e308 is out of range [0, 86400] s",
        ),
        (
            "kind = \"noise\"\nsigma = 0.01\nat_plan_time = 1e6",
            "f.toml:4:16: fault[0]: at_plan_time = 1000000 is out of range [0, 100000] s",
        ),
        (
            "kind = \"noise\"\nsigma = 0.01\nat_position = 1001",
            "f.toml:4:15: fault[0]: at_position = 1001 is out of range [0, 1000] m",
        ),
        (
            "kind = \"noise\"\nsigma = 0.01\nat_time = -0.0001",
            "at_time = -0.0001 is out of range",
        ),
        (
            "kind = \"noise\"\nsigma = nan",
            "f.toml:3:9: fault[0]: sigma = NaN is out of range [0, 0.3] m",
        ),
        (
            "kind = \"stall\"\nrobot = 1\nduration = 1e6",
            "f.toml:4:12: fault[0]: duration = 1000000 is out of range [0, 86400] s",
        ),
        (
            "kind = \"stall\"\nrobot = 128\nduration = 1",
            "f.toml:3:9: fault[0]: robot = 128 must be an index 0 to 127",
        ),
        (
            "kind = \"stall\"\nrobot = -1\nduration = 1",
            "robot = -1 must be",
        ),
        (
            "kind = \"stall\"\nrobot = 1e308\nduration = 1",
            "robot = 1e308 must be",
        ),
        (
            "kind = \"stall\"\nrobot = \"\"\nduration = 1",
            "robot = \"\" must be",
        ),
        (
            "kind = \"stall\"\nrobot = \"A\\nB\"\nduration = 1",
            "must be an index",
        ),
        (
            "kind = \"stall\"\nrobot = 1\nduration = \"nan\"",
            "f.toml:4:12: fault.duration: invalid type",
        ),
        (
            "kind = \"stall\"\nrobot = 1\nduration = 99999999999999999999999",
            "fault.duration: ",
        ),
        (
            "kind = \"noise\"\nsigma = 0.01\nfactor = 2",
            "f.toml:4:10: fault[0]: kind = \"noise\" takes no factor",
        ),
    ];
    for (body, expected) in cases {
        let e = one(body).expect_err(body);
        assert!(e.contains(expected), "{body}: {e}\nwanted {expected}");
    }
    assert_eq!(
        one("kind = \"stall\"\nrobot = 127\nduration = 86400\nat_position = 1000"),
        Ok(Kind::Stall { duration: 86400.0 })
    );
}

#[test]
fn a_drift_does_nothing_to_the_path_model() {
    let drift = Kind::Drift {
        offset: 0.0,
        rate: 0.02,
    };
    assert!(!drift.applies_to(Model::Path) && drift.applies_to(Model::Unicycle));
    assert!(Kind::PoseJump {
        dx: 0.3,
        dy: 0.0,
        duration: None
    }
    .applies_to(Model::Path));
}

#[test]
fn the_shipped_scripts_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/faults");
    let mut n = 0;
    for dir in [dir.clone(), dir.join("noise")] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                n += 1;
            }
        }
    }
    assert!(n >= 18, "{n} scripts");
}
