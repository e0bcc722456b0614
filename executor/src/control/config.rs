//! Tuning of the control policy and the monitor (see `config/runtime/executor.toml` for the
//! defaults and what each key does).

use paracord_shared::limits::{self, Range};

use super::noise::{NamedNoise, RobotName};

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
    /// Time a robot without a deceleration limit in the schedule (`max_decel`) needs to
    /// stop from its top speed, s: its deceleration is taken as `max_speed / stop_time`.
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
    /// A robot commanded to stand that drives this much past its stopping point
    /// disobeys, and every other robot holds, m.
    pub disobey_tolerance: f64,
    /// Standard deviation of a robot's reported x and y (each) when its driver does not
    /// state one, m: the noise the position estimate's gate expects.
    pub pose_sigma: f64,
    /// Standard deviation of a robot's reported heading when its driver does not state
    /// one, rad.
    pub heading_sigma: f64,
    /// Robots whose reports have a noise of their own where their drivers state none
    /// (the runtime file's `[robots.NAME]` tables); the others' is `pose_sigma` and
    /// `heading_sigma`.
    pub robots: NamedNoise,
    /// How many standard deviations of the position estimates the clearance checks add
    /// to the margin: a pair is within the margin when its clearance is below
    /// `margin + k * sqrt(sigma_i^2 + sigma_j^2)`.
    pub uncertainty_k: f64,
    /// Odometry's error, a fraction of the distance driven (one standard deviation): how
    /// fast the estimate's uncertainty grows as a robot drives.
    pub odometry_slip: f64,
    /// How long the fleet stands after a robot relocalised, s.
    pub relocalisation_hold: f64,
    /// Time over which a localiser's position errors are correlated, s (0: independent
    /// at every report): the estimator follows the localiser's error as a Gauss-Markov
    /// state with this time constant and states its uncertainty accordingly.
    pub pose_tau: f64,
    /// How plan time runs: one clock for the fleet, or one per robot bound by who passes
    /// whom first ([`Execution`]).
    pub execution: Execution,
    /// With `execution = clock`: cap every command where the robot can still stop short of
    /// the robots it lets pass first, as they actually are (default true). Not a key of
    /// the runtime file: false only for tests of the monitor's own holds.
    pub clock_caps: bool,
}

/// How plan time runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Execution {
    /// One plan time for the fleet: when any robot lags, the plan slows or stops for all.
    Clock,
    /// Each robot on its own plan time, waiting only where the plan has it let another
    /// pass first, up to that one's reported progress
    /// ([`paracord_shared::precedence`]).
    Orders,
    /// As `orders`, and when a robot waits for one far behind at a conflict neither has
    /// entered, the conflict is passed in the other order where that is predicted to gain
    /// ([`crate::reschedule`]).
    #[default]
    Reschedule,
}

impl Execution {
    /// The mode's name, as the command line and the runtime file spell it.
    pub fn name(self) -> &'static str {
        match self {
            Execution::Clock => "clock",
            Execution::Orders => "orders",
            Execution::Reschedule => "reschedule",
        }
    }

    /// The mode named `name`.
    pub fn from_name(name: &str) -> Option<Execution> {
        [Execution::Clock, Execution::Orders, Execution::Reschedule]
            .into_iter()
            .find(|e| e.name() == name)
    }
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
            disobey_tolerance: 0.05,
            pose_sigma: 0.05,
            heading_sigma: 0.05,
            robots: NamedNoise::default(),
            uncertainty_k: 3.0,
            odometry_slip: 0.02,
            relocalisation_hold: 1.0,
            pose_tau: 0.0,
            execution: Execution::default(),
            clock_caps: true,
        }
    }
}

/// A value out of its range: `KEY = VALUE is out of range RANGE UNIT`.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{key} = {} is out of range {range}{}{unit}", short(*.value), space_before(.unit))]
pub struct OutOfRange {
    /// The key (or flag, or parameter).
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// Its range.
    pub range: Range,
    /// The range's unit (may be empty).
    pub unit: &'static str,
}

/// " " before a unit, nothing before none.
fn space_before(unit: &str) -> &'static str {
    if unit.is_empty() {
        ""
    } else {
        " "
    }
}

