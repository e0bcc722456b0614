//! Holding one robot alone. With passing orders (`execution = orders` or `reschedule`),
//! a robot whose reports stop coming (older than `feedback_timeout`), turn malformed, or
//! whose driver reports a fault is told to stand by itself; the others go on, bound as
//! always by the passing orders with that robot where it was last measured, which cannot
//! bring them where it may be:
//!
//! - a robot that lets it pass first is bound by its position *less* `uncertainty_k`
//!   standard deviations, and such bounds only grow as it moves on, so the last measured
//!   position bounds every position it may have reached since;
//! - a robot it lets pass first is not held back by it, and its own commands were capped
//!   to stop short of where that robot's orders let it go.
//!
//! The monitor still judges every pair, with the silent robot's pose where it was last
//! measured and its stopping pose as far on as it could have gone since (at its measured
//! speed for the reaction time and the feedback timeout, then braking): clearance, risk
//! and contact still hold the fleet. A robot that is lost, relocalised, disobeying,
//! replaced or has never reported holds the fleet as before, as does every fault with one
//! plan clock (`execution = clock`) and before the run starts.

use paracord_shared::msg::HoldCause;
use paracord_shared::MAX_ROBOTS;

use super::hold::HoldRecord;
use super::{Execution, Executor};

/// True for the causes that hold their robot alone with passing orders.
pub(super) fn alone(cause: HoldCause) -> bool {
    matches!(
        cause,
        HoldCause::StaleFeedback(_) | HoldCause::Malformed(_) | HoldCause::DriverFault(_)
    )
}

/// True for the causes after which the robot's position is known only from its last
/// well-formed report (not moved on with its speed: it was told to stand).
pub(super) fn frozen(cause: Option<HoldCause>) -> bool {
    matches!(
        cause,
        Some(HoldCause::StaleFeedback(_) | HoldCause::Malformed(_))
    )
}

impl Executor {
    /// Finds the robots to hold alone at `now_ns`, and records each such hold as it
    /// begins (and counts its cycles).
    pub(super) fn isolate(&mut self, now_ns: u64) {
        let m = self.schedule.dim();
        let may = self.config.execution != Execution::Clock
            && self.clocks.precedence.is_some()
            && !self.starting
            && !self.stopped;
        let mut now = [None; MAX_ROBOTS];
        if may {
            for (i, c) in now.iter_mut().enumerate().take(m) {
                *c = self.robot_fault(i, now_ns).filter(|&c| alone(c));
            }
        }
        for (i, &cause) in now.iter().enumerate().take(m) {
            let Some(c) = cause else {
                continue;
            };
            if self.robots[i].isolated != cause {
                self.stats.hold_count += 1;
                let _ = self.stats.holds.push(HoldRecord {
                    cause: c,
                    plan_time: self.clocks.tau[i],
                    cycles: 0,
                    recovered_by: None,
                    alone: true,
                });
            }
            if let Some(h) = self
                .stats
                .holds
                .iter_mut()
                .rev()
                .find(|h| h.alone && h.cause == c)
            {
                h.cycles += 1;
            }
        }
        for (r, c) in self.robots.iter_mut().zip(now) {
            r.isolated = c;
        }
    }

    /// The cause that holds robot `i` alone in this cycle, if any.
    pub fn held_alone(&self, i: usize) -> Option<HoldCause> {
        self.robots.get(i).and_then(|r| r.isolated)
    }
}
