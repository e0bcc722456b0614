//! A simulated robot on its fixed path, in one of two models ([`Model`]):
//!
//! - [`Model::Path`]: a point moving along the path's arc length, always exactly on it;
//! - [`Model::Unicycle`]: a differential-drive base with a true pose in the plane that
//!   follows its path with a path follower ([`crate::follower`]: the Stanley law with curvature
//!   feedforward) under limits on speed, acceleration, turn rate and turn acceleration
//!   ([`unicycle`]), and can be pushed off it.
//!
//! Both follow velocity setpoints (the commanded speed *along the path*) through a
//! first-order lag and an acceleration limit, may be slowed or sped up (wheel slip,
//! overspeed), stalled, and disobey slow-downs; both have a watchdog that ramps the robot
//! to a stop when setpoints grow older than a timeout (0.5 s by default, the convention of
//! real drivers). What they report may carry localisation errors: Gaussian noise, a pose
//! jump, an odometry bias growing with the distance driven. Errors of the report never
//! move the robot: its controller is taken to follow its own (good) odometry, and the
//! report is what paracord sees. Pure: time comes in as an argument; deterministic for a
//! seed.

pub mod noise;
pub mod reactive;
pub mod rng;
pub mod unicycle;

use std::fmt;
use std::str::FromStr;

use paracord_shared::geometry::{vec2, Pose, Vec2};
use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};
use paracord_shared::path::Path;
use paracord_shared::projection::Projection;

use self::noise::PositionNoise;
use self::rng::Gaussian;
use self::unicycle::{Disturbance, Limits, Unicycle};

/// The least noise a simulated robot's reports state, m and rad: its localisation is
/// exact, and it says so to within a millimetre (the executor's configured `pose_sigma`
/// is for drivers that state nothing).
pub const STATED_FLOOR: f64 = 0.001;

/// Arc length searched around the previous report's s for the next one, beyond how far
/// the robot can have driven since, m (as the driver API's projection window).
pub const REPORT_WINDOW: f64 = crate::driver::PROJECTION_WINDOW;

/// Which robot model the simulator runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Model {
    /// A point on the path's arc length: always exactly on its path.
    #[default]
    Path,
    /// A differential-drive base with a true pose in the plane, following its path.
    Unicycle,
}

impl Model {
    /// The model's name on command lines: `path` or `unicycle`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Path => "path",
            Model::Unicycle => "unicycle",
        }
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Model {
    type Err = String;

    fn from_str(s: &str) -> Result<Model, String> {
        match s {
            "path" => Ok(Model::Path),
            "unicycle" => Ok(Model::Unicycle),
            other => Err(format!("unknown model {other:?}: path or unicycle")),
        }
    }
}

