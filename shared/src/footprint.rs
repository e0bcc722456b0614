//! Robot footprints as convex polygons in the body frame, and the pairwise collision test
//! (eq. 11 of the paper) with a clearance margin.
//!
//! The body frame has its origin at the robot's path point and its x axis along the path
//! tangent. A circular robot is represented by a circumscribed regular polygon, so the
//! polygon always contains the true footprint and every test here is conservative.

use core::f64::consts::PI;
use core::fmt;

use crate::geometry::{cross, point_segment_distance_squared, vec2, Pose, Vec2};
use crate::MAX_FOOTPRINT_VERTICES;

/// Number of sides of the polygon that stands for a circular footprint.
pub const CIRCLE_SIDES: usize = 16;

/// Why a footprint was rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FootprintError {
    /// A dimension or coordinate is NaN or infinite.
    NonFinite,
    /// A length, width or radius is not > 0.
    NonPositive,
    /// Fewer than 3 vertices.
    TooFewVertices,
    /// More than [`MAX_FOOTPRINT_VERTICES`] vertices.
    TooManyVertices,
    /// The polygon is not convex (or is degenerate) at vertex `index`.
    NotConvex {
        /// Index of the offending vertex.
        index: usize,
    },
}

impl fmt::Display for FootprintError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FootprintError::NonFinite => write!(f, "a footprint number is not finite"),
            FootprintError::NonPositive => write!(f, "footprint dimensions must be > 0"),
            FootprintError::TooFewVertices => {
                write!(f, "a footprint polygon needs at least 3 vertices")
            }
            FootprintError::TooManyVertices => {
                write!(
                    f,
                    "a footprint polygon may have at most {MAX_FOOTPRINT_VERTICES} vertices"
                )
            }
            FootprintError::NotConvex { index } => write!(
                f,
                "the footprint polygon is not convex at vertex {index} (give the vertices of a \
                 convex polygon in order, without repeats)"
            ),
        }
    }
}

impl core::error::Error for FootprintError {}

/// Vertices of a polygon, counter-clockwise.
pub type Vertices = heapless::Vec<Vec2, MAX_FOOTPRINT_VERTICES>;

/// A convex polygon in the body frame, vertices counter-clockwise.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    vertices: Vertices,
    /// Largest distance from the body origin to a vertex.
    radius: f64,
}

impl Footprint {
    /// A rectangle `length` (along the tangent) by `width`, centred on the path point.
    pub fn rectangle(length: f64, width: f64) -> Result<Footprint, FootprintError> {
        if !length.is_finite() || !width.is_finite() {
            return Err(FootprintError::NonFinite);
        }
        if length <= 0.0 || width <= 0.0 {
            return Err(FootprintError::NonPositive);
        }
        let (a, b) = (length / 2.0, width / 2.0);
        Footprint::polygon(&[vec2(-a, -b), vec2(a, -b), vec2(a, b), vec2(-a, b)])
    }

    /// A circle of `radius`, as the circumscribed regular polygon of [`CIRCLE_SIDES`] sides.
    pub fn circle(radius: f64) -> Result<Footprint, FootprintError> {
        if !radius.is_finite() {
            return Err(FootprintError::NonFinite);
        }
        if radius <= 0.0 {
            return Err(FootprintError::NonPositive);
        }
        // The circumradius of a regular n-gon whose inscribed circle has `radius`.
        let n = CIRCLE_SIDES as f64;
        let r = radius / libm::cos(PI / n);
        let mut v = [Vec2::zeros(); CIRCLE_SIDES];
        for (i, p) in v.iter_mut().enumerate() {
            let a = 2.0 * PI * i as f64 / n;
            *p = vec2(r * libm::cos(a), r * libm::sin(a));
        }
        Footprint::polygon(&v)
    }

    /// A convex polygon from its vertices in either winding order.
    pub fn polygon(points: &[Vec2]) -> Result<Footprint, FootprintError> {
        if points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
            return Err(FootprintError::NonFinite);
        }
        if points.len() < 3 {
            return Err(FootprintError::TooFewVertices);
        }
        if points.len() > MAX_FOOTPRINT_VERTICES {
            return Err(FootprintError::TooManyVertices);
        }
        let n = points.len();
        let area2: f64 = (0..n).map(|i| cross(points[i], points[(i + 1) % n])).sum();
        let mut vertices = Vertices::new();
        for i in 0..n {
            let p = if area2 >= 0.0 {
                points[i]
            } else {
                points[n - 1 - i]
            };
            // Capacity was checked above.
            let _ = vertices.push(p);
        }
        for i in 0..n {
            let a = vertices[i];
            let b = vertices[(i + 1) % n];
            let c = vertices[(i + 2) % n];
            if cross(b - a, c - b) <= 1e-12 {
                return Err(FootprintError::NotConvex { index: (i + 1) % n });
            }
        }
        let radius = vertices.iter().map(|v| v.norm()).fold(0.0, f64::max);
        Ok(Footprint { vertices, radius })
    }

    /// The vertices in the body frame, counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Largest distance from the body origin to any point of the footprint.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The footprint placed at `pose` in the world frame.
    pub fn place(&self, pose: &Pose) -> Placed {
        let mut world = Vertices::new();
        let (mut lo, mut hi) = match self.vertices.first() {
            Some(v) => (pose.transform(*v), pose.transform(*v)),
            None => (pose.position, pose.position),
        };
        for v in &self.vertices {
            let w = pose.transform(*v);
            lo = lo.inf(&w);
            hi = hi.sup(&w);
            let _ = world.push(w);
        }
        Placed {
            vertices: world,
            center: pose.position,
            radius: self.radius,
            lo,
            hi,
        }
    }
}

