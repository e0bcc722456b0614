//! Fault scripts (`config/faults/*.toml`): what goes wrong, to whom and when, for
//! hardware-in-the-loop runs. See `config/faults/README.md` for the format.
//!
//! The script's types (what, to whom, when) are here; reading a script's text, checking
//! every key and number and naming the file, line and key of what is wrong is in
//! `parse`; the range of every number in [`ranges`].

mod parse;
pub mod ranges;
#[cfg(test)]
mod tests;

pub use parse::{parse, parse_for};

use std::path::Path;

use serde::Deserialize;

use crate::input::{self, LoadError};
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