/// How the simulated robot behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    /// The robot model.
    pub model: Model,
    /// Time to reach top speed from standstill at the acceleration limit, s (used when
    /// `accel` is `None`).
    pub accel_time: f64,
    /// Linear acceleration limit, m/s² (`None`: top speed / `accel_time`).
    pub accel: Option<f64>,
    /// Linear deceleration limit (while the speed falls), m/s² (`None`: as `accel`).
    pub decel: Option<f64>,
    /// Time constant of the first-order velocity lag, s.
    pub lag: f64,
    /// Standard deviation of the noise on the reported position, m: on s for the path
    /// model, on each of x and y for the unicycle.
    pub noise: f64,
    /// Time constant of the position noise, s: 0 for white noise (independent in every
    /// report), above 0 for a first-order Gauss-Markov process of standard deviation
    /// `noise` (an error that wanders slowly, as a scan matcher's does).
    pub noise_tau: f64,
    /// Unicycle: standard deviation of the noise on the reported heading, rad.
    pub heading_noise: f64,
    /// Fraction of the commanded speed the robot really achieves (1 = exact, below 1
    /// wheel slip or a slow robot, above 1 overspeed).
    pub speed_factor: f64,
    /// Setpoints older than this make the watchdog stop the robot, s.
    pub watchdog: f64,
    /// The robot is stuck from `stall_start` (s of its own clock) for `stall_duration`.
    pub stall_start: f64,
    /// Duration of the stall, s (0: none).
    pub stall_duration: f64,
    /// Unicycle: top angular rate, rad/s.
    pub max_turn_rate: f64,
    /// Unicycle: angular acceleration limit, rad/s².
    pub turn_accel: f64,
    /// Unicycle: initial lateral offset from the path's start, m (left positive).
    pub initial_lateral: f64,
    /// Unicycle: initial heading error, rad (counter-clockwise positive).
    pub initial_heading: f64,
    /// Unicycle: sideways drift to the left of the path while driving, m/s (a disturbance
    /// the follower fights: a cross slope, a caster pulling to one side).
    pub drift: f64,
    /// Unicycle: lateral offset the follower aims at, m (a mis-aligned map).
    pub follow_offset: f64,
    /// Odometry bias: the reported pose drifts from the true one by this fraction of
    /// each true displacement (0.02: 2 cm per metre driven), turned by
    /// `odometry_bias_angle`.
    pub odometry_bias: f64,
    /// Direction of the odometry bias relative to the direction of travel, rad (0: along
    /// it, as a wheel radius calibrated too large; pi/2: to the left).
    pub odometry_bias_angle: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SimParams {
    /// The path model with a 0.5 s acceleration time, a 50 ms lag, no noise and a 0.5 s
    /// watchdog (the unicycle's limits: 1.5 rad/s and 3 rad/s²).
    fn default() -> Self {
        SimParams {
            model: Model::Path,
            accel_time: 0.5,
            accel: None,
            decel: None,
            lag: 0.05,
            noise: 0.0,
            noise_tau: 0.0,
            heading_noise: 0.0,
            speed_factor: 1.0,
            watchdog: 0.5,
            stall_start: 0.0,
            stall_duration: 0.0,
            max_turn_rate: 1.5,
            turn_accel: 3.0,
            initial_lateral: 0.0,
            initial_heading: 0.0,
            drift: 0.0,
            follow_offset: 0.0,
            odometry_bias: 0.0,
            odometry_bias_angle: 0.0,
            seed: 1,
        }
    }
}

impl SimParams {
    /// The base limits of a robot with top speed `max_speed` under these parameters: the
    /// acceleration limit (default: top speed in `accel_time`), the braking limit (default:
    /// the acceleration limit), the turn limits and the lag.
    pub fn base_limits(&self, max_speed: f64) -> Limits {
        let accel = self.accel.unwrap_or(max_speed / self.accel_time.max(1e-6));
        Limits {
            max_speed,
            accel,
            decel: self.decel.unwrap_or(accel),
            max_turn_rate: self.max_turn_rate,
            turn_accel: self.turn_accel,
            lag: self.lag,
        }
    }

    /// The defaults with the unicycle model (what `paracord hil`, `paracord demo` and
    /// `paracord-sim` use unless told otherwise).
    pub fn unicycle() -> SimParams {
        SimParams {
            model: Model::Unicycle,
            ..SimParams::default()
        }
    }

    /// The defaults with `model`.
    pub fn with_model(model: Model) -> SimParams {
        SimParams {
            model,
            ..SimParams::default()
        }
    }

    /// `model`'s defaults with the limits that are given (a scenario's `[sim]` table):
    /// acceleration, m/s², top turn rate, rad/s, and angular acceleration, rad/s².
    pub fn with_limits(
        model: Model,
        accel: Option<f64>,
        max_turn_rate: Option<f64>,
        turn_accel: Option<f64>,
    ) -> SimParams {
        let d = SimParams::with_model(model);
        SimParams {
            accel: accel.or(d.accel),
            max_turn_rate: max_turn_rate.unwrap_or(d.max_turn_rate),
            turn_accel: turn_accel.unwrap_or(d.turn_accel),
            ..d
        }
    }

    /// These parameters for a robot whose schedule gives it the acceleration limits
    /// `accel` and `decel` (m/s², `f64::INFINITY`: none): the simulated robot then has the
    /// same limits, unless an acceleration was set here (a `[sim]` table, a flag), which
    /// stays (to simulate a robot weaker than its plan).
    pub fn with_schedule_limits(self, accel: f64, decel: f64) -> SimParams {
        if self.accel.is_some() {
            return self;
        }
        let own = |a: f64| a.is_finite().then_some(a);
        match (own(accel), own(decel)) {
            (None, None) => self,
            (a, d) => SimParams {
                accel: a.or(d),
                decel: d.or(a),
                ..self
            },
        }
    }

