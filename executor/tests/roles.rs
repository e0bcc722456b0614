//! One writer per role over iceoryx2, tried the way a stray process would break it: a
//! second driver of a robot, a second executor, a second schedule publisher, a service
//! created by someone else with room for more publishers, setpoints of another schedule,
//! reports of another run, and reports that change their publisher mid-run. Also the
//! fleet's private directory. Fleet names are unique per test and process.

use std::time::Duration;

mod common;

use common::{eventually, report};
use iceoryx2::prelude::*;
use paracord_executor::isolation;
use paracord_executor::transport::{
    clean_stale_resources, node, DriverPorts, ExecutorPorts, SchedulePublisher, REJOIN_QUIET,
};
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Mode, Setpoint};

const SCHEDULE_ID: u64 = 0x5eed;

fn fleet(tag: &str) -> common::FleetName {
    common::FleetName::new("roles", tag)
}

fn names(m: usize) -> Vec<String> {
    (0..m).map(|i| format!("R{i}")).collect()
}

fn executor(fleet: &str, m: usize, schedule_id: u64) -> ExecutorPorts {
    let names = names(m);
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    ExecutorPorts::open(fleet, &refs, schedule_id).expect("executor ports")
}

fn run_setpoints(m: usize, seq: u64) -> Vec<Setpoint> {
    (0..m as u32)
        .map(|i| Setpoint {
            seq,
            velocity: 0.5,
            mode: Mode::Run as u32,
            ..Setpoint::hold(i)
        })
        .collect()
}

fn send(exec: &mut ExecutorPorts, m: usize, seq: u64) {
    let mut status = ExecutorStatus::initial(m as u32);
    status.cycle = seq;
    exec.send(&run_setpoints(m, seq), &status, seq);
}

/// The newest feedback of every robot the executor counts, waiting up to a second.
fn counted(exec: &mut ExecutorPorts, m: usize, robot: usize) -> Option<Feedback> {
    eventually(|| {
        let mut buf = vec![None; m];
        exec.read_feedback(&mut buf);
        buf[robot]
    })
}

fn error_of<T>(r: Result<T, impl std::fmt::Display>) -> String {
    match r {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_second_driver_of_a_robot_is_refused_naming_the_first() {
    let fleet = fleet("driver");
    let _first = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("first driver");
    let e = error_of(DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID));
    let me = format!("process {}", std::process::id());
    assert!(
        e.contains("the driver of robot R0") && e.contains(&me),
        "the error does not name the holder: {e}"
    );
    // Another robot of the fleet is fine.
    DriverPorts::open(&fleet, "R1", 1, SCHEDULE_ID).expect("a driver of another robot");
}

#[test]
fn a_second_executor_is_refused_naming_the_first() {
    let fleet = fleet("exec");
    let _first = executor(&fleet, 2, SCHEDULE_ID);
    let refs = ["R0", "R1"];
    let e = error_of(ExecutorPorts::open(&fleet, &refs, SCHEDULE_ID));
    assert!(
        e.contains(&format!(
            "the executor of fleet {fleet} is already held by process {}",
            std::process::id()
        )),
        "{e}"
    );
}

#[test]
fn a_second_schedule_on_offer_is_refused() {
    let fleet = fleet("publish");
    let _first = SchedulePublisher::offer(&fleet, b"first").expect("first offer");
    let e = error_of(SchedulePublisher::offer(&fleet, b"second"));
    assert!(
        e.contains("another schedule is on offer") && e.contains("process"),
        "{e}"
    );
}

#[test]
fn a_feedback_service_with_room_for_two_publishers_is_refused() {
    let fleet = fleet("squat");
    // A stray program creates robot R0's feedback service first, for two publishers.
    let stray = node(&fleet, "stray").expect("node");
    let name = ServiceName::new(&format!("paracord/{fleet}/R0/feedback")).unwrap();
    let _service = stray
        .service_builder(&name)
        .publish_subscribe::<Feedback>()
        .max_publishers(2)
        .max_subscribers(8)
        .max_nodes(paracord_shared::MAX_ROBOTS + 16)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .enable_safe_overflow(true)
        .create()
        .expect("the stray service");
    let e = error_of(DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID));
    assert!(e.contains("room for 2 publishers"), "{e}");
}

#[test]
fn setpoints_of_another_schedule_are_not_obeyed() {
    let fleet = fleet("other-schedule");
    let mut exec = executor(&fleet, 1, SCHEDULE_ID + 1);
    let mut driver = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    for seq in 1..=3 {
        send(&mut exec, 1, seq);
        assert!(
            driver.newest_setpoint().is_none(),
            "obeyed another schedule"
        );
    }
    assert_eq!(driver.run_id(), None);
}

