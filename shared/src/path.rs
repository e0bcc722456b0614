//! Arc-length parameterised robot paths made of line and circular-arc segments, and turns
//! on the spot.
//!
//! A [`Path`] maps arc length `s` in `[0, length]` to a [`Pose`] and a signed curvature
//! `K(s)` (positive when turning left). A turn on the spot ([`Segment::Pivot`]) has a
//! length too: the angle turned times a radius, the distance the robot's farthest point
//! travels (so a robot's top speed along the path bounds its turn rate there), while its
//! position stays put; its curvature is `1 / radius`, so speed times curvature is the turn
//! rate, as on an arc. Paths are built either from explicit segments
//! ([`PathBuilder`]) or from waypoints whose interior corners are rounded into arcs tangent
//! to both neighbouring segments ([`Path::from_waypoints`]).

use core::f64::consts::PI;
use core::fmt;

use crate::geometry::{angle_of, cross, unit, vec2, wrap_angle, Pose, Vec2};
use crate::MAX_SEGMENTS;

/// Turns smaller than this (radians) count as straight through.
const STRAIGHT_TOLERANCE: f64 = 1e-9;

/// One piece of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// A straight line from `start` with constant `heading`.
    Line {
        /// First point, metres.
        start: Vec2,
        /// Direction of travel, radians.
        heading: f64,
        /// Unit vector of the direction of travel.
        direction: Vec2,
        /// Length, metres.
        length: f64,
    },
    /// A circular arc around `center`.
    Arc {
        /// Centre of the circle, metres.
        center: Vec2,
        /// Radius, metres (> 0).
        radius: f64,
        /// Angle of the first point as seen from the centre, radians.
        start_angle: f64,
        /// Signed angle turned: positive is counter-clockwise (a left turn), radians.
        turn: f64,
    },
    /// A turn on the spot at `at`: the heading turns by `turn`, the position stays.
    Pivot {
        /// The point turned about, metres.
        at: Vec2,
        /// Heading at the start of the turn, radians.
        heading: f64,
        /// The radius whose arc gives the segment's length, metres (> 0).
        radius: f64,
        /// Signed angle turned: positive is counter-clockwise, radians.
        turn: f64,
    },
}

impl Segment {
    /// Arc length of the segment, metres.
    pub fn length(&self) -> f64 {
        match *self {
            Segment::Line { length, .. } => length,
            Segment::Arc { radius, turn, .. } | Segment::Pivot { radius, turn, .. } => {
                radius * turn.abs()
            }
        }
    }

    /// Signed curvature (1/m), zero on lines: heading turned per metre of the segment.
    pub fn curvature(&self) -> f64 {
        match *self {
            Segment::Line { .. } => 0.0,
            Segment::Arc { radius, turn, .. } | Segment::Pivot { radius, turn, .. } => {
                turn.signum() / radius
            }
        }
    }

    /// Whether the robot turns on the spot here (its position does not move along it).
    pub fn is_pivot(&self) -> bool {
        matches!(self, Segment::Pivot { .. })
    }

    /// Pose at arc length `u` from the start of this segment.
    pub fn pose(&self, u: f64) -> Pose {
        match *self {
            Segment::Line {
                start,
                heading,
                direction,
                ..
            } => Pose {
                position: start + direction * u,
                heading,
                tangent: direction,
            },
            Segment::Arc {
                center,
                radius,
                start_angle,
                turn,
            } => {
                let sign = turn.signum();
                let phi = start_angle + sign * u / radius;
                let radial = unit(phi);
                Pose {
                    position: center + radial * radius,
                    heading: wrap_angle(phi + sign * PI / 2.0),
                    tangent: vec2(-radial.y, radial.x) * sign,
                }
            }
            Segment::Pivot {
                at,
                heading,
                radius,
                turn,
            } => {
                let h = wrap_angle(heading + turn.signum() * u / radius);
                Pose {
                    position: at,
                    heading: h,
                    tangent: unit(h),
                }
            }
        }
    }
}

