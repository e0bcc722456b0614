//! The hardware-in-the-loop matrix: every shipped scenario against every shipped fault
//! script, executed in lockstep; and golden traces that show a change of behaviour as a
//! diff.
//!
//! For each case the lockstep run checks, independently of the executor's own monitor,
//! that footprints never touch at the simulated true poses, U_rep there stays within
//! U_max, every hold begins in the cycle its cause becomes observable, every setpoint
//! reaches its live driver in order, and the run finishes once transient faults end.

use std::path::{Path, PathBuf};

use paracord_executor::control::Config;
use paracord_executor::faults::{self, FaultScript};
use paracord_executor::lockstep;
use paracord_executor::sim::SimParams;
use paracord_planner::export::schedule_wire;
use paracord_planner::scenario::Scenario;
use paracord_shared::wire::Schedule;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(workspace().join(dir))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

fn schedule_of(file: &Path) -> (String, Box<Schedule>) {
    let sc = Scenario::load(file).unwrap();
    let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let bytes = schedule_wire(&names, &out.space, &out.time_safety.plan, sc.dt).unwrap();
    let mut sch = Box::new(Schedule::new());
    sch.decode_from(&bytes).unwrap();
    (sc.name, sch)
}

#[test]
fn every_scenario_keeps_every_property_under_every_fault() {
    let scripts: Vec<FaultScript> = std::iter::once(FaultScript::none())
        .chain(
            files("config/faults")
                .iter()
                .map(|f| faults::load(f).unwrap()),
        )
        .collect();
    assert!(scripts.len() >= 9, "expected the shipped fault scripts");
    let mut table = String::from("scenario | faults | outcome | holds | elapsed / makespan\n");
    let mut failures = Vec::new();
    for file in files("config") {
        let (name, sch) = schedule_of(&file);
        for script in &scripts {
            let out = lockstep::run(&sch, script, Config::default(), SimParams::default(), 1);
            table.push_str(&format!(
                "{name} | {} | {} | {} | {:.2} / {:.2} s\n",
                script.name,
                out.ending,
                out.holds.len(),
                out.elapsed,
                out.makespan
            ));
            if !out.violations.is_empty() {
                failures.push(format!(
                    "{name} x {}: {}",
                    script.name,
                    out.violations.join("; ")
                ));
            }
            let expected = if script
                .faults
                .iter()
                .any(|f| matches!(f.kind, faults::Kind::KillExecutor))
            {
                "stopped"
            } else if script
                .faults
                .iter()
                .any(|f| matches!(f.kind, faults::Kind::KillDriver))
            {
                "held"
            } else {
                "finished"
            };
            if out.ending != expected {
                failures.push(format!(
                    "{name} x {}: ended {} instead of {expected}",
                    script.name, out.ending
                ));
            }
            if expected == "finished" {
                assert!(
                    out.elapsed >= out.makespan - 1e-9,
                    "{name} x {}: faster than planned",
                    script.name
                );
            }
        }
    }
    eprintln!("{table}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_same_case_gives_a_byte_identical_trace_and_another_seed_does_not() {
    let (_, sch) = schedule_of(&workspace().join("config/paper-experiment.toml"));
    let script = faults::load(&workspace().join("config/faults/position-noise.toml")).unwrap();
    let a = lockstep::run(&sch, &script, Config::default(), SimParams::default(), 1);
    let b = lockstep::run(&sch, &script, Config::default(), SimParams::default(), 1);
    assert_eq!(a.trace, b.trace);
    assert_eq!(a.hash, b.hash);
    let c = lockstep::run(&sch, &script, Config::default(), SimParams::default(), 2);
    assert_ne!(a.hash, c.hash, "the seed must change the noise");
}

/// Golden traces kept in tests/golden/: a hash and an excerpt (every 250th line). Set
/// PARACORD_BLESS=1 to rewrite them after an intended change of behaviour.
#[test]
fn golden_traces_are_unchanged() {
    let cases = [
        ("paper-experiment", "none"),
        ("paper-experiment", "a2-stall-before-crossing"),
        ("intersection-four", "feedback-dropout"),
    ];
    let bless = std::env::var("PARACORD_BLESS").is_ok_and(|v| v == "1");
    let mut failures = Vec::new();
    for (scenario, fault) in cases {
        let (_, sch) = schedule_of(&workspace().join(format!("config/{scenario}.toml")));
        let script = if fault == "none" {
            FaultScript::none()
        } else {
            faults::load(&workspace().join(format!("config/faults/{fault}.toml"))).unwrap()
        };
        let out = lockstep::run(&sch, &script, Config::default(), SimParams::default(), 1);
        let mut text = format!(
            "# paracord golden trace: scenario {scenario}, faults {fault}, seed 1, 100 Hz, lockstep\n\
             # line: cycle plan_time mode U_rep clearance hold_cause | per robot: setpoint_v feedback_s ... # true s per robot\n\
             hash {:016x}\nlines {}\nending {}\n",
            out.hash,
            out.trace.lines().count(),
            out.ending
        );
        for (i, (line, truth)) in out.trace.lines().zip(out.truth.lines()).enumerate() {
            if i % 250 == 0 {
                text.push_str(&format!("{line} # {}\n", truth.trim_end()));
            }
        }
        let path = workspace().join(format!("tests/golden/{scenario}--{fault}.txt"));
        if bless {
            std::fs::write(&path, &text).unwrap();
            continue;
        }
        let kept = std::fs::read_to_string(&path).unwrap_or_default();
        if kept != text {
            let diff = kept
                .lines()
                .zip(text.lines())
                .find(|(a, b)| a != b)
                .map(|(a, b)| format!("\n  kept: {a}\n  now:  {b}"))
                .unwrap_or_else(|| " (length differs)".into());
            failures.push(format!("{}: the trace changed{diff}", path.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "{}\nIf the change is intended, rerun with PARACORD_BLESS=1 and commit tests/golden/.",
        failures.join("\n")
    );
}
