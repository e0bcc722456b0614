//! Reads saved outputs back: `schedule.json` into the planner's own types, so that figures
//! and reports are made from exactly what was written, and `roadmap.json`.

use std::fmt;
use std::path::{Path as FsPath, PathBuf};

use paracord_shared::footprint::{Footprint, FootprintError};
use paracord_shared::geometry::vec2;
use paracord_shared::limits::{self, Range};
use paracord_shared::path::{Path, PathBuilder, PathError};
use paracord_shared::safety::{SafetyError, SafetyParams};
use paracord_shared::wire::WireError;
use serde::{Deserialize, Serialize};

use crate::io::export::WireParts;
use crate::io::schedule_file::{
    KnotEntry, RobotEntry, ScheduleFile as File, SegmentEntry, FORMAT, FORMAT_VERSION,
    OLDEST_VERSION,
};
use crate::methods::prm::roadmap::Roadmap;
use crate::space::Space;
use crate::timing::ramp::{Limits, Profile};
use crate::timing::schedule::Metrics;

/// Why a saved file could not be read: the file and what is wrong with it.
///
/// Its message names the file and what is wrong; the error underneath (the I/O error, the
/// JSON parser's, the path builder's), where there is one, is its
/// [`source`](std::error::Error::source), so `{:#}` of an `anyhow::Error` prints both.
#[derive(Debug)]
pub struct ReadError {
    /// The file.
    pub file: PathBuf,
    /// What is wrong.
    pub kind: ReadErrorKind,
}

/// What is wrong with a saved file.
#[derive(Debug)]
pub enum ReadErrorKind {
    /// The file cannot be opened or read.
    Io(std::io::Error),
    /// The file is larger than `max` bytes.
    TooLarge {
        /// The largest file read, bytes.
        max: u64,
    },
    /// The text is not JSON of the file's form.
    Json {
        /// The form: `schedule` or `roadmap`.
        what: &'static str,
        /// The parser's error (it names the line, the column and the unknown key).
        source: serde_json::Error,
    },
    /// A `schedule.json` of another format or version.
    Format {
        /// The file's format.
        format: String,
        /// The file's version.
        version: u32,
    },
    /// A value out of its range or inconsistent with the others: the key and what is
    /// wrong (`robots[0].max_speed (A1): must be a finite number in (0, 10], got 1000000`).
    Invalid(String),
    /// A robot's path cannot be built from its segments.
    Path {
        /// The robot.
        robot: String,
        /// The path builder's error.
        source: PathError,
    },
    /// A robot's footprint is not a convex polygon.
    Footprint {
        /// The robot.
        robot: String,
        /// The footprint's error.
        source: FootprintError,
    },
    /// The safety parameters are refused.
    Safety(SafetyError),
    /// The plan cannot be encoded as the schedule's shared-memory bytes.
    Encode(WireError),
}

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadErrorKind::Io(_) => write!(f, "cannot read"),
            ReadErrorKind::TooLarge { max } => {
                write!(f, "larger than {max} bytes: not a paracord output")
            }
            ReadErrorKind::Json { what, .. } => write!(f, "not a paracord {what}"),
            ReadErrorKind::Format { format, version } => write!(
                f,
                "format {format} version {version} is not {FORMAT} version {OLDEST_VERSION} to \
                 {FORMAT_VERSION}"
            ),
            ReadErrorKind::Invalid(message) => f.write_str(message),
            ReadErrorKind::Path { robot, .. } | ReadErrorKind::Footprint { robot, .. } => {
                write!(f, "robot {robot}")
            }
            ReadErrorKind::Safety(_) => write!(f, "the safety parameters"),
            ReadErrorKind::Encode(_) => write!(f, "cannot encode the schedule"),
        }
    }
}