/// A configuration the executor cannot run with.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A value out of its range ([`RANGES`]).
    #[error("executor configuration: {0}")]
    OutOfRange(OutOfRange),
    /// A schedule without robots.
    #[error("executor configuration: the schedule is empty")]
    EmptySchedule,
    /// `feedback_timeout` below [`MIN_TIMEOUT_PERIODS`] control periods.
    #[error(
        "executor configuration: feedback_timeout = {} s is below {MIN_TIMEOUT_PERIODS} control periods at rate_hz = {} Hz ({} s): a report is up to a period old when a cycle reads it, so a shorter timeout either holds every robot as stale or lets the fleet run on a report the cycle it arrives and no longer; set feedback_timeout to at least {} s or raise rate_hz",
        short(*timeout), short(*rate_hz), short(*floor), short(*floor)
    )]
    TimeoutBelowPeriods {
        /// The timeout given, s.
        timeout: f64,
        /// The control rate, Hz.
        rate_hz: f64,
        /// The least timeout at that rate, s.
        floor: f64,
    },
    /// `execution = orders` or `reschedule` (the default) with a schedule whose passing
    /// orders cannot be derived or do not keep the margin.
    #[error(
        "executor configuration: execution = orders or reschedule (the default): {0}; \
         --execution clock runs any verified schedule on one plan clock"
    )]
    Orders(paracord_shared::precedence::PrecedenceError),
    /// A robot given a noise of its own (`[robots.NAME]`) that the schedule does not have.
    #[error(
        "executor configuration: robots.{name}: the schedule has no robot named {name}; name one of its robots or remove the table"
    )]
    UnknownRobot {
        /// The name given.
        name: RobotName,
        /// The line of its table in the runtime file (0: not from a file).
        line: u32,
    },
}

impl Config {
    /// Each of the robots `names`' noise where their reports state none: its own
    /// (`robots`), else `pose_sigma` and `heading_sigma`. Refuses a robot of `robots`
    /// that is not among `names`.
    pub(super) fn noise_of<N: AsRef<str>>(
        &self,
        names: &[N],
    ) -> Result<super::noise::Configured, ConfigError> {
        self.robots
            .resolve(names, self.pose_sigma, self.heading_sigma)
            .map_err(|e| ConfigError::UnknownRobot {
                name: e.name,
                line: e.line,
            })
    }

    /// `Err` when `robots` names a robot that is not among `names` (the schedule's), as
    /// [`Executor::new`](super::Executor::new) would refuse it.
    pub fn check_robots<N: AsRef<str>>(&self, names: &[N]) -> Result<(), ConfigError> {
        self.noise_of(names).map(|_| ())
    }
}

impl ConfigError {
    /// The error as `FILE:LINE: error (the schedule's robots are ...)` where it is about
    /// a line of the runtime file `file` (a `[robots.NAME]` table that names none of
    /// `names`), else as it is.
    pub fn in_file<N: AsRef<str>>(&self, file: Option<&std::path::Path>, names: &[N]) -> String {
        match self {
            ConfigError::UnknownRobot { line, .. } => {
                let at = match file {
                    Some(f) if *line > 0 => format!("{}:{line}: ", f.display()),
                    _ => String::new(),
                };
                let list: Vec<&str> = names.iter().map(|n| n.as_ref()).collect();
                format!("{at}{self} (its robots are {})", list.join(", "))
            }
            _ => self.to_string(),
        }
    }
}

/// The least `feedback_timeout`, in control periods.
pub const MIN_TIMEOUT_PERIODS: f64 = 2.0;

