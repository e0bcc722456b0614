//! Fault scripts (`config/faults/*.toml`): what goes wrong, to whom and when, for
//! hardware-in-the-loop runs. See `config/faults/README.md` for the format.

use std::path::Path;

use paracord_shared::limits::Range;
use serde::Deserialize;
use toml::Spanned;

use crate::input::{self, LoadError, ParseError, Problem};
use crate::sim::Model;

/// When a fault begins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trigger {
    /// At this time since the start of the run, s.
    Time(f64),
    /// When plan time reaches this, s.
    PlanTime(f64),
    /// When the robot (the fault's robot, or robot 0) has driven this far along its path, m.
    Position(f64),
}

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// The robot stands still (wheels blocked) for `duration` s.
    Stall {
        /// s.
        duration: f64,
    },
    /// Feedback reaches the executor `seconds` late.
    Delay {
        /// s.
        seconds: f64,
    },
    /// Feedback is lost for `duration` s.
    Dropout {
        /// s.
        duration: f64,
    },
    /// Gaussian noise of standard deviation `sigma` on the reported position: white
    /// (`tau` 0), or a first-order Gauss-Markov process with time constant `tau` s (the
    /// slowly wandering error of a scan matcher); the reports state `stated` as their
    /// noise (default `sigma`: a localiser that knows its noise).
    Noise {
        /// m.
        sigma: f64,
        /// s (0: white).
        tau: f64,
        /// m; `None`: `sigma`.
        stated: Option<f64>,
    },
    /// The robot's driver reports at `hz` (its localisation's rate) instead of every
    /// control period.
    ReportRate {
        /// Hz.
        hz: f64,
    },
    /// The robot achieves only `factor` of the commanded speed.
    Slow {
        /// 0 to 1.
        factor: f64,
    },
    /// The robot's driver process dies (no more feedback; the robot coasts to a stop).
    KillDriver,
    /// The executor process dies (no more setpoints; drivers' watchdogs stop the robots).
    KillExecutor,
    /// The executor's cycle start times jitter uniformly by up to `seconds`.
    Jitter {
        /// s.
        seconds: f64,
    },
    /// The robot drives `factor` of the commanded speed (like `Slow`, but faster); a hold
    /// (commanded 0) still stops it.
    Overspeed {
        /// Above 1, up to 2.
        factor: f64,
    },
    /// For `duration` s the robot ignores setpoints slower than its current command (it
    /// keeps its speed through slow-downs, holds and stops): a robot that disobeys.
    IgnoreHold {
        /// s.
        duration: f64,
    },
    /// A sideways disturbance of the unicycle: it aims at a constant lateral `offset`
    /// (m, left positive), or is pushed sideways at `rate` (m/s) while it drives, which
    /// its follower fights. Exactly one of the two is non-zero. The path model's robot is
    /// on its path by definition: there the fault does nothing (see [`Kind::applies_to`]).
    Drift {
        /// m.
        offset: f64,
        /// m/s.
        rate: f64,
    },
    /// The reported position jumps by (`dx`, `dy`) (world frame) once and stays offset
    /// (a relocalisation to a wrong place), for `duration` s if given (then it jumps back:
    /// corrected). The true pose is unchanged.
    PoseJump {
        /// m.
        dx: f64,
        /// m.
        dy: f64,
        /// s (`None`: to the end of the run).
        duration: Option<f64>,
    },
    /// The reported pose drifts from the true one by `fraction` of the distance driven
    /// since the trigger, along the direction of travel (a mis-calibrated wheel radius).
    OdometryBias {
        /// 0 to 0.1.
        fraction: f64,
    },
}

/// Position noise above this, m (one standard deviation), is a lost robot: no
/// localisation that steers a robot is this bad, and the executor holds the fleet for it
/// (the estimator's own bound on a report's stated noise).
pub const LOST_NOISE: f64 = paracord_shared::estimate::LOST_SIGMA;

