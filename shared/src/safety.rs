//! The safety cost map of section 3: estimated paths, possible collision points and the
//! repulsive potential.
//!
//! A robot's *estimated path* is its osculating circle at its current position, or the
//! tangent line where the curvature is about zero. The possible collision points of a pair
//! are the intersections of their estimated paths, and `d_eij` is the smallest sum of the
//! two robots' distances along their estimated paths to such a point, measured either way
//! (the shorter way round a circle), so a robot just past a crossing still counts as near
//! it. The potential of eq. 9 is then computed from `d_e`, the minimum over all pairs.

use core::fmt;

use crate::geometry::{angle_of, cross, vec2, wrap_angle, Pose, Vec2};

/// Curvatures below this (1/m) make the estimated path a straight line.
pub const LINE_CURVATURE: f64 = 1e-6;
/// Geometric tolerance for coincident lines and circles and for tangency, metres.
const TOLERANCE: f64 = 1e-9;

/// The local path a robot is expected to follow from where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatedPath {
    /// The tangent line through `point` along the unit vector `direction`.
    Line {
        /// A point on the line (the robot's position).
        point: Vec2,
        /// Unit direction.
        direction: Vec2,
    },
    /// The osculating circle.
    Circle {
        /// Centre, metres.
        center: Vec2,
        /// Radius, metres.
        radius: f64,
    },
}

impl EstimatedPath {
    /// The estimated path of a robot at `pose` on a path of signed curvature `curvature`.
    pub fn at(pose: &Pose, curvature: f64) -> EstimatedPath {
        let t = pose.tangent;
        if curvature.abs() < LINE_CURVATURE {
            EstimatedPath::Line {
                point: pose.position,
                direction: t,
            }
        } else {
            let n = vec2(-t.y, t.x);
            EstimatedPath::Circle {
                center: pose.position + n / curvature,
                radius: 1.0 / curvature.abs(),
            }
        }
    }

    /// Distance along this estimated path from `from` to `to` (both on it), the shorter way.
    fn along(&self, from: Vec2, to: Vec2) -> f64 {
        match *self {
            EstimatedPath::Line { .. } => (to - from).norm(),
            EstimatedPath::Circle { center, radius } => {
                radius * wrap_angle(angle_of(to - center) - angle_of(from - center)).abs()
            }
        }
    }
}

/// Up to two intersection points, or "the paths coincide".
enum Meeting {
    Points(heapless::Vec<Vec2, 2>),
    Coincident,
}

fn points(list: &[Vec2]) -> Meeting {
    let mut v = heapless::Vec::new();
    for p in list.iter().take(2) {
        let _ = v.push(*p);
    }
    Meeting::Points(v)
}

fn line_line(p1: Vec2, d1: Vec2, p2: Vec2, d2: Vec2) -> Meeting {
    let c = cross(d1, d2);
    let w = p2 - p1;
    if c.abs() < TOLERANCE {
        if cross(d1, w).abs() < TOLERANCE {
            return Meeting::Coincident;
        }
        return points(&[]);
    }
    let t1 = cross(w, d2) / c;
    points(&[p1 + d1 * t1])
}

fn line_circle(p: Vec2, d: Vec2, center: Vec2, r: f64) -> Meeting {
    let w = p - center;
    let b = d.dot(&w);
    let c = w.norm_squared() - r * r;
    let disc = b * b - c;
    let scale = TOLERANCE * (r + w.norm()).max(1.0);
    if disc < -scale {
        return points(&[]);
    }
    if disc <= scale {
        return points(&[p - d * b]);
    }
    let h = libm::sqrt(disc);
    points(&[p + d * (-b - h), p + d * (-b + h)])
}

fn circle_circle(c1: Vec2, r1: f64, c2: Vec2, r2: f64) -> Meeting {
    let w = c2 - c1;
    let dd = w.norm();
    if dd < TOLERANCE {
        if (r1 - r2).abs() < TOLERANCE {
            return Meeting::Coincident;
        }
        return points(&[]);
    }
    if dd > r1 + r2 + TOLERANCE || dd < (r1 - r2).abs() - TOLERANCE {
        return points(&[]);
    }
    let u = w / dd;
    let a = (r1 * r1 - r2 * r2 + dd * dd) / (2.0 * dd);
    let h2 = r1 * r1 - a * a;
    let base = c1 + u * a;
    if h2 <= TOLERANCE * r1.max(1.0) {
        return points(&[base]);
    }
    let h = libm::sqrt(h2);
    let perp = vec2(-u.y, u.x);
    points(&[base + perp * h, base - perp * h])
}