/// Why a path could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathError {
    /// Fewer than two waypoints.
    TooFewWaypoints,
    /// A number was NaN or infinite.
    NonFinite,
    /// Waypoint `index` repeats the one before it.
    DuplicateWaypoint {
        /// Index of the repeated waypoint.
        index: usize,
    },
    /// The path turns at waypoint `index` but no corner radius was given.
    SharpCorner {
        /// Index of the corner.
        index: usize,
        /// How much the path turns there, degrees.
        angle_deg: f64,
    },
    /// The path doubles back on itself at waypoint `index`.
    Reversal {
        /// Index of the corner.
        index: usize,
    },
    /// The rounded corners at both ends of the segment ending at waypoint `index` need more
    /// length than the segment has.
    CornerDoesNotFit {
        /// Index of the waypoint that ends the segment.
        index: usize,
        /// Length the corner arcs need, metres.
        needed: f64,
        /// Length of the segment, metres.
        available: f64,
    },
    /// A segment with a non-positive length or radius.
    NonPositive {
        /// Index of the segment.
        index: usize,
    },
    /// More than [`MAX_SEGMENTS`] segments.
    TooManySegments,
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PathError::TooFewWaypoints => write!(f, "a path needs at least two waypoints"),
            PathError::NonFinite => write!(f, "a coordinate or length is not a finite number"),
            PathError::DuplicateWaypoint { index } => {
                write!(f, "waypoint {index} repeats waypoint {}", index - 1)
            }
            PathError::SharpCorner { index, angle_deg } => write!(
                f,
                "the path turns by {angle_deg:.1} degrees at waypoint {index} but corner_radius \
                 is 0: a robot on a fixed path cannot turn on the spot, give corner_radius > 0"
            ),
            PathError::Reversal { index } => {
                write!(f, "the path doubles back on itself at waypoint {index}")
            }
            PathError::CornerDoesNotFit {
                index,
                needed,
                available,
            } => write!(
                f,
                "the corner radius does not fit the segment from waypoint {} to {index}: the \
                 rounded corners need {needed:.4} m but the segment is {available:.4} m long; \
                 use a smaller corner_radius",
                index - 1
            ),
            PathError::NonPositive { index } => {
                write!(f, "segment {index} has a length or radius that is not > 0")
            }
            PathError::TooManySegments => {
                write!(f, "a path may have at most {MAX_SEGMENTS} segments")
            }
        }
    }
}

impl core::error::Error for PathError {}

/// An arc-length parameterised path.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    segments: heapless::Vec<Segment, MAX_SEGMENTS>,
    /// Arc length at the start of each segment.
    starts: heapless::Vec<f64, MAX_SEGMENTS>,
    length: f64,
    max_abs_curvature: f64,
    pivots: bool,
}

