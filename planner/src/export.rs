//! Writes plans as `schedule.json` and `trajectory.csv`.
//!
//! The JSON carries everything a consumer needs to follow or re-check the plan: the
//! robots (footprint polygon in the body frame, counter-clockwise, and the path as line
//! and arc segments), the knots of the coordination path in time, and the metrics. No
//! timing information is written, so the same scenario and seed give byte-identical files.

use std::fmt::Write as _;
use std::io;
use std::path::Path as FsPath;

use paracord_shared::path::Segment;
use serde::Serialize;

use crate::scenario::Scenario;
use crate::schedule::{Metrics, Plan};
use crate::space::Space;

/// Name of the format in `schedule.json`.
pub const FORMAT: &str = "paracord-schedule";
/// Version of the format in `schedule.json`.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Serialize)]
struct ScheduleFile<'a> {
    scenario: &'a str,
    dt: f64,
    robots: Vec<RobotOut<'a>>,
    knots: Vec<KnotOut<'a>>,
    metrics: Metrics,
    format: &'static str,
    version: u32,
    objective: &'a str,
    mu: f64,
    planner: PlannerOut,
}

#[derive(Serialize)]
struct RobotOut<'a> {
    name: &'a str,
    max_speed: f64,
    path_length: f64,
    footprint: Vec<[f64; 2]>,
    path: Vec<SegmentOut>,
}

/// A path segment as `schedule.json` holds it.
#[derive(Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum SegmentOut {
    Line {
        start: [f64; 2],
        heading: f64,
        length: f64,
    },
    Arc {
        center: [f64; 2],
        radius: f64,
        start_angle: f64,
        turn: f64,
    },
}

#[derive(Serialize)]
struct KnotOut<'a> {
    t: f64,
    s: &'a [f64],
}

#[derive(Serialize)]
struct PlannerOut {
    samples: usize,
    neighbours: usize,
    step: f64,
    eta: f64,
    d_star: f64,
    u_max: f64,
    seed: u64,
    margin: f64,
    allow_reverse: bool,
    vertices: usize,
    edges: usize,
}

/// Roadmap size, for the record in `schedule.json`.
#[derive(Clone, Copy, Debug)]
pub struct RoadmapSize {
    /// Vertices.
    pub vertices: usize,
    /// Edges.
    pub edges: usize,
}

/// The `schedule.json` text of a plan.
pub fn schedule_json(
    sc: &Scenario,
    plan: &Plan,
    metrics: &Metrics,
    objective: &str,
    mu: f64,
    size: RoadmapSize,
) -> String {
    let robots = sc
        .robots
        .iter()
        .map(|r| RobotOut {
            name: &r.name,
            max_speed: r.max_speed,
            path_length: r.path.length(),
            footprint: r.footprint.vertices().iter().map(|v| [v.x, v.y]).collect(),
            path: r
                .path
                .segments()
                .iter()
                .map(|s| match *s {
                    Segment::Line {
                        start,
                        heading,
                        length,
                        ..
                    } => SegmentOut::Line {
                        start: [start.x, start.y],
                        heading,
                        length,
                    },
                    Segment::Arc {
                        center,
                        radius,
                        start_angle,
                        turn,
                    } => SegmentOut::Arc {
                        center: [center.x, center.y],
                        radius,
                        start_angle,
                        turn,
                    },
                })
                .collect(),
        })
        .collect();
    let knots = (0..plan.len())
        .map(|k| KnotOut {
            t: plan.times[k],
            s: plan.knot(k),
        })
        .collect();
    let p = &sc.params;
    let file = ScheduleFile {
        scenario: &sc.name,
        dt: sc.dt,
        robots,
        knots,
        metrics: *metrics,
        format: FORMAT,
        version: FORMAT_VERSION,
        objective,
        mu,
        planner: PlannerOut {
            samples: p.samples,
            neighbours: p.neighbours,
            step: p.step,
            eta: p.safety.eta,
            d_star: p.safety.d_star,
            u_max: p.safety.u_max,
            seed: p.seed,
            margin: p.margin,
            allow_reverse: p.allow_reverse,
            vertices: size.vertices,
            edges: size.edges,
        },
    };
    // Serialising plain structs of numbers and strings cannot fail.
    let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
    text.push('\n');
    text
}

/// Sample times of the trajectory: every `dt` from 0, and the makespan itself.
pub fn sample_times(makespan: f64, dt: f64) -> Vec<f64> {
    let mut times = Vec::new();
    let mut k = 0u64;
    loop {
        let t = k as f64 * dt;
        if t >= makespan - 1e-9 {
            break;
        }
        times.push(t);
        k += 1;
    }
    times.push(makespan);
    times
}

