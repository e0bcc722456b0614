//! Recovery from a hold with every robot at rest: which robot to move on alone.

use paracord_shared::geometry::Pose;
use paracord_shared::msg::HoldCause;

use super::observe::Seen;
use super::Executor;

/// Step of the walk that finds whether moving a robot on opens the gap, m.
const RECOVERY_PROBE: f64 = 0.02;
/// How far that walk looks, m.
const RECOVERY_REACH: f64 = 1.0;
/// How much the gap must grow on the walk for the move to count, m.
const RECOVERY_GAIN: f64 = 0.01;

impl Executor {
    /// The robot of the pair `(i, j)` whose forward motion opens the gap soonest: walked
    /// on alone in RECOVERY_PROBE steps, up to RECOVERY_REACH, the fleet's clearance (for a
    /// risk hold: the distance `d_e`) never shrinks and grows by RECOVERY_GAIN, whether the
    /// robot keeps its offset from its path or its follower brings it back onto the path
    /// at once (a robot standing off its path moves sideways as it drives on). For an
    /// off-path robot `i`, that robot if its first step keeps the margin.
    pub(super) fn choose_mover(&self, cause: HoldCause, seen: &Seen) -> Option<usize> {
        let fleet = self.schedule.fleet();
        let m = self.schedule.dim();
        // Moving robot k alone changes only k's pairs: score those.
        let score = |poses: &[Pose], k: usize| match cause {
            HoldCause::Risk(..) => fleet.distance_to(poses, &seen.curvature[..m], k),
            _ => fleet.closest_to(poses, k).clearance,
        };
        // Robot k moved on by d, off its path as it is now, or (`back`) already brought
        // back onto it by its follower (which takes a few centimetres of driving): the walk
        // must open the gap either way.
        let moved_as = |k: usize, d: f64, back: bool| {
            let mut poses = seen.stops.clone();
            let kept = if back { 0.0 } else { 1.0 };
            poses[k] = self.schedule.paths[k].offset_pose(
                seen.s[k] + d,
                seen.lateral[k] * kept,
                seen.heading[k] * kept,
            );
            poses
        };
        let moved = |k: usize, d: f64| moved_as(k, d, false);
        let (i, j) = match cause {
            HoldCause::Clearance(i, j) | HoldCause::Risk(i, j) => (i, j),
            HoldCause::OffPath(i) => {
                // At most RECOVERY_REACH of creeping: a robot its follower does not bring
                // back by then stays held.
                let crept = self
                    .recovery_from
                    .filter(|&(k, _)| k == i)
                    .map(|(_, s)| seen.s[i] - s)
                    .unwrap_or(0.0);
                let c = fleet.closest_to(&moved(i, RECOVERY_PROBE), i).clearance;
                let room = self.schedule.paths[i].length() - seen.s[i];
                let ok = crept < RECOVERY_REACH
                    && room > RECOVERY_PROBE
                    && c >= self.schedule.margin
                    && c > 0.0;
                return ok.then_some(i);
            }
            _ => return None,
        };
        let opens = |k: usize| -> Option<f64> {
            // From where it is (its own stopping distance would make the first step look
            // like a step back once it creeps).
            let now = score(&moved(k, 0.0), k);
            let room = self.schedule.paths[k].length() - seen.s[k];
            let steps = (RECOVERY_REACH.min(room) / RECOVERY_PROBE).floor() as usize;
            for n in 1..=steps {
                let d = n as f64 * RECOVERY_PROBE;
                let c = score(&moved(k, d), k);
                // Coming back onto its path must not close the gap either.
                let c_back = score(&moved_as(k, d, true), k);
                if c < now - 1e-9 || c_back < now - 1e-9 {
                    return None;
                }
                if c >= now + RECOVERY_GAIN && c_back >= now + RECOVERY_GAIN {
                    return Some(d);
                }
            }
            None
        };
        // A robot already being moved is kept while its walk still opens the gap.
        if let Some(k) = self.mover.filter(|&k| k == i || k == j) {
            if opens(k).is_some() {
                return Some(k);
            }
        }
        match (opens(i), opens(j)) {
            (Some(a), Some(b)) => Some(if a <= b { i } else { j }),
            (Some(_), None) => Some(i),
            (None, Some(_)) => Some(j),
            (None, None) => None,
        }
    }
}
