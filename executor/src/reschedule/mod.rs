//! Rescheduling: when a delay makes the plan's passing orders costly (a robot waits for
//! one far behind, at a conflict neither has entered), pass such conflicts in the other
//! order, computed outside the control cycle and handed over without allocating.
//!
//! The executor takes a [`Snapshot`] of the fleet (estimated positions and speeds, where
//! each robot would stand after braking at half its limit, plan times, each robot's own
//! pace and how long it has stood, the orders as they are) every [`PERIOD`] s while some
//! robot is behind (it stands or is slow, or one waits for a robot far behind it), and
//! hands it to a [`Worker`] thread. The worker predicts the fleet from the snapshot under
//! the orders as they are ([`predict()`]: each robot on its own plan time at its own pace,
//! speeding up at most at its acceleration limit, a standing robot standing as long again,
//! stopping where its orders bind) and, conflict by conflict, under each order the flip of
//! one conflict gives (then of pairs of those that gained nothing alone,
//! [`search::PAIRS`]): only conflicts that hold a robot in the prediction, and only where
//! the robot that would then wait can still stop before its part of the conflict
//! ([`may_flip`]). A flip is kept when the prediction's sum of arrival times gains at
//! least [`search::MIN_GAIN`] under every stall length of [`search::STALL_FRACTIONS`]; at
//! most [`search::MAX_PREDICTIONS`] predictions per decision. A flip that deadlocks the
//! prediction is never kept, so rescheduling never makes the predicted plan worse than
//! keeping the orders.
//!
//! In lockstep the decision is taken [`LATENCY`] s after its snapshot, in that cycle, the
//! executor waiting for it there, so runs stay repeatable; on the real clock it is taken in
//! the first cycle it is ready, and refused, ready or not, by a cycle [`STALE`] s or more
//! after its snapshot (the orders stay). Each flip is checked again against the state of the cycle
//! that takes it before it is applied.

pub mod predict;
pub mod search;
mod worker;

pub use predict::{predict, Prediction};
pub use search::{decide, may_flip};
pub use worker::Worker;

use paracord_shared::MAX_ROBOTS;

/// Most conflicts a schedule may have for rescheduling (more: the orders stay as planned).
pub const MAX_CONFLICTS: usize = 16_384;
/// Most flips one decision makes.
pub const MAX_FLIPS: usize = 32;
/// How often the executor asks for a decision while some robot is behind, s.
pub const PERIOD: f64 = 1.0;
/// How long after its snapshot a decision is taken in lockstep, s: the cycle then waits
/// for it, so that runs are repeatable.
pub const LATENCY: f64 = 0.2;
/// On the real clock a decision is taken in the first cycle it is ready, and refused by a
/// cycle this long or longer after its snapshot, ready or not, s.
pub const STALE: f64 = 2.0;

/// The fleet's state a decision starts from (fixed size: it is copied, not allocated).
#[derive(Clone, Copy, Debug)]
pub struct Snapshot {
    /// Number of the request.
    pub seq: u64,
    /// Each robot's estimated position, m.
    pub s: [f64; MAX_ROBOTS],
    /// Where each would stand at most after braking now at half its limit (plus its
    /// `uncertainty_k` standard deviations), m.
    pub stop: [f64; MAX_ROBOTS],
    /// Each robot's plan time, s.
    pub tau: [f64; MAX_ROBOTS],
    /// Each robot's speed, m/s.
    pub v: [f64; MAX_ROBOTS],
    /// How fast each robot speeds up at most, m/s^2.
    pub accel: [f64; MAX_ROBOTS],
    /// The conflict at which each robot waits now (`u32::MAX`: none).
    pub waits_at: [u32; MAX_ROBOTS],
    /// Each moving robot's own pace of late (0 to 1: what its lag lets its plan time keep,
    /// before the orders bind).
    pub pace: [f64; MAX_ROBOTS],
    /// How long each robot has stood of its own accord, s (its own pace about 0: a stall,
    /// or held alone; 0: it moves).
    pub stood: [f64; MAX_ROBOTS],
    /// The conflicts passed in the other order than the plan's, a bit each.
    pub swapped: [u64; MAX_CONFLICTS / 64],
}

/// A decision: the conflicts to pass in the other order.
#[derive(Clone, Debug)]
pub struct Decision {
    /// The request it answers.
    pub seq: u64,
    /// The conflicts whose order to flip.
    pub flips: heapless::Vec<u32, MAX_FLIPS>,
    /// The predicted sum of arrival times keeping the orders, s from the snapshot.
    pub keep: f64,
    /// The same with the flips.
    pub new: f64,
    /// Wall time the decision took, s (differs from run to run: not part of any trace).
    pub took: f64,
}

impl Decision {
    /// The predicted gain, robot-seconds.
    pub fn gain(&self) -> f64 {
        self.keep - self.new
    }
}
