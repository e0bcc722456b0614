//! Where a measured pose lies relative to a robot's path: the arc length of the closest
//! point, the signed lateral error and the heading error. Computed once, here, for every
//! driver (real or simulated) and carried in [`crate::msg::Feedback`].
//!
//! Paths may come back near themselves (a loop, a U-turn), so a projection can be limited
//! to a window of arc length around the previous one: a robot cannot jump along its path
//! between two reports.
//!
//! A turn on the spot ([`Segment::Pivot`]) has one position for all its arc lengths: there
//! the measured heading says how far through the turn the robot is. On a path with turns
//! on the spot each candidate is scored by its distance plus [`PIVOT_HEADING_WEIGHT`] times
//! its heading error, so that a robot standing at the turning point, a centimetre off,
//! projects into the turn its heading is in rather than onto the end of the line before
//! it; on other paths the score is the distance alone.

use crate::geometry::{cross, wrap_angle, Pose, Vec2};
use crate::path::{Path, Segment};

/// A pose seen from the path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Arc length of the closest point of the path, m.
    pub s: f64,
    /// Signed distance from the path, m: positive to the left of the direction of travel.
    pub lateral: f64,
    /// Measured heading minus the path's heading at `s`, radians in (-pi, pi].
    pub heading_error: f64,
}

impl Projection {
    /// The projection of a robot exactly on its path at `s`.
    pub const fn on_path(s: f64) -> Projection {
        Projection {
            s,
            lateral: 0.0,
            heading_error: 0.0,
        }
    }
}

/// On paths that turn on the spot, metres of distance a radian of heading error weighs as
/// in choosing a projection.
pub const PIVOT_HEADING_WEIGHT: f64 = 0.2;

/// The closest point of `seg` (which starts at arc length `start`) to the measured pose
/// (position `p`, heading `heading`), restricted to arc lengths in `[lo, hi]` of the path:
/// (arc length, signed lateral, distance). On a turn on the spot, the point of the turn
/// whose heading is the measured one (the nearer end of the window outside it).
fn closest_on(
    seg: &Segment,
    start: f64,
    p: Vec2,
    heading: f64,
    lo: f64,
    hi: f64,
) -> (f64, f64, f64) {
    let len = seg.length();
    let (ulo, uhi) = ((lo - start).clamp(0.0, len), (hi - start).clamp(0.0, len));
    let u = match *seg {
        Segment::Line {
            start: a,
            direction,
            ..
        } => (p - a).dot(&direction).clamp(ulo, uhi),
        Segment::Arc {
            center,
            radius,
            start_angle,
            turn,
        } => {
            let r = p - center;
            if r.norm() < 1e-12 {
                ulo
            } else {
                // Angle swept from the start in the turn's direction, in [0, 2 pi).
                let phi = libm::atan2(r.y, r.x);
                let tau = core::f64::consts::TAU;
                let raw = turn.signum() * (phi - start_angle);
                let swept = raw - tau * libm::floor(raw / tau);
                let u = swept * radius;
                if u >= ulo && u <= uhi {
                    u
                } else {
                    // Outside the window: the nearer end of it.
                    let (a, b) = (seg.pose(ulo).position, seg.pose(uhi).position);
                    if (p - a).norm() <= (p - b).norm() {
                        ulo
                    } else {
                        uhi
                    }
                }
            }
        }
        Segment::Pivot {
            heading: h0,
            radius,
            turn,
            ..
        } => {
            let tau = core::f64::consts::TAU;
            let raw = turn.signum() * (heading - h0);
            // Angle turned from the start in the turn's direction, in [0, 2 pi).
            let swept = raw - tau * libm::floor(raw / tau);
            let u = swept * radius;
            if u >= ulo && u <= uhi {
                u
            } else {
                let miss = |v: f64| wrap_angle(heading - seg.pose(v).heading).abs();
                if miss(ulo) <= miss(uhi) {
                    ulo
                } else {
                    uhi
                }
            }
        }
    };
    let pose = seg.pose(u);
    let d = p - pose.position;
    (start + u, cross(pose.tangent, d), d.norm())
}

