//! Where the plan brings each robot to rest, and the fastest a robot may be told to go so
//! that it can still stop there.
//!
//! A plan waits a robot at a point so that another can pass: the point is where the plan
//! keeps the two apart. A robot that lags behind its plan is told to catch up (the
//! correction on top of the planned speed); if it catches up while the plan brakes it into
//! such a wait, at the plan's own braking limit, it arrives too fast to stop there and runs
//! on into the crossing the other robot is about to use. So every forward command is capped
//! at the speed from which the robot, reacting after the executor's reaction time and then
//! braking at its deceleration limit, still stops at the next point where the plan has it
//! at rest (its goal at the latest).

use paracord_shared::wire::Schedule;
use paracord_shared::MAX_ROBOTS;

/// A planned speed at or below this counts as rest, m/s.
const REST_SPEED: f64 = 1e-6;
/// A planned acceleration at or below this (with the speed at rest) keeps the robot at
/// rest for the piece, m/s^2.
const REST_ACCEL: f64 = 1e-6;

/// Each robot's rest points: (plan time the rest ends, position), in plan-time order, the
/// robot's goal last (at infinite time).
#[derive(Clone, Debug)]
pub struct Rests {
    events: Vec<(f64, f64)>,
    start: [usize; MAX_ROBOTS + 1],
}

impl Rests {
    /// The rest points of `schedule`'s robots (allocates; built before the loop).
    pub fn new(schedule: &Schedule) -> Rests {
        let m = schedule.dim();
        let knots = &schedule.knots;
        let mut events: Vec<(f64, f64)> = Vec::new();
        let mut start = [0; MAX_ROBOTS + 1];
        for (i, first) in start.iter_mut().enumerate().take(m) {
            *first = events.len();
            let own = *first;
            for (k, knot) in knots.iter().enumerate() {
                if knot.v[i].abs() > REST_SPEED {
                    continue;
                }
                // Standing for the whole piece: the rest lasts until the next knot;
                // otherwise the robot only passes through rest at this knot.
                let end = match knots.get(k + 1) {
                    Some(next) if knot.a[i].abs() <= REST_ACCEL => next.t,
                    _ => knot.t,
                };
                let ours = events.len() > own;
                match events.last_mut() {
                    Some(last) if ours && last.1 == knot.s[i] => last.0 = end,
                    _ => events.push((end, knot.s[i])),
                }
            }
            events.push((f64::INFINITY, schedule.paths[i].length()));
        }
        start[m] = events.len();
        Rests { events, start }
    }

    /// Robot `i`'s position where the plan next has it at rest after plan time `tau`
    /// (or its goal), m. Allocation-free.
    pub fn next(&self, i: usize, tau: f64) -> f64 {
        let own = &self.events[self.start[i]..self.start[i + 1]];
        let k = own.partition_point(|e| e.0 <= tau);
        own.get(k).or(own.last()).map(|e| e.1).unwrap_or(0.0)
    }
}

/// The fastest speed from which a robot that keeps it for `reaction` s and then brakes at
/// `decel` stops within `distance`, m/s (0 when `distance` is not positive): the inverse
/// of [`super::monitor::stopping_distance`] for a robot at its commanded speed; 0 for a
/// robot that cannot brake (`decel` not positive).
pub fn stoppable_speed(distance: f64, decel: f64, reaction: f64) -> f64 {
    // A robot that cannot brake is not told to move (fail closed).
    if !(distance > 0.0 && decel > 0.0) {
        return 0.0;
    }
    if decel.is_infinite() || distance.is_infinite() {
        return f64::INFINITY;
    }
    // v * reaction + v^2 / (2 decel) = distance.
    let r = reaction.max(0.0);
    decel * ((r * r + 2.0 * distance / decel).sqrt() - r)
}

#[cfg(test)]
mod tests {
    use super::super::monitor::stopping_distance;
    use super::*;

    #[test]
    fn the_stoppable_speed_stops_exactly_within_the_distance() {
        for &(d, a, r) in &[
            (1.0, 0.5, 0.05),
            (0.3, 1.2, 0.1),
            (2.0, 0.51, 0.0),
            (1e-4, 1.0, 0.05),
        ] {
            let v = stoppable_speed(d, a, r);
            assert!(v > 0.0);
            let back = stopping_distance(v, v, a, r);
            assert!(
                (back - d).abs() < 1e-9 * d.max(1.0),
                "{d} {a} {r}: {v} -> {back}"
            );
        }
        assert_eq!(stoppable_speed(0.0, 1.0, 0.05), 0.0);
        assert_eq!(stoppable_speed(-0.1, 1.0, 0.05), 0.0);
    }
}
