//! Routes on a route map: the shortest drive between two nodes along the lanes, with its
//! corners rounded, as a path a robot follows.
//!
//! The search runs over lanes (a state is the lane a robot is on, so the cost of a corner
//! and which corners are allowed depend on both lanes at it): Dijkstra's, its ties broken
//! by lane index, so the same map always gives the same route. A corner between lane `a`
//! into node `n` and lane `b` out of it is taken when `b` does not turn back onto `a`,
//! `n` is not a station (robots park there), and the arc of `corner_radius` fits: its
//! tangent length `r tan(phi / 2)` at most half of each lane (all of it when the lane's
//! other end is a station, where routes start and end straight). A route's length is
//! exact: each corner shortens the two straight lines by the tangent lengths and adds the
//! arc `r phi`.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::fmt;

use paracord_shared::geometry::{wrap_angle, Vec2};
use paracord_shared::path::{Path, PathError};

use super::RouteMap;

/// Turns closer than this to a half turn count as turning back, radians.
const TURN_BACK: f64 = 1e-3;

/// A route between two nodes.
#[derive(Debug, Clone)]
pub struct Route {
    /// The lanes in order.
    pub lanes: Vec<usize>,
    /// The nodes in order, both ends included.
    pub nodes: Vec<usize>,
    /// The path through the nodes, its corners rounded.
    pub path: Path,
}

impl Route {
    /// The direction the route leaves its first node in, radians.
    pub fn start_heading(&self) -> f64 {
        self.path.pose(0.0).heading
    }

    /// The direction it reaches its last node in, radians.
    pub fn end_heading(&self) -> f64 {
        self.path.pose(self.path.length()).heading
    }
}

/// Why there is no route.
#[derive(Debug, Clone, PartialEq)]
pub enum RouteError {
    /// No sequence of lanes and allowed corners joins the two nodes.
    NoRoute,
    /// The route's path cannot be built (more segments than a path holds).
    Path(PathError),
}

impl fmt::Display for RouteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RouteError::NoRoute => write!(
                f,
                "no sequence of lanes joins them (lanes are one way unless given as between; \
                 routes do not pass through stations)"
            ),
            RouteError::Path(e) => write!(f, "the route's path cannot be built: {e}"),
        }
    }
}

impl std::error::Error for RouteError {}

/// A cost in the search's heap, ordered by `f64::total_cmp`.
#[derive(Clone, Copy, PartialEq)]
struct Cost(f64);

impl Eq for Cost {}

impl PartialOrd for Cost {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cost {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl RouteMap {
    /// How much a robot turns from lane `a` onto lane `b`, radians (signed, left positive).
    fn turn(&self, a: usize, b: usize) -> f64 {
        wrap_angle(self.heading(b) - self.heading(a))
    }

    /// How much of lane `k` a corner at its node `node` may take, m.
    fn room(&self, k: usize, node: usize) -> f64 {
        let l = &self.lanes[k];
        let other = if l.from == node { l.to } else { l.from };
        if self.nodes[other].station {
            l.length
        } else {
            l.length / 2.0
        }
    }

    /// The tangent length of the arc of the corner from lane `a` onto lane `b`, m.
    fn tangent(&self, a: usize, b: usize) -> f64 {
        self.corner_radius * (self.turn(a, b).abs() / 2.0).tan()
    }

    /// Whether a route may go from lane `a` onto lane `b` (`b` leaves where `a` arrives).
    pub fn corner_allowed(&self, a: usize, b: usize) -> bool {
        let (la, lb) = (&self.lanes[a], &self.lanes[b]);
        let node = la.to;
        if lb.from != node || lb.to == la.from || self.nodes[node].station {
            return false;
        }
        let phi = self.turn(a, b).abs();
        if phi > std::f64::consts::PI - TURN_BACK {
            return false;
        }
        let t = self.tangent(a, b);
        t <= self.room(a, node) + 1e-9 && t <= self.room(b, node) + 1e-9
    }

    /// Corners between lanes that no route takes because their arcs do not fit, as
    /// `"at N from A to B: needs X m of each lane"`.
    pub fn sharp_corners(&self) -> Vec<String> {
        let mut out = Vec::new();
        for a in 0..self.lanes.len() {
            for b in 0..self.lanes.len() {
                let (la, lb) = (&self.lanes[a], &self.lanes[b]);
                let node = la.to;
                if lb.from != node || lb.to == la.from || self.nodes[node].station {
                    continue;
                }
                if !self.corner_allowed(a, b) {
                    out.push(format!(
                        "at {} from {} to {}: needs {:.2} m of each lane",
                        self.nodes[node].name,
                        self.nodes[la.from].name,
                        self.nodes[lb.to].name,
                        self.tangent(a, b)
                    ));
                }
            }
        }
        out
    }

    /// What the corner from lane `a` onto `b` takes off the route's length: the two
    /// tangent lengths less the arc, m.
    fn saving(&self, a: usize, b: usize) -> f64 {
        let phi = self.turn(a, b).abs();
        if phi < 1e-9 {
            return 0.0;
        }
        2.0 * self.tangent(a, b) - self.corner_radius * phi
    }

    /// The shortest route from node `from` to node `to` (`from != to`).
    pub fn route(&self, from: usize, to: usize) -> Result<Route, RouteError> {
        let n = self.lanes.len();
        let mut best = vec![f64::INFINITY; n];
        let mut previous: Vec<Option<usize>> = vec![None; n];
        let mut heap = BinaryHeap::new();
        for (k, l) in self.lanes.iter().enumerate() {
            if l.from == from {
                best[k] = l.length;
                heap.push(Reverse((Cost(l.length), k)));
            }
        }
        let mut last = None;
        while let Some(Reverse((Cost(cost), a))) = heap.pop() {
            if cost > best[a] {
                continue;
            }
            let node = self.lanes[a].to;
            if node == to {
                last = Some(a);
                break;
            }
            for b in 0..n {
                if self.lanes[b].from != node || !self.corner_allowed(a, b) {
                    continue;
                }
                let next = cost + self.lanes[b].length - self.saving(a, b);
                if next < best[b] {
                    best[b] = next;
                    previous[b] = Some(a);
                    heap.push(Reverse((Cost(next), b)));
                }
            }
        }
        let mut k = last.ok_or(RouteError::NoRoute)?;
        let mut lanes = vec![k];
        while let Some(p) = previous[k] {
            lanes.push(p);
            k = p;
        }
        lanes.reverse();
        let mut nodes = vec![from];
        nodes.extend(lanes.iter().map(|&k| self.lanes[k].to));
        let points: Vec<Vec2> = nodes.iter().map(|&i| self.nodes[i].at).collect();
        let path = Path::from_waypoints(&points, self.corner_radius).map_err(RouteError::Path)?;
        Ok(Route { lanes, nodes, path })
    }
}
