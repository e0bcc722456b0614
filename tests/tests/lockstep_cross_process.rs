//! The same hardware-in-the-loop case gives the same trace hash in one process and across
//! processes (paracord-exec --lockstep and one paracord-sim --lockstep per robot over
//! iceoryx2, each step acknowledged before the next).

use paracord_tests::{exec_bin, paracord, sim_bin};

#[test]
fn cross_process_lockstep_traces_hash_like_in_process_ones() {
    // The executor and driver binaries must exist next to paracord.
    exec_bin();
    sim_bin();
    let cases = [
        ("paper-experiment", None),
        ("paper-experiment", Some("a2-stall-before-crossing")),
        ("paper-experiment", Some("feedback-dropout")),
        ("paper-experiment", Some("clock-jitter")),
        ("paper-experiment", Some("kill-driver")),
        ("intersection-four", Some("feedback-delay-50ms")),
        ("paper-three-robots", Some("position-noise")),
        ("warehouse-eight", Some("robot-slow-20")),
    ];
    for (scenario, fault) in cases {
        let file = format!("config/{scenario}.toml");
        let mut args = vec!["hil", file.as_str(), "--cross-process"];
        let fault_file = fault.map(|f| format!("config/faults/{f}.toml"));
        if let Some(f) = &fault_file {
            args.push("--faults");
            args.push(f);
        }
        let out = paracord(&args);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "{scenario} x {fault:?}: exit {:?}\n{stdout}\n{stderr}",
            out.status.code()
        );
        let hashes: Vec<&str> = stdout
            .lines()
            .filter(|l| l.contains("trace hash"))
            .collect();
        assert_eq!(
            hashes.len(),
            2,
            "{scenario} x {fault:?}: expected both hashes:\n{stdout}"
        );
        assert!(
            hashes[1].contains("the same"),
            "{scenario} x {fault:?}:\n{stdout}"
        );
        let h = |l: &str| {
            l.split_whitespace()
                .skip_while(|w| *w != "hash")
                .nth(1)
                .map(|w| w.trim_end_matches(':').to_string())
        };
        assert_eq!(h(hashes[0]), h(hashes[1]), "{scenario} x {fault:?}");
        eprintln!(
            "{scenario} x {}: {}",
            fault.unwrap_or("none"),
            hashes[0].trim()
        );
    }
}

#[test]
fn a_rescheduled_run_hashes_alike_across_processes() {
    // A 10 s stall of the robot that passes first at a crossing of the 16-robot dense
    // warehouse: the executor reschedules (a decision of the worker thread, taken 0.2 s
    // after its snapshot in lockstep) in one process and across processes alike.
    exec_bin();
    sim_bin();
    let dir = tempfile::tempdir().expect("a temporary directory");
    let faults = dir.path().join("stall.toml");
    std::fs::write(
        &faults,
        "name = \"stall-e1\"\ndescription = \"E1 stalls 10 s at 2 m\"\n\
         [[fault]]\nkind = \"stall\"\nrobot = 0\nat_position = 2.0\nduration = 10.0\n",
    )
    .unwrap();
    let out = paracord(&[
        "hil",
        "config/hard/dense-warehouse-sixteen.toml",
        "--method",
        "orders",
        "--execution",
        "reschedule",
        "--faults",
        faults.to_str().unwrap(),
        "--cross-process",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "exit {:?}\n{stdout}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let reschedules = stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("reschedules "))
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse::<u64>().ok())
        .unwrap_or(0);
    assert!(reschedules >= 1, "no reschedule in the run:\n{stdout}");
    let hashes: Vec<&str> = stdout
        .lines()
        .filter(|l| l.contains("trace hash"))
        .collect();
    assert_eq!(hashes.len(), 2, "{stdout}");
    assert!(hashes[1].contains("the same"), "{stdout}");
    eprintln!("{reschedules} reschedule(s); {}", hashes[1].trim());
}
