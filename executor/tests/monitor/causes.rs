//! Every hold cause and every mode, each raised by name by its own situation on a fresh
//! executor, and the table of situations covers them all.

use std::collections::BTreeSet;

use paracord_shared::geometry::vec2;

use super::*;

/// What one situation raised: every hold cause (the fleet's, and each robot's held alone)
/// and every mode, each once, in the order first seen.
#[derive(Debug, Default)]
struct Seen {
    causes: Vec<HoldCause>,
    modes: Vec<Mode>,
}

impl Seen {
    fn note(&mut self, exec: &Executor) {
        // (With passing orders, the default, a robot whose reports stop, turn malformed
        // or report a fault is held alone.)
        let alone = (0..2).filter_map(|i| exec.held_alone(i));
        for c in exec.hold().into_iter().chain(alone) {
            if !self.causes.contains(&c) {
                self.causes.push(c);
            }
        }
        let mode = Mode::from_code(exec.output().status.mode).unwrap();
        if !self.modes.contains(&mode) {
            self.modes.push(mode);
        }
    }
}

/// Cycle `k`'s time, ns.
fn tk(k: u64) -> u64 {
    1_000_000_000 + k * PERIOD
}

/// Robot `robot` standing at its start, reported at cycle `k`.
fn standing(sch: &Schedule, robot: u32, k: u64) -> Feedback {
    at(sch, robot, k + 1, tk(k), 0.0, 0.0)
}

/// A fresh executor on the crossing, run over `cycles` cycles with the reports `f(k)`.
fn situation(sch: &Schedule, cycles: u64, mut f: impl FnMut(u64) -> [Option<Feedback>; 2]) -> Seen {
    let mut exec = executor(sch);
    let mut seen = Seen::default();
    for k in 0..cycles {
        exec.cycle(tk(k), &f(k));
        seen.note(&exec);
    }
    seen
}

/// Both robots reported standing at their starts for `k < 10`, then as `f(k)`.
fn then(sch: &Schedule, cycles: u64, f: impl Fn(u64) -> [Option<Feedback>; 2]) -> Seen {
    situation(sch, cycles, |k| {
        if k < 10 {
            [Some(standing(sch, 0, k)), Some(standing(sch, 1, k))]
        } else {
            f(k)
        }
    })
}

/// R0 reported at `s` from cycle 10 on (a jump from its start), R1 standing.
fn jumping(sch: &Schedule, s: [f64; 2]) -> Seen {
    then(sch, 40, |k| {
        [
            Some(at(sch, 0, k + 1, tk(k), s[k as usize % 2], 0.0)),
            Some(standing(sch, 1, k)),
        ]
    })
}

/// Both robots reported standing at `s` on the crossing with the plan's `u_max`.
fn near(u_max: f64) -> Seen {
    let sch = common::crossing_with(2, 1.0, 0.02, u_max, 3.0);
    situation(&sch, 1, |k| {
        [
            Some(at(&sch, 0, k + 1, tk(k), 4.6, 0.0)),
            Some(at(&sch, 1, k + 1, tk(k), 4.1, 0.0)),
        ]
    })
}

/// A row of the table: the situation, the cause it must raise (with the robots it names),
/// the mode, and the situation run on a fresh executor.
type Row<'a> = (&'a str, Option<HoldCause>, Mode, Box<dyn Fn() -> Seen + 'a>);

/// Both robots standing at their starts, reported at cycle `k`.
fn both_standing(sch: &Schedule, k: u64) -> [Option<Feedback>; 2] {
    [Some(standing(sch, 0, k)), Some(standing(sch, 1, k))]
}

/// Every hold cause and every mode, each raised by its own situation on a fresh executor:
/// a table of situation -> the cause (with the robots it names) and the mode it must
/// raise, checked row by row, and the table covers every cause and mode.
#[test]
fn every_hold_cause_and_every_mode_is_reached_by_name() {
    let sch = common::crossing_one_by_one(2, 1.0);
    let sch = &sch;
    // U_rep of the `near` state, to place u_max below and above it.
    let u = {
        let probe = common::crossing_with(2, 1.0, 0.02, 1e6, 3.0);
        let mut exec = executor(&probe);
        exec.cycle(
            tk(0),
            &[
                Some(at(&probe, 0, 1, tk(0), 4.6, 0.0)),
                Some(at(&probe, 1, 1, tk(0), 4.1, 0.0)),
            ],
        );
        exec.output().status.u_rep
    };
    assert!(u > 0.0 && u.is_finite(), "U_rep {u}");
    let mut table = report_rows(sch);
    table.extend(fleet_rows(sch, u));
    for (what, cause, mode, run) in &table {
        let seen = run();
        // The situation's own cause (with the robots it names) and no other.
        assert_eq!(
            seen.causes,
            Vec::from_iter(*cause),
            "{what}: expected {cause:?}, saw {seen:?}"
        );
        assert!(
            seen.modes.contains(mode),
            "{what}: expected mode {mode:?}, saw {seen:?}"
        );
    }
    let causes: BTreeSet<&str> = table
        .iter()
        .filter_map(|(_, c, _, _)| c.map(|c| c.name()))
        .collect();
    let all: BTreeSet<&str> = HoldCause::NAMES.into_iter().collect();
    assert_eq!(causes, all, "the table leaves a cause out");
    let modes: BTreeSet<&str> = table.iter().map(|(_, _, m, _)| m.name()).collect();
    let all_modes: BTreeSet<&str> = [Mode::Run, Mode::Slow, Mode::Hold, Mode::Stop]
        .map(|m| m.name())
        .into_iter()
        .collect();
    assert_eq!(modes, all_modes, "the table leaves a mode out");
}

