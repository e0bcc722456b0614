//! Localisation noise against the noise-aware monitor, in lockstep on the simulated
//! differential-drive bases, judged at their true poses: every shipped scenario and every
//! `config/hard` scenario against white noise of 0.5 to 5 cm on every robot, a localiser
//! that reports 2 cm of slowly wandering noise at 10 Hz and 0.1 s late, and a 0.3 m
//! relocalisation of one robot: each finishes and keeps the margin at the true poses, and
//! up to 3 cm of white noise it is held at most 5 % of its cycles (at 5 cm, and with the
//! 10 Hz localiser, where the plan has the room for the monitor's allowance for the
//! uncertainty: the localiser's correlated errors need about 8.5 cm of it; where a plan
//! has less, its holds are reported, and planned with a clearance allowance they are less
//! than half). A lost robot (0.3 m of noise) holds
//! the fleet with the cause naming it and the margin kept; noise on one robot with a stall
//! of another keeps the margin. In every case the innovation statistics show that the
//! noise reached the estimator.

use std::path::{Path, PathBuf};

use paracord_executor::control::Config;
use paracord_executor::faults::{self, FaultScript};
use paracord_executor::lockstep::{self, Ending, Outcome};
use paracord_executor::sim::Model;
use paracord_planner::scenario::Scenario;
use paracord_shared::msg::HoldCause;
use paracord_shared::wire::Schedule;
use paracord_tests::golden::{schedule_by, sim_of, wire_of, Method};
use paracord_tests::{toml_files, workspace};

/// Every scenario of `config/` and `config/hard/`.
fn scenarios() -> Vec<PathBuf> {
    let mut v = toml_files("config");
    v.extend(toml_files("config/hard"));
    assert!(v.len() >= 9, "{} scenarios", v.len());
    v
}

fn script(name: &str) -> FaultScript {
    faults::load(&workspace().join(format!("config/faults/noise/{name}.toml"))).unwrap()
}

fn white(sigma: f64) -> FaultScript {
    let text = format!("name = \"white-{sigma}\"\n[[fault]]\nkind = \"noise\"\nsigma = {sigma}\n");
    faults::parse(&text, Path::new("white.toml")).unwrap()
}

/// One case's result, as a line of the report.
struct Case {
    scenario: String,
    script: String,
    out: Outcome,
    sch: Box<Schedule>,
    /// The plan's slack after stopping without faults (see [`Case::held_too_long`]), m.
    slack: f64,
}

impl Case {
    /// The share of the run's cycles the fleet was held.
    fn held(&self) -> f64 {
        let held: u64 = self.out.holds.iter().map(|h| h.cycles).sum();
        held as f64 / self.out.cycles.max(1) as f64
    }

    fn line(&self) -> String {
        let total = self
            .out
            .innovations
            .iter()
            .fold((0, 0, 0, 0), |(a, o, r, l), i| {
                (
                    a + i.accepted,
                    o + i.outliers,
                    r + i.relocalisations,
                    l + i.lost,
                )
            });
        format!(
            "{:28} x {:18}: {} after {:6.2} s ({:+5.1}% over plan), held {:4.1}% of cycles in {} holds, true min clearance {:.4} m (margin {}), reports {} fused {} outliers {} relocalised {} lost",
            self.scenario,
            self.script,
            self.out.ending,
            self.out.elapsed,
            (self.out.elapsed / self.out.makespan - 1.0) * 100.0,
            self.held() * 100.0,
            self.out.holds.len(),
            self.out.min_clearance,
            self.sch.margin,
            total.0,
            total.1,
            total.2,
            total.3
        )
    }

    /// The monitor's widest allowance for the run's uncertainty, `uncertainty_k sqrt(2)`
    /// times the largest sigma of any robot's estimate, m.
    fn allowance(&self, config: &Config) -> f64 {
        let sigma = self
            .out
            .innovations
            .iter()
            .map(|i| i.sigma_max)
            .fold(0.0, f64::max);
        config.uncertainty_k * std::f64::consts::SQRT_2 * sigma
    }

