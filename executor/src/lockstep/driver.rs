//! One simulated driver of a lockstep run, with the faults of its script that concern it.

use std::collections::VecDeque;

use paracord_shared::msg::{Feedback, Setpoint};
use paracord_shared::wire::Schedule;

use super::{robot_seed, START_NS};
use crate::faults::{FaultScript, Kind, Trigger};
use crate::sim::{SimParams, SimRobot};

/// One simulated driver in lockstep, with the faults of a script that concern it.
pub struct LockstepDriver {
    sim: SimRobot,
    base: SimParams,
    faults: Vec<(Kind, Trigger, Option<f64>)>,
    queue: VecDeque<(f64, Feedback)>,
    alive: bool,
    last_seq: u64,
    delivered: Option<Feedback>,
    /// When feedback last reached the executor, s since the start.
    pub(super) last_delivery: f64,
    /// The first setpoint that arrived lost or out of order, described.
    pub(super) out_of_order: Option<String>,
    /// When the next report is due under a `report-rate` fault, s since the start.
    next_report: Option<f64>,
}

impl LockstepDriver {
    /// Driver of robot `index` of `schedule` under `script`.
    pub fn new(
        schedule: &Schedule,
        index: usize,
        script: &FaultScript,
        sim: SimParams,
        seed: u64,
    ) -> LockstepDriver {
        let names: Vec<&str> = schedule.names.iter().map(|n| n.as_str()).collect();
        let faults = script
            .faults
            .iter()
            .filter(|f| !matches!(f.kind, Kind::KillExecutor | Kind::Jitter { .. }))
            .filter(|f| {
                f.robot
                    .as_ref()
                    .is_none_or(|r| r.resolve(&names) == Some(index))
            })
            .map(|f| (f.kind, f.trigger, None))
            .collect();
        let p = SimParams {
            seed: robot_seed(seed, index),
            ..sim
        }
        .with_schedule_limits(schedule.max_accels[index], schedule.max_decels[index]);
        LockstepDriver {
            sim: SimRobot::new(
                index as u32,
                schedule.paths[index].clone(),
                schedule.max_speeds[index],
                p,
            ),
            base: sim,
            faults,
            queue: VecDeque::new(),
            alive: true,
            last_seq: 0,
            delivered: None,
            last_delivery: 0.0,
            out_of_order: None,
            next_report: None,
        }
    }

    /// Puts the robot at rest `s` along its path (see [`SimRobot::place`]).
    pub fn place(&mut self, s: f64) {
        self.sim.place(s);
    }

    /// Moves the robot onto a revision's new `path`, which starts `ds` along its old one
    /// (see [`SimRobot::set_path`]); reports still on their way are moved with it.
    pub fn set_path(&mut self, path: paracord_shared::path::Path, ds: f64) {
        let len = path.length();
        for (_, fb) in self.queue.iter_mut() {
            fb.s = (fb.s - ds).clamp(0.0, len);
        }
        self.sim.set_path(path, ds);
    }