#[test]
fn reports_of_another_run_do_not_count() {
    let fleet = fleet("other-run");
    let mut exec = executor(&fleet, 1, SCHEDULE_ID);
    let mut driver = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    // Before the driver has looked at the setpoints it follows no run: not counted.
    driver.send_feedback(report(0, 1, DriverStatus::Ok));
    std::thread::sleep(Duration::from_millis(50));
    let mut buf = [None];
    exec.read_feedback(&mut buf);
    assert!(buf[0].is_none(), "a report of no run counted");
    // Once it has, its reports carry the run and count.
    let _ = driver.newest_setpoint();
    assert_eq!(driver.run_id(), Some(exec.run_id()));
    driver.send_feedback(report(0, 2, DriverStatus::Ok));
    let fb = counted(&mut exec, 1, 0).expect("the report of this run");
    assert_eq!((fb.seq, fb.run_id), (2, exec.run_id()));
}

#[test]
fn reports_from_a_second_publisher_mid_run_are_marked_replaced() {
    let fleet = fleet("replaced");
    let mut exec = executor(&fleet, 1, SCHEDULE_ID);
    let mut first = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    let _ = first.newest_setpoint();
    first.send_feedback(report(0, 1, DriverStatus::Ok));
    let fb = counted(&mut exec, 1, 0).expect("the first driver's report");
    assert_eq!(fb.status, DriverStatus::Ok as u32);
    // The driver goes; another process (here: ports) takes its place in the same run.
    drop(first);
    let mut second = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("second driver");
    let _ = second.newest_setpoint();
    second.send_feedback(report(0, 2, DriverStatus::Ok));
    let fb = counted(&mut exec, 1, 0).expect("the second driver's report");
    assert_eq!(
        fb.status,
        DriverStatus::Replaced as u32,
        "a changed publisher was not marked"
    );
    // And it stays marked, whatever the reports say.
    second.send_feedback(report(0, 3, DriverStatus::Ok));
    let fb = counted(&mut exec, 1, 0).expect("a later report");
    assert_eq!((fb.seq, fb.status), (3, DriverStatus::Replaced as u32));
}

#[test]
fn a_driver_restarted_before_the_run_begins_is_not_a_replacement() {
    let fleet = fleet("restart-waiting");
    let mut exec = executor(&fleet, 1, SCHEDULE_ID);
    let mut first = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    let _ = first.newest_setpoint();
    first.send_feedback(report(0, 1, DriverStatus::Ok));
    assert!(counted(&mut exec, 1, 0).is_some());
    drop(first);
    let mut second = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("second driver");
    let _ = second.newest_setpoint();
    // The executor was still waiting for its drivers: the run begins now.
    exec.begin_run();
    second.send_feedback(report(0, 2, DriverStatus::Ok));
    let fb = counted(&mut exec, 1, 0).expect("the second driver's report");
    assert_eq!((fb.seq, fb.status), (2, DriverStatus::Ok as u32));
}

#[test]
fn a_new_executor_takes_over_and_drivers_join_it_once_the_old_run_is_quiet() {
    let fleet = fleet("takeover");
    let mut driver = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    let mut old = executor(&fleet, 1, SCHEDULE_ID);
    send(&mut old, 1, 1);
    let sp = driver.newest_setpoint().expect("the first run's setpoint");
    let old_run = sp.run_id;
    assert_eq!(driver.run_id(), Some(old_run));
    drop(old);
    // The blackboard lives on (the driver reads it); the next executor takes it over.
    let mut new = executor(&fleet, 1, SCHEDULE_ID);
    assert_ne!(new.run_id(), old_run);
    send(&mut new, 1, 1);
    assert!(
        driver.newest_setpoint().is_none(),
        "joined a new run while the old one was not quiet"
    );
    std::thread::sleep(Duration::from_secs_f64(REJOIN_QUIET + 0.1));
    send(&mut new, 1, 2);
    let sp = driver.newest_setpoint().expect("the new run's setpoint");
    assert_eq!((sp.run_id, sp.seq), (new.run_id(), 2));
    assert_eq!(driver.run_id(), Some(new.run_id()));
    clean_stale_resources(&fleet);
}

