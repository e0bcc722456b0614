//! Reading a fault script's text: every kind with its keys, every number within its range
//! ([`ranges`](super::ranges)), one trigger, the robot a fault names; what is wrong is an
//! error naming the file, the line and the key.

use std::path::Path;

use paracord_shared::limits::Range;
use serde::Deserialize;
use toml::Spanned;

use super::{Fault, FaultScript, Kind, RobotRef, Trigger, VERSION};
use crate::input::{ParseError, Problem};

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
        faults.push(fault(text, file, names, i, f)?);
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

/// Entry `i` of a script (`f`, in `text` of `file`) as a fault; `names` as for
/// [`parse_for`].
fn fault(
    text: &str,
    file: &Path,
    names: Option<&[&str]>,
    i: usize,
    f: &Spanned<RawFault>,
) -> Result<Fault, ParseError> {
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
    let need =
        |v: &Num, key: &'static str, range: Range, unit: &'static str| -> Result<f64, ParseError> {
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
    let kind = kind_of(f, &need, &at, &at_key)?;
    use super::ranges::*;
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
    Ok(Fault {
        kind,
        robot,
        trigger,
    })
}

/// The kind of the fault `f` with its parameters, each checked by `need`, and no key the
/// kind does not take; `at` and `at_key` make the errors about the entry and about a key.
fn kind_of(
    f: &RawFault,
    need: &impl Fn(&Num, &'static str, Range, &'static str) -> Result<f64, ParseError>,
    at: &impl Fn(Problem) -> ParseError,
    at_key: &impl Fn(std::ops::Range<usize>, &str, Problem) -> ParseError,
) -> Result<Kind, ParseError> {
    // An optional key: checked as `need` checks it when given.
    let maybe = |v: &Num, key: &'static str, range: Range, unit: &'static str| {
        v.as_ref().map(|_| need(v, key, range, unit)).transpose()
    };
    use super::ranges::*;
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
                e.with_hint("an overspeed is faster than commanded (use kind = \"slow\" below 1)")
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
    Ok(kind)
}
