//! `paracord bench latency` runs as a user runs it: a short run over iceoryx2 and UDP ends
//! with exit 0, prints its tables and writes JSON whose every figure is a measurement
//! (samples taken, hold trials completed and raising alarms, ordered percentiles). No time
//! is asserted.
//! Its own test binary, so that its busy-polling peer never runs beside the real-time
//! tests.

use paracord_tests::paracord;

#[test]
fn a_short_latency_run_measures_every_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("latency.json");
    let out = paracord(&[
        "bench",
        "latency",
        "--runs",
        "1",
        "--robots",
        "2,3",
        "--rates",
        "1000",
        "--transports",
        "iceoryx2,udp",
        "--floor-samples",
        "2000",
        "--paced-floor-samples",
        "500",
        "--samples",
        "100",
        "--max-seconds",
        "3",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for heading in [
        "floor:",
        "setpoint delivery:",
        "one driver's view:",
        "hold reaction:",
        "loop jitter:",
    ] {
        assert!(stdout.contains(heading), "no {heading} table:\n{stdout}");
    }
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let run = &runs[0];
    let ordered = |s: &serde_json::Value, what: &str| {
        let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{what}: no {k}"));
        assert!(f("samples") > 0.0, "{what}: no samples");
        let (min, p50, p99, p999, max) = (
            f("min_us"),
            f("p50_us"),
            f("p99_us"),
            f("p999_us"),
            f("max_us"),
        );
        assert!(
            0.0 < min && min <= p50 && p50 <= p99 && p99 <= p999 && p999 <= max,
            "{what}: percentiles out of order: {s}"
        );
    };
    let floors = run["floor"].as_array().unwrap();
    assert_eq!(floors.len(), 3, "busy-poll, waitset and paced busy-poll");
    assert_eq!(floors[2]["paced_hz"].as_f64(), Some(1000.0));
    assert_eq!(floors[2]["one_way"]["samples"].as_f64(), Some(500.0));
    for f in floors {
        ordered(&f["one_way"], "floor one way");
        ordered(&f["round_trip"], "floor round trip");
    }
    let deliveries = run["delivery"].as_array().unwrap();
    assert_eq!(deliveries.len(), 4, "2 transports x 1 rate x 2 fleet sizes");
    for d in deliveries {
        let what = format!(
            "{} with {} robots",
            d["config"]["transport"], d["config"]["robots"]
        );
        ordered(&d["drivers"]["delivery"], &what);
        // Every robot's setpoints arrive: at least a second's worth at 1 kHz.
        let samples = d["drivers"]["delivery"]["samples"].as_f64().unwrap();
        let robots = d["config"]["robots"].as_f64().unwrap();
        assert!(
            samples >= robots * 1000.0,
            "{what}: only {samples} setpoints"
        );
        // One robot alone every 4th cycle: a quarter of the cycles, less the hold trials.
        ordered(&d["drivers"]["own_poll"], &format!("{what}: own poll"));
        let own = d["drivers"]["own_poll"]["samples"].as_f64().unwrap();
        assert!(
            own >= 0.1 * samples / robots,
            "{what}: only {own} own-poll samples of {samples}"
        );
        ordered(
            &d["drivers"]["hold_reaction"],
            &format!("{what}: hold reaction"),
        );
        // The in-run floor: a ping per period during the run itself, less the first ones.
        ordered(
            &d["drivers"]["in_run_floor"],
            &format!("{what}: in-run floor"),
        );
        let pings = d["drivers"]["in_run_floor"]["samples"].as_f64().unwrap();
        let cycles = d["jitter"]["cycles"].as_f64().unwrap();
        assert!(
            pings >= 0.5 * cycles,
            "{what}: {pings} in-run pings in {cycles} cycles"
        );
        // The faults of the hold trials reached the executor as alarms, between deadlines.
        assert!(
            d["alarm_cycles"].as_f64().unwrap() >= 1.0,
            "{what}: no alarm cycle in {} hold trials",
            d["drivers"]["hold_reaction"]["samples"]
        );
        assert!(
            d["jitter"]["cycles"].as_f64().unwrap() >= 2000.0,
            "{what}: too few cycles"
        );
        assert!(
            !d["rt"].as_array().unwrap().is_empty(),
            "{what}: no real-time settings"
        );
    }
}