#[test]
fn the_fleet_directory_is_private_and_shared_memory_files_are_closed() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let fleet = fleet("private");
    let _exec = executor(&fleet, 1, SCHEDULE_ID);
    for dir in [isolation::base_dir(), isolation::fleet_dir(&fleet)] {
        let meta = std::fs::metadata(&dir).expect("the directory exists");
        assert_eq!(
            meta.mode() & 0o077,
            0,
            "{} is open to others",
            dir.display()
        );
    }
    let prefix = isolation::prefix(&fleet);
    let files: Vec<_> = std::fs::read_dir("/dev/shm")
        .expect("/dev/shm")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .collect();
    assert!(
        !files.is_empty(),
        "no shared memory file has the fleet's prefix"
    );
    for f in &files {
        let mode = f.metadata().unwrap().permissions().mode();
        assert_eq!(
            mode & 0o077,
            0,
            "{:?} is open to others ({mode:o})",
            f.file_name()
        );
    }
    // A fleet directory opened to others is refused, not used.
    let dir = isolation::fleet_dir(&fleet);
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    let e = error_of(node(&fleet, "late"));
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
    assert!(e.contains("mode 0755"), "{e}");
}

#[test]
fn a_fleet_is_removed_only_once_nothing_of_it_runs() {
    let fleet = fleet("remove");
    let exec = executor(&fleet, 1, SCHEDULE_ID);
    assert_eq!(
        paracord_executor::transport::remove_fleet(&fleet).ok(),
        Some(false),
        "removed while the executor runs"
    );
    assert!(isolation::fleet_dir(&fleet).exists());
    drop(exec);
    assert_eq!(
        paracord_executor::transport::remove_fleet(&fleet).ok(),
        Some(true)
    );
    assert!(!isolation::fleet_dir(&fleet).exists());
    let prefix = isolation::prefix(&fleet);
    let left = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .count();
    assert_eq!(left, 0, "files of the fleet left in /dev/shm");
}

#[test]
fn a_stray_blackboard_of_another_schedule_does_not_command_the_drivers() {
    let fleet = fleet("stray-board");
    // A stray program writes a setpoint blackboard for the fleet before the executor
    // starts: robot 0 at top speed, with another schedule's identity.
    let stray = node(&fleet, "stray").expect("node");
    let name = ServiceName::new(&format!("paracord/{fleet}/setpoints/0000000000000001")).unwrap();
    let board = stray
        .service_builder(&name)
        .blackboard_creator::<u64>()
        .add::<Setpoint>(0, Setpoint::hold(0))
        .create()
        .expect("the stray blackboard");
    let writer = board.writer_builder().create().expect("stray writer");
    let entry = writer.entry::<Setpoint>(&0).expect("stray entry");
    let mut driver = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    for seq in 1..=5 {
        entry.update_with_copy(Setpoint {
            seq,
            velocity: 2.0,
            mode: Mode::Run as u32,
            run_id: 99,
            schedule_id: SCHEDULE_ID + 1,
            ..Setpoint::hold(0)
        });
        assert!(
            driver.newest_setpoint().is_none(),
            "obeyed a stray blackboard"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The real executor appears: the driver finds its blackboard and follows it.
    let mut exec = executor(&fleet, 1, SCHEDULE_ID);
    let got = eventually(|| {
        send(&mut exec, 1, 7);
        driver.newest_setpoint()
    })
    .expect("the driver never found the executor");
    assert_eq!((got.run_id, got.seq), (exec.run_id(), 7));
    drop(entry);
    drop(writer);
}

#[test]
fn a_setpoint_board_written_without_the_executor_role_is_not_obeyed() {
    let fleet = fleet("roleless-board");
    // A stray program writes a board of the fleet's naming with the driver's schedule
    // digest and a run setpoint, before any executor runs.
    let stray = node(&fleet, "stray").expect("node");
    let name = ServiceName::new(&format!("paracord/{fleet}/setpoints/00000000000000aa")).unwrap();
    let drive = Setpoint {
        seq: 1,
        velocity: 0.5,
        mode: Mode::Run as u32,
        run_id: 0xaa,
        schedule_id: SCHEDULE_ID,
        ..Setpoint::hold(0)
    };
    let board = stray
        .service_builder(&name)
        .blackboard_creator::<u64>()
        .max_readers(paracord_shared::MAX_ROBOTS + 16)
        .max_nodes(paracord_shared::MAX_ROBOTS + 16)
        .add::<Setpoint>(0, drive)
        .create()
        .expect("the stray board");
    let _writer = board.writer_builder().create().expect("the stray writer");
    let mut driver = DriverPorts::open(&fleet, "R0", 0, SCHEDULE_ID).expect("driver");
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_secs_f64(2.5 * REJOIN_QUIET.max(0.5)) {
        assert!(
            driver.newest_setpoint().is_none(),
            "obeyed a board whose writer does not hold the executor role"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(driver.run_id(), None);
    // The real executor takes the role: its setpoints are obeyed.
    let mut exec = executor(&fleet, 1, SCHEDULE_ID);
    let sp = eventually(|| {
        send(&mut exec, 1, 1);
        driver.newest_setpoint()
    })
    .expect("the executor's setpoint");
    assert_eq!(sp.run_id, exec.run_id());
}