impl Path {
    /// Builds a path through `points`, rounding every interior corner into an arc of
    /// `corner_radius` tangent to both neighbouring segments. With `corner_radius == 0`
    /// the waypoints must be collinear.
    pub fn from_waypoints(points: &[Vec2], corner_radius: f64) -> Result<Path, PathError> {
        if points.len() < 2 {
            return Err(PathError::TooFewWaypoints);
        }
        if !corner_radius.is_finite() || points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite())
        {
            return Err(PathError::NonFinite);
        }
        for i in 1..points.len() {
            if (points[i] - points[i - 1]).norm() < 1e-9 {
                return Err(PathError::DuplicateWaypoint { index: i });
            }
        }
        // Signed turn and tangent length at every waypoint (zero at both ends).
        let n = points.len();
        let mut turns = [0.0f64; MAX_SEGMENTS + 1];
        let mut tangents = [0.0f64; MAX_SEGMENTS + 1];
        if n > MAX_SEGMENTS + 1 {
            return Err(PathError::TooManySegments);
        }
        for i in 1..n - 1 {
            let din = (points[i] - points[i - 1]).normalize();
            let dout = (points[i + 1] - points[i]).normalize();
            let phi = libm::atan2(cross(din, dout), din.dot(&dout));
            if phi.abs() < STRAIGHT_TOLERANCE {
                continue;
            }
            if phi.abs() > PI - 1e-6 {
                return Err(PathError::Reversal { index: i });
            }
            if corner_radius <= 0.0 {
                return Err(PathError::SharpCorner {
                    index: i,
                    angle_deg: phi.abs().to_degrees(),
                });
            }
            turns[i] = phi;
            tangents[i] = corner_radius * libm::tan(phi.abs() / 2.0);
        }
        for i in 1..n {
            let available = (points[i] - points[i - 1]).norm();
            let needed = tangents[i - 1] + tangents[i];
            if needed > available + 1e-9 {
                return Err(PathError::CornerDoesNotFit {
                    index: i,
                    needed,
                    available,
                });
            }
        }
        let heading0 = angle_of(points[1] - points[0]);
        let mut builder = PathBuilder::new(points[0], heading0);
        for i in 1..n {
            let available = (points[i] - points[i - 1]).norm();
            let straight = available - tangents[i - 1] - tangents[i];
            if straight > 1e-12 {
                builder = builder.line(straight)?;
            }
            if turns[i] != 0.0 {
                builder = builder.arc(corner_radius, turns[i])?;
            }
        }
        builder.build()
    }

    /// Total arc length, metres.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The segments in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Whether the path turns on the spot anywhere ([`Segment::Pivot`]).
    pub fn has_pivots(&self) -> bool {
        self.pivots
    }

    /// Whether the robot turns on the spot at arc length `s` (the segment that starts
    /// there, at a joint).
    pub fn pivots_at(&self, s: f64) -> bool {
        self.pivots && self.segments[self.locate(s).0].is_pivot()
    }

    /// Largest |K| over the path (1/m); 0 for a straight path.
    pub fn max_abs_curvature(&self) -> f64 {
        self.max_abs_curvature
    }

    fn locate(&self, s: f64) -> (usize, f64) {
        let s = if s.is_nan() {
            0.0
        } else {
            s.clamp(0.0, self.length)
        };
        // Last segment whose start is <= s.
        let k = self
            .starts
            .partition_point(|&start| start <= s)
            .saturating_sub(1);
        (k, s - self.starts[k])
    }

    /// Pose at arc length `s` (clamped to `[0, length]`).
    pub fn pose(&self, s: f64) -> Pose {
        let (k, u) = self.locate(s);
        self.segments[k].pose(u)
    }

    /// Signed curvature K(s) at arc length `s` (1/m, positive turning left). At a joint
    /// between segments the curvature of the segment that starts there is returned.
    pub fn curvature(&self, s: f64) -> f64 {
        let (k, _) = self.locate(s);
        self.segments[k].curvature()
    }

    /// Pose and curvature together, with one segment look-up.
    pub fn pose_and_curvature(&self, s: f64) -> (Pose, f64) {
        let (k, u) = self.locate(s);
        (self.segments[k].pose(u), self.segments[k].curvature())
    }
}

/// Builds a [`Path`] from explicit segments, each starting where the last one ended and
/// tangent to it.
#[derive(Clone, Debug)]
pub struct PathBuilder {
    position: Vec2,
    heading: f64,
    segments: heapless::Vec<Segment, MAX_SEGMENTS>,
    error: Option<PathError>,
}

impl PathBuilder {
    /// Starts a path at `start` heading `heading` (radians).
    pub fn new(start: Vec2, heading: f64) -> PathBuilder {
        let error = if start.x.is_finite() && start.y.is_finite() && heading.is_finite() {
            None
        } else {
            Some(PathError::NonFinite)
        };
        PathBuilder {
            position: start,
            heading: wrap_angle(heading),
            segments: heapless::Vec::new(),
            error,
        }
    }

    fn push(mut self, seg: Segment) -> Result<PathBuilder, PathError> {
        let end = seg.pose(seg.length());
        self.segments
            .push(seg)
            .map_err(|_| PathError::TooManySegments)?;
        self.position = end.position;
        self.heading = end.heading;
        Ok(self)
    }

