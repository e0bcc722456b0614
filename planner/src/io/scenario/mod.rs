//! Scenario files: robots, their fixed paths, footprints and top speeds, and the planner's
//! parameters, read from TOML and checked before any planning starts.
//!
//! Every error names the file, the line and the key, and says what to change. See
//! `config/README.md` for every key and its default.
//!
//! This module holds the checked scenario's types; `parse` reads the TOML (and places
//! errors in the file), `check` checks the ranges and what can be planned at all.

use std::fmt;
use std::path::{Path as FsPath, PathBuf};

use paracord_shared::footprint::Footprint;
use paracord_shared::path::Path;
use paracord_shared::safety::SafetyParams;

use crate::resources::need::Need;
use crate::space::Space;

mod check;
pub(crate) mod parse;

pub use parse::VERSION;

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
    /// The paper's safety range of front-avoid (`reactive.d_avoid`), m.
    pub const D_AVOID: f64 = 0.6;
    /// The paper's turn of front-avoid (`reactive.delta_theta`): 15 degrees, rad.
    pub const DELTA_THETA: f64 = 15.0 * std::f64::consts::PI / 180.0;
    /// The paper's speed of front-avoid at the safety range (`reactive.v_avoid`), m/s.
    pub const V_AVOID: f64 = 0.08;
    /// The front sector's half-angle (`reactive.sector`): ARIA's front-avoid reads its
    /// range devices from -70 to 70 degrees (the paper does not give it), rad.
    pub const SECTOR: f64 = 70.0 * std::f64::consts::PI / 180.0;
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
    /// Acceleration limit, m/s² (`None`: speeds may jump, as in the paper).
    pub max_accel: Option<f64>,
    /// Deceleration limit, m/s² (`max_decel`, or `max_accel` when only that is given).
    pub max_decel: Option<f64>,
    /// The fixed path.
    pub path: Path,
    /// The footprint polygon (body frame).
    pub footprint: Footprint,
    /// How the footprint was given.
    pub footprint_spec: FootprintSpec,
}

/// A robot's body and speeds: a [`Robot`] but for its path (a robot on a route map gets
/// one path per mission).
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Unique name.
    pub name: String,
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Acceleration limit, m/s² (`None`: speeds may jump).
    pub max_accel: Option<f64>,
    /// Deceleration limit, m/s².
    pub max_decel: Option<f64>,
    /// The footprint polygon (body frame).
    pub footprint: Footprint,
    /// How the footprint was given.
    pub footprint_spec: FootprintSpec,
}

impl Vehicle {
    /// The robot driving this vehicle along `path`.
    pub fn with_path(&self, path: Path) -> Robot {
        Robot {
            name: self.name.clone(),
            max_speed: self.max_speed,
            max_accel: self.max_accel,
            max_decel: self.max_decel,
            path,
            footprint: self.footprint.clone(),
            footprint_spec: self.footprint_spec.clone(),
        }
    }
}

/// Where a value is written in a file: 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// Line.
    pub line: usize,
    /// Column.
    pub column: usize,
}

/// A scenario on a route map as checked without its map ([`crate::io::cell`] reads the
/// map and places the robots): everything a scenario has but the robots' paths, and what
/// names the map and each robot's start station, with where it is written.
#[derive(Debug, Clone)]
pub struct CellParts {
    /// Name (the file stem unless given).
    pub name: String,
    /// Trajectory sample period, s.
    pub dt: f64,
    /// Planner parameters.
    pub params: PlannerParams,
    /// The simulated robots' limits.
    pub sim: SimLimits,
    /// The reactive robots' behaviour (unused on a map).
    pub reactive: Reactive,
    /// The robots in order.
    pub vehicles: Vec<Vehicle>,
    /// The map file as written (relative to the scenario) and where.
    pub map: (String, Written),
    /// Each robot's start station as written and where.
    pub starts: Vec<(String, Written)>,
}

impl CellParts {
    /// Parses and checks the text of a scenario on a route map.
    pub fn parse(text: &str, file: &FsPath) -> Result<CellParts, ScenarioError> {
        parse::parse_cell(text, file)
    }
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
    /// Clearance the plan keeps beyond `margin` without the schedule claiming it, metres:
    /// room for the executor's allowance for localisation noise.
    pub clearance_allowance: f64,
    /// Whether edges may move robots backwards.
    pub allow_reverse: bool,
}

impl PlannerParams {
    /// The clearance the plan keeps: `margin + clearance_allowance`, metres.
    pub fn planning_margin(&self) -> f64 {
        self.margin + self.clearance_allowance
    }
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
    /// The reactive robots of `paracord experiment`.
    pub reactive: Reactive,
}

/// The front-avoid behaviour of the reactive robots of `paracord experiment` (`[reactive]`,
/// eq. 19 of the paper; the planner ignores it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reactive {
    /// Safety range: a robot in front closer than this is avoided, m.
    pub d_avoid: f64,
    /// Turn away from it at each command, rad.
    pub delta_theta: f64,
    /// Speed at the safety range (falling linearly to 0 at half of it), m/s.
    pub v_avoid: f64,
    /// Half-angle of the front sector a robot sees, rad.
    pub sector: f64,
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
        parse::parse(text, file)
    }

    /// Top speeds in robot order.
    pub fn max_speeds(&self) -> Vec<f64> {
        self.robots.iter().map(|r| r.max_speed).collect()
    }

    /// The robots' acceleration limits (unlimited where a robot has none).
    pub fn accel_limits(&self) -> crate::timing::ramp::Limits {
        let or_inf = |a: Option<f64>| a.unwrap_or(f64::INFINITY);
        crate::timing::ramp::Limits {
            accel: self.robots.iter().map(|r| or_inf(r.max_accel)).collect(),
            decel: self.robots.iter().map(|r| or_inf(r.max_decel)).collect(),
        }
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
    /// before anything is allocated ([`crate::resources::need`]).
    pub fn need(&self) -> Need {
        let need = Need::of(
            &self.lengths(),
            self.params.step,
            self.params.samples,
            self.params.neighbours,
            self.dt,
            self.longest_drive(),
        );
        if need.check().is_err() {
            return need;
        }
        // Where the paths come near (which the lengths alone cannot tell).
        let paths: Vec<_> = self.robots.iter().map(|r| r.path.clone()).collect();
        let footprints: Vec<_> = self.robots.iter().map(|r| r.footprint.clone()).collect();
        let inflation = crate::space::inflation(&paths, &footprints, self.params.step);
        need.with_layout(crate::space::pairs::layout_bytes(
            paracord_shared::fleet::Fleet {
                paths: &paths,
                footprints: &footprints,
            },
            &inflation,
            self.params.planning_margin(),
            self.params.safety,
            self.params.step,
        ))
    }
}

impl Space {
    /// The space of a checked scenario (here rather than in [`crate::space`], so that the
    /// space does not depend on the scenario that checks against it).
    pub fn new(sc: &Scenario) -> Space {
        let mut space = Space::from_parts(
            sc.robots.iter().map(|r| r.path.clone()).collect(),
            sc.robots.iter().map(|r| r.footprint.clone()).collect(),
            sc.max_speeds(),
            sc.params.planning_margin(),
            sc.params.safety,
            sc.params.step,
        );
        space.claimed_margin = sc.params.margin;
        space
    }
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
