//! Writes plans as `schedule.json` and `trajectory.csv`.
//!
//! The JSON carries everything a consumer needs to follow or re-check the plan: the
//! robots (footprint polygon in the body frame, counter-clockwise, the path as line and
//! arc segments, the top speed and the acceleration limits), the knots of the schedule in
//! time (positions, and the velocities and constant accelerations until the next knot),
//! and the metrics. No timing information is written, so the same scenario and seed give
//! byte-identical files.

use std::fmt::Write as _;
use std::io;
use std::path::Path as FsPath;

use paracord_shared::footprint::Footprint;
use paracord_shared::path::{Path, Segment};
use paracord_shared::safety::SafetyParams;
use paracord_shared::wire::{Knot, Schedule, WireError};

use crate::io::scenario::Scenario;
use crate::io::schedule_file::{KnotEntry, PlannerEntry, RobotEntry, ScheduleFile, SegmentEntry};
use crate::space::Space;
use crate::timing::ramp::{Limits, Profile};
use crate::timing::schedule::Metrics;

pub use crate::io::schedule_file::{FORMAT, FORMAT_VERSION};

/// Roadmap size, for the record in `schedule.json`.
#[derive(Clone, Copy, Debug)]
pub struct RoadmapSize {
    /// Vertices.
    pub vertices: usize,
    /// Edges.
    pub edges: usize,
}

