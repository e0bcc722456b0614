//! The driver API in process (`paracord_executor::driver`), against a schedule offered on
//! a fleet of its own and the executor's ports: connecting to its robot (and refusing an
//! unknown robot, bytes that do not decode, a schedule that fails the check, no schedule at
//! all), taking only its own well-formed setpoints, the command it gives (the mode, the top
//! speed, the watchdog), and the reports it sends (along the path, a pose projected onto
//! the path, a stated noise, a fault that raises the alarm, a malformed pose). Fleet names
//! are unique per test and process.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use paracord_executor::driver::{Driver, DriverError, PoseSigma, DEFAULT_WATCHDOG};
use paracord_executor::transport::{ExecutorPorts, SchedulePublisher, TransportError};
use paracord_shared::body::Body;
use paracord_shared::geometry::{vec2, Pose};
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};
use paracord_shared::wire::{digest, Schedule, MAX_ENCODED};

const SECOND: u64 = 1_000_000_000;

/// True once `f` is, polling for up to `timeout`.
fn within(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < timeout {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    false
}

fn fleet(tag: &str) -> common::FleetName {
    common::FleetName::new("driver-api", tag)
}

/// The encoded bytes of `sch`.
fn bytes_of(sch: &Schedule) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = sch.encode_into(&mut buf).expect("encode the schedule");
    buf.truncate(n);
    buf
}

/// Sets `flag` when dropped (also when the test panics), so the serving thread ends.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// Runs `f` while `bytes` are on offer as the fleet's schedule (served from a thread of
/// its own, as `paracord publish` serves them).
fn offering<T>(fleet: &str, bytes: &[u8], f: impl FnOnce() -> T) -> T {
    let (stop, offered) = (AtomicBool::new(false), AtomicBool::new(false));
    std::thread::scope(|s| {
        let _stop = SetOnDrop(&stop);
        s.spawn(|| {
            let offer = SchedulePublisher::offer(fleet, bytes).expect("offer the schedule");
            offered.store(true, Ordering::SeqCst);
            while !stop.load(Ordering::SeqCst) {
                offer.serve();
                std::thread::sleep(Duration::from_millis(2));
            }
        });
        assert!(
            within(Duration::from_secs(5), || offered.load(Ordering::SeqCst)),
            "the schedule was never offered"
        );
        f()
    })
}

/// The error of connecting to `robot` of a fleet offering `bytes`.
fn refusal(tag: &str, bytes: &[u8], robot: &str) -> DriverError {
    let fleet = fleet(tag);
    offering(&fleet, bytes, || {
        match Driver::connect(&fleet, robot, Duration::from_secs(5)) {
            Ok(_) => panic!("{tag}: connected to {robot}"),
            Err(e) => e,
        }
    })
}

fn setpoint(robot: u32, seq: u64, velocity: f64, mode: Mode) -> Setpoint {
    Setpoint {
        seq,
        plan_time: 0.0,
        send_time_ns: 0,
        velocity,
        reference_s: 0.0,
        mode: mode as u32,
        robot,
        run_id: 0,
        schedule_id: 0,
    }
}

/// The executor's side: sends `r1` as R1's setpoint (R0 holds).
fn send(exec: &mut ExecutorPorts, seq: u64, r1: Setpoint) {
    let mut status = ExecutorStatus::initial(2);
    status.cycle = seq;
    exec.send(&[Setpoint::hold(0), r1], &status, seq);
}

/// The newest setpoint the driver takes within a second (`None`: none, or refused).
fn polled(driver: &mut Driver, now_ns: u64) -> Option<Setpoint> {
    polled_within(driver, now_ns, Duration::from_secs(1))
}

/// [`polled`] within `timeout`.
fn polled_within(driver: &mut Driver, now_ns: u64, timeout: Duration) -> Option<Setpoint> {
    let mut got = None;
    within(timeout, || {
        got = driver.poll(now_ns);
        got.is_some()
    });
    got
}

/// R1's newest report as the executor reads it.
fn read(exec: &mut ExecutorPorts) -> Feedback {
    let mut out = [None; 2];
    let mut got = None;
    assert!(
        within(Duration::from_secs(2), || {
            exec.read_feedback(&mut out);
            got = got.or(out[1]);
            got.is_some()
        }),
        "the executor got no report of R1"
    );
    got.unwrap()
}

