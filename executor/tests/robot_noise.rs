//! A robot's own noise from the runtime file (`[robots.NAME]`) is the noise its estimate
//! expects where its driver states none, and a table naming no robot of the schedule is
//! refused before the loop, naming the file's line. Two robots cross at the origin (see
//! `common::crossing_one_by_one`): R0 along +x, R1 along +y; both stand at their starts.

mod common;

use paracord_executor::control::{
    Config, ConfigError, Executor, NamedNoise, RobotName, RobotNoise,
};
use paracord_shared::geometry::Pose;
use paracord_shared::msg::{DriverStatus, Feedback, Mode};
use paracord_shared::wire::Schedule;

const PERIOD: u64 = 10_000_000;

fn own(name: &str, pose_sigma: Option<f64>, heading_sigma: Option<f64>) -> NamedNoise {
    let mut n = NamedNoise::default();
    n.push(RobotNoise {
        name: RobotName::new(name).unwrap(),
        pose_sigma,
        heading_sigma,
        line: 7,
    })
    .unwrap();
    n
}

/// A report of robot `robot` standing at its start, measured off by (`dx`, `dy`) and
/// turned by `dtheta`, stating no noise.
fn report(sch: &Schedule, robot: u32, seq: u64, t: u64, dx: f64, dy: f64, dtheta: f64) -> Feedback {
    let path = &sch.paths[robot as usize];
    let on = path.pose(0.0);
    let mut fb = Feedback::at_start(robot, DriverStatus::Ok);
    fb.seq = seq;
    fb.time_ns = t;
    let pose = Pose::new(
        on.position + paracord_shared::geometry::vec2(dx, dy),
        on.heading + dtheta,
    );
    fb.set_pose(path, &pose, None);
    assert_eq!(fb.pose_sigma, 0.0, "the report states no noise");
    fb
}

/// Runs `cycles` cycles with R0 reported exactly and R1 by `r1(k, t)`; the executor after.
fn run(config: Config, cycles: u64, mut r1: impl FnMut(u64, u64) -> Feedback) -> Executor {
    let sch = common::crossing_one_by_one(2, 1.0);
    let mut exec = Executor::new(sch.boxed_copy(), config).unwrap();
    for k in 0..cycles {
        let t = 1_000_000_000 + k * PERIOD;
        let fb = [
            Some(report(&sch, 0, k + 1, t, 0.0, 0.0, 0.0)),
            Some(r1(k, t)),
        ];
        exec.cycle(t, &fb);
    }
    exec
}

#[test]
fn a_robot_with_a_noise_of_its_own_is_estimated_with_it() {
    let sch = common::crossing_one_by_one(2, 1.0);
    // R1's reports carry 4 cm of white noise on each axis (a fixed pseudo-random draw).
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut draws = Vec::new();
    for _ in 0..600 {
        let mut gauss = || {
            // Sum of 12 uniforms less 6: about standard normal.
            (0..12)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        draws.push((0.04 * gauss(), 0.04 * gauss()));
    }
    let noisy = |k: u64, t: u64| {
        let (dx, dy) = draws[k as usize];
        report(&sch, 1, k + 1, t, dx, dy, 0.0)
    };
    // The fleet's 5 mm: R1's reports do not fit it, and R1 is taken for lost.
    let fleet = Config {
        pose_sigma: 0.005,
        ..Config::default()
    };
    let exec = run(fleet, 600, noisy);
    let seen = exec.innovations(1);
    assert!(seen.lost >= 1 && seen.outliers > 100, "{seen:?}");
    // Its own 4 cm: fused, as noise of that size (mean NIS about 2), and the exact R0
    // keeps the fleet's.
    let config = Config {
        robots: own("R1", Some(0.04), None),
        ..fleet
    };
    let exec = run(config, 600, noisy);
    let seen = exec.innovations(1);
    assert_eq!(seen.lost, 0, "{seen:?}");
    assert!(seen.outliers < 6, "{seen:?}");
    assert!((1.0..3.5).contains(&seen.mean_nis()), "{seen:?}");
    assert!(exec.innovations(0).accepted > 500);
}

#[test]
fn a_robots_own_heading_noise_widens_only_its_heading_check() {
    let sch = common::crossing_one_by_one(2, 1.0);
    // R1 reported turned 0.7 rad: beyond the 0.5 rad heading tolerance by more than
    // 3 x the fleet's 0.05 rad, within it by 3 x its own 0.2 rad.
    let turned = |k: u64, t: u64| report(&sch, 1, k + 1, t, 0.0, 0.0, 0.7);
    let exec = run(Config::default(), 50, turned);
    let mode = Mode::from_code(exec.output().status.mode).unwrap();
    assert_eq!(
        mode,
        Mode::Slow,
        "off path by its heading with the fleet's noise"
    );
    let config = Config {
        robots: own("R1", None, Some(0.2)),
        ..Config::default()
    };
    let exec = run(config, 50, turned);
    let mode = Mode::from_code(exec.output().status.mode).unwrap();
    assert_eq!(mode, Mode::Run, "its own heading noise covers the error");
}

#[test]
fn a_table_naming_no_robot_of_the_schedule_is_refused_with_its_line() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let config = Config {
        robots: own("ZZ", Some(0.02), None),
        ..Config::default()
    };
    let e = Executor::new(sch.boxed_copy(), config)
        .err()
        .expect("refused");
    assert!(
        matches!(e, ConfigError::UnknownRobot { line: 7, .. }),
        "{e:?}"
    );
    let text = e.in_file(Some(std::path::Path::new("exec.toml")), &["R0", "R1"]);
    assert_eq!(
        text,
        "exec.toml:7: executor configuration: robots.ZZ: the schedule has no robot named ZZ; name one of its robots or remove the table (its robots are R0, R1)"
    );
}