/// The table's rows of what one robot reports on the crossing `sch`: nothing yet, stale,
/// malformed or faulty reports, a start beside its path, jumps, and motion while told to
/// stand (and both robots reporting as planned).
fn report_rows(sch: &Schedule) -> Vec<Row<'_>> {
    vec![
        (
            "both robots report at their starts",
            None,
            Mode::Run,
            Box::new(move || situation(sch, 5, |k| both_standing(sch, k))),
        ),
        (
            "R1 has not reported yet",
            Some(HoldCause::NoFeedback(1)),
            Mode::Hold,
            Box::new(move || situation(sch, 1, |k| [Some(standing(sch, 0, k)), None])),
        ),
        // (With passing orders, the default, R1 is held alone on stale or malformed
        // reports and on a driver fault: the fleet runs on.)
        (
            "R1's reports stop for 0.3 s",
            Some(HoldCause::StaleFeedback(1)),
            Mode::Run,
            Box::new(move || then(sch, 40, |k| [Some(standing(sch, 0, k)), None])),
        ),
        (
            "R1 reports an infinite speed",
            Some(HoldCause::Malformed(1)),
            Mode::Run,
            Box::new(move || {
                then(sch, 11, |k| {
                    let mut bad = standing(sch, 1, k);
                    bad.v = f64::INFINITY;
                    [Some(standing(sch, 0, k)), Some(bad)]
                })
            }),
        ),
        (
            "R1's driver reports a fault",
            Some(HoldCause::DriverFault(1)),
            Mode::Run,
            Box::new(move || {
                then(sch, 11, |k| {
                    let mut fault = standing(sch, 1, k);
                    fault.status = DriverStatus::Fault as u32;
                    [Some(standing(sch, 0, k)), Some(fault)]
                })
            }),
        ),
        (
            "R0 starts 0.5 m beside its path",
            Some(HoldCause::OffPath(0)),
            Mode::Hold,
            Box::new(move || {
                situation(sch, 1, |k| {
                    let pose = Pose::new(vec2(-5.0, 0.5), 0.0);
                    [
                        Some(posed(sch, 0, k + 1, tk(k), pose)),
                        Some(standing(sch, 1, k)),
                    ]
                })
            }),
        ),
        (
            "R0's reports jump 0.3 m and stay",
            Some(HoldCause::Relocalised(0)),
            Mode::Hold,
            Box::new(move || jumping(sch, [0.3, 0.3])),
        ),
        (
            "R0's reports agree with nothing (0.8 m, 1.6 m, 0.8 m, ...)",
            Some(HoldCause::Lost(0)),
            Mode::Hold,
            Box::new(move || jumping(sch, [0.8, 1.6])),
        ),
        (
            "R1 drives at 0.5 m/s while told to stand",
            Some(HoldCause::Disobeying(1)),
            Mode::Hold,
            Box::new(move || {
                situation(sch, 60, |k| {
                    let v = if k == 0 { 0.0 } else { 0.5 };
                    [
                        Some(standing(sch, 0, k)),
                        Some(at(sch, 1, k + 1, tk(k), k as f64 * 0.005, v)),
                    ]
                })
            }),
        ),
    ]
}

/// The table's rows of the fleet on the crossing `sch`: the two robots too close or
/// too risky (`u` the U_rep of the `near` state), a replaced driver, a stop and the wait
/// before the run.
fn fleet_rows(sch: &Schedule, u: f64) -> Vec<Row<'_>> {
    vec![
        (
            "both robots reported in the middle of the crossing",
            Some(HoldCause::Clearance(0, 1)),
            Mode::Hold,
            Box::new(move || {
                situation(sch, 1, |k| {
                    [
                        Some(at(sch, 0, k + 1, tk(k), 5.0, 0.0)),
                        Some(at(sch, 1, k + 1, tk(k), 5.0, 0.0)),
                    ]
                })
            }),
        ),
        (
            "U_rep above u_max",
            Some(HoldCause::Risk(0, 1)),
            Mode::Hold,
            Box::new(move || near(0.9 * u)),
        ),
        (
            "U_rep at 85 % of u_max",
            None,
            Mode::Slow,
            Box::new(move || near(u / 0.85)),
        ),
        (
            "a second driver process reports for R1 (the link marks it)",
            Some(HoldCause::Replaced(1)),
            Mode::Hold,
            Box::new(move || {
                situation(sch, 1, |k| {
                    let mut second = standing(sch, 1, k);
                    second.status = DriverStatus::Replaced as u32;
                    [Some(standing(sch, 0, k)), Some(second)]
                })
            }),
        ),
        (
            "a stop is requested",
            Some(HoldCause::Stopped),
            Mode::Stop,
            Box::new(move || {
                let mut exec = executor(sch);
                exec.stop();
                exec.cycle(tk(0), &both_standing(sch, 0));
                let mut seen = Seen::default();
                seen.note(&exec);
                seen
            }),
        ),
        (
            "the executor waits for its drivers before the run",
            Some(HoldCause::Starting),
            Mode::Hold,
            Box::new(move || {
                let mut exec = executor(sch);
                exec.hold_until_start();
                exec.cycle(tk(0), &both_standing(sch, 0));
                let mut seen = Seen::default();
                seen.note(&exec);
                seen
            }),
        ),
    ]
}