impl Path {
    /// Projects the measured `pose` onto the path. With `near = Some((s, half))` only arc
    /// lengths within `half` of `s` are considered (tracking: the previous projection and
    /// how far the robot can have driven since); `None` searches the whole path.
    pub fn project(&self, pose: &Pose, near: Option<(f64, f64)>) -> Projection {
        let (lo, hi) = match near {
            Some((s, half)) if s.is_finite() && half.is_finite() => (
                (s - half.abs()).max(0.0),
                (s + half.abs()).min(self.length()),
            ),
            _ => (0.0, self.length()),
        };
        let weight = if self.has_pivots() {
            PIVOT_HEADING_WEIGHT
        } else {
            0.0
        };
        // (arc length, lateral, score)
        let mut best: Option<(f64, f64, f64)> = None;
        let mut start = 0.0;
        for seg in self.segments() {
            let end = start + seg.length();
            if end >= lo && start <= hi {
                let (s, lateral, d) = closest_on(seg, start, pose.position, pose.heading, lo, hi);
                let score = if weight > 0.0 {
                    let miss = wrap_angle(pose.heading - seg.pose(s - start).heading).abs();
                    d + weight * miss
                } else {
                    d
                };
                if best.is_none_or(|b| score < b.2 - 1e-12) {
                    best = Some((s, lateral, score));
                }
            }
            start = end;
        }
        let (s, lateral, _) = best.unwrap_or((lo, 0.0, 0.0));
        Projection {
            s,
            lateral,
            heading_error: wrap_angle(pose.heading - self.pose(s).heading),
        }
    }

    /// The pose displaced from the path at `s` by `lateral` (to the left) and turned by
    /// `heading_error`: the inverse of [`Path::project`] near the path.
    pub fn offset_pose(&self, s: f64, lateral: f64, heading_error: f64) -> Pose {
        let on = self.pose(s);
        let normal = crate::geometry::vec2(-on.tangent.y, on.tangent.x);
        Pose::new(on.position + normal * lateral, on.heading + heading_error)
    }
}

#[cfg(test)]
mod tests {
    use crate::geometry::{vec2, Pose};
    use crate::path::{point, Path, PathBuilder};

    fn l_path() -> Path {
        Path::from_waypoints(&[point(0.0, 0.0), point(4.0, 0.0), point(4.0, 4.0)], 1.0).unwrap()
    }

    #[test]
    fn offset_then_project_gives_back_s_lateral_and_heading_error() {
        let path = l_path();
        for k in 0..=40 {
            let s = path.length() * k as f64 / 40.0;
            for lateral in [-0.3, -0.05, 0.0, 0.1, 0.4] {
                let pose = path.offset_pose(s, lateral, 0.2);
                let p = path.project(&pose, None);
                assert!((p.s - s).abs() < 1e-9, "s {s} lateral {lateral}: got {p:?}");
                assert!((p.lateral - lateral).abs() < 1e-9, "{s} {lateral}: {p:?}");
                assert!((p.heading_error - 0.2).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn left_of_travel_is_positive_and_ends_clamp() {
        let path = l_path();
        let p = path.project(&Pose::new(vec2(1.0, 0.5), 0.0), None);
        assert!((p.s - 1.0).abs() < 1e-12 && (p.lateral - 0.5).abs() < 1e-12);
        let before = path.project(&Pose::new(vec2(-1.0, -0.2), 0.0), None);
        assert_eq!(before.s, 0.0);
        let after = path.project(&Pose::new(vec2(4.0, 6.0), 0.0), None);
        assert!((after.s - path.length()).abs() < 1e-12);
    }

    #[test]
    fn a_window_keeps_the_projection_on_the_nearby_part_of_a_loop() {
        // A closed loop driven one and a bit times: (0.5, 0) is on it at s = 0.5 and again
        // 0.5 m before its end.
        let pi = core::f64::consts::PI;
        let path = PathBuilder::new(vec2(0.0, 0.0), 0.0)
            .line(2.0)
            .and_then(|b| b.arc(1.0, pi))
            .and_then(|b| b.line(2.0))
            .and_then(|b| b.arc(1.0, pi))
            .and_then(|b| b.line(1.0))
            .and_then(|b| b.build())
            .unwrap();
        let p = Pose::new(vec2(0.5, 0.01), 0.0);
        let near_start = path.project(&p, Some((0.3, 0.5)));
        assert!((near_start.s - 0.5).abs() < 1e-9, "{near_start:?}");
        let end = path.length();
        let near_end = path.project(&p, Some((end - 0.7, 0.5)));
        assert!((near_end.s - (end - 0.5)).abs() < 1e-9, "{near_end:?}");
    }
}
