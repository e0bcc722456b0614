//! `paracord hil --record`: the run as MCAP, read back with the reference `mcap` reader.
//! Every channel is there with its schema, every cycle has its status, setpoints and
//! planned poses, every report its feedback and pose, the scene comes at 10 Hz with every
//! robot's path and footprints, and the messages are the run's: the status's plan time
//! never goes back and ends at the makespan, the last feedback has each robot at its goal.

use std::collections::BTreeMap;

use paracord_tests::paracord;
use serde_json::Value;

#[test]
fn a_recorded_run_reads_back_with_every_channel_and_message() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let out = paracord(&[
        "hil",
        "config/crossing-short.toml",
        "--record",
        file.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // "... N cycles in ..." and "recorded N cycles (M messages) to ...".
    let cycles: usize = stdout
        .split(" cycles in ")
        .next()
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cycle count in\n{stdout}"));
    let recorded = stdout
        .lines()
        .find(|l| l.contains("recorded "))
        .unwrap_or_else(|| panic!("no recording line in\n{stdout}"));
    assert!(
        recorded.contains(&format!("recorded {cycles} cycles")),
        "{recorded}"
    );

    let bytes = std::fs::read(&file).unwrap();
    let mut per_topic: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    let mut schemas: BTreeMap<String, (String, String)> = BTreeMap::new();
    let mut last_time = 0u64;
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = message.expect("a readable message");
        assert!(m.log_time >= last_time, "log times go back");
        last_time = m.log_time;
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        schemas.insert(
            m.channel.topic.clone(),
            (schema.name.clone(), schema.encoding.clone()),
        );
        let v: Value = serde_json::from_slice(&m.data).expect("JSON messages");
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(v);
    }
    let count = |t: &str| per_topic.get(t).map(|v| v.len()).unwrap_or(0);
    assert_eq!(count("/paracord/status"), cycles);
    for robot in ["A1", "A2"] {
        let t = |what: &str| format!("/paracord/{robot}/{what}");
        assert_eq!(count(&t("setpoint")), cycles, "{robot}");
        assert_eq!(count(&t("planned_pose")), cycles, "{robot}");
        // Reports arrive from the first cycle after the drivers start.
        let fb = count(&t("feedback"));
        assert!(
            fb + 2 >= cycles && fb <= cycles,
            "{robot}: {fb} of {cycles}"
        );
        assert_eq!(count(&t("pose")), fb, "{robot}");
        assert_eq!(
            schemas[&t("pose")],
            ("foxglove.PoseInFrame".into(), "jsonschema".into())
        );
        // The last report has the robot at the end of its 3 m path.
        let last = per_topic[&t("feedback")].last().unwrap();
        assert!(
            (last["s"].as_f64().unwrap() - 3.0).abs() < 0.02,
            "{robot}: {last}"
        );
    }
    assert_eq!(
        schemas["/paracord/scene"],
        ("foxglove.SceneUpdate".into(), "jsonschema".into())
    );
    // 10 Hz of a 100 Hz run.
    let scenes = count("/paracord/scene");
    assert_eq!(
        scenes,
        cycles.div_ceil(10),
        "{scenes} scenes of {cycles} cycles"
    );
    let scene = &per_topic["/paracord/scene"][scenes / 2];
    let entities = scene["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 2);
    for e in entities {
        // The path, the planned footprint and the reported one (a 4-corner loop).
        let lines = e["lines"].as_array().unwrap();
        assert_eq!(lines.len(), 3, "{e}");
        assert_eq!(lines[2]["type"], 1);
        assert_eq!(lines[2]["points"].as_array().unwrap().len(), 4);
    }
    // Plan time never goes back and ends at the makespan; the run ends stopped.
    let status = &per_topic["/paracord/status"];
    let plan: Vec<f64> = status
        .iter()
        .map(|s| s["plan_time"].as_f64().unwrap())
        .collect();
    assert!(plan.windows(2).all(|w| w[1] >= w[0]));
    assert!(plan[plan.len() - 1] > 9.0, "{}", plan[plan.len() - 1]);
    assert_eq!(status.last().unwrap()["mode"], "stop");
}