impl std::error::Error for ReadErrorKind {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadErrorKind::Io(e) => Some(e),
            ReadErrorKind::Json { source, .. } => Some(source),
            ReadErrorKind::Path { source, .. } => Some(source),
            ReadErrorKind::Footprint { source, .. } => Some(source),
            ReadErrorKind::Safety(e) => Some(e),
            ReadErrorKind::Encode(e) => Some(e),
            ReadErrorKind::TooLarge { .. }
            | ReadErrorKind::Format { .. }
            | ReadErrorKind::Invalid(_) => None,
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.kind)
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.kind)
    }
}

impl ReadError {
    fn new(file: &FsPath, kind: ReadErrorKind) -> ReadError {
        ReadError {
            file: file.to_path_buf(),
            kind,
        }
    }
}

/// Largest `schedule.json` read, bytes (64 MiB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// A heading or an arc's start angle in `schedule.json`, rad (a path of at most
/// [`paracord_shared::MAX_SEGMENTS`] arcs of at most a full turn each, from any start).
const ANGLE: Range = Range::within(-1000.0, 1000.0);

/// "`key`: must be a finite number in RANGE, got X" unless `x` is in `range`.
fn within(key: &str, x: f64, range: Range) -> Result<(), String> {
    if range.contains(x) {
        Ok(())
    } else {
        Err(format!(
            "{key}: must be a finite number in {range}, got {}",
            crate::io::scenario::number(x)
        ))
    }
}

/// Every value of the file within its documented range (see `config/README.md`), before
/// anything is rebuilt from it; the first value out of range is the error.
fn check_bounds(f: &File) -> Result<(), String> {
    check_header(f)?;
    let n = f.robots.len();
    if !(2..=paracord_shared::MAX_ROBOTS).contains(&n) {
        return Err(format!(
            "robots: a schedule has 2 to {} robots, got {n}",
            paracord_shared::MAX_ROBOTS
        ));
    }
    for (i, r) in f.robots.iter().enumerate() {
        check_robot(f, i, r)?;
    }
    if f.knots.is_empty() {
        return Err("knots: a schedule has at least one knot".into());
    }
    for (i, r) in f.robots.iter().enumerate() {
        for (key, a) in [("max_accel", r.max_accel), ("max_decel", r.max_decel)] {
            if f.version < 2 && a.is_some() {
                return Err(format!(
                    "robots[{i}].{key}: version 1 has no acceleration limits"
                ));
            }
            if let Some(a) = a {
                within(&format!("robots[{i}].{key}"), a, limits::ACCEL)?;
            }
        }
    }
    for (k, knot) in f.knots.iter().enumerate() {
        check_knot(f, k, knot)?;
    }
    Ok(())
}

/// The file's scenario name, `dt`, `mu`, objective, planner parameters and metrics.
fn check_header(f: &File) -> Result<(), String> {
    use crate::io::scenario::{ranges, unprintable};
    if f.scenario.len() > ranges::MAX_SCENARIO_NAME || unprintable(&f.scenario).is_some() {
        return Err(format!(
            "scenario: a scenario name is printable and at most {} bytes",
            ranges::MAX_SCENARIO_NAME
        ));
    }
    within("dt", f.dt, limits::DT)?;
    within("mu", f.mu, limits::MU)?;
    if f.objective != "time+safety" && f.objective != "time-only" {
        return Err(format!(
            "objective: must be \"time+safety\" or \"time-only\", got {:?}",
            f.objective
        ));
    }
    let p = &f.planner;
    within("planner.step", p.step, limits::STEP)?;
    within("planner.eta", p.eta, limits::ETA)?;
    within("planner.d_star", p.d_star, limits::D_STAR)?;
    within("planner.u_max", p.u_max, limits::U_MAX)?;
    within("planner.margin", p.margin, limits::MARGIN)?;
    if p.samples > limits::MAX_SAMPLES || !(1..=limits::MAX_NEIGHBOURS).contains(&p.neighbours) {
        return Err(format!(
            "planner: samples is at most {} and neighbours 1 to {}, got {} and {}",
            limits::MAX_SAMPLES,
            limits::MAX_NEIGHBOURS,
            p.samples,
            p.neighbours
        ));
    }
    let m = &f.metrics;
    within("metrics.makespan", m.makespan, limits::MAKESPAN)?;
    for (key, x) in [
        ("metrics.motion_cost", m.motion_cost),
        ("metrics.safety_cost", m.safety_cost),
        ("metrics.max_potential", m.max_potential),
        ("metrics.min_clearance", m.min_clearance),
    ] {
        if !x.is_finite() {
            return Err(format!("{key}: must be a finite number, got {x}"));
        }
    }
    Ok(())
}

