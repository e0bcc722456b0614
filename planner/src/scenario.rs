//! Scenario files: robots, their fixed paths, footprints and top speeds, and the planner's
//! parameters, read from TOML and checked before any planning starts.
//!
//! Every error names the file, the line and the key, and says what to change. See
//! `config/README.md` for every key and its default.

use std::fmt;
use std::ops::Range;
use std::path::{Path as FsPath, PathBuf};

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::Footprint;
use paracord_shared::geometry::vec2;
use paracord_shared::limits::{self, Range as Bounds};
use paracord_shared::path::{Path, PathBuilder};
use paracord_shared::safety::SafetyParams;
use paracord_shared::MAX_ROBOTS;
use serde::Deserialize;
use toml::Spanned;

use crate::need::Need;
use crate::space::Space;

/// Ranges of the scenario keys that only the planner reads (the others are in
/// [`paracord_shared::limits`]); `config/README.md` documents them all.
pub mod ranges {
    use paracord_shared::limits::Range;

    /// Largest scenario file, bytes.
    pub const MAX_FILE_BYTES: u64 = 1 << 20;
    /// Longest scenario name, bytes.
    pub const MAX_SCENARIO_NAME: usize = 128;
    /// The initial heading of a segment path, degrees.
    pub const HEADING_DEGREES: Range = Range::within(-360.0, 360.0);
    /// The absolute turn of an arc segment, degrees (the range of
    /// [`paracord_shared::limits::ARC_TURN`] in degrees).
    pub const TURN_DEGREES: Range = Range::above(0.0, 360.0);
    /// A corner radius (0: no rounding, for collinear waypoints), m.
    pub const CORNER_RADIUS: Range = Range::within(0.0, paracord_shared::limits::ARC_RADIUS.max);
    /// A polygon vertex coordinate in the body frame, m.
    pub const VERTEX: Range = Range::within(
        -paracord_shared::limits::FOOTPRINT_EXTENT.max,
        paracord_shared::limits::FOOTPRINT_EXTENT.max,
    );
    /// `planner.samples`.
    pub const SAMPLES: (i64, i64) = (0, paracord_shared::limits::MAX_SAMPLES as i64);
    /// `planner.neighbours`.
    pub const NEIGHBOURS: (i64, i64) = (1, paracord_shared::limits::MAX_NEIGHBOURS as i64);
    /// `planner.seed` (every integer TOML can write that is not negative).
    pub const SEED: (i64, i64) = (0, i64::MAX);
}

/// The first character of `text` that is not printable (a control character, a line or
/// paragraph separator, or an invisible formatting character such as a bidirectional
/// override or a zero-width space), with its byte offset.
pub fn unprintable(text: &str) -> Option<(usize, char)> {
    text.char_indices().find(|&(_, c)| {
        c.is_control()
            || matches!(
                c,
                '\u{00AD}'
                    | '\u{061C}'
                    | '\u{180E}'
                    | '\u{200B}'..='\u{200F}'
                    | '\u{2028}'..='\u{202E}'
                    | '\u{2060}'..='\u{206F}'
                    | '\u{FEFF}'
                    | '\u{FFF9}'..='\u{FFFB}'
            )
    })
}

/// Why a robot name cannot be used, or `None` when it can: non-empty, at most
/// [`paracord_shared::wire::MAX_NAME`] bytes, printable, no commas or quotes (it is a
/// field of `trajectory.csv` and a key of the fleet's services).
pub fn bad_robot_name(name: &str) -> Option<String> {
    use paracord_shared::wire::MAX_NAME;
    if name.is_empty() || name.contains(',') || name.contains('"') {
        return Some("a robot name must be non-empty and contain no commas or quotes".into());
    }
    if name.len() > MAX_NAME {
        return Some(format!(
            "a robot name has at most {MAX_NAME} bytes (UTF-8), this one has {}",
            name.len()
        ));
    }
    if let Some((at, c)) = unprintable(name) {
        return Some(format!(
            "a robot name must be printable: U+{:04X} at byte {at} is a control or invisible \
             character",
            c as u32
        ));
    }
    None
}