/// A footprint placed in the world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    vertices: Vertices,
    center: Vec2,
    radius: f64,
    /// Lower corner of the axis-aligned box around the vertices.
    lo: Vec2,
    /// Upper corner of that box.
    hi: Vec2,
}

impl Placed {
    /// World-frame vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }
}

/// True when some edge of `a` separates `a` from `b` (the separating axis test).
fn separated_by_edges_of(a: &[Vec2], b: &[Vec2]) -> bool {
    let n = a.len();
    (0..n).any(|i| {
        let p = a[i];
        let e = a[(i + 1) % n] - p;
        // `a` is counter-clockwise: its interior lies left of every edge, so the edge
        // separates when all of `b` lies on or right of it.
        b.iter().all(|q| cross(e, q - p) <= 0.0)
    })
}

/// True when the two placed polygons share interior points.
pub fn overlaps(a: &Placed, b: &Placed) -> bool {
    let d = (a.center - b.center).norm();
    if d > a.radius + b.radius {
        return false;
    }
    !(separated_by_edges_of(&a.vertices, &b.vertices)
        || separated_by_edges_of(&b.vertices, &a.vertices))
}

/// Smallest distance between the boundaries: over the vertices of each against the edges
/// of the other, compared squared and rooted once (the root is monotone, so the value is
/// the same as the smallest root).
fn boundary_distance(a: &[Vec2], b: &[Vec2]) -> f64 {
    let mut best = f64::INFINITY;
    for (pts, poly) in [(a, b), (b, a)] {
        let n = poly.len();
        for p in pts {
            for i in 0..n {
                best = best.min(point_segment_distance_squared(
                    *p,
                    poly[i],
                    poly[(i + 1) % n],
                ));
            }
        }
    }
    libm::sqrt(best)
}

/// Relative slack of the box tests of [`clearance_below`]: a box settles a pair only when
/// it is farther than this beyond the threshold, so that rounding can never drop the pair
/// that attains the minimum.
const BOX_SLACK: f64 = 1e-9;

/// Squared distance from `p` to the box `[lo, hi]` (0 inside).
fn box_distance_squared(p: Vec2, lo: Vec2, hi: Vec2) -> f64 {
    let dx = (lo.x - p.x).max(p.x - hi.x).max(0.0);
    let dy = (lo.y - p.y).max(p.y - hi.y).max(0.0);
    dx * dx + dy * dy
}

/// [`clearance`] where only values under `below` matter: exactly `clearance(a, b)` when
/// that is below `below`, else `below`. Cheaper than [`clearance`] for pairs that are not
/// that close: the two placed boxes settle a pair whose boxes are farther apart, and a
/// vertex farther from the other's box than the nearest edge found so far is not measured
/// against its edges (boxes are tested with a relative slack of 1e-9, so the value is the
/// very one [`clearance`] gives).
pub fn clearance_below(a: &Placed, b: &Placed, below: f64) -> f64 {
    if below <= 0.0 {
        return below;
    }
    let gx = (a.lo.x - b.hi.x).max(b.lo.x - a.hi.x).max(0.0);
    let gy = (a.lo.y - b.hi.y).max(b.lo.y - a.hi.y).max(0.0);
    let limit = below * below * (1.0 + BOX_SLACK);
    if gx * gx + gy * gy > limit {
        return below;
    }
    if overlaps(a, b) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for (pts, poly) in [(a, b), (b, a)] {
        let n = poly.vertices.len();
        let v = &poly.vertices;
        for p in pts.vertices.iter() {
            if box_distance_squared(*p, poly.lo, poly.hi) > best.min(limit) * (1.0 + BOX_SLACK) {
                continue;
            }
            for i in 0..n {
                best = best.min(point_segment_distance_squared(*p, v[i], v[(i + 1) % n]));
            }
        }
    }
    let d = libm::sqrt(best);
    if d < below {
        d
    } else {
        below
    }
}

/// Distance between two placed footprints: 0 when they overlap.
pub fn clearance(a: &Placed, b: &Placed) -> f64 {
    if overlaps(a, b) {
        return 0.0;
    }
    boundary_distance(&a.vertices, &b.vertices)
}