/// Robot `i` of the file: its name (valid, not used before it), top speed, path length,
/// footprint and path segments.
fn check_robot(f: &File, i: usize, r: &RobotEntry) -> Result<(), String> {
    use crate::io::scenario::bad_robot_name;
    let vertex = crate::io::scenario::ranges::VERTEX;
    if let Some(why) = bad_robot_name(&r.name) {
        return Err(format!("robots[{i}].name: {why}"));
    }
    if f.robots[..i].iter().any(|o| o.name == r.name) {
        return Err(format!("robots[{i}].name: {:?} is used twice", r.name));
    }
    let key = |k: &str| format!("robots[{i}].{k} ({})", r.name);
    within(&key("max_speed"), r.max_speed, limits::MAX_SPEED)?;
    within(&key("path_length"), r.path_length, limits::PATH_LENGTH)?;
    if r.footprint.len() > paracord_shared::MAX_FOOTPRINT_VERTICES {
        return Err(format!(
            "{}: at most {} vertices",
            key("footprint"),
            paracord_shared::MAX_FOOTPRINT_VERTICES
        ));
    }
    for (k, v) in r.footprint.iter().enumerate() {
        within(&format!("{}[{k}].x", key("footprint")), v[0], vertex)?;
        within(&format!("{}[{k}].y", key("footprint")), v[1], vertex)?;
    }
    if r.path.len() > paracord_shared::MAX_SEGMENTS {
        return Err(format!(
            "{}: at most {} segments",
            key("path"),
            paracord_shared::MAX_SEGMENTS
        ));
    }
    check_path(&key("path"), &r.path)
}

/// The segments of a path (`key` names it), each within reach of a path that starts within
/// the coordinates and is at most a path's length long.
fn check_path(key: &str, path: &[SegmentEntry]) -> Result<(), String> {
    // A path starts within COORDINATE and is at most PATH_LENGTH long, so no point of it
    // is further out than this; arc centres are at most ARC_RADIUS further.
    let reach = limits::COORDINATE.max + limits::PATH_LENGTH.max;
    let points = Range::within(-reach, reach);
    let centres = Range::within(
        -reach - limits::ARC_RADIUS.max,
        reach + limits::ARC_RADIUS.max,
    );
    for (k, seg) in path.iter().enumerate() {
        let sk = format!("{key}[{k}]");
        match *seg {
            SegmentEntry::Line {
                start,
                heading,
                length,
            } => {
                within(&format!("{sk}.start.x"), start[0], points)?;
                within(&format!("{sk}.start.y"), start[1], points)?;
                within(&format!("{sk}.heading"), heading, ANGLE)?;
                within(&format!("{sk}.length"), length, limits::LINE_LENGTH)?;
            }
            SegmentEntry::Arc {
                center,
                radius,
                start_angle,
                turn,
            } => {
                within(&format!("{sk}.center.x"), center[0], centres)?;
                within(&format!("{sk}.center.y"), center[1], centres)?;
                within(&format!("{sk}.radius"), radius, limits::ARC_RADIUS)?;
                within(&format!("{sk}.start_angle"), start_angle, ANGLE)?;
                within(&format!("{sk}.turn"), turn.abs(), limits::ARC_TURN)?;
            }
            SegmentEntry::Pivot {
                at,
                heading,
                radius,
                turn,
            } => {
                within(&format!("{sk}.at.x"), at[0], points)?;
                within(&format!("{sk}.at.y"), at[1], points)?;
                within(&format!("{sk}.heading"), heading, ANGLE)?;
                within(&format!("{sk}.radius"), radius, limits::ARC_RADIUS)?;
                within(&format!("{sk}.turn"), turn.abs(), limits::ARC_TURN)?;
            }
        }
    }
    Ok(())
}

