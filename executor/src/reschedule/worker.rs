//! The rescheduling thread and its two one-slot channels: snapshots in, decisions out.
//! Both are bounded (`sync_channel(1)`), so sending and receiving copy into preallocated
//! slots: the control loop allocates nothing to ask or to take.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use paracord_shared::precedence::{first_time_at_or_beyond, Precedence};
use paracord_shared::wire::Schedule;

use super::search::decide;
use super::{Decision, Snapshot, MAX_CONFLICTS};

/// The handle of a rescheduling thread.
pub struct Worker {
    ask: Option<SyncSender<Snapshot>>,
    answers: Receiver<Decision>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Worker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Worker")
    }
}

impl Worker {
    /// Starts a thread deciding for `schedule` and `precedence` (copied; allocates).
    /// `None` when the schedule has more than [`MAX_CONFLICTS`] conflicts or the thread
    /// cannot start.
    pub fn start(schedule: &Schedule, precedence: &Precedence) -> Option<Worker> {
        if precedence.conflicts().len() > MAX_CONFLICTS {
            return None;
        }
        let (ask, snapshots) = sync_channel::<Snapshot>(1);
        let (answer, answers) = sync_channel::<Decision>(1);
        let schedule = schedule.boxed_copy();
        let mut precedence = precedence.clone();
        let thread = std::thread::Builder::new()
            .name("paracord-reschedule".into())
            .spawn(move || {
                let m = schedule.dim();
                let done_at: Vec<f64> = (0..m)
                    .map(|i| first_time_at_or_beyond(&schedule, i, schedule.paths[i].length()))
                    .collect();
                let horizon = 3.0 * schedule.makespan() + 30.0;
                while let Ok(at) = snapshots.recv() {
                    for k in 0..precedence.conflicts().len() {
                        let on = at.swapped[k / 64] >> (k % 64) & 1 == 1;
                        precedence.set_swapped(k, on);
                    }
                    // Robots that stand are taken to stand as long again.
                    let stood = at.stood[..m].iter().fold(0.0f64, |a, &b| a.max(b));
                    let d = decide(&schedule, &mut precedence, &done_at, &at, horizon + stood);
                    if answer.send(d).is_err() {
                        break;
                    }
                }
            })
            .ok()?;
        let mut w = Worker {
            ask: Some(ask),
            answers,
            thread: Some(thread),
        };
        // A wait on the empty answer channel now, then one round trip, so that the first
        // wait in the loop finds everything a blocking receive makes already made (the
        // receiving thread's waiting context and the channel's list of waiting receivers,
        // both made the first time a receive has to block: the round trip alone does not
        // block when the thread answers first).
        let warm = Snapshot {
            seq: 0,
            s: [0.0; paracord_shared::MAX_ROBOTS],
            stop: [0.0; paracord_shared::MAX_ROBOTS],
            tau: [0.0; paracord_shared::MAX_ROBOTS],
            v: [0.0; paracord_shared::MAX_ROBOTS],
            accel: [1.0; paracord_shared::MAX_ROBOTS],
            waits_at: [u32::MAX; paracord_shared::MAX_ROBOTS],
            pace: [1.0; paracord_shared::MAX_ROBOTS],
            stood: [0.0; paracord_shared::MAX_ROBOTS],
            swapped: [0; MAX_CONFLICTS / 64],
        };
        let _ = w.answers.recv_timeout(std::time::Duration::from_millis(2));
        if w.ask(&warm) {
            let _ = w.answers.recv();
        }
        Some(w)
    }

    /// Hands `at` to the thread; false when its slot is still taken (a request pending).
    pub fn ask(&mut self, at: &Snapshot) -> bool {
        self.ask.as_ref().is_some_and(|a| a.try_send(*at).is_ok())
    }

    /// The decision answering request `seq`: waited for when `wait` (lockstep), else
    /// only if it is ready. Older answers are dropped.
    pub fn take(&mut self, seq: u64, wait: bool) -> Option<Decision> {
        loop {
            let got = if wait {
                self.answers.recv().ok()
            } else {
                self.answers.try_recv().ok()
            };
            match got {
                Some(d) if d.seq == seq => return Some(d),
                Some(_) => continue,
                None => return None,
            }
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the request channel ends the thread's loop.
        self.ask = None;
        // A decision it is still sending needs a reader: drain until it is gone.
        while self.answers.recv().is_ok() {}
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