/// The collision test of eq. 11 with a margin: true when the footprints overlap or come
/// closer than `margin` metres.
pub fn collides(a: &Placed, b: &Placed, margin: f64) -> bool {
    let d = (a.center - b.center).norm();
    if d - a.radius - b.radius >= margin {
        return false;
    }
    if overlaps(a, b) {
        return true;
    }
    margin > 0.0 && boundary_distance(&a.vertices, &b.vertices) < margin
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::point_segment_distance;

    fn at(x: f64, y: f64, heading: f64) -> Pose {
        Pose::new(vec2(x, y), heading)
    }

    #[test]
    fn rectangles_hand_computed_clearance() {
        let f = Footprint::rectangle(2.0, 1.0).unwrap();
        let a = f.place(&at(0.0, 0.0, 0.0));
        let b = f.place(&at(3.0, 0.0, 0.0));
        assert!((clearance(&a, &b) - 1.0).abs() < 1e-12);
        assert!(!collides(&a, &b, 0.99));
        assert!(collides(&a, &b, 1.01));
        // Rotated 90 degrees: the half-length along x is now 0.5.
        let c = f.place(&at(2.0, 0.0, PI / 2.0));
        assert!((clearance(&a, &c) - 0.5).abs() < 1e-12);
        let d = f.place(&at(1.5, 0.2, 0.3));
        assert!(overlaps(&a, &d));
        assert_eq!(clearance(&a, &d), 0.0);
        assert!(collides(&a, &d, 0.0));
    }

    #[test]
    fn clearance_below_is_the_clearance_under_the_threshold_and_the_threshold_above() {
        // Random pairs of three shapes (one a circle polygon) at random poses in a 3 m
        // square, random thresholds (crate::test_rng).
        let mut next = crate::test_rng::uniform(0x2545_F491_4F6C_DD1Du64);
        let shapes = [
            Footprint::rectangle(0.4, 0.3).unwrap(),
            Footprint::circle(0.35).unwrap(),
            Footprint::rectangle(1.5, 0.2).unwrap(),
        ];
        let (mut under, mut over) = (0, 0);
        for k in 0..20_000 {
            let mut place =
                |f: &Footprint| f.place(&at(3.0 * next(), 3.0 * next(), (next() - 0.5) * 2.0 * PI));
            let a = place(&shapes[k % 3]);
            let b = place(&shapes[(k / 3) % 3]);
            let below = 2.0 * next();
            let c = clearance(&a, &b);
            let got = clearance_below(&a, &b, below);
            if c < below {
                // The very value, not an approximation.
                assert_eq!(got, c, "pair {k}");
                under += 1;
            } else {
                assert_eq!(got, below, "pair {k}");
                over += 1;
            }
        }
        assert!(under > 2000 && over > 2000, "{under} / {over}");
        // Touching pairs and thresholds at or below zero.
        let f = &shapes[0];
        let (a, b) = (f.place(&at(0.0, 0.0, 0.0)), f.place(&at(0.3, 0.0, 0.4)));
        assert_eq!(clearance_below(&a, &b, 0.5), 0.0);
        assert_eq!(clearance_below(&a, &b, 0.0), 0.0);
        assert_eq!(clearance_below(&a, &b, -1.0), -1.0);
    }

    #[test]
    fn circle_polygon_contains_circle() {
        let f = Footprint::circle(0.5).unwrap();
        assert_eq!(f.vertices().len(), CIRCLE_SIDES);
        // Every edge is at distance >= radius from the centre.
        let v = f.vertices();
        for i in 0..v.len() {
            let d = point_segment_distance(Vec2::zeros(), v[i], v[(i + 1) % v.len()]);
            assert!(d >= 0.5 - 1e-12);
        }
        // Two such polygons 1.2 m apart along x face each other vertex to vertex.
        let a = f.place(&at(0.0, 0.0, 0.0));
        let b = f.place(&at(1.2, 0.0, 0.0));
        let r = 0.5 / libm::cos(PI / CIRCLE_SIDES as f64);
        assert!((clearance(&a, &b) - (1.2 - 2.0 * r)).abs() < 1e-9);
    }

    #[test]
    fn polygon_winding_and_convexity() {
        let cw = [
            vec2(0.0, 0.0),
            vec2(0.0, 1.0),
            vec2(1.0, 1.0),
            vec2(1.0, 0.0),
        ];
        let f = Footprint::polygon(&cw).unwrap();
        let v = f.vertices();
        let area2: f64 = (0..4).map(|i| cross(v[i], v[(i + 1) % 4])).sum();
        assert!(area2 > 0.0);
        let dent = [
            vec2(0.0, 0.0),
            vec2(2.0, 0.0),
            vec2(1.0, 0.5),
            vec2(2.0, 2.0),
            vec2(0.0, 2.0),
        ];
        assert!(matches!(
            Footprint::polygon(&dent),
            Err(FootprintError::NotConvex { .. })
        ));
        assert_eq!(
            Footprint::rectangle(0.0, 1.0),
            Err(FootprintError::NonPositive)
        );
        assert_eq!(Footprint::circle(f64::NAN), Err(FootprintError::NonFinite));
    }

    #[test]
    fn crossing_rectangles_overlap_without_shared_vertices() {
        // A plus sign: neither polygon has a vertex inside the other.
        let long = Footprint::rectangle(4.0, 0.5).unwrap();
        let a = long.place(&at(0.0, 0.0, 0.0));
        let b = long.place(&at(0.0, 0.0, PI / 2.0));
        assert!(overlaps(&a, &b));
    }
}