/// Every key of [`Config`] with its range and unit, in the order of the runtime file
/// (`config/runtime/executor.toml` documents them).
pub const RANGES: [(&str, Range, &str); 21] = [
    ("rate_hz", limits::RATE_HZ, "Hz"),
    ("lag_tolerance", limits::TOLERANCE, "m"),
    ("gain", Range::within(0.0, 100.0), "1/s"),
    ("max_correction", Range::above(0.0, 1.0), ""),
    ("feedback_timeout", limits::FEEDBACK_TIMEOUT, "s"),
    ("u_warn_fraction", Range::above(0.0, 1.0), ""),
    ("slow_factor", Range::above(0.0, 1.0), ""),
    ("goal_tolerance", limits::TOLERANCE, "m"),
    ("stop_time", Range::above(0.0, 60.0), "s"),
    ("reaction_time", Range::within(0.0, 10.0), "s"),
    ("slack_horizon", Range::above(0.0, 60.0), "s"),
    ("lateral_tolerance", limits::TOLERANCE, "m"),
    ("heading_tolerance", Range::above(0.0, 3.0), "rad"),
    ("ahead_tolerance", limits::TOLERANCE, "m"),
    ("disobey_tolerance", limits::TOLERANCE, "m"),
    ("pose_sigma", Range::within(0.001, 1.0), "m"),
    ("heading_sigma", Range::within(0.001, 1.0), "rad"),
    ("uncertainty_k", Range::within(0.0, 10.0), ""),
    ("odometry_slip", Range::within(0.0, 0.5), ""),
    ("relocalisation_hold", Range::within(0.0, 60.0), "s"),
    ("pose_tau", Range::within(0.0, 60.0), "s"),
];

/// The range and unit of the key `key` of [`Config`], if it is one.
pub fn range_of(key: &str) -> Option<(Range, &'static str)> {
    RANGES
        .iter()
        .find(|(k, _, _)| *k == key)
        .map(|&(_, r, unit)| (r, unit))
}

/// [`OutOfRange`], or `None` when `value` is within `range`.
pub fn out_of_range(
    key: &'static str,
    value: f64,
    range: Range,
    unit: &'static str,
) -> Option<OutOfRange> {
    (!range.contains(value)).then_some(OutOfRange {
        key,
        value,
        range,
        unit,
    })
}

/// `x` as written in a file or on a command line: 1e308 and 1e-300, not all their digits.
pub fn short(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl Config {
    /// Every key's value, in the order of [`RANGES`].
    pub fn values(&self) -> [f64; 21] {
        [
            self.rate_hz,
            self.lag_tolerance,
            self.gain,
            self.max_correction,
            self.feedback_timeout,
            self.u_warn_fraction,
            self.slow_factor,
            self.goal_tolerance,
            self.stop_time,
            self.reaction_time,
            self.slack_horizon,
            self.lateral_tolerance,
            self.heading_tolerance,
            self.ahead_tolerance,
            self.disobey_tolerance,
            self.pose_sigma,
            self.heading_sigma,
            self.uncertainty_k,
            self.odometry_slip,
            self.relocalisation_hold,
            self.pose_tau,
        ]
    }

    /// Checks every value against its range ([`RANGES`]); the error names the first key
    /// out of range, its value and the range. And `feedback_timeout` must be at least
    /// [`MIN_TIMEOUT_PERIODS`] control periods.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (&(key, range, unit), value) in RANGES.iter().zip(self.values()) {
            if let Some(e) = out_of_range(key, value, range, unit) {
                return Err(ConfigError::OutOfRange(e));
            }
        }
        let floor = self.timeout_floor();
        if self.feedback_timeout < floor {
            return Err(ConfigError::TimeoutBelowPeriods {
                timeout: self.feedback_timeout,
                rate_hz: self.rate_hz,
                floor,
            });
        }
        Ok(())
    }

    /// The least `feedback_timeout` at this rate, s: [`MIN_TIMEOUT_PERIODS`] periods.
    pub fn timeout_floor(&self) -> f64 {
        MIN_TIMEOUT_PERIODS / self.rate_hz
    }

    /// Sets the control rate; a `feedback_timeout` at its default (0.1 s) that is shorter
    /// than [`MIN_TIMEOUT_PERIODS`] periods at the new rate becomes that (the default is
    /// 0.1 s or two periods, whichever is longer: 2 s at 1 Hz).
    pub fn set_rate(&mut self, rate_hz: f64) {
        self.rate_hz = rate_hz;
        if self.feedback_timeout == Config::default().feedback_timeout && rate_hz > 0.0 {
            self.feedback_timeout = self.feedback_timeout.max(self.timeout_floor());
        }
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