    /// Checks every number against its range ([`ranges`]); the error names the
    /// parameter, its value and the range.
    pub fn validate(&self) -> Result<(), crate::control::OutOfRange> {
        use ranges::*;
        let checks = [
            ("accel_time", self.accel_time, ACCEL_TIME, "s"),
            ("accel", self.accel.unwrap_or(1.0), ACCEL, "m/s²"),
            ("decel", self.decel.unwrap_or(1.0), ACCEL, "m/s²"),
            ("lag", self.lag, LAG, "s"),
            ("watchdog", self.watchdog, WATCHDOG, "s"),
            ("max_turn_rate", self.max_turn_rate, TURN_RATE, "rad/s"),
            ("turn_accel", self.turn_accel, TURN_ACCEL, "rad/s²"),
            ("noise", self.noise, NOISE, "m"),
            ("noise_tau", self.noise_tau, NOISE_TAU, "s"),
            ("heading_noise", self.heading_noise, HEADING_NOISE, "rad"),
            ("stall_start", self.stall_start, STALL, "s"),
            ("stall_duration", self.stall_duration, STALL, "s"),
            ("odometry_bias", self.odometry_bias, ODOMETRY_BIAS, ""),
            (
                "initial_lateral",
                self.initial_lateral,
                INITIAL_LATERAL,
                "m",
            ),
            (
                "initial_heading",
                self.initial_heading,
                INITIAL_HEADING,
                "rad",
            ),
            ("drift", self.drift, DRIFT, "m/s"),
            ("follow_offset", self.follow_offset, FOLLOW_OFFSET, "m"),
            (
                "odometry_bias_angle",
                self.odometry_bias_angle,
                BIAS_ANGLE,
                "rad",
            ),
            ("speed_factor", self.speed_factor, SPEED_FACTOR, ""),
        ];
        for (key, x, range, unit) in checks {
            if let Some(e) = crate::control::out_of_range(key, x, range, unit) {
                return Err(e);
            }
        }
        Ok(())
    }
}

/// The range of every number of [`SimParams`], and so of `paracord-sim`'s flags.
pub mod ranges {
    use core::f64::consts::PI;

    pub use paracord_shared::limits::{Range, ACCEL, TURN_ACCEL, TURN_RATE, WATCHDOG};

    /// Time from standstill to top speed at the acceleration limit, s.
    pub const ACCEL_TIME: Range = Range::above(0.0, 60.0);
    /// Time constant of the velocity lag, s.
    pub const LAG: Range = Range::above(0.0, 10.0);
    /// Standard deviation of the position noise, m (as a `noise` fault): up to a lost
    /// robot's.
    pub const NOISE: Range = Range::within(0.0, 0.3);
    /// Time constant of the position noise, s (as a `noise` fault's `tau`).
    pub const NOISE_TAU: Range = Range::within(0.0, 60.0);
    /// Standard deviation of the heading noise, rad.
    pub const HEADING_NOISE: Range = Range::within(0.0, PI);
    /// Start and length of a stall, s.
    pub const STALL: Range = Range::within(0.0, 86_400.0);
    /// Odometry bias, a fraction of the distance driven (as an `odometry-bias` fault).
    pub const ODOMETRY_BIAS: Range = Range::within(0.0, 0.1);
    /// Direction of the odometry bias against the direction of travel, rad.
    pub const BIAS_ANGLE: Range = Range::within(-2.0 * PI, 2.0 * PI);
    /// Initial lateral offset from the path's start, m.
    pub const INITIAL_LATERAL: Range = Range::within(-10.0, 10.0);
    /// Initial heading error, rad.
    pub const INITIAL_HEADING: Range = Range::within(-PI, PI);
    /// Sideways drift, m/s (as a `drift` fault's rate).
    pub const DRIFT: Range = Range::within(-0.2, 0.2);
    /// Lateral offset the follower aims at, m (as a `drift` fault's offset).
    pub const FOLLOW_OFFSET: Range = Range::within(-0.5, 0.5);
    /// Fraction of the commanded speed reached.
    pub const SPEED_FACTOR: Range = Range::above(0.0, 2.0);
    /// Delay of the feedback, s (as a `delay` fault).
    pub const DELAY: Range = Range::within(0.0, 10.0);
}

/// The robot's body in its model.
#[derive(Clone, Debug)]
enum Body {
    Path { s: f64, v: f64 },
    Unicycle(Unicycle),
}