    /// Appends a straight line of `length` metres.
    pub fn line(self, length: f64) -> Result<PathBuilder, PathError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if !length.is_finite() {
            return Err(PathError::NonFinite);
        }
        if length <= 0.0 {
            return Err(PathError::NonPositive {
                index: self.segments.len(),
            });
        }
        let seg = Segment::Line {
            start: self.position,
            heading: self.heading,
            direction: unit(self.heading),
            length,
        };
        self.push(seg)
    }

    /// Appends an arc of `radius` metres turning by `turn` radians (positive: left).
    pub fn arc(self, radius: f64, turn: f64) -> Result<PathBuilder, PathError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if !radius.is_finite() || !turn.is_finite() {
            return Err(PathError::NonFinite);
        }
        if radius <= 0.0 || turn == 0.0 {
            return Err(PathError::NonPositive {
                index: self.segments.len(),
            });
        }
        let sign = turn.signum();
        let center = self.position + unit(self.heading + sign * PI / 2.0) * radius;
        let start_angle = self.heading - sign * PI / 2.0;
        let seg = Segment::Arc {
            center,
            radius,
            start_angle,
            turn,
        };
        self.push(seg)
    }

    /// Appends a turn on the spot by `turn` radians (positive: left), its length that of
    /// an arc of `radius` metres through the same angle.
    pub fn pivot(self, radius: f64, turn: f64) -> Result<PathBuilder, PathError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if !radius.is_finite() || !turn.is_finite() {
            return Err(PathError::NonFinite);
        }
        if radius <= 0.0 || turn == 0.0 {
            return Err(PathError::NonPositive {
                index: self.segments.len(),
            });
        }
        let seg = Segment::Pivot {
            at: self.position,
            heading: self.heading,
            radius,
            turn,
        };
        self.push(seg)
    }

    /// Finishes the path.
    pub fn build(self) -> Result<Path, PathError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if self.segments.is_empty() {
            return Err(PathError::TooFewWaypoints);
        }
        let mut starts = heapless::Vec::new();
        let mut length = 0.0;
        let mut max_abs_curvature = 0.0f64;
        for seg in &self.segments {
            // Capacities are equal, so this push cannot fail.
            let _ = starts.push(length);
            length += seg.length();
            max_abs_curvature = max_abs_curvature.max(seg.curvature().abs());
        }
        let pivots = self.segments.iter().any(Segment::is_pivot);
        Ok(Path {
            segments: self.segments,
            starts,
            length,
            max_abs_curvature,
            pivots,
        })
    }
}

/// A point on a straight line, for tests and examples.
pub fn straight(from: Vec2, to: Vec2) -> Result<Path, PathError> {
    Path::from_waypoints(&[from, to], 0.0)
}

