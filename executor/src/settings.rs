//! The executor's runtime file (`config/runtime/executor.toml`): the control policy and the
//! real-time settings, every key optional with the defaults of [`Config::default`] and
//! [`RtSettings::default`]. Every number has a range ([`crate::control::RANGES`],
//! [`crate::runner::PRIORITY`], [`crate::runner::check_cpu`]); unknown keys are errors; every error names
//! the file, the line and column, and the key. `[robots.NAME]` tables give a robot its
//! own `pose_sigma` and `heading_sigma` (a name the schedule does not have is refused when
//! the executor starts, at the table's line: [`crate::control::ConfigError::in_file`]).
//!
//! Also the checks of command-line flags against the same ranges ([`flag_in`]), so that a
//! flag's error names the flag.

use std::path::Path;

use paracord_shared::limits::Range;
use serde::Deserialize;
use toml::Spanned;

use crate::control::{out_of_range, range_of, short};
use crate::control::{Config, NamedNoise, RobotName, RobotNoise, MAX_NAMED};
use crate::input::{self, LoadError, ParseError, Problem};
use crate::runner::RtSettings;

pub use crate::runner::PRIORITY;

type Num = Option<Spanned<f64>>;

/// The version of the runtime settings' format this build reads (the file's optional
/// `version` key).
pub const VERSION: u32 = 1;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct File {
    version: Option<Spanned<i64>>,
    rate_hz: Num,
    lag_tolerance: Num,
    gain: Num,
    max_correction: Num,
    feedback_timeout: Num,
    u_warn_fraction: Num,
    slow_factor: Num,
    goal_tolerance: Num,
    stop_time: Num,
    reaction_time: Num,
    slack_horizon: Num,
    lateral_tolerance: Num,
    heading_tolerance: Num,
    ahead_tolerance: Num,
    disobey_tolerance: Num,
    pose_sigma: Num,
    heading_sigma: Num,
    uncertainty_k: Num,
    odometry_slip: Num,
    relocalisation_hold: Num,
    pose_tau: Num,
    execution: Option<crate::control::Execution>,
    #[serde(default)]
    realtime: Realtime,
    /// A robot's own noise, by name.
    #[serde(default)]
    robots: std::collections::BTreeMap<String, Spanned<RobotTable>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RobotTable {
    pose_sigma: Num,
    heading_sigma: Num,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Realtime {
    lock_memory: Option<bool>,
    priority: Option<Spanned<i64>>,
    cpu: Option<Spanned<i64>>,
}

/// Reads a runtime file into a control configuration and real-time settings.
pub fn load(path: &Path) -> Result<(Config, RtSettings), LoadError> {
    Ok(parse(&input::read(path)?, path)?)
}

/// Parses runtime-file text; `path` names it in errors (`FILE:LINE:COL: message`).
pub fn parse(text: &str, path: &Path) -> Result<(Config, RtSettings), ParseError> {
    let f: File = toml::from_str(text).map_err(|e| ParseError::toml(path, text, e))?;
    input::check_version(&f.version, VERSION, path, text)?;
    let at = |span: std::ops::Range<usize>, problem: Problem| {
        ParseError::at(path, text, Some(span.start), problem)
    };
    let d = Config::default();
    let get = |v: &Num, key: &'static str, default: f64| -> Result<f64, ParseError> {
        let Some(v) = v else { return Ok(default) };
        // (Every key given here is one of RANGES: tests/settings.rs loads each.)
        let (range, unit) = range_of(key).expect("a key of the runtime file has a range");
        match out_of_range(key, *v.get_ref(), range, unit) {
            Some(e) => Err(at(v.span(), Problem::OutOfRange(e)).of_key(key)),
            None => Ok(*v.get_ref()),
        }
    };
    let mut config = Config {
        rate_hz: get(&f.rate_hz, "rate_hz", d.rate_hz)?,
        lag_tolerance: get(&f.lag_tolerance, "lag_tolerance", d.lag_tolerance)?,
        gain: get(&f.gain, "gain", d.gain)?,
        max_correction: get(&f.max_correction, "max_correction", d.max_correction)?,
        feedback_timeout: get(&f.feedback_timeout, "feedback_timeout", d.feedback_timeout)?,
        u_warn_fraction: get(&f.u_warn_fraction, "u_warn_fraction", d.u_warn_fraction)?,
        slow_factor: get(&f.slow_factor, "slow_factor", d.slow_factor)?,
        goal_tolerance: get(&f.goal_tolerance, "goal_tolerance", d.goal_tolerance)?,
        stop_time: get(&f.stop_time, "stop_time", d.stop_time)?,
        reaction_time: get(&f.reaction_time, "reaction_time", d.reaction_time)?,
        slack_horizon: get(&f.slack_horizon, "slack_horizon", d.slack_horizon)?,
        lateral_tolerance: get(
            &f.lateral_tolerance,
            "lateral_tolerance",
            d.lateral_tolerance,
        )?,
        heading_tolerance: get(
            &f.heading_tolerance,
            "heading_tolerance",
            d.heading_tolerance,
        )?,
        ahead_tolerance: get(&f.ahead_tolerance, "ahead_tolerance", d.ahead_tolerance)?,
        disobey_tolerance: get(
            &f.disobey_tolerance,
            "disobey_tolerance",
            d.disobey_tolerance,
        )?,
        pose_sigma: get(&f.pose_sigma, "pose_sigma", d.pose_sigma)?,
        heading_sigma: get(&f.heading_sigma, "heading_sigma", d.heading_sigma)?,
        uncertainty_k: get(&f.uncertainty_k, "uncertainty_k", d.uncertainty_k)?,
        odometry_slip: get(&f.odometry_slip, "odometry_slip", d.odometry_slip)?,
        relocalisation_hold: get(
            &f.relocalisation_hold,
            "relocalisation_hold",
            d.relocalisation_hold,
        )?,
        pose_tau: get(&f.pose_tau, "pose_tau", d.pose_tau)?,
        execution: f.execution.unwrap_or(d.execution),
        clock_caps: d.clock_caps,
        robots: named_noise(&f, text, path)?,
    };
    // Left out, the timeout is its default or two control periods, whichever is longer.
    if f.feedback_timeout.is_none() {
        let rate = config.rate_hz;
        config.set_rate(rate);
    }
    config.validate().map_err(|e| {
        let span = match (&e, &f.feedback_timeout) {
            (crate::control::ConfigError::TimeoutBelowPeriods { .. }, Some(v)) => Some(v.span()),
            _ => None,
        };
        let located = ParseError::at(
            path,
            text,
            span.as_ref().map(|s| s.start),
            Problem::Config(e),
        );
        if span.is_some() {
            located.of_key("feedback_timeout")
        } else {
            located
        }
    })?;
    let priority = match &f.realtime.priority {
        Some(p) if PRIORITY.contains(p.get_ref()) => Some(*p.get_ref() as i32),
        Some(p) => {
            return Err(at(p.span(), Problem::Priority(*p.get_ref())).of_key("realtime.priority"))
        }
        None => None,
    };
    let cpu = match &f.realtime.cpu {
        Some(c) => {
            let n = *c.get_ref();
            let checked = usize::try_from(n)
                .map_err(|_| format!("{n} is not a CPU number"))
                .and_then(|cpu| crate::runner::check_cpu(cpu).map(|()| cpu));
            Some(checked.map_err(|why| {
                at(c.span(), Problem::Cpu { value: n, why }).of_key("realtime.cpu")
            })?)
        }
        None => None,
    };
    let rt = RtSettings {
        lock_memory: f.realtime.lock_memory.unwrap_or(false),
        priority,
        cpu,
    };
    Ok((config, rt))
}

/// The `[robots.NAME]` tables: each robot's own `pose_sigma` and `heading_sigma`, in the
/// fleet keys' ranges.
fn named_noise(f: &File, text: &str, path: &Path) -> Result<NamedNoise, ParseError> {
    let mut named = NamedNoise::default();
    for (name, table) in &f.robots {
        let start = table.span().start;
        let here = |problem: Problem| ParseError::at(path, text, Some(start), problem).line_only();
        let key = |k: &str| format!("robots.{name}.{k}");
        let get = |v: &Num, k: &'static str| -> Result<Option<f64>, ParseError> {
            let Some(v) = v else { return Ok(None) };
            let (range, unit) = range_of(k).expect("a fleet key of the runtime file");
            match out_of_range(k, *v.get_ref(), range, unit) {
                Some(e) => {
                    Err(
                        ParseError::at(path, text, Some(v.span().start), Problem::OutOfRange(e))
                            .in_entry(format!("robots.{name}"))
                            .of_key(&key(k)),
                    )
                }
                None => Ok(Some(*v.get_ref())),
            }
        };
        let robot = RobotName::new(name).ok_or_else(|| {
            here(Problem::Invalid {
                key: format!("robots.{name}"),
                why: format!(
                    "a robot's name is at most {} bytes",
                    paracord_shared::wire::MAX_NAME
                ),
            })
        })?;
        let t = table.get_ref();
        let noise = RobotNoise {
            name: robot,
            pose_sigma: get(&t.pose_sigma, "pose_sigma")?,
            heading_sigma: get(&t.heading_sigma, "heading_sigma")?,
            line: u32::try_from(text.get(..start).unwrap_or(text).matches('\n').count() + 1)
                .unwrap_or(u32::MAX),
        };
        named.push(noise).map_err(|_| {
            here(Problem::Invalid {
                key: format!("robots.{name}"),
                why: format!(
                    "at most {MAX_NAMED} robots may have a noise of their own here; \
                         let their drivers state it in their reports instead"
                ),
            })
        })?;
    }
    Ok(named)
}

