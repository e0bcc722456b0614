//! Fault scripts (`config/faults/*.toml`): what goes wrong, to whom and when, for
//! hardware-in-the-loop runs. See `config/faults/README.md` for the format.

use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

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
}

impl Kind {
    /// True for faults after which the run cannot finish.
    pub fn is_permanent(&self) -> bool {
        matches!(self, Kind::KillDriver | Kind::KillExecutor)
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
            "noise" => Kind::Noise { sigma: need(f.sigma, "sigma", 0.0, 1.0)? },
            "slow" => Kind::Slow { factor: need(f.factor, "factor", 0.0, 1.0)? },
            "kill-driver" => Kind::KillDriver,
            "kill-executor" => Kind::KillExecutor,
            "jitter" => Kind::Jitter { seconds: need(f.seconds, "seconds", 0.0, 1.0)? },
            other => {
                return Err(at(format!(
                    "unknown kind {other:?}: one of stall, delay, dropout, noise, slow, kill-driver, kill-executor, jitter"
                )))
            }
        };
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
                Kind::Stall { .. } | Kind::KillDriver | Kind::Dropout { .. } | Kind::Slow { .. }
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