impl Kind {
    /// True for faults after which the run need not finish: a dead process, a jump of a
    /// robot's reported pose that is never corrected (the executor takes the robot to be
    /// where it reports, which it is not), or noise above [`LOST_NOISE`] (a lost robot,
    /// which holds the fleet).
    pub fn is_permanent(&self) -> bool {
        match self {
            Kind::KillDriver | Kind::KillExecutor | Kind::PoseJump { duration: None, .. } => true,
            Kind::Noise { sigma, .. } => *sigma > LOST_NOISE,
            _ => false,
        }
    }

    /// The kind's name in a script.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Stall { .. } => "stall",
            Kind::Delay { .. } => "delay",
            Kind::Dropout { .. } => "dropout",
            Kind::Noise { .. } => "noise",
            Kind::Slow { .. } => "slow",
            Kind::KillDriver => "kill-driver",
            Kind::KillExecutor => "kill-executor",
            Kind::Jitter { .. } => "jitter",
            Kind::Overspeed { .. } => "overspeed",
            Kind::IgnoreHold { .. } => "ignore-hold",
            Kind::Drift { .. } => "drift",
            Kind::PoseJump { .. } => "pose-jump",
            Kind::OdometryBias { .. } => "odometry-bias",
            Kind::ReportRate { .. } => "report-rate",
        }
    }

    /// False for faults the simulated `model` cannot show (a drift of the path model,
    /// whose robot is always on its path): they do nothing there.
    pub fn applies_to(&self, model: Model) -> bool {
        !(matches!(self, Kind::Drift { .. }) && model == Model::Path)
    }

    /// How long the fault lasts from its trigger, s (`None`: to the end of the run).
    pub fn duration(&self) -> Option<f64> {
        match *self {
            Kind::Stall { duration }
            | Kind::Dropout { duration }
            | Kind::IgnoreHold { duration } => Some(duration),
            Kind::PoseJump { duration, .. } => duration,
            _ => None,
        }
    }
}

/// A robot named in a script: by name, or by index in the schedule (0 is the first).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RobotRef {
    /// By index.
    Index(usize),
    /// By name.
    Name(String),
}

impl core::fmt::Display for RobotRef {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RobotRef::Index(i) => write!(f, "{i}"),
            RobotRef::Name(n) => write!(f, "{n:?}"),
        }
    }
}

impl RobotRef {
    /// The robot's index among `names`, if it is there.
    pub fn resolve<S: AsRef<str>>(&self, names: &[S]) -> Option<usize> {
        match self {
            RobotRef::Index(i) => (*i < names.len()).then_some(*i),
            RobotRef::Name(n) => names.iter().position(|x| x.as_ref() == n),
        }
    }
}

/// One fault.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// What.
    pub kind: Kind,
    /// Which robot (`None`: every robot).
    pub robot: Option<RobotRef>,
    /// When it begins.
    pub trigger: Trigger,
}

/// A named list of faults.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FaultScript {
    /// Name.
    pub name: String,
    /// What it tests.
    pub description: String,
    /// The faults.
    pub faults: Vec<Fault>,
}

impl FaultScript {
    /// The script that injects nothing.
    pub fn none() -> FaultScript {
        FaultScript {
            name: "none".into(),
            description: "no fault".into(),
            faults: Vec::new(),
        }
    }

    /// True when some fault means the run cannot finish.
    pub fn is_permanent(&self) -> bool {
        self.faults.iter().any(|f| f.kind.is_permanent())
    }

    /// The faults that do nothing with the simulated `model` (see [`Kind::applies_to`]).
    pub fn inapplicable(&self, model: Model) -> Vec<&Fault> {
        self.faults
            .iter()
            .filter(|f| !f.kind.applies_to(model))
            .collect()
    }
}

/// The version of the fault scripts' format this build reads (the file's optional
/// `version` key).
pub const VERSION: u32 = 1;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScript {
    version: Option<Spanned<i64>>,
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    fault: Vec<Spanned<RawFault>>,
}

type Num = Option<Spanned<f64>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFault {
    kind: String,
    robot: Option<Spanned<toml::Value>>,
    at_time: Num,
    at_plan_time: Num,
    at_position: Num,
    duration: Num,
    seconds: Num,
    sigma: Num,
    factor: Num,
    offset: Num,
    rate: Num,
    dx: Num,
    dy: Num,
    fraction: Num,
    tau: Num,
    hz: Num,
    stated: Num,
}

