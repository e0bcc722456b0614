//! Rescheduling never loses to keeping the plan's orders, on a case where it once did:
//! the 12 robots of `tests/scenarios/crossing-corridors-12.toml` (`paracord gen
//! crossing-corridors --robots 12 --seed 11`, its passing-orders plan kept in
//! `tests/golden/schedules/orders/`), whose robot H1-east-1 loses its reports for 3 s
//! just before its first conflict (a driver restarted) and is held alone meanwhile. When
//! it drives on it speeds up from rest behind its plan; the rescheduler took that lag for
//! a slow robot and passed the others first at three conflicts: 19.3 robot-seconds lost
//! against 14.7 keeping the orders. Judged in lockstep on the simulated robots' true
//! poses (every property of [`paracord_executor::lockstep::PROPERTIES`]).

use paracord_executor::control::{Config, Execution};
use paracord_executor::faults;
use paracord_executor::lockstep;
use paracord_executor::sim::Model;
use paracord_tests::golden::{schedule_by, sim_of, Method};
use paracord_tests::workspace;

#[test]
fn after_a_silent_robot_drives_on_rescheduling_loses_no_more_than_keeping_the_orders() {
    let file = workspace().join("tests/scenarios/crossing-corridors-12.toml");
    let (_, sch) = schedule_by(&file, Method::Orders);
    let sim = sim_of(&file, Model::Unicycle);
    let script = faults::parse_for(
        "name = \"h1-east-1-lost-3s\"\n[[fault]]\nkind = \"dropout\"\nrobot = \"H1-east-1\"\nat_position = 0.43\nduration = 3.0\n",
        std::path::Path::new("lost.toml"),
        Some(&sch.names.iter().map(|n| n.as_str()).collect::<Vec<_>>()),
    )
    .unwrap();
    let run = |execution| {
        let config = Config {
            execution,
            ..Config::default()
        };
        let out = lockstep::run(&sch, &script, config, sim, 1);
        assert_eq!(out.ending, lockstep::Ending::Finished, "{execution:?}");
        assert!(
            out.violations.is_empty(),
            "{execution:?}: {:?}",
            out.violations
        );
        // The silence reached the executor: H1-east-1 was held alone.
        assert!(
            out.holds.iter().any(|h| h.alone),
            "{execution:?}: {:?}",
            out.holds
        );
        out
    };
    let kept = run(Execution::Orders);
    let rescheduled = run(Execution::Reschedule);
    let (lost_kept, lost_new) = (kept.robot_seconds_lost(), rescheduled.robot_seconds_lost());
    eprintln!(
        "robot-seconds lost: orders {lost_kept:.1}, reschedule {lost_new:.1} ({} reschedules)",
        rescheduled.reschedules.1
    );
    assert!(
        lost_new <= lost_kept + 0.05,
        "rescheduling lost {lost_new:.1} robot-seconds, keeping the orders {lost_kept:.1}"
    );
}