/// Defaults of the planner parameters (also documented in `config/README.md`).
pub mod defaults {
    /// Number of random samples n.
    pub const SAMPLES: usize = 1000;
    /// Neighbours k each vertex is joined to (in each direction).
    pub const NEIGHBOURS: usize = 10;
    /// Largest motion of any robot between two collision checks, metres.
    pub const STEP: f64 = 0.05;
    /// Scaling factor eta of the repulsive potential.
    pub const ETA: f64 = 1.0;
    /// Distance d* beyond which the potential vanishes, metres.
    pub const D_STAR: f64 = 1.0;
    /// Potential above which a state is forbidden.
    pub const U_MAX: f64 = 10.0;
    /// Weight mu of the safety cost.
    pub const MU: f64 = 1.0;
    /// Seed of the sampler.
    pub const SEED: u64 = 1;
    /// Clearance margin between footprints, metres.
    pub const MARGIN: f64 = 0.0;
    /// Whether an edge may move a robot backwards.
    pub const ALLOW_REVERSE: bool = false;
    /// Period of the trajectory samples, seconds (the paper's command period).
    pub const DT: f64 = 0.1;
}

/// A configuration error: where it is and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// 1-based line (0 when the error is about the whole file).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub column: usize,
    /// The key, as a dotted path (`robots[1].max_speed`), or empty.
    pub key: String,
    /// What is wrong and what to do.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if self.column > 0 {
                write!(f, ":{}", self.column)?;
            }
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<Spanned<String>>,
    dt: Option<Spanned<f64>>,
    #[serde(default)]
    planner: RawPlanner,
    #[serde(default)]
    sim: RawSim,
    robots: Option<Spanned<Vec<Spanned<RawRobot>>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSim {
    accel: Option<Spanned<f64>>,
    max_turn_rate: Option<Spanned<f64>>,
    turn_accel: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    samples: Option<Spanned<i64>>,
    neighbours: Option<Spanned<i64>>,
    step: Option<Spanned<f64>>,
    eta: Option<Spanned<f64>>,
    d_star: Option<Spanned<f64>>,
    u_max: Option<Spanned<f64>>,
    mu: Option<Spanned<f64>>,
    seed: Option<Spanned<i64>>,
    margin: Option<Spanned<f64>>,
    allow_reverse: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: Spanned<String>,
    max_speed: Spanned<f64>,
    footprint: Spanned<RawFootprint>,
    path: Spanned<RawPath>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFootprint {
    length: Option<Spanned<f64>>,
    width: Option<Spanned<f64>>,
    radius: Option<Spanned<f64>>,
    polygon: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPath {
    waypoints: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
    corner_radius: Option<Spanned<f64>>,
    start: Option<Spanned<Vec<f64>>>,
    heading: Option<Spanned<f64>>,
    segments: Option<Spanned<Vec<Spanned<RawSegment>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    line: Option<Spanned<f64>>,
    radius: Option<Spanned<f64>>,
    turn: Option<Spanned<f64>>,
}

/// What the user wrote for a footprint, kept for output.
#[derive(Debug, Clone, PartialEq)]
pub enum FootprintSpec {
    /// A rectangle, length along the path tangent, centred on the path point.
    Rectangle {
        /// Along the tangent, metres.
        length: f64,
        /// Across, metres.
        width: f64,
    },
    /// A circle centred on the path point.
    Circle {
        /// Metres.
        radius: f64,
    },
    /// A convex polygon in the body frame.
    Polygon,
}

/// One robot of a checked scenario.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Unique name.
    pub name: String,
    /// Top speed, m/s.
    pub max_speed: f64,
    /// The fixed path.
    pub path: Path,
    /// The footprint polygon (body frame).
    pub footprint: Footprint,
    /// How the footprint was given.
    pub footprint_spec: FootprintSpec,
}

/// The planner's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerParams {
    /// Random samples n.
    pub samples: usize,
    /// Neighbours k.
    pub neighbours: usize,
    /// Largest motion of one robot between collision checks, metres.
    pub step: f64,
    /// The repulsive potential's parameters.
    pub safety: SafetyParams,
    /// Weight of the safety cost.
    pub mu: f64,
    /// Seed of the sampler.
    pub seed: u64,
    /// Clearance margin, metres.
    pub margin: f64,
    /// Whether edges may move robots backwards.
    pub allow_reverse: bool,
}

