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
use paracord_executor::faults::{self, FaultScript, Kind};
use paracord_executor::lockstep::{self, Ending};
use paracord_executor::sim::{Model, SimParams};
use paracord_shared::msg::HoldKind;
use paracord_shared::wire::Schedule;
use paracord_tests::golden::{bless, schedule_of, sim_of};
use paracord_tests::toml_files;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// What a case must show: the endings it may have, the hold cause the fault must provoke
/// (and how soon after the fault strikes), and whether the executor can counter the fault,
/// so that the margin must hold at the true poses.
struct Expect {
    ending: &'static [Ending],
    cause: Option<HoldKind>,
    within: Option<f64>,
    countered: bool,
}

/// `a|b`: the endings a case may have, for messages.
fn either(endings: &[Ending]) -> String {
    endings
        .iter()
        .map(|e| e.name())
        .collect::<Vec<_>>()
        .join("|")
}

fn expect(script: &FaultScript, config: &Config) -> Expect {
    let has = |kind: fn(&Kind) -> bool| script.faults.iter().any(|f| kind(&f.kind));
    let period = 1.0 / config.rate_hz;
    // Silence is seen once it is older than the timeout, at the next cycle.
    let silence = config.feedback_timeout + 2.0 * period;
    use Ending::{Finished, Held, Stopped};
    let (ending, cause, within, countered): (&[Ending], _, _, _) =
        if has(|k| matches!(k, Kind::KillExecutor)) {
            (&[Stopped], None, None, true)
        } else if has(|k| matches!(k, Kind::KillDriver)) {
            (&[Held], Some(HoldKind::StaleFeedback), Some(silence), true)
        } else if has(|k| matches!(k, Kind::PoseJump { .. })) {
            // The jumped reports are outliers of the estimate; once RELOCALISE_RUN of them
            // agree the robot has relocalised and the fleet holds for relocalisation_hold.
            // A jump that is corrected (a duration) is countered; one that stays misleads
            // any monitor, as a wrong map would.
            let corrected = has(|k| {
                matches!(
                    k,
                    Kind::PoseJump {
                        duration: Some(_),
                        ..
                    }
                )
            });
            let run = f64::from(paracord_shared::estimate::RELOCALISE_RUN);
            (
                if corrected {
                    &[Finished]
                } else {
                    &[Finished, Held]
                },
                Some(HoldKind::Relocalised),
                Some((run + 2.0) * period),
                corrected,
            )
        } else if has(|k| matches!(k, Kind::IgnoreHold { .. })) {
            // Not countered: the disobedient robot drives on; the others must hold.
            (&[Finished], Some(HoldKind::Disobeying), None, false)
        } else if has(|k| matches!(k, Kind::Dropout { .. })) {
            (
                &[Finished],
                Some(HoldKind::StaleFeedback),
                Some(silence),
                true,
            )
        } else if has(|k| matches!(k, Kind::OdometryBias { .. })) {
            // Not countered: no executor can see a bias along the path without an outside
            // reference; a bias across it shows as lateral error and may hold the fleet.
            (&[Finished, Held], None, None, false)
        } else {
            (&[Finished], None, None, true)
        };
    Expect {
        ending,
        cause,
        within,
        countered,
    }
}

/// One row of the matrix: the first hold after the fault struck, its reaction time, and
/// what broke.
struct Row {
    scenario: String,
    script: String,
    ending: Ending,
    first_hold: Option<(HoldKind, f64)>,
    min_clearance: f64,
    margin: f64,
    failures: Vec<String>,
}