    /// The faults that have struck this robot, with the time each did (s since the start).
    pub fn onsets(&self) -> impl Iterator<Item = (Kind, f64)> + '_ {
        self.faults
            .iter()
            .filter_map(|(kind, _, since)| since.map(|s| (*kind, s)))
    }

    /// The simulated robot.
    pub fn sim(&self) -> &SimRobot {
        &self.sim
    }

    /// False once a kill-driver fault struck.
    pub fn alive(&self) -> bool {
        self.alive
    }

    /// The feedback the executor most recently received from this driver.
    pub fn delivered(&self) -> Option<Feedback> {
        self.delivered
    }

    /// Step k: set the robot's faults active at `k * period` (a position trigger looks at
    /// the robot's true s), apply the setpoint of the last cycle (plan time `plan_time`),
    /// step the robot to `k * period` and report. Returns the feedback that reaches the
    /// executor now.
    pub fn step(
        &mut self,
        k: u64,
        period: u64,
        plan_time: f64,
        setpoint: Option<Setpoint>,
    ) -> Option<Feedback> {
        let t = k as f64 * period as f64 * 1e-9;
        let now = START_NS + k * period;
        let s_before = self.sim.s();
        for (kind, trigger, since) in &mut self.faults {
            if since.is_none() {
                let hit = match *trigger {
                    Trigger::Time(x) => t >= x,
                    Trigger::PlanTime(x) => plan_time >= x,
                    Trigger::Position(x) => s_before >= x,
                };
                if hit {
                    *since = Some(t);
                    if matches!(kind, Kind::KillDriver) {
                        self.alive = false;
                    }
                }
            }
        }
        let on = |kind: &Kind, since: &Option<f64>| {
            since.is_some_and(|s| kind.duration().is_none_or(|d| t < s + d))
        };
        let b = &self.base;
        let (mut blocked, mut factor, mut noise, mut delay, mut dropped) = (
            false,
            b.speed_factor,
            (b.noise, b.noise_tau, None),
            0.0,
            false,
        );
        let mut report_hz = None;
        let (mut disobey, mut drift, mut offset, mut jump, mut bias) =
            (false, b.drift, b.follow_offset, (0.0, 0.0), b.odometry_bias);
        for (kind, _, since) in &self.faults {
            if !on(kind, since) {
                continue;
            }
            match *kind {
                Kind::Stall { .. } => blocked = true,
                Kind::Slow { factor: x } | Kind::Overspeed { factor: x } => factor = x,
                Kind::Noise { sigma, tau, stated } => noise = (sigma, tau, stated),
                Kind::ReportRate { hz } => report_hz = Some(hz),
                Kind::Delay { seconds } => delay = seconds,
                Kind::Dropout { .. } => dropped = true,
                Kind::IgnoreHold { .. } => disobey = true,
                Kind::Drift { offset: o, rate } => (offset, drift) = (o, rate),
                Kind::PoseJump { dx, dy, .. } => jump = (jump.0 + dx, jump.1 + dy),
                Kind::OdometryBias { fraction } => bias = fraction,
                Kind::KillDriver | Kind::KillExecutor | Kind::Jitter { .. } => {}
            }
        }
        self.sim.set_blocked(blocked);
        self.sim.set_speed_factor(factor);
        self.sim.set_noise(noise.0, noise.1, noise.2);
        self.sim.set_ignore_slowdown(disobey);
        self.sim.set_drift(drift);
        self.sim.set_follow_offset(offset);
        self.sim.set_pose_offset(jump.0, jump.1);
        self.sim.set_odometry_bias(bias);
        if self.alive {
            if let Some(sp) = setpoint {
                if self.last_seq != 0 && sp.seq != self.last_seq + 1 && self.out_of_order.is_none()
                {
                    self.out_of_order = Some(format!(
                        "setpoint {} arrived after {} (lost or out of order)",
                        sp.seq, self.last_seq
                    ));
                }
                self.last_seq = sp.seq;
                self.sim.apply(now, &sp);
            }
        }
        self.sim.step(now);
        if !self.alive {
            return None;
        }
        // A driver that reports at its localisation's rate: a report when one is due.
        let due = match report_hz {
            Some(hz) => {
                let due = self.next_report.is_none_or(|n| t >= n - 1e-9);
                if due {
                    self.next_report =
                        Some(self.next_report.unwrap_or(t).max(t - 1.0 / hz) + 1.0 / hz);
                }
                due
            }
            None => {
                self.next_report = None;
                true
            }
        };
        if due {
            let fb = self.sim.feedback(now);
            if !dropped {
                self.queue.push_back((t + delay, fb));
            }
        }
        let mut out = None;
        while self.queue.front().is_some_and(|(due, _)| *due <= t + 1e-12) {
            out = self.queue.pop_front().map(|(_, f)| f);
        }
        if out.is_some() {
            self.delivered = out;
            self.last_delivery = t;
        }
        out
    }
}