/// The limits of the simulated robots of hardware-in-the-loop runs (`[sim]`): `None`
/// leaves the simulator's default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimLimits {
    /// Linear acceleration and deceleration limit, m/s² (default: top speed in 0.5 s).
    pub accel: Option<f64>,
    /// Top angular rate of a unicycle, rad/s (default 1.5).
    pub max_turn_rate: Option<f64>,
    /// Angular acceleration limit of a unicycle, rad/s² (default 3).
    pub turn_accel: Option<f64>,
}

impl SimLimits {
    /// The simulated robots of a hil run or a demo: `model` with these limits over the
    /// simulator's defaults.
    pub fn params(
        &self,
        model: paracord_executor::sim::Model,
    ) -> paracord_executor::sim::SimParams {
        let d = paracord_executor::sim::SimParams::with_model(model);
        paracord_executor::sim::SimParams {
            accel: self.accel.or(d.accel),
            max_turn_rate: self.max_turn_rate.unwrap_or(d.max_turn_rate),
            turn_accel: self.turn_accel.unwrap_or(d.turn_accel),
            ..d
        }
    }
}

/// A checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (the file stem unless given).
    pub name: String,
    /// Trajectory sample period, s.
    pub dt: f64,
    /// Robots in order.
    pub robots: Vec<Robot>,
    /// Planner parameters.
    pub params: PlannerParams,
    /// The simulated robots' limits.
    pub sim: SimLimits,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(file: &FsPath) -> Result<Scenario, ScenarioError> {
        use std::io::Read as _;
        let whole = |message: String| ScenarioError {
            file: file.to_path_buf(),
            line: 0,
            column: 0,
            key: String::new(),
            message,
        };
        let mut text = String::new();
        // Never more than the limit (and one byte to tell) is read into memory.
        std::fs::File::open(file)
            .and_then(|f| f.take(ranges::MAX_FILE_BYTES + 1).read_to_string(&mut text))
            .map_err(|e| whole(format!("cannot read the file: {e}")))?;
        Scenario::parse(&text, file)
    }

    /// Parses and checks scenario text; `file` is used in error messages and for the
    /// default name.
    pub fn parse(text: &str, file: &FsPath) -> Result<Scenario, ScenarioError> {
        if text.len() as u64 > ranges::MAX_FILE_BYTES {
            return Err(ScenarioError {
                file: file.to_path_buf(),
                line: 0,
                column: 0,
                key: String::new(),
                message: format!(
                    "a scenario file has at most {} bytes (1 MiB); this one is larger",
                    ranges::MAX_FILE_BYTES
                ),
            });
        }
        let ctx = Ctx { text, file };
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| ctx.line_col(s.start)).unwrap_or((0, 0));
            ScenarioError {
                file: file.to_path_buf(),
                line,
                column,
                key: e
                    .span()
                    .map(|s| ctx.key_before(s.start))
                    .unwrap_or_default(),
                message: e.message().trim().to_string(),
            }
        })?;
        ctx.check(raw)
    }

    /// Top speeds in robot order.
    pub fn max_speeds(&self) -> Vec<f64> {
        self.robots.iter().map(|r| r.max_speed).collect()
    }

    /// Path lengths in robot order.
    pub fn lengths(&self) -> Vec<f64> {
        self.robots.iter().map(|r| r.path.length()).collect()
    }

    /// The longest drive of a robot at top speed, s: no plan is shorter.
    pub fn longest_drive(&self) -> f64 {
        self.robots
            .iter()
            .map(|r| r.path.length() / r.max_speed)
            .fold(0.0, f64::max)
    }

    /// The memory planning this scenario with its parameters and `dt` needs, estimated
    /// before anything is allocated ([`crate::need`]).
    pub fn need(&self) -> Need {
        Need::of(
            &self.lengths(),
            self.params.step,
            self.params.samples,
            self.params.neighbours,
            self.dt,
            self.longest_drive(),
        )
    }
}