#[test]
fn a_driver_connects_to_its_robot_and_declares_the_schedule_s_body() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let bytes = bytes_of(&sch);
    let fleet = fleet("connect");
    let mut exec = ExecutorPorts::open(&fleet, &["R0", "R1"], digest(&bytes)).expect("ports");
    let driver = offering(&fleet, &bytes, || {
        Driver::connect(&fleet, "R1", Duration::from_secs(5)).expect("connect R1")
    });
    assert_eq!(driver.index(), 1);
    assert_eq!(driver.max_speed(), 1.0);
    assert_eq!(driver.accel_limits(), (f64::INFINITY, f64::INFINITY));
    // R1 drives 10 m from (0, -5) heading +y (tests/common).
    assert!((driver.path().length() - 10.0).abs() < 1e-9);
    let start = driver.path().pose(0.0);
    assert!(
        (start.position - vec2(0.0, -5.0)).norm() < 1e-9,
        "{start:?}"
    );
    assert!((start.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    // Declared as the schedule has it: the executor reads the same body.
    let want = Body::of_schedule(&sch, 1).expect("R1's body");
    let mut bodies = [None; 2];
    assert!(
        within(Duration::from_secs(2), || {
            exec.read_bodies(&mut bodies);
            bodies[1].is_some()
        }),
        "no body declared"
    );
    assert_eq!(bodies[1], Some(want));
    assert_eq!(bodies[0], None, "R0 has no driver");
}

#[test]
fn an_unknown_robot_bad_bytes_a_colliding_schedule_and_no_schedule_are_refused() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let bytes = bytes_of(&sch);
    match refusal("unknown", &bytes, "R9") {
        DriverError::UnknownRobot { robot, known } => {
            assert_eq!(
                (robot.as_str(), known),
                ("R9", vec!["R0".into(), "R1".into()])
            );
        }
        e => panic!("unknown robot: {e:?}"),
    }
    let e = refusal("unknown-text", &bytes, "R9");
    assert_eq!(
        e.to_string(),
        "robot \"R9\" is not in the schedule (it has R0, R1)"
    );
    // Bytes that do not decode: cut short, or one flipped byte (its checksum fails).
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x40;
    for (tag, bad) in [
        ("truncated", &bytes[..bytes.len() / 2]),
        ("flipped", &flipped[..]),
        ("noise", &b"PCSC not a schedule"[..]),
    ] {
        let e = refusal(tag, bad, "R0");
        assert!(matches!(e, DriverError::Decode(_)), "{tag}: {e:?}");
        assert_eq!(e.to_string(), "the fleet's schedule is invalid", "{tag}");
    }
    // Well formed, but the robots drive through the crossing together: they collide.
    let starts = [
        ([-5.0, 0.0], 0.0),
        ([0.0, -5.0], std::f64::consts::FRAC_PI_2),
    ];
    let knots = [(0.0, vec![0.0, 0.0]), (10.0, vec![10.0, 10.0])];
    let limits = common::Limits {
        margin: 0.02,
        u_max: 1e6,
        d_star: 1.0,
    };
    let colliding = common::lines(&starts, 1.0, &knots, limits);
    let e = refusal("colliding", &bytes_of(&colliding), "R0");
    assert!(matches!(e, DriverError::Check(_)), "colliding: {e:?}");
    // Nothing on offer: a time-out naming the fleet, soon.
    let quiet = fleet("quiet");
    let t0 = std::time::Instant::now();
    match Driver::connect(&quiet, "R0", Duration::from_millis(100)) {
        Err(DriverError::Transport(TransportError::NoSchedule { fleet, .. })) => {
            assert_eq!(fleet, &*quiet)
        }
        Err(e) => panic!("no schedule: {e:?}"),
        Ok(_) => panic!("connected without a schedule"),
    }
    assert!(t0.elapsed() < Duration::from_secs(5));
}

