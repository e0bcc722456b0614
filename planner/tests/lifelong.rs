//! Lifelong planning on the ring cell, with robots that track their plans exactly: every
//! mission completes, every revision passes the shared checker (collision-free at the
//! margin along its continuous schedule), each takes over where the last one had the
//! robots, no robot is sent into a station another occupies, and the missions take little
//! more than the same drives alone. Also on random mission streams.

use std::path::PathBuf;

use paracord_planner::io::cell::Cell;
use paracord_planner::io::missions::{self, Mission};
use paracord_planner::lifelong::{Lifelong, Revision, Snapshot};
use paracord_shared::wire::Schedule;

fn cells() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/cells")
}

/// Handover this long after a revision is planned, s.
const LEAD: f64 = 0.5;
/// Time step of the run, s.
const STEP: f64 = 0.1;

/// Runs the missions with perfect tracking; returns the model and the run's length.
fn run(cell: Cell, ms: Vec<Mission>, limit: f64) -> (Lifelong, f64, usize) {
    let m = cell.vehicles.len();
    let mut life = Lifelong::new(cell, ms);
    let first = life.first().unwrap();
    let mut current: Box<Schedule> = first.schedule;
    let mut tau = vec![0.0; m];
    let mut pending: Option<Revision> = None;
    let mut revisions = 1;
    let mut now = 0.0;
    for step in 0.. {
        now = step as f64 * STEP;
        if now >= limit {
            break;
        }
        if let Some(r) = pending.take_if(|r| r.handover <= now + 1e-9) {
            // Continuity: where the old schedule has each robot at its plan time at the
            // handover, the new one has it at its new plan time.
            #[allow(clippy::needless_range_loop)]
            for i in 0..m {
                let old = current.position_at(i, tau[i]);
                let new_tau = if r.changed[i] {
                    0.0
                } else {
                    tau[i] - r.from[i]
                };
                let new = r.schedule.position_at(i, new_tau);
                if r.changed[i] {
                    assert!(
                        (old - current.paths[i].length()).abs() < 1e-6,
                        "robot {i} moved"
                    );
                    assert!(new.abs() < 1e-9);
                } else {
                    assert!((old - new).abs() < 1e-6, "robot {i}: {old} then {new}");
                    let (v0, v1) = (
                        current.velocity_of(i, tau[i]),
                        r.schedule.velocity_of(i, new_tau),
                    );
                    assert!((v0 - v1).abs() < 1e-6, "robot {i}: speed {v0} then {v1}");
                }
                tau[i] = new_tau;
            }
            current = r.schedule;
            revisions += 1;
        }
        // Drives only go forward: a robot has arrived once it reached its path's end.
        let arrived: Vec<bool> = (0..m)
            .map(|i| {
                let end = current.paths[i].length();
                tau[i] >= current.time_reaching(i, end - 1e-6)
                    && current.velocity_of(i, tau[i]).abs() < 1e-9
            })
            .collect();
        let advancing = vec![true; m];
        let snap = Snapshot {
            now,
            tau: &tau,
            advancing: &advancing,
            arrived: &arrived,
            revision: current.revision,
            heading: &[],
            standing: &[],
        };
        if pending.is_none() {
            match life.revise(&snap, now + LEAD) {
                Some(Ok(r)) => pending = Some(r),
                Some(Err(e)) => panic!("at {now:.1} s: {e}"),
                None => {}
            }
        } else {
            life.observe(&snap);
        }
        if life.done() {
            break;
        }
        for t in tau.iter_mut() {
            *t += STEP;
        }
    }
    (life, now, revisions)
}

#[test]
fn the_ring_cell_completes_its_missions_close_to_free_drive() {
    let cell = Cell::load(&cells().join("ring-cell.toml")).unwrap();
    let ms = missions::load(&cells().join("ring-cell.missions.toml"), &cell).unwrap();
    let (life, end, revisions) = run(cell, ms, 900.0);
    let sum = life.summary(end);
    eprintln!("{sum:?} in {end:.1} s, {revisions} revisions");
    assert_eq!(sum.completed, 48, "{sum:?}");
    assert!(sum.over_free_p50 <= 1.3, "{sum:?}");
    assert!(life
        .missions
        .iter()
        .all(|r| r.drives > 0 || r.free_drive == 0.0));
}

#[test]
fn random_mission_streams_complete_and_every_revision_checks() {
    let cell = Cell::load(&cells().join("ring-cell.toml")).unwrap();
    for seed in [3, 17, 2024] {
        let ms = missions::generate(&cell, 30, 200.0, seed);
        let (life, end, _) = run(cell.clone(), ms, 1200.0);
        let sum = life.summary(end);
        eprintln!("seed {seed}: {sum:?}");
        assert_eq!(sum.completed, 30, "seed {seed}: {sum:?}");
    }
}

#[test]
fn a_mission_to_a_station_a_parked_robot_never_leaves_waits_and_says_so() {
    let cell = Cell::load(&cells().join("ring-cell.toml")).unwrap();
    // r1 is sent to P2, where r2 stays; r3 goes to P4 and back to P3.
    let text = "[[mission]]\nat = 1.0\nrobot = \"r1\"\nto = \"P2\"\n\
                [[mission]]\nat = 2.0\nrobot = \"r3\"\nto = \"P4\"\n\
                [[mission]]\nat = 3.0\nrobot = \"r3\"\nto = \"P3\"\n";
    let ms = missions::parse(text, std::path::Path::new("m.toml"), &cell).unwrap();
    let (life, end, _) = run(cell, ms, 120.0);
    let sum = life.summary(end);
    assert_eq!(sum.completed, 2, "{sum:?}");
    assert!(life.missions[0].arrived.is_none());
    assert_eq!(
        sum.waits,
        ["mission 0 (r1 to P2) waits at 1.0 s: r2 is parked there"],
        "{sum:?}"
    );
}
