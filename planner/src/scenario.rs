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
use paracord_shared::path::{Path, PathBuilder};
use paracord_shared::safety::SafetyParams;
use paracord_shared::MAX_ROBOTS;
use serde::Deserialize;
use toml::Spanned;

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
    name: Option<String>,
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
    polygon: Option<Spanned<Vec<[f64; 2]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPath {
    waypoints: Option<Spanned<Vec<[f64; 2]>>>,
    corner_radius: Option<Spanned<f64>>,
    start: Option<Spanned<[f64; 2]>>,
    heading: Option<Spanned<f64>>,
    segments: Option<Spanned<Vec<Spanned<RawSegment>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    line: Option<f64>,
    radius: Option<f64>,
    turn: Option<f64>,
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
        let text = std::fs::read_to_string(file).map_err(|e| ScenarioError {
            file: file.to_path_buf(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!("cannot read the file: {e}"),
        })?;
        Scenario::parse(&text, file)
    }

    /// Parses and checks scenario text; `file` is used in error messages and for the
    /// default name.
    pub fn parse(text: &str, file: &FsPath) -> Result<Scenario, ScenarioError> {
        let ctx = Ctx { text, file };
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| ctx.line_col(s.start)).unwrap_or((0, 0));
            ScenarioError {
                file: file.to_path_buf(),
                line,
                column,
                key: String::new(),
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
}

struct Ctx<'a> {
    text: &'a str,
    file: &'a FsPath,
}

impl Ctx<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let column = before[line_start..].chars().count() + 1;
        (line, column)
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

    fn positive(&self, v: &Spanned<f64>, key: &str) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if !x.is_finite() || x <= 0.0 {
            return Err(self.err(
                Some(v.span()),
                key,
                format!("must be a finite number > 0, got {x}"),
            ));
        }
        Ok(x)
    }

    fn non_negative(&self, v: &Spanned<f64>, key: &str) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if !x.is_finite() || x < 0.0 {
            return Err(self.err(
                Some(v.span()),
                key,
                format!("must be a finite number >= 0, got {x}"),
            ));
        }
        Ok(x)
    }

    fn count(&self, v: &Spanned<i64>, key: &str, min: i64) -> Result<usize, ScenarioError> {
        let x = *v.get_ref();
        if x < min {
            return Err(self.err(
                Some(v.span()),
                key,
                format!("must be an integer >= {min}, got {x}"),
            ));
        }
        Ok(x as usize)
    }

    fn check(&self, raw: RawScenario) -> Result<Scenario, ScenarioError> {
        let name = raw.name.unwrap_or_else(|| {
            self.file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into())
        });
        let dt = match &raw.dt {
            Some(v) => self.positive(v, "dt")?,
            None => defaults::DT,
        };
        let p = &raw.planner;
        let opt_pos = |v: &Option<Spanned<f64>>, key: &str, d: f64| match v {
            Some(v) => self.positive(v, key),
            None => Ok(d),
        };
        let step = opt_pos(&p.step, "planner.step", defaults::STEP)?;
        let eta = opt_pos(&p.eta, "planner.eta", defaults::ETA)?;
        let d_star = opt_pos(&p.d_star, "planner.d_star", defaults::D_STAR)?;
        let u_max = opt_pos(&p.u_max, "planner.u_max", defaults::U_MAX)?;
        let mu = match &p.mu {
            Some(v) => self.non_negative(v, "planner.mu")?,
            None => defaults::MU,
        };
        let margin = match &p.margin {
            Some(v) => self.non_negative(v, "planner.margin")?,
            None => defaults::MARGIN,
        };
        let samples = match &p.samples {
            Some(v) => self.count(v, "planner.samples", 0)?,
            None => defaults::SAMPLES,
        };
        let neighbours = match &p.neighbours {
            Some(v) => self.count(v, "planner.neighbours", 1)?,
            None => defaults::NEIGHBOURS,
        };
        let seed = match &p.seed {
            Some(v) => self.count(v, "planner.seed", 0)? as u64,
            None => defaults::SEED,
        };
        let opt = |v: &Option<Spanned<f64>>, key: &str| {
            v.as_ref().map(|v| self.positive(v, key)).transpose()
        };
        let sim = SimLimits {
            accel: opt(&raw.sim.accel, "sim.accel")?,
            max_turn_rate: opt(&raw.sim.max_turn_rate, "sim.max_turn_rate")?,
            turn_accel: opt(&raw.sim.turn_accel, "sim.turn_accel")?,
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
        self.check_ends(&scenario, &robots_raw)?;
        Ok(scenario)
    }

    fn robot(&self, i: usize, r: &RawRobot, step: f64) -> Result<Robot, ScenarioError> {
        let name = r.name.get_ref().trim().to_string();
        if name.is_empty() || name.contains(',') || name.contains('"') {
            return Err(self.err(
                Some(r.name.span()),
                format!("robots[{i}].name"),
                "a robot name must be non-empty and contain no commas or quotes",
            ));
        }
        let key = |k: &str| format!("robots[{i}].{k} ({name})");
        let max_speed = self.positive(&r.max_speed, &key("max_speed"))?;
        let (footprint, footprint_spec) =
            self.footprint(r.footprint.get_ref(), r.footprint.span(), &key("footprint"))?;
        let path = self.path(r.path.get_ref(), r.path.span(), &key("path"))?;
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
        if let Some(r) = &f.radius {
            let radius = self.positive(r, &format!("{key}.radius"))?;
            let fp = Footprint::circle(radius).map_err(|e| shape_err(r.span(), e))?;
            return Ok((fp, FootprintSpec::Circle { radius }));
        }
        if let Some(poly) = &f.polygon {
            let pts: Vec<_> = poly.get_ref().iter().map(|p| vec2(p[0], p[1])).collect();
            let fp = Footprint::polygon(&pts).map_err(|e| shape_err(poly.span(), e))?;
            return Ok((fp, FootprintSpec::Polygon));
        }
        let (Some(l), Some(w)) = (&f.length, &f.width) else {
            return Err(self.err(Some(span), key, "a rectangle needs both length and width"));
        };
        let length = self.positive(l, &format!("{key}.length"))?;
        let width = self.positive(w, &format!("{key}.width"))?;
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
                    Some(r) => self.non_negative(r, &format!("{key}.corner_radius"))?,
                    None => 0.0,
                };
                let pts: Vec<_> = w.get_ref().iter().map(|p| vec2(p[0], p[1])).collect();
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
                let st = start.get_ref();
                let mut b = PathBuilder::new(vec2(st[0], st[1]), heading.get_ref().to_radians());
                for (j, s) in segs.get_ref().iter().enumerate() {
                    let sk = format!("{key}.segments[{j}]");
                    let seg = s.get_ref();
                    let built = match (seg.line, seg.radius, seg.turn) {
                        (Some(len), None, None) => b.line(len),
                        (None, Some(r), Some(t)) => b.arc(r, t.to_radians()),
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