#[test]
fn a_driver_takes_only_its_own_well_formed_setpoints_and_commands_within_its_watchdog() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let bytes = bytes_of(&sch);
    let fleet = fleet("setpoints");
    let mut exec = ExecutorPorts::open(&fleet, &["R0", "R1"], digest(&bytes)).expect("ports");
    let mut driver = offering(&fleet, &bytes, || {
        Driver::connect(&fleet, "R1", Duration::from_secs(5)).expect("connect R1")
    });
    let t = 10 * SECOND;
    // Nothing received yet: the watchdog has expired and the command is 0.
    assert!(driver.watchdog_expired(t));
    assert_eq!(driver.command(t), 0.0);
    assert_eq!(driver.last_setpoint(), None);
    send(&mut exec, 1, setpoint(1, 1, 0.5, Mode::Run));
    let sp = polled(&mut driver, t).expect("R1's setpoint");
    assert_eq!((sp.seq, sp.velocity), (1, 0.5));
    assert_eq!(
        driver.last_setpoint().map(|(sp, at)| (sp.seq, at)),
        Some((1, t))
    );
    assert_eq!(driver.command(t), 0.5);
    // The same setpoint is not taken twice.
    assert_eq!(driver.poll(t), None);
    // Within the watchdog (0.5 s by default) the command stands; past it, 0.
    assert_eq!(DEFAULT_WATCHDOG, 0.5);
    assert_eq!(driver.command(t + 4 * SECOND / 10), 0.5);
    assert_eq!(driver.command(t + 6 * SECOND / 10), 0.0);
    assert!(driver.watchdog_expired(t + 6 * SECOND / 10));
    driver.set_watchdog(1.0);
    assert_eq!(driver.command(t + 6 * SECOND / 10), 0.5);
    assert_eq!(driver.command(t + 11 * SECOND / 10), 0.0);
    // Slow drives at its speed, beyond the top speed is clipped to it, hold and stop are
    // 0, and so is a reverse speed beyond the top speed clipped to minus it.
    for (seq, v, mode, want) in [
        (2, 0.3, Mode::Slow, 0.3),
        (3, 3.0, Mode::Run, 1.0),
        (4, -3.0, Mode::Run, -1.0),
        (5, 0.5, Mode::Hold, 0.0),
        (6, 0.5, Mode::Stop, 0.0),
    ] {
        send(&mut exec, seq, setpoint(1, seq, v, mode));
        let sp = polled(&mut driver, t).unwrap_or_else(|| panic!("setpoint {seq}"));
        assert_eq!(sp.seq, seq);
        assert_eq!(driver.command(t), want, "{mode:?} at {v} m/s");
    }
    // Refused, the last good setpoint kept: another robot's, a speed that is not a
    // number, a mode there is not.
    send(&mut exec, 7, setpoint(1, 7, 0.4, Mode::Run));
    polled(&mut driver, t).expect("setpoint 7");
    let mut unknown_mode = setpoint(1, 10, 0.2, Mode::Run);
    unknown_mode.mode = 99;
    for (seq, bad) in [
        (8, setpoint(0, 8, 0.2, Mode::Run)),
        (9, setpoint(1, 9, f64::NAN, Mode::Run)),
        (10, unknown_mode),
    ] {
        send(&mut exec, seq, bad);
        // (Written to the blackboard at once: a fifth of a second is ample to take it.)
        let got = polled_within(&mut driver, t + SECOND / 10, Duration::from_millis(200));
        assert_eq!(got, None, "setpoint {seq}");
        assert_eq!(driver.last_setpoint().map(|(sp, _)| sp.seq), Some(7));
        assert_eq!(driver.command(t), 0.4, "after refusing setpoint {seq}");
    }
}