/// The `schedule.json` text of a plan's profile.
pub fn schedule_json(
    sc: &Scenario,
    profile: &Profile,
    metrics: &Metrics,
    objective: &str,
    mu: f64,
    size: RoadmapSize,
) -> String {
    let robots = sc
        .robots
        .iter()
        .map(|r| RobotEntry {
            name: r.name.clone(),
            max_speed: r.max_speed,
            max_accel: r.max_accel,
            max_decel: r.max_decel,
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
                    } => SegmentEntry::Line {
                        start: [start.x, start.y],
                        heading,
                        length,
                    },
                    Segment::Arc {
                        center,
                        radius,
                        start_angle,
                        turn,
                    } => SegmentEntry::Arc {
                        center: [center.x, center.y],
                        radius,
                        start_angle,
                        turn,
                    },
                    Segment::Pivot {
                        at,
                        heading,
                        radius,
                        turn,
                    } => SegmentEntry::Pivot {
                        at: [at.x, at.y],
                        heading,
                        radius,
                        turn,
                    },
                })
                .collect(),
        })
        .collect();
    let knots = (0..profile.len())
        .map(|k| KnotEntry {
            t: profile.times[k],
            s: profile.knot(k).to_vec(),
            v: Some(profile.velocity(k).to_vec()),
            a: Some(
                (0..profile.dim)
                    .map(|i| profile.acceleration(k, i))
                    .collect(),
            ),
        })
        .collect();
    let p = &sc.params;
    let file = ScheduleFile {
        scenario: sc.name.clone(),
        dt: sc.dt,
        robots,
        knots,
        metrics: *metrics,
        format: FORMAT.to_string(),
        version: FORMAT_VERSION,
        objective: objective.to_string(),
        mu,
        planner: PlannerEntry {
            samples: p.samples as u64,
            neighbours: p.neighbours as u64,
            step: p.step,
            eta: p.safety.eta,
            d_star: p.safety.d_star,
            u_max: p.safety.u_max,
            seed: p.seed,
            margin: p.margin,
            allow_reverse: p.allow_reverse,
            vertices: size.vertices as u64,
            edges: size.edges as u64,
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

/// The `trajectory.csv` text: `t,robot,s,v,a,x,y,theta`, a row per robot every `dt` from
/// 0 up to and including the makespan. `s`, `v` and `a` are the profile's position, signed
/// speed along the path and acceleration at `t` (those leaving a knot at `t`; at rest on
/// the last row).
pub fn trajectory_csv(sc: &Scenario, space: &Space, profile: &Profile, dt: f64) -> String {
    let times = sample_times(profile.makespan(), dt);
    let m = space.dim();
    let (mut s, mut v, mut a) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    let mut out = String::from("t,robot,s,v,a,x,y,theta\n");
    for &t in &times {
        profile.state_at(t, &mut s);
        profile.velocity_at(t, &mut v);
        profile.acceleration_at(t, &mut a);
        for i in 0..m {
            let (s, v, a) = (s[i], v[i], a[i]);
            let pose = space.paths[i].pose(s);
            let theta = angle_text(pose.heading);
            let _ = writeln!(
                out,
                "{t:.6},{},{s:.6},{v:.6},{a:.6},{:.6},{:.6},{theta}",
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

/// What the shared-memory schedule is made of, borrowed from wherever it is: the planner's
/// coordination space (`paracord plan`, `paracord hil`) or a `schedule.json` read back
/// (`paracord publish`), so that both give the same bytes through one encoder.
pub struct WireParts<'a> {
    /// Robot names.
    pub names: &'a [String],
    /// Paths.
    pub paths: &'a [Path],
    /// Footprints.
    pub footprints: &'a [Footprint],
    /// Top speeds, m/s.
    pub max_speeds: &'a [f64],
    /// Acceleration limits speeding up, m/s² (`f64::INFINITY`: none).
    pub max_accels: &'a [f64],
    /// Acceleration limits slowing down, m/s² (`f64::INFINITY`: none).
    pub max_decels: &'a [f64],
    /// The safety potential's parameters.
    pub safety: SafetyParams,
    /// Clearance margin, m.
    pub margin: f64,
    /// Planner step, m.
    pub step: f64,
    /// The schedule.
    pub profile: &'a Profile,
    /// Trajectory period, s.
    pub dt: f64,
}

impl<'a> WireParts<'a> {
    /// The parts of a profile in `space` for robots with `limits`.
    pub fn of(
        names: &'a [String],
        space: &'a Space,
        limits: &'a Limits,
        profile: &'a Profile,
        dt: f64,
    ) -> Self {
        WireParts {
            names,
            paths: &space.paths,
            footprints: &space.footprints,
            max_speeds: &space.max_speeds,
            max_accels: &limits.accel,
            max_decels: &limits.decel,
            safety: space.safety,
            margin: space.claimed_margin,
            step: space.step,
            profile,
            dt,
        }
    }

    /// The schedule in the shared-memory types of `paracord_shared::wire`.
    pub fn schedule(&self) -> Result<Box<Schedule>, WireError> {
        let m = self.profile.dim;
        let robots = [
            self.names.len(),
            self.paths.len(),
            self.footprints.len(),
            self.max_speeds.len(),
            self.max_accels.len(),
            self.max_decels.len(),
        ];
        if robots.iter().any(|&n| n != m) {
            return Err(WireError::RobotCount { found: m });
        }
        let mut s = Schedule::boxed();
        s.dt = self.dt;
        s.safety = self.safety;
        s.margin = self.margin;
        s.step = self.step;
        for (i, name) in self.names.iter().enumerate() {
            let name =
                heapless::String::try_from(name.as_str()).map_err(|_| WireError::BadRobot {
                    index: i,
                    what: "its name is longer than the bytes a schedule holds (wire::MAX_NAME)",
                })?;
            s.names.push(name).map_err(full(m))?;
            s.max_speeds.push(self.max_speeds[i]).map_err(full(m))?;
            s.max_accels.push(self.max_accels[i]).map_err(full(m))?;
            s.max_decels.push(self.max_decels[i]).map_err(full(m))?;
            s.paths.push(self.paths[i].clone()).map_err(full(m))?;
            s.footprints
                .push(self.footprints[i].clone())
                .map_err(full(m))?;
        }
        let p = self.profile;
        for k in 0..p.len() {
            let mut knot = Knot {
                t: p.times[k],
                s: [0.0; paracord_shared::MAX_ROBOTS],
                v: [0.0; paracord_shared::MAX_ROBOTS],
                a: [0.0; paracord_shared::MAX_ROBOTS],
            };
            knot.s[..m].copy_from_slice(p.knot(k));
            knot.v[..m].copy_from_slice(p.velocity(k));
            for i in 0..m {
                knot.a[i] = p.acceleration(k, i);
            }
            s.knots
                .push(knot)
                .map_err(|_| WireError::KnotCount { found: p.len() })?;
        }
        Ok(s)
    }

    /// The schedule's bytes, written by [`Schedule::encode_into`] (the encoder of the shared
    /// format): what `paracord publish` offers on the fleet's schedule service.
    pub fn encode(&self) -> Result<Vec<u8>, WireError> {
        let schedule = self.schedule()?;
        let mut buf = vec![0u8; paracord_shared::wire::MAX_ENCODED];
        let n = schedule.encode_into(&mut buf)?;
        buf.truncate(n);
        Ok(buf)
    }
}

/// The error of a robot list over its capacity.
fn full<T>(m: usize) -> impl FnOnce(T) -> WireError {
    move |_| WireError::RobotCount { found: m }
}

/// The bytes of a profile in `space` for robots with `limits` in the shared-memory
/// encoding (see [`WireParts`]).
pub fn schedule_wire(
    names: &[String],
    space: &Space,
    limits: &Limits,
    profile: &Profile,
    dt: f64,
) -> Result<Vec<u8>, WireError> {
    WireParts::of(names, space, limits, profile, dt).encode()
}