/// One simulated robot.
#[derive(Clone, Debug)]
pub struct SimRobot {
    index: u32,
    path: Path,
    max_speed: f64,
    params: SimParams,
    body: Body,
    command: f64,
    last_setpoint_ns: Option<u64>,
    last_setpoint_seq: u64,
    /// The run of that setpoint.
    last_setpoint_run: u64,
    start_ns: Option<u64>,
    last_ns: Option<u64>,
    seq: u64,
    rng: Gaussian,
    watchdog_tripped: bool,
    blocked: bool,
    disobey: bool,
    pose_offset: Vec2,
    bias: Vec2,
    reported: Option<(f64, u64)>,
    /// The reported position's noise (x and y; x alone, on s, for the path model).
    wander: PositionNoise,
    /// The noise its reports state, when not the noise they carry.
    stated: Option<f64>,
    /// Where it was put at rest before its first report (see [`SimRobot::place`]).
    placed: f64,
}

impl SimRobot {
    /// A robot at the start of `path` (the unicycle offset by `params.initial_lateral` and
    /// `params.initial_heading`), with top speed `max_speed`.
    pub fn new(index: u32, path: Path, max_speed: f64, params: SimParams) -> SimRobot {
        let body = match params.model {
            Model::Path => Body::Path { s: 0.0, v: 0.0 },
            Model::Unicycle => Body::Unicycle(Unicycle::at_start(
                &path,
                params.initial_lateral,
                params.initial_heading,
            )),
        };
        SimRobot {
            index,
            path,
            max_speed,
            params,
            body,
            command: 0.0,
            last_setpoint_ns: None,
            last_setpoint_seq: 0,
            last_setpoint_run: 0,
            start_ns: None,
            last_ns: None,
            seq: 0,
            rng: Gaussian::new(params.seed),
            watchdog_tripped: false,
            blocked: false,
            disobey: false,
            pose_offset: vec2(0.0, 0.0),
            bias: vec2(0.0, 0.0),
            reported: None,
            wander: PositionNoise::default(),
            stated: None,
            placed: 0.0,
        }
    }

    /// Moves the robot onto `path`, `ds` along the old path being the new one's start:
    /// a schedule revision's new path for a robot parked at the end of its old one (`ds`
    /// its old length). Its true pose, speed and everything else stay.
    pub fn set_path(&mut self, path: Path, ds: f64) {
        match &mut self.body {
            Body::Path { s, .. } => *s = (*s - ds).clamp(0.0, path.length()),
            Body::Unicycle(u) => {
                let s = (u.projection().s - ds).clamp(0.0, path.length());
                u.onto(&path, s);
            }
        }
        if let Some((s, t)) = self.reported {
            self.reported = Some(((s - ds).clamp(0.0, path.length()), t));
        }
        self.path = path;
    }

    /// Puts the robot at rest at `s` along its path (on the path, turned as it), as if it
    /// had stopped there: a robot that starts a run parked at its path's end.
    pub fn place(&mut self, s: f64) {
        let s = s.clamp(0.0, self.path.length());
        self.body = match self.params.model {
            Model::Path => Body::Path { s, v: 0.0 },
            Model::Unicycle => Body::Unicycle(Unicycle::at(&self.path, s, 0.0, 0.0)),
        };
        self.reported = None;
        self.placed = s;
    }

    /// The path the robot follows.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The model this robot runs.
    pub fn model(&self) -> Model {
        self.params.model
    }

    /// True position along the path, m: the path model's s, or the arc length of the
    /// projection of the unicycle's true pose (tracked near the previous one, so a path
    /// that comes back near itself does not make it jump).
    pub fn s(&self) -> f64 {
        match &self.body {
            Body::Path { s, .. } => *s,
            Body::Unicycle(u) => u.projection().s,
        }
    }

    /// Speed, m/s: along the path (path model) or forward (unicycle).
    pub fn v(&self) -> f64 {
        match &self.body {
            Body::Path { v, .. } => *v,
            Body::Unicycle(u) => u.v(),
        }
    }

    /// The true pose: the path's at s (path model) or the unicycle's.
    pub fn true_pose(&self) -> Pose {
        match &self.body {
            Body::Path { s, .. } => self.path.pose(*s),
            Body::Unicycle(u) => u.pose(),
        }
    }

    /// The true pose seen from the path: s, lateral and heading error (0 and 0 for the
    /// path model).
    pub fn true_projection(&self) -> Projection {
        match &self.body {
            Body::Path { s, .. } => Projection::on_path(*s),
            Body::Unicycle(u) => u.projection(),
        }
    }