impl Space {
    /// The space of a checked scenario (here rather than in [`crate::space`], so that the
    /// space does not depend on the scenario that checks against it).
    pub fn new(sc: &Scenario) -> Space {
        Space::from_parts(
            sc.robots.iter().map(|r| r.path.clone()).collect(),
            sc.robots.iter().map(|r| r.footprint.clone()).collect(),
            sc.max_speeds(),
            sc.params.margin,
            sc.params.safety,
            sc.params.step,
        )
    }
}

struct Ctx<'a> {
    text: &'a str,
    file: &'a FsPath,
}

/// A number as an error message shows it: exponential when it is very large or very small
/// (`1e-308`, not three hundred zeros), as written otherwise.
pub fn number(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// "must be a finite number in RANGE UNIT, got X".
fn out_of_range(x: f64, range: Bounds, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    format!(
        "must be a finite number in {range}{unit}, got {}",
        number(x)
    )
}

impl Ctx<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let column = before[line_start..].chars().count() + 1;
        (line, column)
    }

    /// The key whose value starts at (or contains) `offset`, as written on its line
    /// (`radius` in `footprint = { radius = 1e400 }`), or empty: names the key of a value of
    /// the wrong type.
    fn key_before(&self, offset: usize) -> String {
        let Some(before) = self.text.get(..offset) else {
            return String::new();
        };
        let line = &before[before.rfind('\n').map_or(0, |i| i + 1)..];
        let Some(eq) = line.rfind('=') else {
            return String::new();
        };
        let key = line[..eq].trim_end();
        // After the last character that cannot be in a bare key (which may be wider than
        // one byte).
        let start = key
            .char_indices()
            .rfind(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        key[start..].to_string()
    }

    fn err(
        &self,
        span: Option<Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let (line, column) = span.map(|s| self.line_col(s.start)).unwrap_or((0, 0));
        ScenarioError {
            file: self.file.to_path_buf(),
            line,
            column,
            key: key.into(),
            message: message.into(),
        }
    }

    /// `v` when it is finite and inside `range` (`unit` follows the range in the message).
    fn ranged(
        &self,
        v: &Spanned<f64>,
        key: &str,
        range: Bounds,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if !range.contains(x) {
            return Err(self.err(Some(v.span()), key, out_of_range(x, range, unit)));
        }
        Ok(x)
    }

    fn count(
        &self,
        v: &Spanned<i64>,
        key: &str,
        (min, max): (i64, i64),
    ) -> Result<usize, ScenarioError> {
        let x = *v.get_ref();
        if x < min || x > max {
            return Err(self.err(
                Some(v.span()),
                key,
                format!("must be an integer in [{min}, {max}], got {x}"),
            ));
        }
        Ok(x as usize)
    }

    /// A point `[x, y]`: exactly two numbers, each inside `range`.
    fn point(
        &self,
        p: &Spanned<Vec<f64>>,
        key: &str,
        range: Bounds,
    ) -> Result<[f64; 2], ScenarioError> {
        let xy = p.get_ref();
        if xy.len() != 2 {
            return Err(self.err(
                Some(p.span()),
                key,
                format!("a point is [x, y], exactly two numbers; {} given", xy.len()),
            ));
        }
        for (c, &x) in ["x", "y"].iter().zip(xy) {
            if !range.contains(x) {
                return Err(self.err(
                    Some(p.span()),
                    format!("{key}.{c}"),
                    out_of_range(x, range, "m"),
                ));
            }
        }
        Ok([xy[0], xy[1]])
    }

    fn points(
        &self,
        pts: &Spanned<Vec<Spanned<Vec<f64>>>>,
        key: &str,
        range: Bounds,
    ) -> Result<Vec<paracord_shared::geometry::Vec2>, ScenarioError> {
        pts.get_ref()
            .iter()
            .enumerate()
            .map(|(k, p)| {
                self.point(p, &format!("{key}[{k}]"), range)
                    .map(|[x, y]| vec2(x, y))
            })
            .collect()
    }

    fn check(&self, raw: RawScenario) -> Result<Scenario, ScenarioError> {
        let name = match &raw.name {
            Some(n) => {
                let name = n.get_ref().clone();
                let bad = if name.len() > ranges::MAX_SCENARIO_NAME {
                    Some(format!(
                        "a scenario name has at most {} bytes, this one has {}",
                        ranges::MAX_SCENARIO_NAME,
                        name.len()
                    ))
                } else {
                    unprintable(&name).map(|(at, c)| {
                        format!(
                            "a scenario name must be printable: U+{:04X} at byte {at} is a \
                             control or invisible character",
                            c as u32
                        )
                    })
                };
                if let Some(message) = bad {
                    return Err(self.err(Some(n.span()), "name", message));
                }
                name
            }
            // The file name, made printable and short enough.
            None => {
                let stem: String = self
                    .file
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "scenario".into())
                    .chars()
                    .map(|c| {
                        if unprintable(c.encode_utf8(&mut [0; 4])).is_some() {
                            '_'
                        } else {
                            c
                        }
                    })
                    .collect();
                let mut end = stem.len().min(ranges::MAX_SCENARIO_NAME);
                while !stem.is_char_boundary(end) {
                    end -= 1;
                }
                stem[..end].to_string()
            }
        };
        let dt = match &raw.dt {
            Some(v) => self.ranged(v, "dt", limits::DT, "s")?,
            None => defaults::DT,
        };
        let p = &raw.planner;
        let opt = |v: &Option<Spanned<f64>>, key: &str, range: Bounds, unit: &str, d: f64| match v {
            Some(v) => self.ranged(v, key, range, unit),
            None => Ok(d),
        };
        let step = opt(&p.step, "planner.step", limits::STEP, "m", defaults::STEP)?;
        let eta = opt(&p.eta, "planner.eta", limits::ETA, "", defaults::ETA)?;
        let d_star = opt(
            &p.d_star,
            "planner.d_star",
            limits::D_STAR,
            "m",
            defaults::D_STAR,
        )?;
        let u_max = opt(
            &p.u_max,
            "planner.u_max",
            limits::U_MAX,
            "",
            defaults::U_MAX,
        )?;
        let mu = opt(&p.mu, "planner.mu", limits::MU, "", defaults::MU)?;
        let margin = opt(
            &p.margin,
            "planner.margin",
            limits::MARGIN,
            "m",
            defaults::MARGIN,
        )?;
        let samples = match &p.samples {
            Some(v) => self.count(v, "planner.samples", ranges::SAMPLES)?,
            None => defaults::SAMPLES,
        };
        let neighbours = match &p.neighbours {
            Some(v) => self.count(v, "planner.neighbours", ranges::NEIGHBOURS)?,
            None => defaults::NEIGHBOURS,
        };
        let seed = match &p.seed {
            Some(v) => self.count(v, "planner.seed", ranges::SEED)? as u64,
            None => defaults::SEED,
        };
        let sim_opt = |v: &Option<Spanned<f64>>, key: &str, range: Bounds, unit: &str| {
            v.as_ref()
                .map(|v| self.ranged(v, key, range, unit))
                .transpose()
        };
        let sim = SimLimits {
            accel: sim_opt(&raw.sim.accel, "sim.accel", limits::ACCEL, "m/s²")?,
            max_turn_rate: sim_opt(
                &raw.sim.max_turn_rate,
                "sim.max_turn_rate",
                limits::TURN_RATE,
                "rad/s",
            )?,
            turn_accel: sim_opt(
                &raw.sim.turn_accel,
                "sim.turn_accel",
                limits::TURN_ACCEL,
                "rad/s²",
            )?,
        };
        let safety = SafetyParams { eta, d_star, u_max };
        let params = PlannerParams {
            samples,
            neighbours,
            step,
            safety,
            mu,
            seed,
            margin,
            allow_reverse: p.allow_reverse.unwrap_or(defaults::ALLOW_REVERSE),
        };

        let Some(robots_raw) = raw.robots else {
            return Err(self.err(
                None,
                "robots",
                "the scenario has no [[robots]]: give at least two robots",
            ));
        };
        let robots_span = robots_raw.span();
        let robots_raw = robots_raw.into_inner();
        if robots_raw.len() < 2 {
            return Err(self.err(
                Some(robots_span),
                "robots",
                "a coordination needs at least two robots",
            ));
        }
        if robots_raw.len() > MAX_ROBOTS {
            return Err(self.err(
                Some(robots_span),
                "robots",
                format!(
                    "{} robots given; paracord coordinates at most {MAX_ROBOTS}",
                    robots_raw.len()
                ),
            ));
        }
        let mut robots: Vec<Robot> = Vec::with_capacity(robots_raw.len());
        for (i, r) in robots_raw.iter().enumerate() {
            let robot = self.robot(i, r.get_ref(), step)?;
            if let Some(other) = robots.iter().position(|o| o.name == robot.name) {
                return Err(self.err(
                    Some(r.get_ref().name.span()),
                    format!("robots[{i}].name"),
                    format!(
                        "the name {:?} is already used by robots[{other}]",
                        robot.name
                    ),
                ));
            }
            robots.push(robot);
        }
        let scenario = Scenario {
            name,
            dt,
            robots,
            params,
            sim,
        };
        // Memory before anything large is allocated; blamed on the key that sets the
        // largest part.
        if let Err(e) = scenario.need().check() {
            let (span, key) = match e.0.largest() {
                crate::need::Largest::Tables => {
                    (raw.planner.step.as_ref().map(|v| v.span()), "planner.step")
                }
                crate::need::Largest::Roadmap => (
                    raw.planner.samples.as_ref().map(|v| v.span()),
                    "planner.samples",
                ),
                crate::need::Largest::Trajectory => (raw.dt.as_ref().map(|v| v.span()), "dt"),
            };
            return Err(self.err(span, key, e.to_string()));
        }
        self.check_ends(&scenario, &robots_raw)?;
        Ok(scenario)
    }

    fn robot(&self, i: usize, r: &RawRobot, step: f64) -> Result<Robot, ScenarioError> {
        let name = r.name.get_ref().trim().to_string();
        if let Some(message) = bad_robot_name(&name) {
            return Err(self.err(Some(r.name.span()), format!("robots[{i}].name"), message));
        }
        let key = |k: &str| format!("robots[{i}].{k} ({name})");
        let max_speed = self.ranged(&r.max_speed, &key("max_speed"), limits::MAX_SPEED, "m/s")?;
        let (footprint, footprint_spec) =
            self.footprint(r.footprint.get_ref(), r.footprint.span(), &key("footprint"))?;
        let path = self.path(r.path.get_ref(), r.path.span(), &key("path"))?;
        if !limits::PATH_LENGTH.contains(path.length()) {
            return Err(self.err(
                Some(r.path.span()),
                key("path"),
                format!(
                    "the path is {:.4} m long; a path is at most {} m long",
                    path.length(),
                    limits::PATH_LENGTH.max
                ),
            ));
        }
        let drive = path.length() / max_speed;
        if !limits::MAKESPAN.contains(drive) {
            return Err(self.err(
                Some(r.max_speed.span()),
                key("max_speed"),
                format!(
                    "at {max_speed} m/s the {:.4} m path takes {drive:.4e} s; a schedule lasts at \
                     most {} s: raise max_speed or shorten the path",
                    path.length(),
                    limits::MAKESPAN.max
                ),
            ));
        }
        if path.length() < step {
            return Err(self.err(
                Some(r.path.span()),
                key("path"),
                format!(
                    "the path is {:.4} m long, shorter than planner.step = {step} m: lengthen the \
                     path or lower planner.step",
                    path.length()
                ),
            ));
        }
        Ok(Robot {
            name,
            max_speed,
            path,
            footprint,
            footprint_spec,
        })
    }

    fn footprint(
        &self,
        f: &RawFootprint,
        span: Range<usize>,
        key: &str,
    ) -> Result<(Footprint, FootprintSpec), ScenarioError> {
        let given = [
            f.length.is_some() || f.width.is_some(),
            f.radius.is_some(),
            f.polygon.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(self.err(
                Some(span),
                key,
                "give exactly one shape: { length = .., width = .. } (a rectangle), { radius = .. } \
                 (a circle) or { polygon = [[x, y], ...] } (a convex polygon, body frame)",
            ));
        }
        let shape_err = |span: Range<usize>, e: paracord_shared::footprint::FootprintError| {
            self.err(Some(span), key, e.to_string())
        };
        let extent = |v: &Spanned<f64>, k: &str| {
            self.ranged(v, &format!("{key}.{k}"), limits::FOOTPRINT_EXTENT, "m")
        };
        if let Some(r) = &f.radius {
            let radius = extent(r, "radius")?;
            let fp = Footprint::circle(radius).map_err(|e| shape_err(r.span(), e))?;
            return Ok((fp, FootprintSpec::Circle { radius }));
        }
        if let Some(poly) = &f.polygon {
            let pts = self.points(poly, &format!("{key}.polygon"), ranges::VERTEX)?;
            let fp = Footprint::polygon(&pts).map_err(|e| shape_err(poly.span(), e))?;
            return Ok((fp, FootprintSpec::Polygon));
        }
        let (Some(l), Some(w)) = (&f.length, &f.width) else {
            return Err(self.err(Some(span), key, "a rectangle needs both length and width"));
        };
        let length = extent(l, "length")?;
        let width = extent(w, "width")?;
        let fp = Footprint::rectangle(length, width).map_err(|e| shape_err(span.clone(), e))?;
        Ok((fp, FootprintSpec::Rectangle { length, width }))
    }

    fn path(&self, p: &RawPath, span: Range<usize>, key: &str) -> Result<Path, ScenarioError> {
        match (&p.waypoints, &p.segments) {
            (Some(w), None) => {
                if p.start.is_some() || p.heading.is_some() {
                    return Err(self.err(Some(span), key, "start and heading belong to segments, not to waypoints"));
                }
                let radius = match &p.corner_radius {
                    Some(r) => self.ranged(r, &format!("{key}.corner_radius"), ranges::CORNER_RADIUS, "m")?,
                    None => 0.0,
                };
                let pts = self.points(w, &format!("{key}.waypoints"), limits::COORDINATE)?;
                Path::from_waypoints(&pts, radius).map_err(|e| self.err(Some(w.span()), format!("{key}.waypoints"), e.to_string()))
            }
            (None, Some(segs)) => {
                if p.corner_radius.is_some() {
                    return Err(self.err(Some(span), key, "corner_radius belongs to waypoints, not to segments"));
                }
                let (Some(start), Some(heading)) = (&p.start, &p.heading) else {
                    return Err(self.err(Some(span), key, "segments need start = [x, y] and heading (degrees)"));
                };
                if segs.get_ref().is_empty() {
                    return Err(self.err(Some(segs.span()), format!("{key}.segments"), "give at least one segment"));
                }
                let st = self.point(start, &format!("{key}.start"), limits::COORDINATE)?;
                let heading = self.ranged(heading, &format!("{key}.heading"), ranges::HEADING_DEGREES, "degrees")?;
                if segs.get_ref().len() > paracord_shared::MAX_SEGMENTS {
                    return Err(self.err(
                        Some(segs.span()),
                        format!("{key}.segments"),
                        format!("a path may have at most {} segments", paracord_shared::MAX_SEGMENTS),
                    ));
                }
                let mut b = PathBuilder::new(vec2(st[0], st[1]), heading.to_radians());
                for (j, s) in segs.get_ref().iter().enumerate() {
                    let sk = format!("{key}.segments[{j}]");
                    let seg = s.get_ref();
                    let built = match (&seg.line, &seg.radius, &seg.turn) {
                        (Some(len), None, None) => {
                            b.line(self.ranged(len, &format!("{sk}.line"), limits::LINE_LENGTH, "m")?)
                        }
                        (None, Some(r), Some(t)) => {
                            let r = self.ranged(r, &format!("{sk}.radius"), limits::ARC_RADIUS, "m")?;
                            let turn = *t.get_ref();
                            if !ranges::TURN_DEGREES.contains(turn.abs()) {
                                return Err(self.err(
                                    Some(t.span()),
                                    format!("{sk}.turn"),
                                    format!(
                                        "must be a finite number of degrees with absolute value in {} \
                                         (positive turns left), got {}",
                                        ranges::TURN_DEGREES,
                                        number(turn)
                                    ),
                                ));
                            }
                            b.arc(r, turn.to_radians())
                        }
                        _ => {
                            return Err(self.err(
                                Some(s.span()),
                                sk,
                                "a segment is { line = LENGTH } or { radius = R, turn = DEGREES } (positive turns left)",
                            ))
                        }
                    };
                    b = built.map_err(|e| self.err(Some(s.span()), sk, e.to_string()))?;
                }
                b.build().map_err(|e| self.err(Some(segs.span()), format!("{key}.segments"), e.to_string()))
            }
            _ => Err(self.err(
                Some(span),
                key,
                "give either waypoints = [[x, y], ...] (with optional corner_radius) or start, heading and segments",
            )),
        }
    }

    /// Robots that overlap at their starts or at their goals cannot be coordinated at all.
    fn check_ends(&self, sc: &Scenario, raw: &[Spanned<RawRobot>]) -> Result<(), ScenarioError> {
        let paths: Vec<Path> = sc.robots.iter().map(|r| r.path.clone()).collect();
        let fps: Vec<Footprint> = sc.robots.iter().map(|r| r.footprint.clone()).collect();
        let fleet = Fleet {
            paths: &paths,
            footprints: &fps,
        };
        let inflation = crate::space::inflation(&paths, &fps, sc.params.step);
        let start = vec![0.0; paths.len()];
        let goal: Vec<f64> = paths.iter().map(|p| p.length()).collect();
        for (state, which) in [(&start, "starts"), (&goal, "goals")] {
            if let Some((i, j)) = fleet.first_collision(state, sc.params.margin, &inflation) {
                let clearance = {
                    let a = fps[i].place(&paths[i].pose(state[i]));
                    let b = fps[j].place(&paths[j].pose(state[j]));
                    paracord_shared::footprint::clearance(&a, &b)
                };
                let need = sc.params.margin + inflation[i] + inflation[j];
                return Err(self.err(
                    Some(raw[j].span()),
                    "robots",
                    format!(
                        "robots {} and {} are too close at their {which}: clearance {clearance:.4} m, \
                         needed {need:.4} m (margin {} m plus {:.4} m for motion between checks at \
                         step {} m); no coordination can exist: move their {which} apart{}",
                        sc.robots[i].name,
                        sc.robots[j].name,
                        sc.params.margin,
                        inflation[i] + inflation[j],
                        sc.params.step,
                        if clearance > sc.params.margin { " or lower planner.step" } else { "" }
                    ),
                ));
            }
            let risk = fleet.risk(state, &sc.params.safety);
            if risk.potential > sc.params.safety.u_max {
                let (i, j) = risk.pair.unwrap_or((0, 1));
                return Err(self.err(
                    Some(raw[j].span()),
                    "robots",
                    format!(
                        "robots {} and {} are too near a possible collision point at their {which}: \
                         U_rep = {:.3} > u_max = {} (d_e = {:.4} m); no coordination can exist: \
                         raise planner.u_max, lower planner.eta or planner.d_star, or move their {which}",
                        sc.robots[i].name,
                        sc.robots[j].name,
                        risk.potential,
                        sc.params.safety.u_max,
                        risk.distance
                    ),
                ));
            }
        }
        Ok(())
    }
}