/// The range of every number of a fault script, with its unit (`config/faults/README.md`
/// documents them). A parameter's range depends on the kind; see [`parse`].
pub mod ranges {
    use paracord_shared::limits::{self, Range};

    /// `at_time`: time since the start of the run, s (a run lasts at most a day).
    pub const AT_TIME: Range = Range::within(0.0, limits::WAIT.max);
    /// `at_plan_time`: plan time, s (at most a schedule's longest makespan).
    pub const AT_PLAN_TIME: Range = Range::within(0.0, limits::MAKESPAN.max);
    /// `at_position`: distance along the robot's path, m (at most the longest path).
    pub const AT_POSITION: Range = Range::within(0.0, limits::PATH_LENGTH.max);
    /// `duration` of a `stall` or a `dropout`, s.
    pub const DURATION: Range = Range::within(0.0, limits::WAIT.max);
    /// `duration` of an `ignore-hold`, s.
    pub const IGNORE_HOLD: Range = Range::within(0.0, 60.0);
    /// `seconds` of a `delay`.
    pub const DELAY: Range = Range::within(0.0, 10.0);
    /// `seconds` of a `jitter`.
    pub const JITTER: Range = Range::within(0.0, 1.0);
    /// `sigma` and `stated` of a `noise`, m.
    pub const SIGMA: Range = Range::within(0.0, 0.3);
    /// `tau` of a `noise`, s.
    pub const TAU: Range = Range::within(0.0, 60.0);
    /// `hz` of a `report-rate`.
    pub const REPORT_HZ: Range = Range::within(1.0, 1000.0);
    /// `duration` of a `pose-jump`, s.
    pub const JUMP_DURATION: Range = Range::within(0.0, limits::WAIT.max);
    /// `factor` of a `slow`.
    pub const SLOW: Range = Range::within(0.0, 1.0);
    /// `factor` of an `overspeed`.
    pub const OVERSPEED: Range = Range::above(1.0, 2.0);
    /// `offset` of a `drift`, m.
    pub const DRIFT_OFFSET: Range = Range::within(-0.5, 0.5);
    /// `rate` of a `drift`, m/s.
    pub const DRIFT_RATE: Range = Range::within(-0.2, 0.2);
    /// `dx` and `dy` of a `pose-jump`, m.
    pub const JUMP: Range = Range::within(-2.0, 2.0);
    /// `fraction` of an `odometry-bias`.
    pub const ODOMETRY_BIAS: Range = Range::within(0.0, 0.1);
}

/// The robot a fault names: an index below [`paracord_shared::MAX_ROBOTS`], or a name of
/// printable characters of at most [`paracord_shared::wire::MAX_NAME`] bytes.
fn robot_ref(v: &toml::Value) -> Result<RobotRef, Problem> {
    let max = paracord_shared::MAX_ROBOTS;
    let name_max = paracord_shared::wire::MAX_NAME;
    match v {
        toml::Value::Integer(i) if (0..max as i64).contains(i) => Ok(RobotRef::Index(*i as usize)),
        toml::Value::String(n)
            if !n.is_empty() && n.len() <= name_max && !n.chars().any(char::is_control) =>
        {
            Ok(RobotRef::Name(n.clone()))
        }
        other => Err(Problem::Robot(match other {
            toml::Value::Float(x) => crate::control::short(*x),
            _ => other.to_string(),
        })),
    }
}

/// Parses fault-script text; `file` names it in errors (`FILE:LINE:COL: message`, the
/// line of the key at fault).
pub fn parse(text: &str, file: &Path) -> Result<FaultScript, ParseError> {
    parse_for(text, file, None)
}