fn judge(
    scenario: &str,
    sch: &Schedule,
    script: &FaultScript,
    config: &Config,
    out: &lockstep::Outcome,
) -> Row {
    let e = expect(script, config);
    let mut failures = Vec::new();
    let onset = out.onsets.iter().map(|o| o.t).fold(f64::INFINITY, f64::min);
    let after: Vec<&lockstep::HoldStart> = out
        .hold_starts
        .iter()
        .filter(|h| h.t >= onset - 1e-9)
        .collect();
    let mut first_hold = after.first().map(|h| (h.cause.kind(), h.t - onset));
    if !e.ending.contains(&out.ending) {
        failures.push(format!(
            "ended {} instead of {}",
            out.ending,
            either(e.ending)
        ));
    }
    if let Some(cause) = e.cause {
        match after.iter().find(|h| h.cause.kind() == cause) {
            None => failures.push(format!("no {cause} hold after the fault")),
            Some(h) => {
                if let Some(bound) = e.within {
                    if h.t - onset > bound + 1e-9 {
                        failures.push(format!(
                            "{cause} hold {:.3} s after the fault (bound {bound:.3} s)",
                            h.t - onset
                        ));
                    }
                }
                if cause == HoldKind::Disobeying {
                    // The cause names the disobedient robot, and every other robot stands
                    // within its stopping time and the reaction time.
                    let bad: Vec<usize> = script
                        .faults
                        .iter()
                        .filter(|f| matches!(f.kind, Kind::IgnoreHold { .. }))
                        .filter_map(|f| f.robot.as_ref())
                        .filter_map(|r| {
                            r.resolve(&sch.names.iter().map(|n| n.as_str()).collect::<Vec<_>>())
                        })
                        .collect();
                    if !bad.contains(&(h.cause.robot() as usize)) {
                        failures.push(format!(
                            "the disobeying hold names robot {}",
                            h.cause.robot()
                        ));
                    }
                    let dt = 1.0 / config.rate_hz;
                    let rows: Vec<Vec<f64>> = out
                        .truth
                        .lines()
                        .map(|l| {
                            l.split_whitespace()
                                .filter_map(|x| x.parse().ok())
                                .collect()
                        })
                        .collect();
                    let modes: Vec<&str> = out
                        .trace
                        .lines()
                        .map(|l| l.split_whitespace().nth(2).unwrap_or(""))
                        .collect();
                    let start = (h.t / dt).round() as usize;
                    // Reaction: from the first standing order the robot ignored.
                    let b = h.cause.robot() as usize;
                    let from = (onset / dt).round() as usize;
                    let told = (from..start).find(|&k| {
                        out.trace
                            .lines()
                            .nth(k)
                            .and_then(|l| l.split('|').nth(1))
                            .and_then(|r| r.split_whitespace().nth(2 * b))
                            .and_then(|v| v.parse::<f64>().ok())
                            == Some(0.0)
                    });
                    if let Some(k) = told {
                        first_hold = Some((HoldKind::Disobeying, (start - k) as f64 * dt));
                    }
                    let end = (start..modes.len())
                        .find(|&k| modes[k] != "hold")
                        .unwrap_or(modes.len());
                    let speed = |k: usize, i: usize| (rows[k + 1][i] - rows[k][i]) / dt;
                    let react = ((config.reaction() + 0.05) / dt).ceil() as usize;
                    for i in (0..sch.dim()).filter(|i| !bad.contains(i)) {
                        let v0 = speed(start, i).abs();
                        let vmax = sch.max_speeds[i];
                        // A robot with a deceleration limit needs what it says to stop.
                        let stop_time = if sch.max_decels[i].is_finite() {
                            vmax / sch.max_decels[i]
                        } else {
                            config.stop_time
                        };
                        let settle = ((stop_time + config.reaction() + 0.1) / dt).ceil() as usize;
                        // Braking from the reaction time on, and standing once it could.
                        for k in start + react..end.min(rows.len() - 1) {
                            let v = speed(k, i).abs();
                            let limit = if k >= start + settle {
                                0.02 * vmax
                            } else {
                                v0 + 0.02 * vmax
                            };
                            if v > limit {
                                failures.push(format!(
                                    "{} at {v:.3} m/s {:.2} s into the disobeying hold",
                                    sch.names[i],
                                    (k - start) as f64 * dt
                                ));
                                break;
                            }
                        }
                    }
                }
            }
        }
    }
    for v in &out.violations {
        let tag = v.split(']').next().unwrap_or("").trim_start_matches('[');
        let excused = (!e.countered && matches!(tag, "margin" | "contact" | "risk"))
            || (!e.ending.contains(&Ending::Finished) || !e.countered) && tag == "finish";
        if !excused {
            failures.push(v.clone());
        }
    }
    // (Clock jitter may end a run a cycle early.)
    if e.ending == [Ending::Finished] && out.elapsed < out.makespan - 2.0 / config.rate_hz {
        failures.push("faster than planned".into());
    }
    Row {
        scenario: scenario.to_string(),
        script: script.name.clone(),
        ending: out.ending,
        first_hold,
        min_clearance: out.min_clearance,
        margin: sch.margin,
        failures,
    }
}

