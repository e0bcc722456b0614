//! A run as an MCAP file (`paracord-exec --record`, `paracord hil --record`), so that it
//! opens in Foxglove: the executor's status, every robot's setpoints and reports, its
//! reported and planned poses, and a 3-D scene of the paths and footprints.
//!
//! Written after the run from its [`Trace`] (the loop itself only fills preallocated
//! rows). Every message is JSON (`message_encoding` `json`, schemas `jsonschema`); log
//! times are the run's clock from `start_ns`. The channels:
//!
//! | topic | schema | rate |
//! |---|---|---|
//! | `/paracord/status` | `paracord.Status` | every cycle |
//! | `/paracord/ROBOT/setpoint` | `paracord.Setpoint` | every cycle |
//! | `/paracord/ROBOT/feedback` | `paracord.Feedback` | every cycle with a report |
//! | `/paracord/ROBOT/pose` | `foxglove.PoseInFrame` (reported) | every cycle with a report |
//! | `/paracord/ROBOT/planned_pose` | `foxglove.PoseInFrame` | every cycle |
//! | `/paracord/scene` | `foxglove.SceneUpdate` | [`SCENE_RATE`] Hz: paths, reported footprints (solid) and planned ones (thin) |
//!
//! Positions are in the scenario's world frame, `frame_id` `world`.

use std::collections::BTreeMap;
use std::fmt;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use paracord_shared::geometry::Pose;
use paracord_shared::wire::Schedule;
use serde_json::{json, Value};

use crate::trace::Trace;

/// Scene updates per second.
pub const SCENE_RATE: f64 = 10.0;

/// Points per path line in the scene (spread along its length).
const PATH_POINTS: usize = 200;

/// Why a recording was not written.
#[derive(Debug)]
pub enum RecordError {
    /// The file could not be created or written.
    Io(std::io::Error),
    /// The MCAP writer failed.
    Mcap(mcap::McapError),
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecordError::Io(e) => write!(f, "cannot write the recording: {e}"),
            RecordError::Mcap(e) => write!(f, "cannot write the MCAP recording: {e}"),
        }
    }
}

impl std::error::Error for RecordError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RecordError::Io(e) => Some(e),
            RecordError::Mcap(e) => Some(e),
        }
    }
}

impl From<mcap::McapError> for RecordError {
    fn from(e: mcap::McapError) -> Self {
        RecordError::Mcap(e)
    }
}