/// Knot `k` of the file: its time, a position per robot on its path, and velocities and
/// accelerations as its version has them.
fn check_knot(f: &File, k: usize, knot: &KnotEntry) -> Result<(), String> {
    let n = f.robots.len();
    within(&format!("knots[{k}].t"), knot.t, limits::MAKESPAN)?;
    if knot.s.len() != n {
        return Err(format!("knots[{k}].s: every knot must have {n} positions"));
    }
    for (key, values) in [("v", &knot.v), ("a", &knot.a)] {
        match values {
            Some(_) if f.version < 2 => {
                return Err(format!(
                    "knots[{k}].{key}: version 1 knots have only t and s"
                ))
            }
            None if f.version >= 2 => {
                return Err(format!(
                    "knots[{k}].{key}: missing (version 2 knots have t, s, v and a)"
                ))
            }
            Some(x) if x.len() != n => {
                return Err(format!("knots[{k}].{key}: every knot must have {n} values"))
            }
            Some(x) => {
                if let Some(i) = x.iter().position(|x| !x.is_finite()) {
                    return Err(format!("knots[{k}].{key}[{i}]: must be a finite number"));
                }
            }
            None => {}
        }
    }
    for (i, (&s, r)) in knot.s.iter().zip(&f.robots).enumerate() {
        // On the path, give or take a rounding.
        let tolerance = 1e-6 * r.path_length.max(1.0);
        if !(s.is_finite() && s >= -tolerance && s <= r.path_length + tolerance) {
            return Err(format!(
                "knots[{k}].s[{i}]: must be a position on robot {}'s path, in [0, {}] m, got {s}",
                r.name, r.path_length
            ));
        }
    }
    Ok(())
}

/// A schedule read back from `schedule.json`.
#[derive(Clone, Debug)]
pub struct Saved {
    /// Scenario name.
    pub scenario: String,
    /// Trajectory period, s.
    pub dt: f64,
    /// Robot names in order.
    pub names: Vec<String>,
    /// The coordination space rebuilt from the file.
    pub space: Space,
    /// The schedule (a version 1 file's knots at constant speeds between them).
    pub profile: Profile,
    /// The robots' acceleration limits (`f64::INFINITY`: none).
    pub limits: Limits,
    /// The metrics as written (a version 1 file's `jump_makespan` is its makespan).
    pub metrics: Metrics,
    /// `time+safety` or `time-only`.
    pub objective: String,
    /// Safety weight used.
    pub mu: f64,
}

/// The path of a robot from its segments; `None` when it has none.
fn rebuild_path(segs: &[SegmentEntry]) -> Option<Result<Path, PathError>> {
    let (start, heading) = match segs.first() {
        Some(SegmentEntry::Line { start, heading, .. }) => (vec2(start[0], start[1]), *heading),
        Some(SegmentEntry::Arc {
            center,
            radius,
            start_angle,
            turn,
        }) => (
            vec2(
                center[0] + radius * start_angle.cos(),
                center[1] + radius * start_angle.sin(),
            ),
            start_angle + turn.signum() * std::f64::consts::FRAC_PI_2,
        ),
        Some(SegmentEntry::Pivot { at, heading, .. }) => (vec2(at[0], at[1]), *heading),
        None => return None,
    };
    Some(build_path(PathBuilder::new(start, heading), segs))
}

