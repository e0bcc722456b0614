//! What the fleet would do from a state under a set of passing orders: each robot on its
//! own plan time, stopping where its orders bind, positions exact. A robot goes at its own
//! pace of late ([`Snapshot::pace`]: a slow robot stays slow); one that stands (a stall,
//! or held alone) is taken to stand as long again as it has stood
//! ([`Snapshot::stood`]), then to go at its plan's pace: the longer a stall lasts, the
//! longer it is expected to last.

use paracord_shared::precedence::{
    first_time_at_or_beyond, last_time_at_or_before, ring_through, Precedence,
};
use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

use super::Snapshot;

/// Step of the prediction, s.
pub const STEP: f64 = 0.1;
/// Slowest pace a moving robot is taken to keep.
const SLOWEST: f64 = 0.1;

/// A prediction: when each robot arrives, and how long each conflict held its waiting
/// robot.
#[derive(Clone, Debug)]
pub struct Prediction {
    /// Arrival times from the snapshot on, s.
    pub arrivals: [f64; MAX_ROBOTS],
    /// The sum of the arrivals, robot-seconds: what rescheduling minimises.
    pub cost: f64,
    /// Seconds each conflict held its waiting robot (indexed by conflict).
    pub waits: Vec<f64>,
}

/// Plan time of robot `i` at position `s` nearest to `tau` (the plan may have it stand
/// there for a while).
fn plan_time_at(schedule: &Schedule, i: usize, s: f64, tau: f64) -> f64 {
    let earliest = first_time_at_or_beyond(schedule, i, s);
    let latest = last_time_at_or_before(schedule, i, s).min(schedule.makespan());
    tau.clamp(earliest, latest.max(earliest))
}

/// Robot `i` at plan time `theta`, from `pos` at `speed`, speeding up at most at `accel`:
/// the plan time and position it reaches in a step (where it cannot keep up, its plan time
/// is where it is: a robot that waited starts from rest). Updates `speed`.
fn speed_limited(
    schedule: &Schedule,
    i: usize,
    theta: f64,
    pos: f64,
    speed: &mut f64,
    accel: f64,
) -> (f64, f64) {
    let want = schedule.position_at(i, theta).max(pos);
    let most = pos + (speed.max(0.0) + accel * STEP) * STEP;
    let (theta, p) = if want > most {
        (first_time_at_or_beyond(schedule, i, most).min(theta), most)
    } else {
        (theta, want)
    };
    *speed = (p - pos) / STEP;
    (theta, p)
}

/// Advances every ring of robots that wait for each other (`by`) by one step on one plan
/// time, bound only by the robots outside it; true when one moved.
fn advance_rings(
    schedule: &Schedule,
    precedence: &Precedence,
    by: &mut [Option<usize>],
    theta: &mut [f64; MAX_ROBOTS],
    pos: &mut [f64; MAX_ROBOTS],
) -> bool {
    let m = by.len();
    let mut ring = [false; MAX_ROBOTS];
    let mut moved = false;
    for start in 0..m {
        if !ring_through(by, start, &mut ring[..m]) {
            continue;
        }
        let members = || (0..m).filter(|&i| ring[i]);
        let common = members().map(|i| theta[i]).fold(f64::INFINITY, f64::min) + STEP;
        for i in members() {
            let limit = precedence.limit_ignoring(schedule, i, &pos[..m], &ring[..m]);
            let latest = if limit.position.is_finite() {
                first_time_at_or_beyond(schedule, i, limit.position)
            } else {
                f64::INFINITY
            };
            let new = common.min(latest).max(theta[i]);
            moved |= new > theta[i] + 1e-12;
            theta[i] = new;
            pos[i] = schedule.position_at(i, new).max(pos[i]);
        }
        for i in 0..m {
            if ring[i] {
                by[i] = None;
            }
        }
        ring[..m].fill(false);
    }
    moved
}

/// Predicts the fleet from `at` under `precedence`'s orders, for at most `horizon` s;
/// `None` when it deadlocks (no robot can move and some have not arrived) or does not
/// arrive within the horizon.
pub fn predict(
    schedule: &Schedule,
    precedence: &Precedence,
    done_at: &[f64],
    at: &Snapshot,
    horizon: f64,
) -> Option<Prediction> {
    let m = schedule.dim();
    let mut pos = [0.0f64; MAX_ROBOTS];
    let mut theta = [0.0f64; MAX_ROBOTS];
    let mut arrivals = [f64::INFINITY; MAX_ROBOTS];
    let mut waits = vec![0.0; precedence.conflicts().len()];
    for i in 0..m {
        pos[i] = at.s[i];
        theta[i] = plan_time_at(schedule, i, at.s[i], at.tau[i]);
    }
    // When each robot goes on, and at what pace.
    let mut resume = [0.0f64; MAX_ROBOTS];
    let mut pace = [1.0f64; MAX_ROBOTS];
    for i in 0..m {
        if at.stood[i] > 0.0 {
            resume[i] = at.stood[i];
        } else {
            pace[i] = at.pace[i].clamp(SLOWEST, 1.0);
        }
    }
    let mut speed = [0.0f64; MAX_ROBOTS];
    speed[..m].copy_from_slice(&at.v[..m]);
    let mut t = 0.0;
    let mut left = m;
    for (i, a) in arrivals.iter_mut().enumerate().take(m) {
        if theta[i] >= done_at[i] {
            *a = 0.0;
            left -= 1;
        }
    }
    while left > 0 {
        if t > horizon {
            return None;
        }
        t += STEP;
        let mut moved = false;
        let mut next = pos;
        let mut by = [None; MAX_ROBOTS];
        for i in 0..m {
            if arrivals[i].is_finite() {
                continue;
            }
            if t <= resume[i] {
                // Still standing: time passes, which is no deadlock.
                moved = true;
                speed[i] = 0.0;
                continue;
            }
            let limit = precedence.limit(schedule, i, &pos[..m]);
            let free = theta[i] + STEP * pace[i];
            let new = if limit.position.is_finite() {
                let latest = first_time_at_or_beyond(schedule, i, limit.position).max(theta[i]);
                if latest < free {
                    if let Some(k) = limit.conflict {
                        waits[k] += STEP;
                    }
                    by[i] = limit.by;
                }
                free.min(latest)
            } else {
                free
            };
            let (new, p) = speed_limited(schedule, i, new, pos[i], &mut speed[i], at.accel[i]);
            moved |= new > theta[i] + 1e-12;
            theta[i] = new;
            next[i] = p;
            if new >= done_at[i] {
                arrivals[i] = t;
                left -= 1;
            }
        }
        pos = next;
        // Robots that wait for each other advance together, as in the executor; only when
        // none can is it a deadlock.
        if !moved && !advance_rings(schedule, precedence, &mut by[..m], &mut theta, &mut pos) {
            return None;
        }
    }
    let cost = arrivals[..m].iter().sum();
    Some(Prediction {
        arrivals,
        cost,
        waits,
    })
}