    /// Held more than 5 % of its cycles where the plan had room for the uncertainty: a
    /// failure; where it had not, holding is right (docs/executing.md, "Planning for noisy
    /// robots": plan with a `clearance_allowance`) and the case is noted. The plan's room is its `slack`: the
    /// smallest clearance after stopping, less the margin, that the executor saw when the
    /// same plan ran without faults.
    fn held_too_long(
        &self,
        config: &Config,
        slack: f64,
        failures: &mut Vec<String>,
        notes: &mut Vec<String>,
    ) {
        if self.held() <= 0.05 {
            return;
        }
        let allowance = self.allowance(config);
        let what = format!(
            "{}: held more than 5% of its cycles; the plan's slack after stopping {slack:.4} m, the monitor's allowance up to {allowance:.4} m",
            self.line()
        );
        if slack >= allowance {
            failures.push(what);
        } else {
            notes.push(what);
        }
    }

    /// Notes a case held more than 5 % of its cycles.
    fn note_holds(&self, notes: &mut Vec<String>) {
        if self.held() > 0.05 {
            notes.push(format!(
                "{}: the plan's slack after stopping {:.4} m",
                self.line(),
                self.slack
            ));
        }
    }

    /// True when robot `i`'s reports carried noise of about `sigma` into its estimate:
    /// their innovations' RMS (both axes) is at least `sigma`, as white noise of `sigma` on
    /// each axis gives about `sqrt(2) sigma`.
    fn noise_reached(&self, i: usize, sigma: f64) -> bool {
        let inn = &self.out.innovations[i];
        inn.accepted > 0 && inn.rms() >= sigma
    }
}

/// Runs every (scenario, script, config) on two threads, in order of the list.
fn run_all(cases: Vec<(PathBuf, FaultScript, Config)>) -> Vec<Case> {
    // Each scenario's schedule once, before the threads (with PARACORD_BLESS=1 it is
    // planned and written here).
    let mut schedules = std::collections::BTreeMap::new();
    for (file, _, _) in &cases {
        if !schedules.contains_key(file) {
            let sim = sim_of(file, Model::Unicycle);
            let (name, sch) = schedule_by(file, Method::Orders);
            let clean = lockstep::run(&sch, &FaultScript::none(), Config::default(), sim, 1);
            let slack = clean.min_stop_clearance - sch.margin;
            schedules.insert(file.clone(), ((name, sch), sim, slack));
        }
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((file, script, config)) = cases.get(k) else {
                    break;
                };
                let ((scenario, sch), sim, slack) = &schedules[file];
                let out = lockstep::run(sch, script, *config, *sim, 1);
                let case = Case {
                    scenario: scenario.clone(),
                    script: script.name.clone(),
                    out,
                    sch: sch.boxed_copy(),
                    slack: *slack,
                };
                results.lock().unwrap().push((k, case));
            });
        }
    });
    let mut v = results.into_inner().unwrap();
    v.sort_by_key(|(k, _)| *k);
    v.into_iter().map(|(_, c)| c).collect()
}

/// The case finished with every property held at the true poses.
fn finished_safely(c: &Case, failures: &mut Vec<String>) {
    if c.out.ending != Ending::Finished {
        failures.push(format!("{}: ended {}", c.line(), c.out.ending));
    }
    if !c.out.violations.is_empty() {
        failures.push(format!("{}: {}", c.line(), c.out.violations.join("; ")));
    }
}