    /// Blocks the wheels (a stall) or frees them.
    pub fn set_blocked(&mut self, blocked: bool) {
        self.blocked = blocked;
    }

    /// Sets the fraction of the commanded speed the robot achieves (above 1: overspeed).
    pub fn set_speed_factor(&mut self, factor: f64) {
        self.params.speed_factor = factor;
    }

    /// Sets the noise on the reported position, m, with its time constant `tau` s (0:
    /// white), and the noise the reports state (`None`: the noise they carry, as a
    /// localiser that knows its noise; at least [`STATED_FLOOR`]).
    pub fn set_noise(&mut self, sigma: f64, tau: f64, stated: Option<f64>) {
        self.params.noise = sigma;
        self.params.noise_tau = tau;
        self.stated = stated;
    }

    /// The position noise of a report at `now_ns` (x, y).
    fn position_noise(&mut self, now_ns: u64) -> Vec2 {
        let (sigma, tau) = (self.params.noise, self.params.noise_tau);
        self.wander.sample(&mut self.rng, sigma, tau, now_ns)
    }

    /// While set, setpoints slower than the current command are ignored (the robot keeps
    /// its speed through slow-downs, holds and stops): a robot that disobeys.
    pub fn set_ignore_slowdown(&mut self, ignore: bool) {
        self.disobey = ignore;
    }

    /// Unicycle: sets the sideways drift, m/s to the left of the path (no effect on the
    /// path model, whose robot is on its path by definition).
    pub fn set_drift(&mut self, rate: f64) {
        self.params.drift = rate;
    }

    /// Unicycle: sets the lateral offset the follower aims at, m (no effect on the path
    /// model).
    pub fn set_follow_offset(&mut self, offset: f64) {
        self.params.follow_offset = offset;
    }

    /// Sets a constant error (`dx`, `dy`, m, world frame) of the reported position (a
    /// relocalisation error). The true pose is unchanged.
    pub fn set_pose_offset(&mut self, dx: f64, dy: f64) {
        self.pose_offset = vec2(dx, dy);
    }

    /// Sets the odometry bias, a fraction of each true displacement added to the reported
    /// pose's error from now on (the error built up so far stays).
    pub fn set_odometry_bias(&mut self, fraction: f64) {
        self.params.odometry_bias = fraction;
    }

    /// True when the watchdog has stopped the robot.
    pub fn watchdog_tripped(&self) -> bool {
        self.watchdog_tripped
    }

    /// Takes a setpoint received at `now_ns`.
    pub fn apply(&mut self, now_ns: u64, sp: &Setpoint) {
        // Numbers order the setpoints of one run; a new run (a new executor) starts afresh.
        let same_run = sp.run_id == self.last_setpoint_run;
        if same_run && sp.seq <= self.last_setpoint_seq && self.last_setpoint_ns.is_some() {
            return;
        }
        self.last_setpoint_run = sp.run_id;
        let runs = matches!(Mode::from_code(sp.mode), Some(Mode::Run) | Some(Mode::Slow));
        let command = if runs && sp.velocity.is_finite() {
            sp.velocity.clamp(-self.max_speed, self.max_speed)
        } else {
            0.0
        };
        if !(self.disobey && command.abs() < self.command.abs()) {
            self.command = command;
        }
        self.last_setpoint_ns = Some(now_ns);
        self.last_setpoint_seq = sp.seq;
    }

    /// The limits of the robot's base (its top speed, and the parameters' acceleration,
    /// braking, turn and lag).
    pub fn base_limits(&self) -> Limits {
        self.params.base_limits(self.max_speed)
    }

    /// The time the robot needs to stop from its top speed at its deceleration limit, s.
    pub fn stop_time(&self) -> f64 {
        let p = &self.params;
        let accel = p.accel.unwrap_or(self.max_speed / p.accel_time.max(1e-6));
        self.max_speed / p.decel.unwrap_or(accel)
    }