/// A parser of a numeric command-line flag that must lie in `range` (`unit` follows the
/// range in the error), for `#[arg(value_parser = flag_in(...))]`: clap's error then names
/// the flag, its value and the range.
pub fn flag_in(
    range: Range,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let x: f64 = s
            .trim()
            .parse()
            .map_err(|e| format!("{s:?} is not a number ({e})"))?;
        if range.contains(x) {
            Ok(x)
        } else if unit.is_empty() {
            Err(format!("{} is out of range {range}", short(x)))
        } else {
            Err(format!("{} is out of range {range} {unit}", short(x)))
        }
    }
}

/// A parser of `--cpu`: a CPU this process may run on ([`crate::runner::check_cpu`]).
pub fn cpu_flag(s: &str) -> Result<usize, String> {
    let cpu: usize = s
        .trim()
        .parse()
        .map_err(|e| format!("{s:?} is not a CPU number ({e})"))?;
    crate::runner::check_cpu(cpu)?;
    Ok(cpu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_file_line_column_and_key() {
        let e = parse("[realtime]\ncpu = -1\n", Path::new("x.toml")).unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(7)));
        assert_eq!(e.key.as_deref(), Some("realtime.cpu"));
        assert_eq!(
            e.to_string(),
            "x.toml:2:7: realtime.cpu = -1: -1 is not a CPU number"
        );
        let e = parse("gain = 1\nbogus = 1\n", Path::new("x.toml")).unwrap_err();
        assert!(matches!(*e.problem, Problem::Toml(_)), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("x.toml:2:1: unknown field `bogus`"),
            "{e}"
        );
        let e = parse("rate_hz = 5000\n", Path::new("x.toml")).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("rate_hz"));
        assert_eq!(
            e.to_string(),
            "x.toml:1:11: rate_hz = 5000 is out of range [1, 1000] Hz"
        );
    }
}