/// [`parse`], and every robot a fault names must be one of `names` (the schedule's, in
/// order), else the error names the file, the line and the key.
pub fn parse_for(
    text: &str,
    file: &Path,
    names: Option<&[&str]>,
) -> Result<FaultScript, ParseError> {
    let raw: RawScript = toml::from_str(text).map_err(|e| ParseError::toml(file, text, e))?;
    crate::input::check_version(&raw.version, VERSION, file, text)?;
    let mut faults = Vec::new();
    for (i, f) in raw.fault.iter().enumerate() {
        let entry = f.span().start;
        // About the whole entry: its line.
        let at = |problem: Problem| {
            ParseError::at(file, text, Some(entry), problem)
                .line_only()
                .in_entry(format!("fault[{i}]"))
        };
        // About a key's value: its line and column.
        let at_key = |span: std::ops::Range<usize>, key: &str, problem: Problem| {
            ParseError::at(file, text, Some(span.start), problem)
                .in_entry(format!("fault[{i}]"))
                .of_key(key)
        };
        let f = f.get_ref();
        let need = |v: &Num,
                    key: &'static str,
                    range: Range,
                    unit: &'static str|
         -> Result<f64, ParseError> {
            match v {
                Some(x) => match crate::control::out_of_range(key, *x.get_ref(), range, unit) {
                    Some(e) => Err(at_key(x.span(), key, Problem::OutOfRange(e))),
                    None => Ok(*x.get_ref()),
                },
                None => Err(at(Problem::Missing {
                    kind: f.kind.clone(),
                    key,
                })
                .of_key(key)),
            }
        };
        // An optional key: checked as `need` checks it when given.
        let maybe = |v: &Num, key: &'static str, range: Range, unit: &'static str| {
            v.as_ref().map(|_| need(v, key, range, unit)).transpose()
        };
        use ranges::*;
        let kind = match f.kind.as_str() {
            "stall" => Kind::Stall {
                duration: need(&f.duration, "duration", DURATION, "s")?,
            },
            "delay" => Kind::Delay {
                seconds: need(&f.seconds, "seconds", DELAY, "s")?,
            },
            "dropout" => Kind::Dropout {
                duration: need(&f.duration, "duration", DURATION, "s")?,
            },
            "noise" => Kind::Noise {
                sigma: need(&f.sigma, "sigma", SIGMA, "m")?,
                tau: maybe(&f.tau, "tau", TAU, "s")?.unwrap_or(0.0),
                stated: maybe(&f.stated, "stated", SIGMA, "m")?,
            },
            "report-rate" => Kind::ReportRate {
                hz: need(&f.hz, "hz", REPORT_HZ, "Hz")?,
            },
            "slow" => Kind::Slow {
                factor: need(&f.factor, "factor", SLOW, "")?,
            },
            "kill-driver" => Kind::KillDriver,
            "kill-executor" => Kind::KillExecutor,
            "jitter" => Kind::Jitter {
                seconds: need(&f.seconds, "seconds", JITTER, "s")?,
            },
            "overspeed" => {
                let factor = need(&f.factor, "factor", OVERSPEED, "").map_err(|e| {
                    e.with_hint(
                        "an overspeed is faster than commanded (use kind = \"slow\" below 1)",
                    )
                })?;
                Kind::Overspeed { factor }
            }
            "ignore-hold" => Kind::IgnoreHold {
                duration: need(&f.duration, "duration", IGNORE_HOLD, "s")?,
            },
            "drift" => match (&f.offset, &f.rate) {
                (Some(_), None) => Kind::Drift {
                    offset: need(&f.offset, "offset", DRIFT_OFFSET, "m")?,
                    rate: 0.0,
                },
                (None, Some(_)) => Kind::Drift {
                    offset: 0.0,
                    rate: need(&f.rate, "rate", DRIFT_RATE, "m/s")?,
                },
                _ => return Err(at(Problem::DriftNeedsOne)),
            },
            "pose-jump" => Kind::PoseJump {
                dx: need(&f.dx, "dx", JUMP, "m")?,
                dy: need(&f.dy, "dy", JUMP, "m")?,
                duration: maybe(&f.duration, "duration", JUMP_DURATION, "s")?,
            },
            "odometry-bias" => Kind::OdometryBias {
                fraction: need(&f.fraction, "fraction", ODOMETRY_BIAS, "")?,
            },
            other => return Err(at(Problem::UnknownKind(other.to_string())).of_key("kind")),
        };
        let given = [
            ("duration", &f.duration),
            ("seconds", &f.seconds),
            ("sigma", &f.sigma),
            ("factor", &f.factor),
            ("offset", &f.offset),
            ("rate", &f.rate),
            ("dx", &f.dx),
            ("dy", &f.dy),
            ("fraction", &f.fraction),
            ("tau", &f.tau),
            ("hz", &f.hz),
            ("stated", &f.stated),
        ];
        let takes: &[&str] = match kind {
            Kind::Stall { .. } | Kind::Dropout { .. } | Kind::IgnoreHold { .. } => &["duration"],
            Kind::Delay { .. } | Kind::Jitter { .. } => &["seconds"],
            Kind::Noise { .. } => &["sigma", "tau", "stated"],
            Kind::ReportRate { .. } => &["hz"],
            Kind::Slow { .. } | Kind::Overspeed { .. } => &["factor"],
            Kind::Drift { .. } => &["offset", "rate"],
            Kind::PoseJump { .. } => &["dx", "dy", "duration"],
            Kind::OdometryBias { .. } => &["fraction"],
            Kind::KillDriver | Kind::KillExecutor => &[],
        };
        if let Some((key, v)) = given
            .iter()
            .find(|(key, v)| v.is_some() && !takes.contains(key))
        {
            let span = v.as_ref().map(|v| v.span()).unwrap_or_default();
            return Err(at_key(
                span,
                key,
                Problem::Unexpected {
                    kind: f.kind.clone(),
                    key,
                },
            ));
        }
        let triggers = [
            (
                "at_time",
                &f.at_time,
                AT_TIME,
                Trigger::Time as fn(f64) -> Trigger,
            ),
            (
                "at_plan_time",
                &f.at_plan_time,
                AT_PLAN_TIME,
                Trigger::PlanTime,
            ),
            (
                "at_position",
                &f.at_position,
                AT_POSITION,
                Trigger::Position,
            ),
        ];
        let mut given = Vec::new();
        for (key, v, range, make) in triggers {
            if v.is_some() {
                let unit = if key == "at_position" { "m" } else { "s" };
                given.push(make(need(v, key, range, unit)?));
            }
        }
        let trigger = match given.as_slice() {
            [] => Trigger::Time(0.0),
            [t] => *t,
            _ => return Err(at(Problem::Triggers)),
        };
        let robot = match &f.robot {
            Some(r) => {
                let robot = robot_ref(r.get_ref()).map_err(|e| at_key(r.span(), "robot", e))?;
                if let Some(names) = names {
                    if robot.resolve(names).is_none() {
                        let problem = Problem::UnknownRobot {
                            robot: robot.to_string(),
                            names: names.join(", "),
                        };
                        return Err(at_key(r.span(), "robot", problem));
                    }
                }
                Some(robot)
            }
            None => None,
        };
        if robot.is_none()
            && matches!(
                kind,
                Kind::Stall { .. }
                    | Kind::KillDriver
                    | Kind::Dropout { .. }
                    | Kind::Slow { .. }
                    | Kind::Overspeed { .. }
                    | Kind::IgnoreHold { .. }
            )
        {
            return Err(at(Problem::NeedsRobot {
                kind: f.kind.clone(),
            })
            .of_key("robot"));
        }
        faults.push(Fault {
            kind,
            robot,
            trigger,
        });
    }
    let name = raw.name.unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    Ok(FaultScript {
        name,
        description: raw.description.unwrap_or_default(),
        faults,
    })
}

