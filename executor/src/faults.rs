//! Fault scripts (`config/faults/*.toml`): what goes wrong, to whom and when, for
//! hardware-in-the-loop runs. See `config/faults/README.md` for the format.

use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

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
    /// Gaussian noise of standard deviation `sigma` on the reported position.
    Noise {
        /// m.
        sigma: f64,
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
    /// The reported position jumps by (`dx`, `dy`) (world frame) once and stays offset:
    /// a relocalisation error. The true pose is unchanged.
    PoseJump {
        /// m.
        dx: f64,
        /// m.
        dy: f64,
    },
    /// The reported pose drifts from the true one by `fraction` of the distance driven
    /// since the trigger, along the direction of travel (a mis-calibrated wheel radius).
    OdometryBias {
        /// 0 to 0.1.
        fraction: f64,
    },
}

impl Kind {
    /// True for faults after which the run cannot finish: a dead process, or a jump of a
    /// robot's reported pose (the executor no longer trusts its localisation and holds
    /// the fleet for the rest of the run).
    pub fn is_permanent(&self) -> bool {
        matches!(
            self,
            Kind::KillDriver | Kind::KillExecutor | Kind::PoseJump { .. }
        )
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScript {
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    fault: Vec<Spanned<RawFault>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFault {
    kind: String,
    robot: Option<RobotRef>,
    at_time: Option<f64>,
    at_plan_time: Option<f64>,
    at_position: Option<f64>,
    duration: Option<f64>,
    seconds: Option<f64>,
    sigma: Option<f64>,
    factor: Option<f64>,
    offset: Option<f64>,
    rate: Option<f64>,
    dx: Option<f64>,
    dy: Option<f64>,
    fraction: Option<f64>,
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    (
        before.matches('\n').count() + 1,
        before[start..].chars().count() + 1,
    )
}

/// Parses fault-script text; `file` names it in errors (`FILE:LINE:COL: message`).
pub fn parse(text: &str, file: &Path) -> Result<FaultScript, String> {
    let raw: RawScript = toml::from_str(text).map_err(|e| {
        let (l, c) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
        format!("{}:{l}:{c}: {}", file.display(), e.message().trim())
    })?;
    let mut faults = Vec::new();
    for (i, f) in raw.fault.iter().enumerate() {
        let (l, _) = line_col(text, f.span().start);
        let at = |msg: String| format!("{}:{l}: fault[{i}]: {msg}", file.display());
        let f = f.get_ref();
        let need = |v: Option<f64>, key: &str, lo: f64, hi: f64| -> Result<f64, String> {
            match v {
                Some(x) if x.is_finite() && x >= lo && x <= hi => Ok(x),
                Some(x) => Err(at(format!("{key} = {x} is out of range [{lo}, {hi}]"))),
                None => Err(at(format!("kind = {:?} needs {key}", f.kind))),
            }
        };
        let kind = match f.kind.as_str() {
            "stall" => Kind::Stall { duration: need(f.duration, "duration", 0.0, 1e6)? },
            "delay" => Kind::Delay { seconds: need(f.seconds, "seconds", 0.0, 10.0)? },
            "dropout" => Kind::Dropout { duration: need(f.duration, "duration", 0.0, 1e6)? },
            "noise" => Kind::Noise { sigma: need(f.sigma, "sigma", 0.0, 0.1)? },
            "slow" => Kind::Slow { factor: need(f.factor, "factor", 0.0, 1.0)? },
            "kill-driver" => Kind::KillDriver,
            "kill-executor" => Kind::KillExecutor,
            "jitter" => Kind::Jitter { seconds: need(f.seconds, "seconds", 0.0, 1.0)? },
            "overspeed" => {
                let factor = need(f.factor, "factor", 1.0, 2.0)?;
                if factor <= 1.0 {
                    return Err(at(format!(
                        "factor = {factor} is out of range (1, 2]: an overspeed is faster than commanded (use kind = \"slow\" below 1)"
                    )));
                }
                Kind::Overspeed { factor }
            }
            "ignore-hold" => Kind::IgnoreHold { duration: need(f.duration, "duration", 0.0, 60.0)? },
            "drift" => match (f.offset, f.rate) {
                (Some(_), None) => Kind::Drift { offset: need(f.offset, "offset", -0.5, 0.5)?, rate: 0.0 },
                (None, Some(_)) => Kind::Drift { offset: 0.0, rate: need(f.rate, "rate", -0.2, 0.2)? },
                _ => return Err(at("kind = \"drift\" needs exactly one of offset (m) and rate (m/s)".into())),
            },
            "pose-jump" => Kind::PoseJump {
                dx: need(f.dx, "dx", -2.0, 2.0)?,
                dy: need(f.dy, "dy", -2.0, 2.0)?,
            },
            "odometry-bias" => Kind::OdometryBias { fraction: need(f.fraction, "fraction", 0.0, 0.1)? },
            other => {
                return Err(at(format!(
                    "unknown kind {other:?}: one of stall, delay, dropout, noise, slow, kill-driver, kill-executor, jitter, overspeed, ignore-hold, drift, pose-jump, odometry-bias"
                )))
            }
        };
        let given = [
            ("duration", f.duration),
            ("seconds", f.seconds),
            ("sigma", f.sigma),
            ("factor", f.factor),
            ("offset", f.offset),
            ("rate", f.rate),
            ("dx", f.dx),
            ("dy", f.dy),
            ("fraction", f.fraction),
        ];
        let takes: &[&str] = match kind {
            Kind::Stall { .. } | Kind::Dropout { .. } | Kind::IgnoreHold { .. } => &["duration"],
            Kind::Delay { .. } | Kind::Jitter { .. } => &["seconds"],
            Kind::Noise { .. } => &["sigma"],
            Kind::Slow { .. } | Kind::Overspeed { .. } => &["factor"],
            Kind::Drift { .. } => &["offset", "rate"],
            Kind::PoseJump { .. } => &["dx", "dy"],
            Kind::OdometryBias { .. } => &["fraction"],
            Kind::KillDriver | Kind::KillExecutor => &[],
        };
        if let Some((key, _)) = given
            .iter()
            .find(|(key, v)| v.is_some() && !takes.contains(key))
        {
            return Err(at(format!("kind = {:?} takes no {key}", f.kind)));
        }
        let triggers = [
            f.at_time.map(Trigger::Time),
            f.at_plan_time.map(Trigger::PlanTime),
            f.at_position.map(Trigger::Position),
        ];
        let given: Vec<Trigger> = triggers.into_iter().flatten().collect();
        let trigger = match given.as_slice() {
            [] => Trigger::Time(0.0),
            [t] => *t,
            _ => {
                return Err(at(
                    "give at most one of at_time, at_plan_time, at_position".into()
                ))
            }
        };
        if matches!(trigger, Trigger::Time(x) | Trigger::PlanTime(x) | Trigger::Position(x) if !x.is_finite() || x < 0.0)
        {
            return Err(at("the trigger must be a finite number >= 0".into()));
        }
        if f.robot.is_none()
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
            return Err(at(format!("kind = {:?} needs robot = NAME", f.kind)));
        }
        faults.push(Fault {
            kind,
            robot: f.robot.clone(),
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
pub fn load(file: &Path) -> Result<FaultScript, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("{}: cannot read: {e}", file.display()))?;
    parse(&text, file)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(body: &str) -> Result<Kind, String> {
        let text = format!("[[fault]]\n{body}\n");
        parse(&text, Path::new("f.toml")).map(|s| s.faults[0].kind)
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
            Ok(Kind::PoseJump { dx: 0.3, dy: -0.1 })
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
                "out of range [1, 2]",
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
            ("kind = \"noise\"\nsigma = 0.2", "out of range [0, 0.1]"),
            (
                "kind = \"noise\"\nsigma = 0.01\nfactor = 2",
                "takes no factor",
            ),
        ];
        for (body, expected) in cases {
            let e = one(body).expect_err(body);
            assert!(e.starts_with("f.toml:1: fault[0]: "), "{body}: {e}");
            assert!(e.contains(expected), "{body}: {e}");
        }
    }

    #[test]
    fn a_drift_does_nothing_to_the_path_model() {
        let drift = Kind::Drift {
            offset: 0.0,
            rate: 0.02,
        };
        assert!(!drift.applies_to(Model::Path) && drift.applies_to(Model::Unicycle));
        assert!(Kind::PoseJump { dx: 0.3, dy: 0.0 }.applies_to(Model::Path));
    }

    #[test]
    fn the_shipped_scripts_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/faults");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                load(&p).unwrap();
                n += 1;
            }
        }
        assert!(n >= 13, "{n} scripts");
    }
}