#[test]
fn reports_reach_the_executor_along_the_path_as_poses_projected_onto_it_and_as_faults() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let bytes = bytes_of(&sch);
    let fleet = fleet("reports");
    let mut exec = ExecutorPorts::open(&fleet, &["R0", "R1"], digest(&bytes)).expect("ports");
    let mut driver = offering(&fleet, &bytes, || {
        Driver::connect(&fleet, "R1", Duration::from_secs(5)).expect("connect R1")
    });
    let t = 10 * SECOND;
    // Before any setpoint: a watchdog report (the driver joins the run on its first
    // setpoint, and the executor reads only reports of its run).
    send(&mut exec, 1, setpoint(1, 1, 0.5, Mode::Run));
    polled(&mut driver, t).expect("R1's setpoint");
    // Along the path: the pose is the path's at s. R1 drives +y from (0, -5).
    assert!(driver.report(t, 2.0, 0.5, false));
    let fb = read(&mut exec);
    assert_eq!((fb.robot, fb.seq, fb.time_ns), (1, 1, t));
    assert_eq!(DriverStatus::from_code(fb.status), Some(DriverStatus::Ok));
    assert_eq!(fb.setpoint_seq, 1, "the setpoint it follows");
    assert_eq!(
        (fb.s, fb.v, fb.lateral, fb.heading_error),
        (2.0, 0.5, 0.0, 0.0)
    );
    assert!(
        (fb.x - 0.0).abs() < 1e-9 && (fb.y + 3.0).abs() < 1e-9,
        "{fb:?}"
    );
    // A measured pose 0.1 m to the left (-x, seen along +y) and turned 0.05 rad: projected
    // onto the path.
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!(driver.report_pose(t + SECOND / 10, -0.1, -2.9, half_pi + 0.05, 0.5, false));
    let fb = read(&mut exec);
    assert_eq!(fb.seq, 2);
    assert!((fb.s - 2.1).abs() < 1e-9, "s {}", fb.s);
    assert!((fb.lateral - 0.1).abs() < 1e-9, "lateral {}", fb.lateral);
    assert!(
        (fb.heading_error - 0.05).abs() < 1e-9,
        "{}",
        fb.heading_error
    );
    assert_eq!((fb.x, fb.y, fb.theta), (-0.1, -2.9, half_pi + 0.05));
    assert_eq!(driver.last_report().map(|r| r.seq), Some(2));
    // Unstated noise is 0 (the executor takes its own); stated noise travels.
    assert_eq!((fb.pose_sigma, fb.heading_sigma), (0.0, 0.0));
    let pose = Pose::new(vec2(0.0, -2.8), half_pi);
    let sigma = PoseSigma {
        position: 0.03,
        heading: 0.02,
    };
    assert!(driver.report_pose_with_sigma(t + 2 * SECOND / 10, &pose, 0.5, Some(sigma), false));
    let fb = read(&mut exec);
    assert!((fb.s - 2.2).abs() < 1e-9, "s {}", fb.s);
    assert_eq!((fb.pose_sigma, fb.heading_sigma), (0.03, 0.02));
    // The projection is searched near the previous report: 10 ms later a pose 6 m on
    // cannot have been reached, and its s stays within the window around 2.2 m.
    let near = t + 2 * SECOND / 10 + SECOND / 100;
    driver.report_pose(near, 0.0, 3.2, half_pi, 0.5, false);
    let fb = read(&mut exec);
    let window = paracord_executor::driver::PROJECTION_WINDOW + 2.0 * 1.0 * 0.01;
    assert!(fb.s <= 2.2 + window + 1e-9, "s {} beyond the window", fb.s);
    // A pose that is not a number: sent, but malformed (the executor holds the robot),
    // never a panic; the next good pose is projected near the last good one.
    assert!(driver.report_pose(near + SECOND / 100, f64::NAN, -2.7, half_pi, 0.5, false));
    let fb = read(&mut exec);
    assert!(!fb.is_well_formed(), "{fb:?}");
    driver.report_pose(t + 10 * SECOND, 0.0, 3.0, half_pi, 0.5, false);
    let fb = read(&mut exec);
    assert!((fb.s - 8.0).abs() < 1e-9, "s {} after 10 s", fb.s);
    // Past the watchdog the report says so; a fault says so and raises the alarm.
    driver.report(t + 10 * SECOND, 8.0, 0.0, false);
    let fb = read(&mut exec);
    assert_eq!(
        DriverStatus::from_code(fb.status),
        Some(DriverStatus::Watchdog)
    );
    while exec.take_alarms() {}
    driver.report(t + 10 * SECOND, 8.0, 0.0, true);
    let fb = read(&mut exec);
    assert_eq!(
        DriverStatus::from_code(fb.status),
        Some(DriverStatus::Fault)
    );
    assert!(
        within(Duration::from_secs(2), || exec.take_alarms()),
        "the fault raised no alarm"
    );
}

#[test]
fn a_pose_s_noise_is_read_from_a_ros_covariance_and_unknown_entries_are_unstated() {
    let cov = |x: f64, y: f64, yaw: f64| {
        let mut c = [0.0; 36];
        (c[0], c[7], c[35]) = (x, y, yaw);
        c
    };
    let sigma = |c: [f64; 36]| PoseSigma::from_covariance(&c);
    // The larger of x's and y's deviations, and yaw's.
    let s = sigma(cov(0.0004, 0.0009, 0.0001));
    assert!((s.position - 0.03).abs() < 1e-12 && (s.heading - 0.01).abs() < 1e-12);
    assert_eq!(sigma(cov(0.0009, 0.0004, 0.0)).heading, 0.0);
    // An unknown (0), negative or non-finite entry is unstated; an axis unstated leaves
    // the position unstated.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(sigma(cov(bad, 0.0009, bad)), PoseSigma::default(), "{bad}");
        assert_eq!(sigma(cov(0.0009, bad, 0.0001)).position, 0.0, "{bad}");
    }
    // Off-diagonal entries do not count.
    let mut c = cov(0.0004, 0.0004, 0.0004);
    c[1] = 99.0;
    c[34] = 99.0;
    let s = sigma(c);
    assert!((s.position - 0.02).abs() < 1e-12 && (s.heading - 0.02).abs() < 1e-12);
}