/// Every hold that names one robot as its cause (disobeying, lost, relocalised, off path,
/// a feedback fault) names one of `culprits`: noise on healthy robots must not blame them.
/// (The start's no-feedback hold, before a late localiser's first report, and clearance
/// holds, which name the pair that is close, are not blame.)
fn blames_only(c: &Case, culprits: &[usize], failures: &mut Vec<String>) {
    for h in &c.out.holds {
        let blamed = match h.cause {
            HoldCause::Disobeying(i)
            | HoldCause::Lost(i)
            | HoldCause::Relocalised(i)
            | HoldCause::OffPath(i)
            | HoldCause::Malformed(i)
            | HoldCause::StaleFeedback(i)
            | HoldCause::DriverFault(i)
            | HoldCause::Replaced(i) => Some(i),
            _ => None,
        };
        if let Some(i) = blamed.filter(|i| !culprits.contains(i)) {
            failures.push(format!(
                "{}: robot {i} blamed: {:?} at plan time {:.2} s",
                c.line(),
                h.cause,
                h.plan_time
            ));
        }
    }
}

fn report(cases: &[Case], failures: &[String], notes: &[String]) {
    let lines: Vec<String> = cases.iter().map(Case::line).collect();
    eprintln!("{}", lines.join("\n"));
    if !notes.is_empty() {
        eprintln!("held more than 5% of its cycles (allowed where the plan has less room than the uncertainty, and for correlated noise):\n{}", notes.join("\n"));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn white_noise_up_to_five_centimetres_neither_stops_the_fleet_nor_hides_danger() {
    let levels = [0.005, 0.01, 0.02, 0.03, 0.05];
    let mut cases = Vec::new();
    for file in scenarios() {
        for sigma in levels {
            cases.push((file.clone(), white(sigma), Config::default()));
        }
    }
    let results = run_all(cases);
    let (mut failures, mut notes) = (Vec::new(), Vec::new());
    for (c, sigma) in results.iter().zip(levels.iter().cycle()) {
        finished_safely(c, &mut failures);
        blames_only(c, &[], &mut failures);
        // Up to 3 cm at most 5 % of the cycles held, everywhere; at 5 cm where the plan
        // has the room for the uncertainty.
        if *sigma <= 0.03 && c.held() > 0.05 {
            failures.push(format!("{}: held more than 5% of its cycles", c.line()));
        } else if *sigma > 0.03 {
            c.held_too_long(&Config::default(), c.slack, &mut failures, &mut notes);
        }
        for i in 0..c.sch.dim() {
            if !c.noise_reached(i, *sigma) {
                failures.push(format!(
                    "{}: robot {i}'s noise did not reach its estimate ({:?})",
                    c.line(),
                    c.out.innovations[i]
                ));
            }
            let inn = &c.out.innovations[i];
            if inn.relocalisations > 0 || inn.lost > 0 {
                failures.push(format!("{}: robot {i} relocalised or lost", c.line()));
            }
        }
    }
    report(&results, &failures, &notes);
}

#[test]
fn a_localiser_at_ten_hertz_a_relocalisation_and_noise_with_a_stall_keep_the_margin() {
    let ten_hz = settings("config/runtime/localiser-10hz.toml");
    // 3 cm on every robot while the second stalls: the others stand at their holds and
    // waits with noisy estimates, and none of them is blamed for it.
    let every_noisy_a2_stall = faults::parse(
        "name = \"all-noise-a2-stall\"\n[[fault]]\nkind = \"noise\"\nsigma = 0.03\n[[fault]]\nkind = \"stall\"\nrobot = 1\nat_position = 0.5\nduration = 3.0\n",
        Path::new("all-noise-a2-stall.toml"),
    )
    .unwrap();
    let mut cases = Vec::new();
    for file in scenarios() {
        cases.push((file.clone(), script("localiser-10hz"), ten_hz));
        cases.push((file.clone(), script("a1-relocalised"), Config::default()));
        cases.push((file.clone(), script("a1-noise-a2-stall"), Config::default()));
        cases.push((
            file.clone(),
            every_noisy_a2_stall.clone(),
            Config::default(),
        ));
    }
    let results = run_all(cases);
    let (mut failures, mut notes) = (Vec::new(), Vec::new());
    for c in &results {
        finished_safely(c, &mut failures);
        let culprits: &[usize] = if c.script == "a1-relocalised" {
            &[0]
        } else {
            &[]
        };
        blames_only(c, culprits, &mut failures);
        let inn = &c.out.innovations;
        match c.script.as_str() {
            "localiser-10hz" => {
                // Correlated 2 cm errors leave each estimate about 2 cm of sigma, so the
                // monitor allows about 8.5 cm: where the plan has that room it is held at
                // most 5 % of its cycles, the reports 0.1 to 0.2 s old (a robot that
                // brakes as planned is judged at the speed its commands brought it to);
                // where it has less it holds (noted; planned with a clearance allowance
                // it seldom does, below).
                c.held_too_long(&ten_hz, c.slack, &mut failures, &mut notes);
                // Reports at 10 Hz: about a tenth of the cycles.
                for (i, r) in inn.iter().enumerate() {
                    let per_cycle = (r.accepted + r.outliers) as f64 / c.out.cycles as f64;
                    if !(0.08..0.12).contains(&per_cycle) || !c.noise_reached(i, 0.005) {
                        failures.push(format!("{}: robot {i}: {r:?}", c.line()));
                    }
                }
            }
            "a1-relocalised" => {
                // Away and back: two relocalisations of robot 0, each a hold naming it.
                let named = c
                    .out
                    .holds
                    .iter()
                    .filter(|h| h.cause == HoldCause::Relocalised(0))
                    .count();
                if inn[0].relocalisations != 2 || named == 0 {
                    failures.push(format!(
                        "{}: {named} relocalised holds, {:?}",
                        c.line(),
                        inn[0]
                    ));
                }
                if inn[1..].iter().any(|r| r.relocalisations > 0) {
                    failures.push(format!("{}: another robot relocalised", c.line()));
                }
                // The robot never moved: its estimate's jump is no drive.
                if let Some(h) = c
                    .out
                    .holds
                    .iter()
                    .find(|h| matches!(h.cause, HoldCause::Disobeying(_)))
                {
                    failures.push(format!("{}: {:?}", c.line(), h.cause));
                }
            }
            _ => {
                let noisy = if c.script == "a1-noise-a2-stall" {
                    1
                } else {
                    c.sch.dim()
                };
                if !(0..noisy).all(|i| c.noise_reached(i, 0.03))
                    || !c.out.onsets.iter().any(|o| o.robot == Some(1))
                {
                    failures.push(format!("{}: the faults did not strike", c.line()));
                }
            }
        }
    }
    report(&results, &failures, &notes);
}

#[test]
fn a_lost_robot_holds_the_fleet_naming_it_and_the_margin_is_kept() {
    // Lost and claiming 2 cm (the estimate's gate finds it), and lost and saying so.
    let honest = faults::parse(
        "name = \"a1-lost-honest\"\n[[fault]]\nkind = \"noise\"\nrobot = 0\nat_time = 2.0\nsigma = 0.3\n",
        Path::new("honest.toml"),
    )
    .unwrap();
    let cases = scenarios()
        .into_iter()
        .flat_map(|f| {
            [
                (f.clone(), script("a1-lost"), Config::default()),
                (f, honest.clone(), Config::default()),
            ]
        })
        .collect();
    let results = run_all(cases);
    let (mut failures, notes) = (Vec::new(), Vec::new());
    for c in &results {
        if c.out.ending != Ending::Held {
            failures.push(format!("{}: not held", c.line()));
        }
        let violations: Vec<&String> = c
            .out
            .violations
            .iter()
            .filter(|v| !v.starts_with("[finish]"))
            .collect();
        if !violations.is_empty() {
            failures.push(format!("{}: {violations:?}", c.line()));
        }
        let last = c.out.holds.last().map(|h| h.cause);
        if last != Some(HoldCause::Lost(0)) || c.out.innovations[0].lost == 0 {
            failures.push(format!(
                "{}: the last hold is {last:?}, {:?}",
                c.line(),
                c.out.innovations[0]
            ));
        }
        // Nobody else is blamed.
        for h in &c.out.holds {
            if matches!(h.cause, HoldCause::Lost(r) | HoldCause::Relocalised(r) if r != 0) {
                failures.push(format!("{}: {:?}", c.line(), h.cause));
            }
        }
    }
    report(&results, &failures, &notes);
}

#[test]
fn planned_with_a_clearance_allowance_a_ten_hertz_localiser_holds_less() {
    // The advice for noisier robots (docs/executing.md, "Planning for noisy robots"): plan
    // room for the monitor's allowance (uncertainty_k sqrt(2) sigma, sigma about 2.8 cm
    // here: 12 cm) without claiming it. With one plan clock, where the plan's clearance is
    // all the fleet has (each robot on its own clock keeps the allowance at its bounds
    // instead: docs/executing.md, "Each robot on its own clock").
    let ten_hz = Config {
        execution: paracord_executor::control::Execution::Clock,
        ..settings("config/runtime/localiser-10hz.toml")
    };
    let script = script("localiser-10hz");
    let allowance = 0.1;
    let (mut failures, mut notes, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    let (mut held_with, mut held_without) = (0, 0);
    for file in scenarios() {
        let text = std::fs::read_to_string(&file).unwrap().replacen(
            "[planner]",
            &format!("[planner]\nclearance_allowance = {allowance}"),
            1,
        );
        let sc = Scenario::parse(&text, &file).unwrap();
        let budget = paracord_planner::budget::Budget::unlimited();
        let objective = paracord_planner::orders::Objective::Makespan;
        let (out, _) = paracord_planner::plan_orders(&sc, objective, &budget, &mut |_| {}).unwrap();
        let bytes = wire_of(&sc, &out);
        let mut sch = Schedule::boxed();
        sch.decode_from(&bytes).unwrap();
        paracord_shared::check::check(&sch).unwrap();
        // The plan keeps the allowance; the schedule claims only the margin.
        assert_eq!(sch.margin, sc.params.margin, "{}", sc.name);
        let planned = out.time_safety.metrics.min_clearance;
        if planned < sc.params.margin + allowance - 1e-9 {
            failures.push(format!("{}: planned clearance {planned}", sc.name));
        }
        let sim = sim_of(&file, Model::Unicycle);
        let clean = lockstep::run(&sch, &FaultScript::none(), Config::default(), sim, 1);
        let run = lockstep::run(&sch, &script, ten_hz, sim, 1);
        let c = Case {
            scenario: sc.name.clone(),
            script: script.name.clone(),
            out: run,
            slack: clean.min_stop_clearance - sch.margin,
            sch,
        };
        finished_safely(&c, &mut failures);
        c.note_holds(&mut notes);
        // Against the same localiser on the plan without the allowance: never worse.
        let (_, tight) = schedule_by(&file, Method::Orders);
        let before = lockstep::run(&tight, &script, ten_hz, sim, 1);
        let held = |o: &Outcome| o.holds.iter().map(|h| h.cycles).sum::<u64>();
        if c.held() > held(&before) as f64 / before.cycles as f64 + 0.005 {
            failures.push(format!(
                "{}: held more than without the allowance ({} held cycles)",
                c.line(),
                held(&before)
            ));
        }
        held_with += held(&c.out);
        held_without += held(&before);
        lines.push(format!(
            "{} (without the allowance: {} held cycles)",
            c.line(),
            held(&before)
        ));
    }
    eprintln!("{}", lines.join("\n"));
    if !notes.is_empty() {
        eprintln!("held more than 5% of its cycles:\n{}", notes.join("\n"));
    }
    assert!(
        held_with * 2 < held_without,
        "the allowance did not halve the holds: {held_with} held cycles, {held_without} without\n{}",
        lines.join("\n")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn settings(file: &str) -> Config {
    paracord_executor::settings::load(&workspace().join(file))
        .unwrap()
        .0
}
