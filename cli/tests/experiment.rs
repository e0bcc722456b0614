//! `paracord experiment` on the paper's scenario: both cases bring every robot to its goal
//! without the footprints touching (at the simulated true poses), the planned case is the
//! faster, the reactive robot leaves its path (it drives farther than its path is long),
//! and the same command prints the same thing twice.

use std::path::PathBuf;
use std::process::Command;

const PARACORD: &str = env!("CARGO_BIN_EXE_paracord");

fn config(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(name)
}

fn experiment(scenario: &str) -> String {
    let out = Command::new(PARACORD)
        .arg("experiment")
        .arg(config(scenario))
        .arg("--no-figures")
        .output()
        .expect("run paracord experiment");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "exit {:?}\n{stdout}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The cells of the first table row whose first cell is `first` and that has `cells`
/// cells.
fn row<'a>(out: &'a str, first: &str, cells: usize) -> Vec<&'a str> {
    out.lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .find(|c| c.len() == cells && c[0] == first)
        .unwrap_or_else(|| panic!("no {first} row of {cells} cells in\n{out}"))
}

#[test]
fn the_paper_experiment_plans_faster_than_reacting_and_nobody_touches() {
    let out = experiment("paper-experiment.toml");
    assert_eq!(out, experiment("paper-experiment.toml"), "deterministic");
    let planned = row(&out, "planned", 4);
    let reactive = row(&out, "reactive", 4);
    let number = |c: &[&str], k: usize| -> f64 {
        c[k].parse()
            .unwrap_or_else(|_| panic!("{:?} is not a number in\n{out}", c[k]))
    };
    let (tp, tr) = (number(&planned, 1), number(&reactive, 1));
    assert!(tp < tr, "planned {tp} s, reactive {tr} s\n{out}");
    // The plan's own makespan is 31.24 s (A2 alone at 0.1 m/s over 3.124 m).
    assert!(tp >= 31.2, "{out}");
    for c in [&planned, &reactive] {
        assert!(number(c, 2) > 0.0, "the footprints touched:\n{out}");
        assert_eq!(c[3], "none", "a first contact:\n{out}");
    }
    // A2's detour: it drove farther than its path.
    let a2 = out
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .find(|c| c.len() == 6 && c[0] == "reactive" && c[1] == "A2")
        .expect("a reactive A2 row");
    let (driven, path) = (number(&a2, 3), number(&a2, 4));
    assert!(
        driven > path + 0.05,
        "A2 drove {driven} m of a {path} m path\n{out}"
    );
    assert!(number(&a2, 5) > 0.1, "A2 kept to its path:\n{out}");
    // The planned robots keep to their paths (the follower's few millimetres).
    for name in ["A1", "A2"] {
        let r = out
            .lines()
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .find(|c| c.len() == 6 && c[0] == "planned" && c[1] == name)
            .expect("a planned row");
        assert!(number(&r, 5) < 0.02, "{name} strayed:\n{out}");
    }
}