/// `d_eij`: the smallest sum of the two robots' distances, along their estimated paths and
/// measured either way, to a common point of the estimated paths. Infinite when the
/// estimated paths never meet (parallel lines, disjoint circles). When both robots are on
/// one line or one circle, every point between them is common and the result is the
/// distance between them along it.
pub fn pair_distance(a: &EstimatedPath, pa: Vec2, b: &EstimatedPath, pb: Vec2) -> f64 {
    use EstimatedPath::{Circle, Line};
    let meeting = match (*a, *b) {
        (
            Line {
                point: p1,
                direction: d1,
            },
            Line {
                point: p2,
                direction: d2,
            },
        ) => line_line(p1, d1, p2, d2),
        (Line { point, direction }, Circle { center, radius })
        | (Circle { center, radius }, Line { point, direction }) => {
            line_circle(point, direction, center, radius)
        }
        (
            Circle {
                center: c1,
                radius: r1,
            },
            Circle {
                center: c2,
                radius: r2,
            },
        ) => circle_circle(c1, r1, c2, r2),
    };
    match meeting {
        Meeting::Coincident => a.along(pa, pb),
        Meeting::Points(list) => list
            .iter()
            .map(|q| a.along(pa, *q) + b.along(pb, *q))
            .fold(f64::INFINITY, f64::min),
    }
}

/// Why safety parameters were rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafetyError {
    /// eta, d* or U_max is not a finite number > 0.
    NotPositive,
}

impl fmt::Display for SafetyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SafetyError::NotPositive => write!(f, "eta, d_star and u_max must be finite and > 0"),
        }
    }
}

impl core::error::Error for SafetyError {}

/// Parameters of the repulsive potential (eq. 9) and its limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyParams {
    /// Scaling factor eta (> 0).
    pub eta: f64,
    /// Distance d* beyond which the potential is zero, metres.
    pub d_star: f64,
    /// States whose potential exceeds this are forbidden.
    pub u_max: f64,
}