    /// Advances the robot to `now_ns`.
    pub fn step(&mut self, now_ns: u64) {
        let start = *self.start_ns.get_or_insert(now_ns);
        let dt = self
            .last_ns
            .map(|l| now_ns.saturating_sub(l) as f64 * 1e-9)
            .unwrap_or(0.0);
        self.last_ns = Some(now_ns);
        let age = self
            .last_setpoint_ns
            .map(|t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.watchdog_tripped = age.is_none_or(|a| a > self.params.watchdog);
        let command = if self.watchdog_tripped {
            0.0
        } else {
            self.command
        };
        let t = (now_ns - start) as f64 * 1e-9;
        let p = self.params;
        let blocked = self.blocked
            || (p.stall_duration > 0.0
                && t >= p.stall_start
                && t < p.stall_start + p.stall_duration);
        let limits = p.base_limits(self.max_speed);
        let (accel, decel) = (limits.accel, limits.decel);
        let before = self.true_pose().position;
        match &mut self.body {
            Body::Path { s, v } => {
                let mut target = command * p.speed_factor;
                if blocked {
                    target = 0.0;
                    *v = 0.0;
                }
                if dt > 0.0 {
                    let lagged = *v + (target - *v) * (1.0 - (-dt / p.lag.max(1e-6)).exp());
                    *v += unicycle::limited_change(*v, lagged - *v, accel, decel, dt);
                    *s = (*s + *v * dt).clamp(0.0, self.path.length());
                    if *s <= 0.0 && *v < 0.0 || *s >= self.path.length() && *v > 0.0 {
                        *v = 0.0;
                    }
                }
            }
            Body::Unicycle(u) => {
                let disturbance = Disturbance {
                    drift: p.drift,
                    offset: p.follow_offset,
                    speed_factor: p.speed_factor,
                    blocked,
                };
                u.step(&self.path, command, dt, &limits, &disturbance);
            }
        }
        if p.odometry_bias != 0.0 {
            let moved = self.true_pose().position - before;
            let (c, s) = (p.odometry_bias_angle.cos(), p.odometry_bias_angle.sin());
            self.bias +=
                vec2(c * moved.x - s * moved.y, s * moved.x + c * moved.y) * p.odometry_bias;
        }
    }

    /// The arc length window of the next report's projection: around the previous
    /// report's s (the start of the path before the first), as far as the robot can have
    /// driven since (the first step before the first) plus [`REPORT_WINDOW`].
    fn report_window(&self, now_ns: u64) -> (f64, f64) {
        let (s, t) = self
            .reported
            .unwrap_or((self.placed, self.start_ns.unwrap_or(now_ns)));
        let elapsed = (now_ns.saturating_sub(t) as f64 * 1e-9).min(10.0);
        let top = self.max_speed * self.params.speed_factor.max(1.0);
        (s, top * elapsed + REPORT_WINDOW)
    }

    /// The feedback a driver would report at `now_ns`: the *measured* position (true
    /// pose with the localisation errors), projected onto the path.
    pub fn feedback(&mut self, now_ns: u64) -> Feedback {
        self.seq += 1;
        let mut fb = Feedback::at_start(self.index, DriverStatus::Ok);
        let error = self.pose_offset + self.bias;
        let window = self.report_window(now_ns);
        let noise = self.position_noise(now_ns);
        let v = match &self.body {
            Body::Path { s, v } => {
                let (s, v) = (*s, *v);
                let s = (s + noise.x).clamp(0.0, self.path.length());
                if error == vec2(0.0, 0.0) {
                    fb.set_path_position(&self.path, s);
                } else {
                    let on = self.path.pose(s);
                    let measured = Pose::new(on.position + error, on.heading);
                    fb.set_pose(&self.path, &measured, Some(window));
                }
                v
            }
            Body::Unicycle(u) => {
                let (pose, at, v) = (u.pose(), u.projection(), u.v());
                let turn = if self.params.heading_noise > 0.0 {
                    self.params.heading_noise * self.rng.sample()
                } else {
                    0.0
                };
                let measured = Pose::new(pose.position + error + noise, pose.heading + turn);
                fb.set_pose(&self.path, &measured, Some(window));
                if self.path.pivots_at(at.s) {
                    // Turning on the spot: the speed along the path is the turn's.
                    u.omega() / self.path.curvature(at.s)
                } else {
                    v * at.heading_error.cos()
                }
            }
        };
        self.reported = Some((fb.s, now_ns));
        Feedback {
            pose_sigma: self.stated.unwrap_or(self.params.noise).max(STATED_FLOOR),
            heading_sigma: self.params.heading_noise.max(STATED_FLOOR),
            seq: self.seq,
            time_ns: now_ns,
            v,
            setpoint_seq: self.last_setpoint_seq,
            status: if self.watchdog_tripped {
                DriverStatus::Watchdog
            } else {
                DriverStatus::Ok
            } as u32,
            ..fb
        }
    }
}

#[cfg(test)]
mod tests;
