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
