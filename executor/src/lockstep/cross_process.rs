//! The executor's side of a lockstep run across processes (`paracord-exec --lockstep`).

use paracord_shared::msg::Feedback;
use paracord_shared::MAX_ROBOTS;

use super::{trace_line, Ending, ExecFaults, Termination};
use crate::control::Executor;
use crate::faults::{FaultScript, Kind};

/// Why a cross-process lockstep run ([`exec_loop`]) could not go on.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LockstepError {
    /// The script kills the executor, which only a run in one process can show.
    #[error("kill-executor runs in one process (paracord hil) or in real time, not in a cross-process lockstep")]
    KillsExecutor,
    /// Some drivers did not acknowledge a step before `wait` gave up.
    #[error("lockstep step {step}: no acknowledgement from {}", .missing.join(", "))]
    NoAcknowledgement {
        /// The step.
        step: u64,
        /// The robots that did not acknowledge it.
        missing: Vec<String>,
    },
}

/// The executor's side of a cross-process lockstep run: cycle k starts once every driver
/// has acknowledged step k (a feedback message whose `setpoint_seq` is k; a message with
/// `seq` 0 acknowledges without a measurement). `read` returns the newest message per
/// robot, `write` sends a cycle's output; `wait` is called between polls and returns false
/// to give up. Returns the trace and how the run ended (never [`Ending::Stopped`] or
/// [`Ending::Rejected`]: a script that kills the executor is refused).
pub fn exec_loop(
    exec: &mut Executor,
    script: &FaultScript,
    seed: u64,
    mut read: impl FnMut(&mut [Option<Feedback>]),
    mut write: impl FnMut(&Executor),
    mut wait: impl FnMut() -> bool,
) -> Result<(String, Ending), LockstepError> {
    let m = exec.schedule().dim();
    let period = exec.config().period_ns();
    let dt = period as f64 * 1e-9;
    let mut rules = Termination::new(exec);
    let mut exec_faults = ExecFaults::new(script, seed);
    if script
        .faults
        .iter()
        .any(|f| matches!(f.kind, Kind::KillExecutor))
    {
        return Err(LockstepError::KillsExecutor);
    }
    let mut trace = String::new();
    let mut k: u64 = 0;
    loop {
        let mut acked = [false; MAX_ROBOTS];
        let mut delivered: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        let mut buf: [Option<Feedback>; MAX_ROBOTS] = [None; MAX_ROBOTS];
        while !acked[..m].iter().all(|a| *a) {
            read(&mut buf[..m]);
            for i in 0..m {
                if let Some(fb) = buf[i].take() {
                    if fb.setpoint_seq == k {
                        acked[i] = true;
                        delivered[i] = (fb.seq != 0).then_some(fb);
                    }
                }
            }
            if !acked[..m].iter().all(|a| *a) && !wait() {
                return Err(LockstepError::NoAcknowledgement {
                    step: k,
                    missing: (0..m)
                        .filter(|&i| !acked[i])
                        .map(|i| exec.schedule().names[i].to_string())
                        .collect(),
                });
            }
        }
        let t = k as f64 * dt;
        let now = exec_faults.now(k, period, exec.plan_time());
        exec.cycle(now, &delivered[..m]);
        write(exec);
        trace_line(k, exec, &mut trace);
        rules.observe(t, exec);
        if let Some(ending) = rules.ending(t, exec, false) {
            if ending == Ending::Finished {
                // One more cycle tells the drivers the run is over.
                exec.stop();
                exec.cycle(now + period, &[None; MAX_ROBOTS][..m]);
                write(exec);
            }
            return Ok((trace, ending));
        }
        k += 1;
    }
}
