//! Planar vectors, poses and small helpers.

use core::f64::consts::PI;

/// A point or vector in the plane, metres.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Builds a [`Vec2`].
#[inline]
pub fn vec2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// The z component of the cross product of two planar vectors.
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The unit vector at angle `theta` (radians, counter-clockwise from +x).
#[inline]
pub fn unit(theta: f64) -> Vec2 {
    vec2(libm::cos(theta), libm::sin(theta))
}

/// The angle of a vector, in (-pi, pi].
#[inline]
pub fn angle_of(v: Vec2) -> f64 {
    wrap_angle(libm::atan2(v.y, v.x))
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut r = libm::fmod(a, 2.0 * PI);
    if r <= -PI {
        r += 2.0 * PI;
    } else if r > PI {
        r -= 2.0 * PI;
    }
    r
}

/// Distance from point `p` to the segment `a`-`b`.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    libm::sqrt(point_segment_distance_squared(p, a, b))
}

/// The square of [`point_segment_distance`] (no root: for minima over many segments,
/// whose root is taken once).
pub fn point_segment_distance_squared(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm_squared()
}

/// Position and heading of a robot's reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position in the world frame, metres.
    pub position: Vec2,
    /// Heading of the body x axis (the path tangent), radians in (-pi, pi].
    pub heading: f64,
    /// Unit vector along the heading (kept so that hot loops need no trigonometry).
    pub tangent: Vec2,
}

impl Pose {
    /// A pose at `position` heading `heading` radians.
    #[inline]
    pub fn new(position: Vec2, heading: f64) -> Pose {
        Pose {
            position,
            heading: wrap_angle(heading),
            tangent: unit(heading),
        }
    }

    /// Maps a point from the body frame into the world frame.
    #[inline]
    pub fn transform(&self, body: Vec2) -> Vec2 {
        let (c, s) = (self.tangent.x, self.tangent.y);
        self.position + vec2(c * body.x - s * body.y, s * body.x + c * body.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn point_segment_distance_hand_computed() {
        let a = vec2(0.0, 0.0);
        let b = vec2(2.0, 0.0);
        assert!((point_segment_distance(vec2(1.0, 1.0), a, b) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance(vec2(3.0, 0.0), a, b) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance(vec2(-3.0, 4.0), a, b) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn pose_transform_rotates_then_translates() {
        let pose = Pose::new(vec2(1.0, 2.0), PI / 2.0);
        let w = pose.transform(vec2(1.0, 0.0));
        assert!((w - vec2(1.0, 3.0)).norm() < 1e-12);
    }
}