/// The `trajectory.csv` text: `t,robot,s,v,x,y,theta`, a row per robot every `dt` from 0
/// up to and including the makespan. `v` is the signed speed along the path on the
/// interval that starts at `t` (0 on the last row).
pub fn trajectory_csv(sc: &Scenario, space: &Space, plan: &Plan, dt: f64) -> String {
    let times = sample_times(plan.makespan(), dt);
    let m = space.dim();
    let mut states = vec![0.0; times.len() * m];
    for (k, &t) in times.iter().enumerate() {
        plan.state_at(t, &mut states[k * m..(k + 1) * m]);
    }
    let mut out = String::from("t,robot,s,v,x,y,theta\n");
    for (k, &t) in times.iter().enumerate() {
        for i in 0..m {
            let s = states[k * m + i];
            let v = if k + 1 < times.len() {
                (states[(k + 1) * m + i] - s) / (times[k + 1] - t)
            } else {
                0.0
            };
            let pose = space.paths[i].pose(s);
            let theta = angle_text(pose.heading);
            let _ = writeln!(
                out,
                "{t:.6},{},{s:.6},{v:.6},{:.6},{:.6},{theta}",
                sc.robots[i].name, pose.position.x, pose.position.y
            );
        }
    }
    out
}

/// An angle in (-pi, pi] as text: six decimals, or the exact shortest form where rounding
/// to six decimals would leave the interval (next to +-pi).
fn angle_text(theta: f64) -> String {
    let short = format!("{theta:.6}");
    match short.parse::<f64>() {
        Ok(x) if x > -std::f64::consts::PI && x <= std::f64::consts::PI => short,
        _ => format!("{theta}"),
    }
}

/// Writes `text` to `path` atomically (a temporary file renamed into place).
pub fn write_atomic(path: &FsPath, text: &str) -> io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// The schedule in the shared-memory encoding (see `paracord_shared::wire`): what
/// `paracord publish` puts on the fleet's schedule service.
pub fn schedule_wire(
    names: &[String],
    space: &Space,
    plan: &Plan,
    dt: f64,
) -> Result<Vec<u8>, String> {
    use paracord_shared::wire::{WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, VERSION};
    let m = space.dim();
    let header = WireHeader {
        magic: MAGIC,
        version: VERSION,
        robots: u16::try_from(m).map_err(|_| "too many robots".to_string())?,
        knots: u32::try_from(plan.len()).map_err(|_| "too many knots".to_string())?,
        dt,
        eta: space.safety.eta,
        d_star: space.safety.d_star,
        u_max: space.safety.u_max,
        margin: space.margin,
        step: space.step,
    };
    let enc = |e: postcard::Error| format!("cannot encode the schedule: {e}");
    let mut out = postcard::to_allocvec(&header).map_err(enc)?;
    for (i, name) in names.iter().enumerate() {
        let path = &space.paths[i];
        let start = path.pose(0.0);
        let mut segments = heapless::Vec::new();
        for seg in path.segments() {
            let w = match *seg {
                Segment::Line { length, .. } => WireSegment::Line(length),
                Segment::Arc { radius, turn, .. } => WireSegment::Arc(radius, turn),
            };
            segments
                .push(w)
                .map_err(|_| "too many segments".to_string())?;
        }
        let mut footprint = heapless::Vec::new();
        for v in space.footprints[i].vertices() {
            footprint
                .push([v.x, v.y])
                .map_err(|_| "too many footprint vertices".to_string())?;
        }
        let robot = WireRobot {
            name: heapless::String::try_from(name.as_str()).map_err(|_| {
                format!(
                    "robot name {name:?} is longer than {} bytes",
                    paracord_shared::wire::MAX_NAME
                )
            })?,
            max_speed: space.max_speeds[i],
            start: [start.position.x, start.position.y],
            heading: start.heading,
            segments,
            footprint,
        };
        out.extend(postcard::to_allocvec(&robot).map_err(enc)?);
    }
    for k in 0..plan.len() {
        let knot = WireKnot {
            t: plan.times[k],
            s: heapless::Vec::from_slice(plan.knot(k))
                .map_err(|_| "too many robots".to_string())?,
        };
        out.extend(postcard::to_allocvec(&knot).map_err(enc)?);
    }
    let crc = paracord_shared::wire::checksum(&out);
    out.extend(crc.to_le_bytes());
    Ok(out)
}