fn build_path(mut b: PathBuilder, segs: &[SegmentEntry]) -> Result<Path, PathError> {
    for seg in segs {
        b = match *seg {
            SegmentEntry::Line { length, .. } => b.line(length),
            SegmentEntry::Arc { radius, turn, .. } => b.arc(radius, turn),
            SegmentEntry::Pivot { radius, turn, .. } => b.pivot(radius, turn),
        }?;
    }
    b.build()
}

/// The text of `file`, refused when it is larger than `max` bytes (never reading more).
fn read_bounded(file: &FsPath, max: u64) -> Result<String, ReadError> {
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(file)
        .and_then(|f| f.take(max + 1).read_to_string(&mut text))
        .map_err(|e| ReadError::new(file, ReadErrorKind::Io(e)))?;
    if text.len() as u64 > max {
        return Err(ReadError::new(file, ReadErrorKind::TooLarge { max }));
    }
    Ok(text)
}

/// Reads a `schedule.json` written by `paracord plan`: every key known, every value within
/// its documented range.
pub fn read_schedule(file: &FsPath) -> Result<Saved, ReadError> {
    let text = read_bounded(file, MAX_FILE_BYTES)?;
    parse_schedule(&text, file)
}

/// A `schedule.json` parsed and checked, its paths and footprints rebuilt.
struct Parsed {
    file: File,
    names: Vec<String>,
    paths: Vec<Path>,
    footprints: Vec<Footprint>,
    safety: SafetyParams,
    profile: Profile,
    limits: Limits,
}

impl Parsed {
    fn max_speeds(&self) -> Vec<f64> {
        self.file.robots.iter().map(|r| r.max_speed).collect()
    }
}

/// Parses and checks the text of a `schedule.json`; `file` names it in errors.
fn parse(text: &str, file: &FsPath) -> Result<Parsed, ReadError> {
    let err = |kind| ReadError::new(file, kind);
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(err(ReadErrorKind::TooLarge {
            max: MAX_FILE_BYTES,
        }));
    }
    let f: File = serde_json::from_str(text).map_err(|source| {
        err(ReadErrorKind::Json {
            what: "schedule",
            source,
        })
    })?;
    if f.format != FORMAT || !(OLDEST_VERSION..=FORMAT_VERSION).contains(&f.version) {
        return Err(err(ReadErrorKind::Format {
            format: f.format,
            version: f.version,
        }));
    }
    check_bounds(&f).map_err(|m| err(ReadErrorKind::Invalid(m)))?;
    let m = f.robots.len();
    let mut paths = Vec::with_capacity(m);
    let mut footprints = Vec::with_capacity(m);
    for r in &f.robots {
        let robot = || r.name.clone();
        let path = match rebuild_path(&r.path) {
            Some(path) => path.map_err(|source| {
                err(ReadErrorKind::Path {
                    robot: robot(),
                    source,
                })
            })?,
            None => {
                return Err(err(ReadErrorKind::Invalid(format!(
                    "robot {}: a robot has an empty path",
                    r.name
                ))))
            }
        };
        if (path.length() - r.path_length).abs() > 1e-6 * r.path_length.max(1.0) {
            return Err(err(ReadErrorKind::Invalid(format!(
                "robot {}: path_length is {} m but its segments are {} m long",
                r.name,
                r.path_length,
                path.length()
            ))));
        }
        paths.push(path);
        let pts: Vec<_> = r.footprint.iter().map(|p| vec2(p[0], p[1])).collect();
        footprints.push(Footprint::polygon(&pts).map_err(|source| {
            err(ReadErrorKind::Footprint {
                robot: robot(),
                source,
            })
        })?);
    }
    let safety = SafetyParams::new(f.planner.eta, f.planner.d_star, f.planner.u_max)
        .map_err(|e| err(ReadErrorKind::Safety(e)))?;
    if f.knots.is_empty() || f.knots.iter().any(|k| k.s.len() != m) {
        return Err(err(ReadErrorKind::Invalid(format!(
            "every knot must have {m} positions"
        ))));
    }
    let times: Vec<f64> = f.knots.iter().map(|k| k.t).collect();
    let states: Vec<f64> = f.knots.iter().flat_map(|k| k.s.iter().copied()).collect();
    let profile = if f.version < 2 {
        Profile::of_plan(&crate::timing::schedule::Plan {
            dim: m,
            times,
            states,
        })
    } else {
        // Checked above: version 2 knots have both lists.
        let all = |pick: fn(&crate::io::schedule_file::KnotEntry) -> &Option<Vec<f64>>| {
            f.knots
                .iter()
                .flat_map(|k| pick(k).iter().flatten().copied())
                .collect()
        };
        Profile {
            dim: m,
            times,
            states,
            velocities: all(|k| &k.v),
            accelerations: all(|k| &k.a),
        }
    };
    let inf = |a: Option<f64>| a.unwrap_or(f64::INFINITY);
    let limits = Limits {
        accel: f.robots.iter().map(|r| inf(r.max_accel)).collect(),
        decel: f.robots.iter().map(|r| inf(r.max_decel)).collect(),
    };
    Ok(Parsed {
        names: f.robots.iter().map(|r| r.name.clone()).collect(),
        file: f,
        paths,
        footprints,
        safety,
        profile,
        limits,
    })
}

