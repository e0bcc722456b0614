//! The executor's runtime file (`config/runtime/executor.toml`): the control policy and the
//! real-time settings, every key optional with the defaults of [`Config::default`] and
//! [`RtSettings::default`]. Unknown keys are errors; every error names file, line and
//! column.

use std::path::Path;

use serde::Deserialize;

use crate::control::Config;
use crate::runner::RtSettings;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct File {
    rate_hz: Option<f64>,
    lag_tolerance: Option<f64>,
    gain: Option<f64>,
    max_correction: Option<f64>,
    feedback_timeout: Option<f64>,
    u_warn_fraction: Option<f64>,
    slow_factor: Option<f64>,
    goal_tolerance: Option<f64>,
    stop_time: Option<f64>,
    reaction_time: Option<f64>,
    slack_horizon: Option<f64>,
    lateral_tolerance: Option<f64>,
    heading_tolerance: Option<f64>,
    ahead_tolerance: Option<f64>,
    jump_tolerance: Option<f64>,
    disobey_tolerance: Option<f64>,
    #[serde(default)]
    realtime: Realtime,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Realtime {
    lock_memory: Option<bool>,
    priority: Option<i32>,
    cpu: Option<usize>,
}

/// Reads a runtime file into a control configuration and real-time settings.
pub fn load(path: &Path) -> Result<(Config, RtSettings), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let f: File = toml::from_str(&text).map_err(|e| {
        let (line, col) = e
            .span()
            .map(|s| {
                let before = text.get(..s.start).unwrap_or("");
                let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
                (
                    before.matches('\n').count() + 1,
                    before[line_start..].chars().count() + 1,
                )
            })
            .unwrap_or((0, 0));
        format!("{}:{line}:{col}: {}", path.display(), e.message().trim())
    })?;
    let d = Config::default();
    let config = Config {
        rate_hz: f.rate_hz.unwrap_or(d.rate_hz),
        lag_tolerance: f.lag_tolerance.unwrap_or(d.lag_tolerance),
        gain: f.gain.unwrap_or(d.gain),
        max_correction: f.max_correction.unwrap_or(d.max_correction),
        feedback_timeout: f.feedback_timeout.unwrap_or(d.feedback_timeout),
        u_warn_fraction: f.u_warn_fraction.unwrap_or(d.u_warn_fraction),
        slow_factor: f.slow_factor.unwrap_or(d.slow_factor),
        goal_tolerance: f.goal_tolerance.unwrap_or(d.goal_tolerance),
        stop_time: f.stop_time.unwrap_or(d.stop_time),
        reaction_time: f.reaction_time.unwrap_or(d.reaction_time),
        slack_horizon: f.slack_horizon.unwrap_or(d.slack_horizon),
        lateral_tolerance: f.lateral_tolerance.unwrap_or(d.lateral_tolerance),
        heading_tolerance: f.heading_tolerance.unwrap_or(d.heading_tolerance),
        ahead_tolerance: f.ahead_tolerance.unwrap_or(d.ahead_tolerance),
        jump_tolerance: f.jump_tolerance.unwrap_or(d.jump_tolerance),
        disobey_tolerance: f.disobey_tolerance.unwrap_or(d.disobey_tolerance),
    };
    config
        .validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let rt = RtSettings {
        lock_memory: f.realtime.lock_memory.unwrap_or(false),
        priority: f.realtime.priority,
        cpu: f.realtime.cpu,
    };
    Ok((config, rt))
}