/// Every shipped scenario (crossing-short, the tight crossing, among them) against every shipped
/// fault script, with the differential-drive robot, on one plan clock (`execution =
/// clock`), checked at the true 2-D footprints:
/// the margin holds in every case the executor can counter, each case shows its expected
/// hold cause within its reaction time, and for a disobedient robot every other robot
/// holds in time under a cause that names it. Prints the matrix and a summary per fault
/// script (the table in BENCHMARKS.md).
#[test]
fn every_scenario_keeps_every_property_under_every_fault() {
    matrix(Config {
        execution: paracord_executor::control::Execution::Clock,
        ..Config::default()
    });
}

/// The same matrix with each robot on its own plan time, the plan's passing orders kept
/// (`execution = orders`).
#[test]
fn every_scenario_keeps_every_property_under_every_fault_with_passing_orders() {
    matrix(Config {
        execution: paracord_executor::control::Execution::Orders,
        ..Config::default()
    });
}

/// The same matrix with each robot on its own plan time and rescheduling
/// (`execution = reschedule`, the default): the passing orders and the flips keep every
/// property too.
#[test]
fn every_scenario_keeps_every_property_under_every_fault_when_rescheduling() {
    matrix(Config {
        execution: paracord_executor::control::Execution::Reschedule,
        ..Config::default()
    });
}

