//! Tuning of the control policy and the monitor (see `config/runtime/executor.toml` for the
//! defaults and what each key does).

use std::fmt;

/// Tuning of the control policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Control rate, Hz (1 to 1000).
    pub rate_hz: f64,
    /// Upper bound on how far a robot may lag before plan time slows, m: plan time slows
    /// beyond it and stops at twice it. Where the plan's clearance slack is smaller, the
    /// slack decides (see [`Config::slack_horizon`]).
    pub lag_tolerance: f64,
    /// Gain of the correction toward the planned position, 1/s.
    pub gain: f64,
    /// Largest correction, as a fraction of the robot's top speed; also the creep speed
    /// of a robot moved to recover from a hold.
    pub max_correction: f64,
    /// Feedback older than this holds the fleet, s.
    pub feedback_timeout: f64,
    /// Above `u_warn_fraction * U_max` at the actual state the fleet slows.
    pub u_warn_fraction: f64,
    /// Pace of tau while slowed (0 to 1).
    pub slow_factor: f64,
    /// A robot within this of its goal has arrived, m.
    pub goal_tolerance: f64,
    /// Time a robot needs to stop from its top speed, s: its deceleration limit is
    /// `max_speed / stop_time` (until schedules carry deceleration limits).
    pub stop_time: f64,
    /// Latency from a measurement to the robot's brakes beyond two control periods
    /// (transport both ways, the driver's own cycle), s.
    pub reaction_time: f64,
    /// How far ahead in plan time the clearance slack of the plan is looked at, s: a
    /// robot's lag may use up at most the smallest slack within it.
    pub slack_horizon: f64,
    /// Lateral distance from the path beyond which the fleet slows, m; at twice this it
    /// holds.
    pub lateral_tolerance: f64,
    /// Heading error beyond which the fleet slows, rad; at twice this it holds.
    pub heading_tolerance: f64,
    /// A robot further ahead of its plan than this is commanded to wait for it, m.
    pub ahead_tolerance: f64,
    /// A report may move at most `1.5 * max_speed * dt + jump_tolerance` from the one
    /// before; more is physically implausible and holds the fleet, m.
    pub jump_tolerance: f64,
    /// A robot commanded to stand that drives this much past its stopping point
    /// disobeys, and every other robot holds, m.
    pub disobey_tolerance: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            rate_hz: 100.0,
            lag_tolerance: 0.1,
            gain: 2.0,
            max_correction: 0.25,
            feedback_timeout: 0.1,
            u_warn_fraction: 0.7,
            slow_factor: 0.5,
            goal_tolerance: 0.02,
            stop_time: 0.7,
            reaction_time: 0.03,
            slack_horizon: 2.0,
            lateral_tolerance: 0.1,
            heading_tolerance: 0.5,
            ahead_tolerance: 0.05,
            jump_tolerance: 0.1,
            disobey_tolerance: 0.05,
        }
    }
}

/// A configuration value out of range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError(pub &'static str);

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "executor configuration: {}", self.0)
    }
}

impl std::error::Error for ConfigError {}

impl Config {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let within = |x: f64, lo: f64, hi: f64| x.is_finite() && x > lo && x <= hi;
        if !within(self.rate_hz, 0.0, 1000.0) {
            return Err(ConfigError("rate_hz must be in (0, 1000]"));
        }
        if !within(self.lag_tolerance, 0.0, 10.0)
            || !within(self.feedback_timeout, 0.0, 10.0)
            || !within(self.goal_tolerance, 0.0, 10.0)
        {
            return Err(ConfigError(
                "lag_tolerance, feedback_timeout and goal_tolerance must be in (0, 10]",
            ));
        }
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        if !non_negative(self.gain) || !within(self.max_correction, 0.0, 1.0) {
            return Err(ConfigError(
                "gain must be >= 0 and max_correction in (0, 1] (it is also the creep speed of a recovery)",
            ));
        }
        let fraction = |x: f64| x > 0.0 && x <= 1.0;
        if !(fraction(self.u_warn_fraction) && fraction(self.slow_factor)) {
            return Err(ConfigError(
                "u_warn_fraction and slow_factor must be in (0, 1]",
            ));
        }
        if !within(self.stop_time, 0.0, 60.0) || !within(self.slack_horizon, 0.0, 60.0) {
            return Err(ConfigError(
                "stop_time and slack_horizon must be in (0, 60] s",
            ));
        }
        if !(non_negative(self.reaction_time) && self.reaction_time <= 10.0) {
            return Err(ConfigError("reaction_time must be in [0, 10] s"));
        }
        if !within(self.lateral_tolerance, 0.0, 10.0)
            || !within(self.heading_tolerance, 0.0, 3.0)
            || !within(self.ahead_tolerance, 0.0, 10.0)
            || !within(self.jump_tolerance, 0.0, 10.0)
            || !within(self.disobey_tolerance, 0.0, 10.0)
        {
            return Err(ConfigError(
                "lateral_tolerance, ahead_tolerance, jump_tolerance and disobey_tolerance must be in (0, 10] m, heading_tolerance in (0, 3] rad",
            ));
        }
        Ok(())
    }

    /// The control period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }

    /// Time from a measurement until a robot starts braking: two control periods (the
    /// measurement's age within a period, the cycle) plus [`Config::reaction_time`], s.
    pub fn reaction(&self) -> f64 {
        2.0 / self.rate_hz + self.reaction_time
    }
}