/// Convenience: `vec2` re-exported for building waypoint lists.
pub fn point(x: f64, y: f64) -> Vec2 {
    vec2(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_path_pose_and_length() {
        let p = straight(point(-1.1, -2.4), point(0.9, 0.0)).unwrap();
        assert!((p.length() - libm::sqrt(4.0 + 5.76)).abs() < 1e-12);
        let mid = p.pose(p.length() / 2.0);
        assert!((mid.position - point(-0.1, -1.2)).norm() < 1e-12);
        assert_eq!(p.curvature(1.0), 0.0);
    }

    #[test]
    fn rounded_corner_is_tangent_and_has_right_length() {
        // An L: (0,0) -> (2,0) -> (2,2) with a 0.5 m corner radius.
        let p = Path::from_waypoints(&[point(0.0, 0.0), point(2.0, 0.0), point(2.0, 2.0)], 0.5)
            .unwrap();
        let expected = 1.5 + PI / 2.0 * 0.5 + 1.5;
        assert!((p.length() - expected).abs() < 1e-12);
        assert_eq!(p.segments().len(), 3);
        // Mid-arc: 45 degrees round the centre (1.5, 0.5).
        let (pose, k) = p.pose_and_curvature(1.5 + PI / 4.0 * 0.5);
        let c = point(1.5, 0.5);
        assert!(((pose.position - c).norm() - 0.5).abs() < 1e-12);
        assert!((pose.heading - PI / 4.0).abs() < 1e-12);
        assert!((k - 2.0).abs() < 1e-12);
        let end = p.pose(p.length());
        assert!((end.position - point(2.0, 2.0)).norm() < 1e-12);
        assert!((end.heading - PI / 2.0).abs() < 1e-12);
        assert!((p.max_abs_curvature() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn right_turn_has_negative_curvature() {
        let p = Path::from_waypoints(&[point(0.0, 0.0), point(2.0, 0.0), point(2.0, -2.0)], 1.0)
            .unwrap();
        assert!(p.curvature(1.2) < 0.0);
        let end = p.pose(p.length());
        assert!((end.heading + PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn builder_segments_join_continuously() {
        let p = PathBuilder::new(point(0.0, 0.0), 0.0)
            .line(1.0)
            .and_then(|b| b.arc(1.0, PI))
            .and_then(|b| b.line(1.0))
            .and_then(|b| b.build())
            .unwrap();
        let end = p.pose(p.length());
        assert!((end.position - point(0.0, 2.0)).norm() < 1e-12);
        assert!((end.heading.abs() - PI).abs() < 1e-12);
        for i in 0..1000 {
            let s = p.length() * i as f64 / 1000.0;
            let a = p.pose(s).position;
            let b = p.pose(s + 1e-4).position;
            assert!((a - b).norm() <= 1e-4 + 1e-12);
        }
    }

    #[test]
    fn bad_waypoints_are_rejected() {
        assert_eq!(
            Path::from_waypoints(&[point(0.0, 0.0)], 0.0),
            Err(PathError::TooFewWaypoints)
        );
        assert_eq!(
            Path::from_waypoints(&[point(0.0, 0.0), point(0.0, 0.0)], 0.0),
            Err(PathError::DuplicateWaypoint { index: 1 })
        );
        assert!(matches!(
            Path::from_waypoints(&[point(0.0, 0.0), point(1.0, 0.0), point(1.0, 1.0)], 0.0),
            Err(PathError::SharpCorner { index: 1, .. })
        ));
        assert!(matches!(
            Path::from_waypoints(&[point(0.0, 0.0), point(1.0, 0.0), point(1.0, 1.0)], 2.0),
            Err(PathError::CornerDoesNotFit { index: 1, .. })
        ));
        assert!(matches!(
            Path::from_waypoints(&[point(0.0, 0.0), point(1.0, 0.0), point(0.0, 0.0)], 0.1),
            Err(PathError::Reversal { index: 1 })
        ));
        assert_eq!(
            Path::from_waypoints(&[point(0.0, f64::NAN), point(1.0, 0.0)], 0.0),
            Err(PathError::NonFinite)
        );
        // Collinear waypoints need no radius.
        let p = Path::from_waypoints(&[point(0.0, 0.0), point(1.0, 0.0), point(3.0, 0.0)], 0.0)
            .unwrap();
        assert!((p.length() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_pivot_turns_on_the_spot_over_its_arc_length() {
        let p = PathBuilder::new(point(1.0, 2.0), 0.0)
            .line(1.0)
            .and_then(|b| b.pivot(0.4, -PI / 2.0))
            .and_then(|b| b.line(1.0))
            .and_then(|b| b.build())
            .unwrap();
        let turn = 0.4 * PI / 2.0;
        assert!((p.length() - (2.0 + turn)).abs() < 1e-12);
        assert!(
            p.has_pivots() && !p.pivots_at(0.5) && p.pivots_at(1.0) && !p.pivots_at(1.0 + turn)
        );
        for k in 0..=10 {
            let u = turn * k as f64 / 10.0;
            let (pose, kappa) = p.pose_and_curvature(1.0 + u.min(turn - 1e-12));
            assert!((pose.position - point(2.0, 2.0)).norm() < 1e-12);
            assert!((pose.heading + u.min(turn - 1e-12) / 0.4).abs() < 1e-9);
            assert!((kappa + 1.0 / 0.4).abs() < 1e-12);
        }
        let end = p.pose(p.length());
        assert!((end.position - point(2.0, 1.0)).norm() < 1e-12);
        assert!(PathBuilder::new(point(0.0, 0.0), 0.0)
            .pivot(0.0, 1.0)
            .is_err());
        assert!(PathBuilder::new(point(0.0, 0.0), 0.0)
            .pivot(1.0, 0.0)
            .is_err());
        assert!(
            !Path::from_waypoints(&[point(0.0, 0.0), point(1.0, 0.0)], 0.0)
                .unwrap()
                .has_pivots()
        );
    }
}