/// Runs the matrix under `config` and fails on any broken property.
fn matrix(config: Config) {
    let scripts: Vec<FaultScript> = std::iter::once(FaultScript::none())
        .chain(
            toml_files("config/faults")
                .iter()
                .map(|f| faults::load(f).unwrap()),
        )
        .collect();
    assert!(scripts.len() >= 14, "expected the shipped fault scripts");
    let mut rows = Vec::new();
    for file in toml_files("config") {
        let (name, sch) = schedule_of(&file);
        let sim = unicycle_of(&file);
        for script in &scripts {
            let out = lockstep::run(&sch, script, config, sim, 1);
            rows.push((
                judge(&name, &sch, script, &config, &out),
                out.elapsed,
                out.makespan,
            ));
        }
    }
    let mut table =
        String::from("scenario | faults | ending | first hold after the fault (reaction) | min clearance (margin) | elapsed / makespan | verdict\n");
    for (r, elapsed, makespan) in &rows {
        let hold = r
            .first_hold
            .map(|(c, t)| format!("{c} ({:.0} ms)", t * 1e3))
            .unwrap_or_else(|| "-".into());
        table.push_str(&format!(
            "{} | {} | {} | {hold} | {:.3} m ({}) | {elapsed:.2} / {makespan:.2} s | {}\n",
            r.scenario,
            r.script,
            r.ending,
            r.min_clearance,
            r.margin,
            if r.failures.is_empty() {
                "ok".to_string()
            } else {
                r.failures.join("; ")
            }
        ));
    }
    let mut summary = String::from(
        "| faults | hold cause | reaction p50 / max | true min clearance - margin (worst) | outcome |\n|---|---|---|---|---|\n",
    );
    for script in &scripts {
        let of: Vec<&Row> = rows
            .iter()
            .map(|(r, ..)| r)
            .filter(|r| r.script == script.name)
            .collect();
        let e = expect(script, &config);
        let mut reactions: Vec<f64> = of
            .iter()
            .filter_map(|r| {
                r.first_hold
                    .filter(|(c, _)| Some(*c) == e.cause)
                    .map(|(_, t)| t)
            })
            .collect();
        let worst = of
            .iter()
            .map(|r| r.min_clearance - r.margin)
            .fold(f64::INFINITY, f64::min);
        let max = reactions.iter().copied().fold(f64::NAN, f64::max);
        let endings: std::collections::BTreeSet<Ending> = of.iter().map(|r| r.ending).collect();
        let ok = of.iter().filter(|r| r.failures.is_empty()).count();
        summary.push_str(&format!(
            "| {} | {} | {} | {worst:+.3} m{} | {} ({ok}/{} pass) |\n",
            script.name,
            e.cause.map_or("-", HoldKind::name),
            if reactions.is_empty() {
                "-".to_string()
            } else {
                format!(
                    "{:.0} / {:.0} ms",
                    paracord_shared::stats::median(&mut reactions).unwrap_or(f64::NAN) * 1e3,
                    max * 1e3
                )
            },
            if e.countered { "" } else { " (not countered)" },
            endings
                .into_iter()
                .map(Ending::name)
                .collect::<Vec<_>>()
                .join(", "),
            of.len()
        ));
    }
    eprintln!("{table}\n{summary}");
    let failures: Vec<String> = rows
        .iter()
        .flat_map(|(r, ..)| {
            r.failures
                .iter()
                .map(move |f| format!("{} x {}: {f}", r.scenario, r.script))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The simulated robots of `file`'s scenario: unicycles with its `[sim]` limits.
fn unicycle_of(file: &Path) -> SimParams {
    sim_of(file, Model::Unicycle)
}

#[test]
fn the_same_case_gives_a_byte_identical_trace_and_another_seed_does_not() {
    let (_, sch) = schedule_of(&workspace().join("config/paper-experiment.toml"));
    let script = faults::load(&workspace().join("config/faults/position-noise.toml")).unwrap();
    let sim = unicycle_of(&workspace().join("config/paper-experiment.toml"));
    let a = lockstep::run(&sch, &script, Config::default(), sim, 1);
    let b = lockstep::run(&sch, &script, Config::default(), sim, 1);
    assert_eq!(a.trace, b.trace);
    assert_eq!(a.hash, b.hash);
    let c = lockstep::run(&sch, &script, Config::default(), sim, 2);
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
    let bless = bless();
    let mut failures = Vec::new();
    for (scenario, fault) in cases {
        let (_, sch) = schedule_of(&workspace().join(format!("config/{scenario}.toml")));
        let script = if fault == "none" {
            FaultScript::none()
        } else {
            faults::load(&workspace().join(format!("config/faults/{fault}.toml"))).unwrap()
        };
        let sim = unicycle_of(&workspace().join(format!("config/{scenario}.toml")));
        let out = lockstep::run(&sch, &script, Config::default(), sim, 1);
        let mut text = format!(
            "# paracord golden trace: scenario {scenario}, faults {fault}, seed 1, 100 Hz, lockstep, unicycle\n\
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
            // Prints what changed (the hash line and the first differing lines).
            paracord_tests::golden::write_blessed(&path, text.as_bytes());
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

/// A robot that stalls *inside* a conflict (S1 of star-six, in the central area all six
/// cross, 10 s at 4.29 m along its path) is kept clear of in every execution: the robots
/// behind it stop where they can still stop short of it as it actually is (with one plan
/// clock too, whose stopping check alone let S5 run into it: true clearance 0). Judged at
/// the true poses; the stall must have struck (S1 arrives at least 9 s late).
#[test]
fn a_robot_stalled_inside_a_conflict_is_kept_clear_of_in_every_execution() {
    use paracord_executor::control::Execution;
    use paracord_tests::golden::{schedule_by, Method};
    let file = workspace().join("config/hard/star-six.toml");
    let (_, sch) = schedule_by(&file, Method::Orders);
    let script = faults::parse(
        "name = \"s1-stall-inside\"\n[[fault]]\nkind = \"stall\"\nrobot = 0\nat_position = 4.29\nduration = 10.0\n",
        Path::new("s1-stall-inside.toml"),
    )
    .unwrap();
    let sim = unicycle_of(&file);
    for execution in [Execution::Clock, Execution::Orders, Execution::Reschedule] {
        let config = Config {
            execution,
            ..Config::default()
        };
        let out = lockstep::run(&sch, &script, config, sim, 1);
        assert!(
            out.violations.is_empty(),
            "{execution:?}: {:?}",
            out.violations
        );
        assert!(
            out.min_clearance >= sch.margin,
            "{execution:?}: {}",
            out.min_clearance
        );
        assert_eq!(out.ending, Ending::Finished, "{execution:?}");
        let late = out.arrivals[0] - out.planned_arrivals[0];
        assert!(
            late >= 9.0,
            "{execution:?}: S1 only {late} s late: the stall did not strike"
        );
    }
}