impl SafetyParams {
    /// Checks and builds the parameters.
    pub fn new(eta: f64, d_star: f64, u_max: f64) -> Result<SafetyParams, SafetyError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if ok(eta) && ok(d_star) && ok(u_max) {
            Ok(SafetyParams { eta, d_star, u_max })
        } else {
            Err(SafetyError::NotPositive)
        }
    }

    /// The repulsive potential of eq. 9 for an estimated distance `d_e` (infinite at 0).
    pub fn potential(&self, d_e: f64) -> f64 {
        if d_e > self.d_star || d_e.is_nan() {
            return if d_e.is_nan() { f64::INFINITY } else { 0.0 };
        }
        if d_e <= 0.0 {
            return f64::INFINITY;
        }
        let x = 1.0 / d_e - 1.0 / self.d_star;
        0.5 * self.eta * x * x
    }

    /// The estimated distance at which the potential reaches `u_max`.
    pub fn forbidden_distance(&self) -> f64 {
        1.0 / (libm::sqrt(2.0 * self.u_max / self.eta) + 1.0 / self.d_star)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn line(x: f64, y: f64, heading: f64) -> (EstimatedPath, Vec2) {
        let pose = Pose::new(vec2(x, y), heading);
        (EstimatedPath::at(&pose, 0.0), pose.position)
    }

    fn circle(x: f64, y: f64, heading: f64, k: f64) -> (EstimatedPath, Vec2) {
        let pose = Pose::new(vec2(x, y), heading);
        (EstimatedPath::at(&pose, k), pose.position)
    }

    fn d(a: (EstimatedPath, Vec2), b: (EstimatedPath, Vec2)) -> f64 {
        pair_distance(&a.0, a.1, &b.0, b.1)
    }

    #[test]
    fn crossing_lines_sum_of_distances() {
        // A1 at (-3, 0) heading +x, A2 at (0, -4) heading +y: they meet at the origin.
        assert!((d(line(-3.0, 0.0, 0.0), line(0.0, -4.0, PI / 2.0)) - 7.0).abs() < 1e-12);
        // A1 already 1 m past the crossing still counts: the distance is measured either way.
        assert!((d(line(1.0, 0.0, 0.0), line(0.0, -4.0, PI / 2.0)) - 5.0).abs() < 1e-12);
        // The paper experiment's lines cross at (0, -1.08); both robots start 1.718 m away.
        let a1 = line(-1.1, -2.4, libm::atan2(2.4, 2.0));
        let a2 = line(1.1, -2.4, libm::atan2(2.4, -2.0));
        let expect = 2.0 * libm::hypot(1.1, 1.32);
        assert!((d(a1, a2) - expect).abs() < 1e-12);
    }

    #[test]
    fn contours_are_parallelograms() {
        // Points of equal d around a right-angle crossing lie on |x| + |y| = const.
        for (x, y) in [
            (2.0, 0.0),
            (1.0, 1.0),
            (-0.5, 1.5),
            (-2.0, 0.0),
            (0.3, -1.7),
        ] {
            let v = d(line(x, 0.0, 0.0), line(0.0, y, PI / 2.0));
            assert!((v - 2.0).abs() < 1e-12, "({x},{y}) gave {v}");
        }
    }

    #[test]
    fn parallel_lines_never_meet() {
        assert!(d(line(0.0, 0.0, 0.0), line(0.0, 1.0, 0.0)).is_infinite());
        assert!(d(line(0.0, 0.0, 0.0), line(5.0, 1.0, PI)).is_infinite());
    }

    #[test]
    fn same_lane_head_on_and_following() {
        // Same line, head-on: the distance between them.
        assert!((d(line(0.0, 0.0, 0.0), line(3.0, 0.0, PI)) - 3.0).abs() < 1e-12);
        // Same line, following.
        assert!((d(line(0.0, 0.0, 0.0), line(2.5, 0.0, 0.0)) - 2.5).abs() < 1e-12);
    }

    #[test]
    fn same_circle_uses_shorter_arc() {
        // Unit circle around the origin; robots at angle 0 and 90 deg, both turning left.
        let a = circle(1.0, 0.0, PI / 2.0, 1.0);
        let b = circle(0.0, 1.0, PI, 1.0);
        assert!((d(a, b) - PI / 2.0).abs() < 1e-9);
        // Opposite directions on the same circle (one turning right): still the shorter arc.
        let c = circle(0.0, -1.0, PI, -1.0);
        assert!((d(a, c) - PI / 2.0).abs() < 1e-9);
    }

    #[test]
    fn tangent_circles_meet_once() {
        // Circles of radius 1 around (0,0) and (2,0) touch at (1,0).
        let a = circle(0.0, 1.0, PI, 1.0); // quarter turn away from (1,0)
        let b = circle(2.0, -1.0, 0.0, 1.0); // on the circle around (2,0), quarter turn away
        assert!((d(a, b) - PI).abs() < 1e-6);
    }

    #[test]
    fn line_through_circle_and_tangent_line() {
        // Unit circle at origin, robot on it at (0,1) heading -x (turning left).
        let c = circle(0.0, 1.0, PI, 1.0);
        // A line along y = 0 from (-3,0): meets at (-1,0) and (1,0).
        let l = line(-3.0, 0.0, 0.0);
        let expect = 2.0 + PI / 2.0;
        assert!((d(c, l) - expect).abs() < 1e-9);
        // A line tangent at (0,-1): one point, half way round.
        let t = line(-2.0, -1.0, 0.0);
        assert!((d(c, t) - (2.0 + PI)).abs() < 1e-6);
        // A line that misses.
        assert!(d(c, line(-2.0, -3.0, 0.0)).is_infinite());
    }

    #[test]
    fn disjoint_and_nested_circles_never_meet() {
        assert!(d(circle(0.0, 1.0, PI, 1.0), circle(5.0, 1.0, PI, 1.0)).is_infinite());
        assert!(d(circle(0.0, 3.0, PI, 1.0 / 3.0), circle(0.0, 1.0, PI, 1.0)).is_infinite());
    }

    #[test]
    fn potential_eq9() {
        let p = SafetyParams::new(2.0, 1.0, 10.0).unwrap();
        assert_eq!(p.potential(1.5), 0.0);
        assert_eq!(p.potential(1.0), 0.0);
        assert!((p.potential(0.5) - 1.0).abs() < 1e-12); // 0.5*2*(2-1)^2
        assert!((p.potential(0.25) - 9.0).abs() < 1e-12); // 0.5*2*(4-1)^2
        assert!(p.potential(0.0).is_infinite());
        assert!(p.potential(f64::NAN).is_infinite());
        assert_eq!(p.potential(f64::INFINITY), 0.0);
        let df = p.forbidden_distance();
        assert!((p.potential(df) - 10.0).abs() < 1e-9);
        assert!(SafetyParams::new(0.0, 1.0, 1.0).is_err());
    }
}
