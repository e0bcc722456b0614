//! A simulated robot on its fixed path: follows velocity setpoints with an acceleration
//! limit and a first-order lag, with optional noise, a constant slowdown and a stall, and
//! a watchdog that ramps the robot to a stop when setpoints grow older than a timeout
//! (0.5 s by default, the convention of real drivers). Pure: time comes in as an argument.

use paracord_shared::msg::{DriverStatus, Feedback, Mode, Setpoint};
use paracord_shared::path::Path;

/// How the simulated robot behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    /// Time to reach top speed from standstill at the acceleration limit, s.
    pub accel_time: f64,
    /// Time constant of the first-order velocity lag, s.
    pub lag: f64,
    /// Standard deviation of the noise on the reported s, m.
    pub noise: f64,
    /// Fraction of the commanded speed the robot really achieves (1 = exact).
    pub speed_factor: f64,
    /// Setpoints older than this make the watchdog stop the robot, s.
    pub watchdog: f64,
    /// The robot is stuck from `stall_start` (s of its own clock) for `stall_duration`.
    pub stall_start: f64,
    /// Duration of the stall, s (0: none).
    pub stall_duration: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            accel_time: 0.5,
            lag: 0.05,
            noise: 0.0,
            speed_factor: 1.0,
            watchdog: 0.5,
            stall_start: 0.0,
            stall_duration: 0.0,
            seed: 1,
        }
    }
}

/// One simulated robot.
#[derive(Clone, Debug)]
pub struct SimRobot {
    index: u32,
    path: Path,
    max_speed: f64,
    params: SimParams,
    s: f64,
    v: f64,
    command: f64,
    last_setpoint_ns: Option<u64>,
    last_setpoint_seq: u64,
    start_ns: Option<u64>,
    last_ns: Option<u64>,
    seq: u64,
    rng: u64,
    watchdog_tripped: bool,
    blocked: bool,
}

impl SimRobot {
    /// A robot at the start of `path`.
    pub fn new(index: u32, path: Path, max_speed: f64, params: SimParams) -> SimRobot {
        SimRobot {
            index,
            path,
            max_speed,
            params,
            s: 0.0,
            v: 0.0,
            command: 0.0,
            last_setpoint_ns: None,
            last_setpoint_seq: 0,
            start_ns: None,
            last_ns: None,
            seq: 0,
            rng: params.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            watchdog_tripped: false,
            blocked: false,
        }
    }

    /// Position along the path, m.
    pub fn s(&self) -> f64 {
        self.s
    }

    /// Speed along the path, m/s.
    pub fn v(&self) -> f64 {
        self.v
    }

    /// Blocks the wheels (a stall) or frees them.
    pub fn set_blocked(&mut self, blocked: bool) {
        self.blocked = blocked;
    }

    /// Sets the fraction of the commanded speed the robot achieves.
    pub fn set_speed_factor(&mut self, factor: f64) {
        self.params.speed_factor = factor;
    }

    /// Sets the noise on the reported position, m.
    pub fn set_noise(&mut self, sigma: f64) {
        self.params.noise = sigma;
    }

    /// True when the watchdog has stopped the robot.
    pub fn watchdog_tripped(&self) -> bool {
        self.watchdog_tripped
    }

    /// Takes a setpoint received at `now_ns`.
    pub fn apply(&mut self, now_ns: u64, sp: &Setpoint) {
        if sp.seq <= self.last_setpoint_seq && self.last_setpoint_ns.is_some() {
            return;
        }
        let runs = matches!(Mode::from_code(sp.mode), Some(Mode::Run) | Some(Mode::Slow));
        self.command = if runs && sp.velocity.is_finite() {
            sp.velocity.clamp(-self.max_speed, self.max_speed)
        } else {
            0.0
        };
        self.last_setpoint_ns = Some(now_ns);
        self.last_setpoint_seq = sp.seq;
    }

    fn gaussian(&mut self) -> f64 {
        // xorshift64* and Box-Muller: deterministic for a seed.
        let mut next = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            ((self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5)
                / (1u64 << 53) as f64
        };
        let (a, b) = (next(), next());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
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
        let mut target = if self.watchdog_tripped {
            0.0
        } else {
            self.command * self.params.speed_factor
        };
        let t = (now_ns - start) as f64 * 1e-9;
        let p = &self.params;
        if self.blocked
            || (p.stall_duration > 0.0
                && t >= p.stall_start
                && t < p.stall_start + p.stall_duration)
        {
            target = 0.0;
            self.v = 0.0;
        }
        if dt > 0.0 {
            let lagged = self.v + (target - self.v) * (1.0 - (-dt / p.lag.max(1e-6)).exp());
            let max_dv = self.max_speed / p.accel_time.max(1e-6) * dt;
            self.v += (lagged - self.v).clamp(-max_dv, max_dv);
            self.s = (self.s + self.v * dt).clamp(0.0, self.path.length());
            if self.s <= 0.0 && self.v < 0.0 || self.s >= self.path.length() && self.v > 0.0 {
                self.v = 0.0;
            }
        }
    }

    /// The feedback a driver would report at `now_ns`.
    pub fn feedback(&mut self, now_ns: u64) -> Feedback {
        self.seq += 1;
        let noise = if self.params.noise > 0.0 {
            self.params.noise * self.gaussian()
        } else {
            0.0
        };
        let s = (self.s + noise).clamp(0.0, self.path.length());
        let mut fb = Feedback::at_start(self.index, DriverStatus::Ok);
        fb.set_path_position(&self.path, s);
        Feedback {
            seq: self.seq,
            time_ns: now_ns,
            v: self.v,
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