/// Reads a fault script file.
pub fn load(file: &Path) -> Result<FaultScript, LoadError> {
    Ok(parse(&input::read(file)?, file)?)
}

/// Reads a fault script file for a run of the robots `names` (the schedule's, in order):
/// a fault aimed at a robot that is not one of them is an error naming the file, the
/// line and the key, not a fault that silently does nothing.
pub fn load_for(file: &Path, names: &[&str]) -> Result<FaultScript, LoadError> {
    Ok(parse_for(&input::read(file)?, file, Some(names))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(body: &str) -> Result<Kind, String> {
        let text = format!("[[fault]]\n{body}\n");
        parse(&text, Path::new("f.toml"))
            .map(|s| s.faults[0].kind)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_new_kinds_parse() {
        assert_eq!(
            one("kind = \"overspeed\"\nrobot = 1\nfactor = 1.3"),
            Ok(Kind::Overspeed { factor: 1.3 })
        );
        assert_eq!(
            one("kind = \"ignore-hold\"\nrobot = 1\nduration = 3"),
            Ok(Kind::IgnoreHold { duration: 3.0 })
        );
        assert_eq!(
            one("kind = \"drift\"\nrate = -0.02"),
            Ok(Kind::Drift {
                offset: 0.0,
                rate: -0.02
            })
        );
        assert_eq!(
            one("kind = \"drift\"\noffset = 0.1"),
            Ok(Kind::Drift {
                offset: 0.1,
                rate: 0.0
            })
        );
        assert_eq!(
            one("kind = \"pose-jump\"\ndx = 0.3\ndy = -0.1"),
            Ok(Kind::PoseJump {
                dx: 0.3,
                dy: -0.1,
                duration: None
            })
        );
        assert_eq!(
            one("kind = \"pose-jump\"\ndx = 0.3\ndy = 0\nduration = 2"),
            Ok(Kind::PoseJump {
                dx: 0.3,
                dy: 0.0,
                duration: Some(2.0)
            })
        );
        assert_eq!(
            one("kind = \"noise\"\nsigma = 0.3\ntau = 0.5"),
            Ok(Kind::Noise {
                sigma: 0.3,
                tau: 0.5,
                stated: None
            })
        );
        assert_eq!(
            one("kind = \"noise\"\nsigma = 0.3\nstated = 0.02"),
            Ok(Kind::Noise {
                sigma: 0.3,
                tau: 0.0,
                stated: Some(0.02)
            })
        );
        assert_eq!(
            one("kind = \"report-rate\"\nhz = 10"),
            Ok(Kind::ReportRate { hz: 10.0 })
        );
        assert_eq!(
            one("kind = \"odometry-bias\"\nfraction = 0.02"),
            Ok(Kind::OdometryBias { fraction: 0.02 })
        );
    }

    #[test]
    fn out_of_range_and_misplaced_parameters_name_the_file_and_line() {
        let cases = [
            (
                "kind = \"overspeed\"\nrobot = 1\nfactor = 1.0",
                "out of range (1, 2]",
            ),
            (
                "kind = \"overspeed\"\nrobot = 1\nfactor = 2.5",
                "out of range (1, 2]",
            ),
            ("kind = \"overspeed\"\nfactor = 1.2", "needs robot"),
            (
                "kind = \"ignore-hold\"\nrobot = 1\nduration = 61",
                "out of range [0, 60]",
            ),
            ("kind = \"drift\"\nrate = 0.3", "out of range [-0.2, 0.2]"),
            (
                "kind = \"drift\"\noffset = -0.6",
                "out of range [-0.5, 0.5]",
            ),
            (
                "kind = \"drift\"\noffset = 0.1\nrate = 0.01",
                "exactly one of offset",
            ),
            ("kind = \"drift\"", "exactly one of offset"),
            (
                "kind = \"pose-jump\"\ndx = 2.5\ndy = 0",
                "out of range [-2, 2]",
            ),
            ("kind = \"pose-jump\"\ndx = 0.1", "needs dy"),
            (
                "kind = \"odometry-bias\"\nfraction = 0.2",
                "out of range [0, 0.1]",
            ),
            ("kind = \"noise\"\nsigma = 0.31", "out of range [0, 0.3]"),
            (
                "kind = \"noise\"\nsigma = 0.01\ntau = -1",
                "tau = -1 is out of range [0, 60]",
            ),
            (
                "kind = \"report-rate\"\nhz = 0.5",
                "hz = 0.5 is out of range [1, 1000] Hz",
            ),
            ("kind = \"report-rate\"", "needs hz"),
            ("kind = \"stall\"\nrobot = 0\nduration = 1\ntau = 1", "tau"),
            (
                "kind = \"noise\"\nsigma = 0.01\nfactor = 2",
                "takes no factor",
            ),
        ];
        for (body, expected) in cases {
            let e = one(body).expect_err(body);
            assert!(
                e.starts_with("f.toml:") && e.contains(": fault[0]: "),
                "{body}: {e}"
            );
            assert!(e.contains(expected), "{body}: {e}");
        }
    }

    /// Triggers, durations and robot indices have upper bounds (at_time = 1e308 must not
    /// run); every number out of range names the line and column of its key.
    #[test]
    fn out_of_range_triggers_durations_and_robots_name_the_key_and_its_line() {
        let cases = [
            (
                "kind = \"noise\"\nsigma = 0.01\nat_time = 1e308",
                "f.toml:4:11: fault[0]: at_time = 1e308 is out of range [0, 86400] s",
            ),
            (
                "kind = \"noise\"\nsigma = 0.01\nat_plan_time = 1e6",
                "f.toml:4:16: fault[0]: at_plan_time = 1000000 is out of range [0, 100000] s",
            ),
            (
                "kind = \"noise\"\nsigma = 0.01\nat_position = 1001",
                "f.toml:4:15: fault[0]: at_position = 1001 is out of range [0, 1000] m",
            ),
            (
                "kind = \"noise\"\nsigma = 0.01\nat_time = -0.0001",
                "at_time = -0.0001 is out of range",
            ),
            (
                "kind = \"noise\"\nsigma = nan",
                "f.toml:3:9: fault[0]: sigma = NaN is out of range [0, 0.3] m",
            ),
            (
                "kind = \"stall\"\nrobot = 1\nduration = 1e6",
                "f.toml:4:12: fault[0]: duration = 1000000 is out of range [0, 86400] s",
            ),
            (
                "kind = \"stall\"\nrobot = 128\nduration = 1",
                "f.toml:3:9: fault[0]: robot = 128 must be an index 0 to 127",
            ),
            (
                "kind = \"stall\"\nrobot = -1\nduration = 1",
                "robot = -1 must be",
            ),
            (
                "kind = \"stall\"\nrobot = 1e308\nduration = 1",
                "robot = 1e308 must be",
            ),
            (
                "kind = \"stall\"\nrobot = \"\"\nduration = 1",
                "robot = \"\" must be",
            ),
            (
                "kind = \"stall\"\nrobot = \"A\\nB\"\nduration = 1",
                "must be an index",
            ),
            (
                "kind = \"stall\"\nrobot = 1\nduration = \"nan\"",
                "f.toml:4:12: fault.duration: invalid type",
            ),
            (
                "kind = \"stall\"\nrobot = 1\nduration = 99999999999999999999999",
                "fault.duration: ",
            ),
            (
                "kind = \"noise\"\nsigma = 0.01\nfactor = 2",
                "f.toml:4:10: fault[0]: kind = \"noise\" takes no factor",
            ),
        ];
        for (body, expected) in cases {
            let e = one(body).expect_err(body);
            assert!(e.contains(expected), "{body}: {e}\nwanted {expected}");
        }
        assert_eq!(
            one("kind = \"stall\"\nrobot = 127\nduration = 86400\nat_position = 1000"),
            Ok(Kind::Stall { duration: 86400.0 })
        );
    }

    #[test]
    fn a_drift_does_nothing_to_the_path_model() {
        let drift = Kind::Drift {
            offset: 0.0,
            rate: 0.02,
        };
        assert!(!drift.applies_to(Model::Path) && drift.applies_to(Model::Unicycle));
        assert!(Kind::PoseJump {
            dx: 0.3,
            dy: 0.0,
            duration: None
        }
        .applies_to(Model::Path));
    }

    #[test]
    fn the_shipped_scripts_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/faults");
        let mut n = 0;
        for dir in [dir.clone(), dir.join("noise")] {
            for e in std::fs::read_dir(dir).unwrap() {
                let p = e.unwrap().path();
                if p.extension().is_some_and(|x| x == "toml") {
                    load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                    n += 1;
                }
            }
        }
        assert!(n >= 18, "{n} scripts");
    }
}