/// Parses and checks the text of a `schedule.json` (as [`read_schedule`] does after reading
/// the file); `file` names it in errors.
pub fn parse_schedule(text: &str, file: &FsPath) -> Result<Saved, ReadError> {
    let p = parse(text, file)?;
    let max_speeds = p.max_speeds();
    let mut f = p.file;
    if f.metrics.jump_makespan.is_nan() {
        f.metrics.jump_makespan = f.metrics.makespan;
    }
    let space = Space::from_parts(
        p.paths,
        p.footprints,
        max_speeds,
        f.planner.margin,
        p.safety,
        f.planner.step,
    );
    Ok(Saved {
        scenario: f.scenario,
        dt: f.dt,
        names: p.names,
        space,
        profile: p.profile,
        limits: p.limits,
        metrics: f.metrics,
        objective: f.objective,
        mu: f.mu,
    })
}

/// The shared-memory bytes of a `schedule.json`'s text, straight from what the file holds
/// (no coordination space is built): what `paracord publish` offers. The bytes are those
/// `paracord plan` would encode for the same plan.
pub fn parse_wire(text: &str, file: &FsPath) -> Result<Vec<u8>, ReadError> {
    let p = parse(text, file)?;
    let max_speeds = p.max_speeds();
    WireParts {
        names: &p.names,
        paths: &p.paths,
        footprints: &p.footprints,
        max_speeds: &max_speeds,
        max_accels: &p.limits.accel,
        max_decels: &p.limits.decel,
        safety: p.safety,
        margin: p.file.planner.margin,
        step: p.file.planner.step,
        profile: &p.profile,
        dt: p.file.dt,
    }
    .encode()
    .map_err(|e| ReadError::new(file, ReadErrorKind::Encode(e)))
}

/// Reads a `schedule.json` as [`parse_wire`] does.
pub fn read_wire(file: &FsPath) -> Result<Vec<u8>, ReadError> {
    let text = read_bounded(file, MAX_FILE_BYTES)?;
    parse_wire(&text, file)
}

/// The roadmap as saved in `roadmap.json`: vertex states and edges (vertex pairs).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SavedRoadmap {
    /// Number of robots.
    pub dim: usize,
    /// One state per vertex.
    pub vertices: Vec<Vec<f64>>,
    /// Edges as vertex index pairs.
    pub edges: Vec<[u32; 2]>,
}

