//! `paracord hil CELL --missions FILE`: the ring cell's 48 missions over five minutes run in
//! lockstep with the executor and simulated unicycles, planned into the running fleet as
//! schedule revisions; every mission completes with every property held at the true poses,
//! the missions take at most 1.3 times their drives alone at the median, also with one
//! robot stalled for 10 s, and the run is repeatable (the same trace hash).

use paracord_tests::paracord;

/// The run's stdout and whether it exited 0.
fn hil(extra: &[&str]) -> (bool, String) {
    let mut args = vec![
        "hil",
        "config/cells/ring-cell.toml",
        "--missions",
        "config/cells/ring-cell.missions.toml",
    ];
    args.extend_from_slice(extra);
    let out = paracord(&args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    (out.status.success(), stdout)
}

/// The number after `key` on the line that starts with `line`.
fn figure(stdout: &str, line: &str, key: &str) -> f64 {
    let l = stdout
        .lines()
        .find(|l| l.starts_with(line))
        .unwrap_or_else(|| panic!("no line {line:?} in\n{stdout}"));
    let at = l.find(key).unwrap_or_else(|| panic!("no {key:?} in {l}")) + key.len();
    l[at..]
        .split_whitespace()
        .next()
        .and_then(|x| x.trim_end_matches([',', ';']).parse().ok())
        .unwrap_or_else(|| panic!("no number after {key:?} in {l}"))
}

fn check(ok: bool, stdout: &str) {
    assert!(ok, "{stdout}");
    assert!(stdout.contains("missions: 48 of 48 completed"), "{stdout}");
    assert!(stdout.contains("all properties held"), "{stdout}");
    assert!(!stdout.contains("violated"), "{stdout}");
    let p50 = figure(stdout, "missions:", "over free drive p50 ");
    assert!(p50 <= 1.3, "p50 {p50}\n{stdout}");
    let clearance = figure(stdout, "true poses:", "min clearance ");
    assert!(clearance >= 0.05, "{stdout}");
}

#[test]
fn the_ring_cell_completes_its_missions_repeatably() {
    let (ok, first) = hil(&[]);
    check(ok, &first);
    let (_, again) = hil(&[]);
    let hash = |s: &str| {
        s.lines()
            .find_map(|l| l.strip_prefix("trace hash ").map(str::to_string))
            .unwrap_or_default()
    };
    assert_eq!(hash(&first), hash(&again));
    assert!(!hash(&first).is_empty());
}

#[test]
fn with_a_robot_stalled_for_ten_seconds_the_missions_still_complete() {
    let (ok, out) = hil(&["--faults", "config/cells/faults/r3-stall-10s.toml"]);
    check(ok, &out);
    // The stall struck: the run is not the one without it.
    let (_, free) = hil(&[]);
    let hash = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("trace hash "))
            .map(str::to_string)
    };
    assert_ne!(hash(&out), hash(&free));
}
