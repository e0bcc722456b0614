//! A watcher of the executor's status and the robots' feedback.

use std::time::Instant;

use iceoryx2::prelude::*;
use paracord_shared::msg::{ExecutorStatus, Feedback};

use super::board::BoardEntry;
use super::{
    newest, node, service_name, subscriber, Sub, TransportError, REJOIN_QUIET, STATUS_KEY,
};

/// A monitor of the executor's status and the robots' feedback (tests, dashboards).
pub struct StatusMonitor {
    status: BoardEntry<ExecutorStatus>,
    last_cycle: Option<u64>,
    last_new: Option<Instant>,
    feedback: Vec<Sub<Feedback>>,
    fleet: String,
    node: Node<ipc::Service>,
}

impl StatusMonitor {
    /// Watches the status of `fleet` and the feedback of `robots`.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<StatusMonitor, TransportError> {
        let node = node(
            fleet,
            &format!("paracord-monitor-{fleet}-{}", std::process::id()),
        )?;
        let mut feedback = Vec::new();
        for r in robots {
            feedback.push(subscriber::<Feedback>(
                &node,
                &service_name(fleet, &format!("{r}/feedback"))?,
            )?);
        }
        Ok(StatusMonitor {
            status: BoardEntry::new(STATUS_KEY),
            last_cycle: None,
            last_new: None,
            feedback,
            fleet: fleet.to_string(),
            node,
        })
    }

    /// The newest status, if the executor wrote a new one since the last call.
    /// (After [`REJOIN_QUIET`] without one, it looks for the status of another executor
    /// of the fleet: the next one after a crash.)
    pub fn newest_status(&mut self) -> Option<ExecutorStatus> {
        let quiet = self
            .last_new
            .is_none_or(|t| t.elapsed().as_secs_f64() >= REJOIN_QUIET);
        if quiet && self.status.look_for_another(&self.node, &self.fleet) {
            self.last_cycle = None;
        }
        let st = self.status.get(&self.node, &self.fleet)?;
        if st.cycle == 0 || Some(st.cycle) == self.last_cycle {
            return None;
        }
        self.last_cycle = Some(st.cycle);
        self.last_new = Some(Instant::now());
        Some(st)
    }

    /// The newest feedback of robot `i` since the last call.
    pub fn newest_feedback(&self, i: usize) -> Option<Feedback> {
        self.feedback.get(i).and_then(newest)
    }
}