impl SavedRoadmap {
    /// The saved form of a roadmap.
    pub fn of(rm: &Roadmap) -> SavedRoadmap {
        SavedRoadmap {
            dim: rm.dim,
            vertices: (0..rm.len()).map(|v| rm.state(v).to_vec()).collect(),
            edges: rm.edges.iter().map(|e| [e.a, e.b]).collect(),
        }
    }

    /// Reads `roadmap.json`.
    pub fn read(file: &FsPath) -> Result<SavedRoadmap, ReadError> {
        let err = |kind| ReadError::new(file, kind);
        let text = std::fs::read_to_string(file).map_err(|e| err(ReadErrorKind::Io(e)))?;
        let rm: SavedRoadmap = serde_json::from_str(&text).map_err(|source| {
            err(ReadErrorKind::Json {
                what: "roadmap",
                source,
            })
        })?;
        let n = rm.vertices.len() as u32;
        if rm.vertices.iter().any(|v| v.len() != rm.dim)
            || rm.edges.iter().any(|e| e[0] >= n || e[1] >= n)
        {
            return Err(err(ReadErrorKind::Invalid(
                "inconsistent vertices or edges".into(),
            )));
        }
        Ok(rm)
    }
}

/// An executor trace (`trace.csv` written by `paracord-exec --trace`): per cycle, the time
/// since the start, plan time, mode, and each robot's reported position and speed.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedTrace {
    /// Robot names in order.
    pub names: Vec<String>,
    /// Time since the start of the run, s.
    pub t: Vec<f64>,
    /// Plan time, s.
    pub plan_time: Vec<f64>,
    /// Mode names.
    pub mode: Vec<String>,
    /// `s[i][k]`: robot i's position at cycle k, m.
    pub s: Vec<Vec<f64>>,
    /// `v[i][k]`: robot i's speed at cycle k, m/s.
    pub v: Vec<Vec<f64>>,
}

impl SavedTrace {
    /// Reads `trace.csv`.
    pub fn read(file: &FsPath) -> Result<SavedTrace, ReadError> {
        let err = |message: String| ReadError::new(file, ReadErrorKind::Invalid(message));
        let text = std::fs::read_to_string(file)
            .map_err(|e| ReadError::new(file, ReadErrorKind::Io(e)))?;
        let mut lines = text.lines();
        if lines.next() != Some("t,plan_time,mode,robot,s,v") {
            return Err(err(
                "not a paracord trace (header t,plan_time,mode,robot,s,v)".into(),
            ));
        }
        let mut tr = SavedTrace {
            names: Vec::new(),
            t: Vec::new(),
            plan_time: Vec::new(),
            mode: Vec::new(),
            s: Vec::new(),
            v: Vec::new(),
        };
        for (n, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || {
                err(format!(
                    "line {}: expected t,plan_time,mode,robot,s,v",
                    n + 2
                ))
            };
            if f.len() != 6 {
                return Err(bad());
            }
            let num = |x: &str| x.parse::<f64>().map_err(|_| bad());
            let (t, tau, s, v) = (num(f[0])?, num(f[1])?, num(f[4])?, num(f[5])?);
            let i = match tr.names.iter().position(|r| r == f[3]) {
                Some(i) => i,
                None => {
                    // New names appear only in the first cycle.
                    if tr.s.first().is_some_and(|col| col.len() > 1) {
                        return Err(bad());
                    }
                    tr.names.push(f[3].to_string());
                    tr.s.push(Vec::new());
                    tr.v.push(Vec::new());
                    tr.names.len() - 1
                }
            };
            if i == 0 {
                tr.t.push(t);
                tr.plan_time.push(tau);
                tr.mode.push(f[2].to_string());
            }
            tr.s[i].push(s);
            tr.v[i].push(v);
        }
        let k = tr.t.len();
        if tr.s.iter().chain(&tr.v).any(|col| col.len() != k) {
            return Err(err("every cycle needs a row for every robot".into()));
        }
        Ok(tr)
    }
}