/// The JSON schemas of the channels: what each message holds.
fn schema(name: &str) -> Value {
    let num = json!({"type": "number"});
    let vec3 = json!({"type": "object", "properties": {"x": num, "y": num, "z": num}});
    let quat = json!({"type": "object", "properties": {"x": num, "y": num, "z": num, "w": num}});
    let pose = json!({"type": "object", "properties": {"position": vec3, "orientation": quat}});
    let time = json!({"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}});
    match name {
        "paracord.Status" => json!({
            "title": name, "type": "object",
            "properties": {
                "timestamp": time, "plan_time": num, "mode": {"type": "string"},
                "u_rep": num, "min_clearance": num,
                "hold_cause": {"type": "integer"}, "hold_robot": {"type": "integer"}
            }
        }),
        "paracord.Setpoint" => json!({
            "title": name, "type": "object",
            "properties": {"timestamp": time, "velocity": num, "reference_s": num, "mode": {"type": "string"}}
        }),
        "paracord.Feedback" => json!({
            "title": name, "type": "object",
            "properties": {"timestamp": time, "s": num, "v": num, "x": num, "y": num, "theta": num}
        }),
        "foxglove.PoseInFrame" => json!({
            "title": name, "type": "object",
            "properties": {"timestamp": time, "frame_id": {"type": "string"}, "pose": pose}
        }),
        _ => json!({
            "title": name, "type": "object",
            "properties": {
                "deletions": {"type": "array"},
                "entities": {"type": "array", "items": {"type": "object", "properties": {
                    "timestamp": time, "frame_id": {"type": "string"}, "id": {"type": "string"},
                    "lines": {"type": "array"}
                }}}
            }
        }),
    }
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn pose_json(pose: &Pose) -> Value {
    let h = 0.5 * pose.heading;
    json!({
        "position": {"x": pose.position.x, "y": pose.position.y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()}
    })
}

/// A line of the scene: `points` (x, y) closed or not, `thickness` m, colour RGBA.
fn line(points: &[(f64, f64)], closed: bool, thickness: f64, colour: [f64; 4]) -> Value {
    json!({
        "type": if closed { 1 } else { 0 },
        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "thickness": thickness,
        "scale_invisible": false,
        "points": points.iter().map(|(x, y)| json!({"x": x, "y": y, "z": 0.0})).collect::<Vec<_>>(),
        "color": {"r": colour[0], "g": colour[1], "b": colour[2], "a": colour[3]},
        "colors": [],
        "indices": []
    })
}

/// The footprint of robot `i` of `s` at `pose`, as points in the world.
fn footprint_at(s: &Schedule, i: usize, pose: &Pose) -> Vec<(f64, f64)> {
    let (c, n) = (pose.heading.cos(), pose.heading.sin());
    s.footprints[i]
        .vertices()
        .iter()
        .map(|v| {
            (
                pose.position.x + c * v.x - n * v.y,
                pose.position.y + n * v.x + c * v.y,
            )
        })
        .collect()
}

/// A colour per robot.
fn colour(i: usize) -> [f64; 3] {
    const C: [[f64; 3]; 6] = [
        [0.0, 0.45, 0.74],
        [0.85, 0.33, 0.1],
        [0.47, 0.67, 0.19],
        [0.49, 0.18, 0.56],
        [0.93, 0.69, 0.13],
        [0.3, 0.75, 0.93],
    ];
    C[i % C.len()]
}

/// Writes `trace` of a run of `schedule` as MCAP into `out`; `start_ns` is the log time
/// of the run's start. Returns the number of messages written.
pub fn write_mcap<W: Write + Seek>(
    out: W,
    schedule: &Schedule,
    trace: &Trace,
    start_ns: u64,
) -> Result<u64, RecordError> {
    let mut w = mcap::Writer::with_options(
        out,
        mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library("paracord"),
    )?;
    let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
    for name in [
        "paracord.Status",
        "paracord.Setpoint",
        "paracord.Feedback",
        "foxglove.PoseInFrame",
        "foxglove.SceneUpdate",
    ] {
        let data = serde_json::to_vec(&schema(name)).unwrap_or_default();
        schemas.insert(name, w.add_schema(name, "jsonschema", &data)?);
    }
    let none = BTreeMap::new();
    let channel = |w: &mut mcap::Writer<W>, topic: &str, schema: &str| {
        w.add_channel(schemas[schema], topic, "json", &none)
    };
    let m = schedule.dim().min(trace.robots());
    let status = channel(&mut w, "/paracord/status", "paracord.Status")?;
    let scene = channel(&mut w, "/paracord/scene", "foxglove.SceneUpdate")?;
    let mut per_robot = Vec::with_capacity(m);
    for name in &schedule.names[..m] {
        let topic = |what: &str| format!("/paracord/{name}/{what}");
        per_robot.push([
            channel(&mut w, &topic("setpoint"), "paracord.Setpoint")?,
            channel(&mut w, &topic("feedback"), "paracord.Feedback")?,
            channel(&mut w, &topic("pose"), "foxglove.PoseInFrame")?,
            channel(&mut w, &topic("planned_pose"), "foxglove.PoseInFrame")?,
        ]);
    }
    let paths: Vec<Vec<(f64, f64)>> = schedule.paths[..m]
        .iter()
        .map(|p| {
            (0..=PATH_POINTS)
                .map(|k| {
                    let q = p.pose(p.length() * k as f64 / PATH_POINTS as f64).position;
                    (q.x, q.y)
                })
                .collect()
        })
        .collect();
    let mut count = 0u64;
    let mut seq = 0u32;
    let mut put = |w: &mut mcap::Writer<W>, id: u16, ns: u64, v: &Value| {
        seq = seq.wrapping_add(1);
        count += 1;
        let data = serde_json::to_vec(v).unwrap_or_default();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: seq,
                log_time: ns,
                publish_time: ns,
            },
            &data,
        )
    };
    // The scene of each 1 / SCENE_RATE s of the run comes with its first cycle.
    let mut last_scene: Option<i64> = None;
    for row in trace.iter() {
        let ns = start_ns + (row.t.max(0.0) * 1e9) as u64;
        let mode = row.mode.name();
        put(
            &mut w,
            status,
            ns,
            &json!({
                "timestamp": stamp(ns), "plan_time": row.plan_time, "mode": mode,
                "u_rep": row.u_rep, "min_clearance": row.min_clearance.min(1e9),
                "hold_cause": row.hold.0, "hold_robot": row.hold.1
            }),
        )?;
        let bucket = (row.t * SCENE_RATE + 1e-6).floor() as i64;
        let scene_due = last_scene != Some(bucket);
        let mut entities = Vec::new();
        for (i, ids) in per_robot.iter().enumerate() {
            let r = row.robot(i);
            let planned =
                schedule.paths[i].pose(r.reference_s.clamp(0.0, schedule.paths[i].length()));
            put(
                &mut w,
                ids[0],
                ns,
                &json!({"timestamp": stamp(ns), "velocity": r.command,
                        "reference_s": r.reference_s, "mode": mode}),
            )?;
            put(
                &mut w,
                ids[3],
                ns,
                &json!({"timestamp": stamp(ns), "frame_id": "world", "pose": pose_json(&planned)}),
            )?;
            let reported = r.s.is_finite().then(|| {
                Pose::new(
                    paracord_shared::geometry::vec2(r.pose[0], r.pose[1]),
                    r.pose[2],
                )
            });
            if let Some(pose) = &reported {
                put(
                    &mut w,
                    ids[1],
                    ns,
                    &json!({"timestamp": stamp(ns), "s": r.s, "v": r.v,
                            "x": r.pose[0], "y": r.pose[1], "theta": r.pose[2]}),
                )?;
                put(
                    &mut w,
                    ids[2],
                    ns,
                    &json!({"timestamp": stamp(ns), "frame_id": "world", "pose": pose_json(pose)}),
                )?;
            }
            if scene_due {
                let [r0, g0, b0] = colour(i);
                let mut lines = vec![
                    line(&paths[i], false, 0.02, [r0, g0, b0, 0.5]),
                    line(
                        &footprint_at(schedule, i, &planned),
                        true,
                        0.01,
                        [r0, g0, b0, 0.6],
                    ),
                ];
                if let Some(pose) = &reported {
                    lines.push(line(
                        &footprint_at(schedule, i, pose),
                        true,
                        0.04,
                        [r0, g0, b0, 1.0],
                    ));
                }
                entities.push(json!({
                    "timestamp": stamp(ns), "frame_id": "world",
                    "id": schedule.names[i].as_str(), "lifetime": {"sec": 0, "nsec": 0},
                    "frame_locked": false, "metadata": [], "arrows": [], "cubes": [],
                    "spheres": [], "cylinders": [], "lines": lines, "triangles": [],
                    "texts": [], "models": []
                }));
            }
        }
        if scene_due {
            last_scene = Some(bucket);
            put(
                &mut w,
                scene,
                ns,
                &json!({"deletions": [], "entities": entities}),
            )?;
        }
    }
    w.finish()?;
    Ok(count)
}

/// Writes `trace` of a run of `schedule` as an MCAP file at `path` (see [`write_mcap`]).
pub fn write_mcap_file(
    path: &Path,
    schedule: &Schedule,
    trace: &Trace,
    start_ns: u64,
) -> Result<u64, RecordError> {
    let file = std::fs::File::create(path).map_err(RecordError::Io)?;
    write_mcap(BufWriter::new(file), schedule, trace, start_ns)
}
