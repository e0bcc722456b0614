//! The coordination space: one arc length per robot, with the collision region and the
//! forbidden region (U_rep > U_max) removed.
//!
//! Collision checks between check points are made safe by inflation (the paper's
//! Remark 1): an edge is checked at points where no robot has moved more than `step`
//! along its path since the last one, so every state on the edge is within `step / 2` of a
//! checked state for every robot at once. A body point at distance `R` from the path point
//! of a robot whose path curvature is at most `K` moves at most `(1 + R K)` metres per metre
//! of path, so each checked state must keep `margin + inflation_i + inflation_j` between
//! robots `i` and `j`, with `inflation_i = step / 2 * (1 + R_i K_i)`. Then the whole
//! continuous schedule keeps at least `margin`.
//!
//! A space is made of its parts ([`Space::from_parts`]) and knows nothing of scenario
//! files: [`Space::new`], the space of a checked scenario, is defined beside the scenario
//! in [`crate::io::scenario`], which depends on this module and not the other way round.

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::{collides, Footprint};
use paracord_shared::geometry::Pose;
use paracord_shared::path::Path;
use paracord_shared::safety::SafetyParams;
use paracord_shared::safety::{pair_distance, EstimatedPath};
use paracord_shared::MAX_ROBOTS;

use std::sync::Arc;

pub mod pairs;

use pairs::PairTables;

/// Per-robot inflation that covers motion between check points `step` apart.
pub fn inflation(paths: &[Path], footprints: &[Footprint], step: f64) -> Vec<f64> {
    paths
        .iter()
        .zip(footprints)
        .map(|(p, f)| 0.5 * step * (1.0 + f.radius() * p.max_abs_curvature()))
        .collect()
}

/// Cost and risk of moving along a straight segment of the coordination space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeCost {
    /// `L_m` (eq. 17): the time the slowest-to-finish robot needs at top speed, s.
    pub motion: f64,
    /// `L_s` (eq. 14 without mu) when travelled from the first state to the second.
    pub safety_forward: f64,
    /// `L_s` when travelled the other way (only rising potential counts).
    pub safety_backward: f64,
    /// Largest `U_rep` at the check points.
    pub max_potential: f64,
}

impl EdgeCost {
    /// Adds one piece of length `de` along which the potential goes from `from` to `to`.
    fn add_step(&mut self, from: f64, to: f64, de: f64) {
        let trapezoid = 0.5 * (to + from) * de;
        if to > from {
            self.safety_forward += trapezoid;
        } else if to < from {
            self.safety_backward += trapezoid;
        }
        self.max_potential = self.max_potential.max(to);
    }
}

/// Every how many check points the coarse pass of a table edge check looks.
const COARSE: usize = 8;

/// Euclidean distance between two states.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (y - x) * (y - x))
        .sum::<f64>()
        .sqrt()
}

/// The coordination space of a scenario.
#[derive(Clone, Debug)]
pub struct Space {
    /// Each robot's path.
    pub paths: Vec<Path>,
    /// Each robot's footprint.
    pub footprints: Vec<Footprint>,
    /// Top speeds, m/s.
    pub max_speeds: Vec<f64>,
    /// Path lengths, m.
    pub lengths: Vec<f64>,
    /// Per-robot inflation of the collision test, m (see the module docs).
    pub inflation: Vec<f64>,
    /// Clearance margin the plan keeps, m: the scenario's margin plus its
    /// `clearance_allowance`.
    pub margin: f64,
    /// The margin the schedule claims, m: `margin` less the scenario's
    /// `clearance_allowance`.
    pub claimed_margin: f64,
    /// Safety map parameters.
    pub safety: SafetyParams,
    /// Largest motion of one robot between checks, m.
    pub step: f64,
    /// Pairwise tables that [`Space::check_edge`] uses when present (see [`Space::with_tables`]).
    pub tables: Option<Arc<PairTables>>,
}

impl Space {
    /// The same space with pairwise tables ([`pairs`]): [`Space::check_edge`] then
    /// checks grid points `step / 2` apart from the tables instead of evaluating every pair
    /// at every check point. The inflation is unchanged (the module docs of
    /// [`pairs`] say why it still covers the edge).
    pub fn with_tables(mut self) -> Space {
        self.tables = Some(Arc::new(PairTables::new(
            self.fleet(),
            &self.inflation,
            self.margin,
            self.safety,
            self.step,
        )));
        self
    }

    /// The space of robots given part by part (as read back from a schedule file).
    pub fn from_parts(
        paths: Vec<Path>,
        footprints: Vec<Footprint>,
        max_speeds: Vec<f64>,
        margin: f64,
        safety: SafetyParams,
        step: f64,
    ) -> Space {
        let inflation = inflation(&paths, &footprints, step);
        Space {
            lengths: paths.iter().map(|p| p.length()).collect(),
            max_speeds,
            paths,
            footprints,
            inflation,
            margin,
            claimed_margin: margin,
            safety,
            step,
            tables: None,
        }
    }

    /// The space of robots `i` and `j` alone (for pairwise projections).
    pub fn pair(&self, i: usize, j: usize) -> Space {
        Space::from_parts(
            vec![self.paths[i].clone(), self.paths[j].clone()],
            vec![self.footprints[i].clone(), self.footprints[j].clone()],
            vec![self.max_speeds[i], self.max_speeds[j]],
            self.margin,
            self.safety,
            self.step,
        )
    }

    /// Number of robots (the dimension of the space).
    pub fn dim(&self) -> usize {
        self.paths.len()
    }

    /// The shared-crate view of the robots.
    pub fn fleet(&self) -> Fleet<'_> {
        Fleet {
            paths: &self.paths,
            footprints: &self.footprints,
        }
    }

    /// The start state (every robot at the start of its path).
    pub fn start(&self) -> Vec<f64> {
        vec![0.0; self.dim()]
    }

    /// The goal state (every robot at the end of its path).
    pub fn goal(&self) -> Vec<f64> {
        self.lengths.clone()
    }

    /// `U_rep` at a state.
    pub fn potential(&self, s: &[f64]) -> f64 {
        self.safety.potential(self.scan(s, false, true).1)
    }

    /// True when no pair collides under the inflated test.
    pub fn collision_free(&self, s: &[f64]) -> bool {
        !self.scan(s, true, false).0
    }

    /// A state usable by the planner: collision-free and not forbidden. Returns its
    /// potential when usable.
    pub fn usable(&self, s: &[f64]) -> Option<f64> {
        let (collides, d) = self.scan(s, true, true);
        if collides {
            return None;
        }
        let u = self.safety.potential(d);
        (u <= self.safety.u_max).then_some(u)
    }

    /// The exact tests of a state, pair by pair, but only of the pairs that can matter:
    /// whether some pair collides under the inflated test (with `collisions`), and the
    /// smallest `d_eij` of the pairs whose positions are within `d*` (with `potential`;
    /// infinite when there is none). The answers are those of [`Fleet::first_collision`]
    /// and of [`Fleet::risk`]'s potential (a pair farther apart than `d*` has none:
    /// `d_eij` is never shorter than the straight distance), but pairs are found by a sweep
    /// along x, so a large fleet costs about its size rather than its number of pairs.
    fn scan(&self, s: &[f64], collisions: bool, potential: bool) -> (bool, f64) {
        let m = self.dim().min(s.len()).min(MAX_ROBOTS);
        let mut poses: heapless::Vec<(Pose, f64), MAX_ROBOTS> = heapless::Vec::new();
        let mut radius = 0.0f64;
        let mut inflation = 0.0f64;
        for (((path, fp), infl), &si) in self
            .paths
            .iter()
            .zip(&self.footprints)
            .zip(&self.inflation)
            .zip(s)
            .take(m)
        {
            // m <= MAX_ROBOTS: the push cannot fail.
            let _ = poses.push(path.pose_and_curvature(si));
            radius = radius.max(fp.radius());
            inflation = inflation.max(*infl);
        }
        let mut reach = 0.0f64;
        if collisions {
            reach = reach.max(2.0 * (radius + inflation) + self.margin);
        }
        if potential {
            reach = reach.max(self.safety.d_star);
        }
        // Slack for rounding: a pair is skipped only when clearly out of reach.
        let reach = reach * (1.0 + 1e-9) + 1e-12;
        const _: () = assert!(MAX_ROBOTS <= 256, "robot indices are sorted as u8");
        let mut order = [0u8; MAX_ROBOTS];
        for (k, o) in order[..m].iter_mut().enumerate() {
            *o = k as u8;
        }
        let x = |k: u8| poses[k as usize].0.position.x;
        order[..m].sort_unstable_by(|&a, &b| x(a).total_cmp(&x(b)));
        let mut d_min = f64::INFINITY;
        for a in 0..m {
            let i = order[a] as usize;
            let (pi, ki) = &poses[i];
            for &o in &order[a + 1..m] {
                let j = o as usize;
                let (pj, kj) = &poses[j];
                if pj.position.x - pi.position.x > reach {
                    break;
                }
                let (i, j, pi, ki, pj, kj) = if i < j {
                    (i, j, pi, ki, pj, kj)
                } else {
                    (j, i, pj, kj, pi, ki)
                };
                let straight = (pi.position - pj.position).norm();
                if collisions {
                    let need = self.margin + self.inflation[i] + self.inflation[j];
                    let bound =
                        straight - self.footprints[i].radius() - self.footprints[j].radius();
                    if bound < need
                        && collides(
                            &self.footprints[i].place(pi),
                            &self.footprints[j].place(pj),
                            need,
                        )
                    {
                        return (true, d_min);
                    }
                }
                if potential
                    && straight <= self.safety.d_star * (1.0 + 1e-9)
                    && straight < d_min * (1.0 + 1e-9)
                {
                    let d = pair_distance(
                        &EstimatedPath::at(pi, *ki),
                        pi.position,
                        &EstimatedPath::at(pj, *kj),
                        pj.position,
                    );
                    d_min = d_min.min(d);
                }
            }
        }
        (false, d_min)
    }

    /// For sampling: with tables, moves `x` to its nearest grid state and answers from the
    /// tables (the answer of [`Space::usable`] there, but for the `f32` rounding of `d_eij`
    /// right at `u_max`); without, [`Space::usable`].
    pub fn usable_on_grid(&self, x: &mut [f64]) -> Option<f64> {
        let Some(t) = &self.tables else {
            return self.usable(x);
        };
        let mut k = [0usize; MAX_ROBOTS];
        for (i, xi) in x.iter_mut().enumerate() {
            k[i] = t.snap(i, *xi);
            *xi = t.at(i, k[i]);
        }
        t.usable(&k[..x.len()])
    }

    /// `L_m` of eq. 17.
    pub fn motion_cost(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.max_speeds)
            .map(|((x, y), v)| (y - x).abs() / v)
            .fold(0.0, f64::max)
    }

    /// Number of pieces an edge is cut into so that no robot moves more than `step` in one.
    pub fn pieces(&self, a: &[f64], b: &[f64], step: f64) -> usize {
        let longest = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        ((longest / step).ceil() as usize).max(1)
    }

    /// Checks the straight edge from `a` to `b` (both usable, with potentials `ua`, `ub`)
    /// every `step` and returns its costs, or `None` when some check point collides or is
    /// forbidden.
    pub fn check_edge(&self, a: &[f64], ua: f64, b: &[f64], ub: f64) -> Option<EdgeCost> {
        match &self.tables {
            Some(t) => self.walk_edge_on(t, a, ua, b, ub),
            None => self.walk_edge(a, ua, b, ub, true),
        }
    }

    /// [`Space::check_edge`] on the pairwise tables: check points at most `h` apart in
    /// every coordinate, each rounded to its grid point.
    fn walk_edge_on(
        &self,
        t: &PairTables,
        a: &[f64],
        ua: f64,
        b: &[f64],
        ub: f64,
    ) -> Option<EdgeCost> {
        let m = self.dim();
        let n = self.pieces(a, b, t.spacing());
        let de = distance(a, b) / n as f64;
        let mut k = [0usize; MAX_ROBOTS];
        let snap_at = |j: usize, k: &mut [usize; MAX_ROBOTS]| {
            let f = j as f64 / n as f64;
            for i in 0..m {
                k[i] = t.snap(i, a[i] + (b[i] - a[i]) * f);
            }
        };
        // A coarse pass first: most rejected edges are rejected at a fraction of the cost.
        if n > 2 * COARSE {
            for j in (COARSE..n).step_by(COARSE) {
                snap_at(j, &mut k);
                t.usable(&k[..m])?;
            }
        }
        let mut cost = EdgeCost {
            motion: self.motion_cost(a, b),
            safety_forward: 0.0,
            safety_backward: 0.0,
            max_potential: ua.max(ub),
        };
        let mut prev = ua;
        for j in 1..=n {
            let u = if j == n {
                ub
            } else {
                snap_at(j, &mut k);
                t.usable(&k[..m])?
            };
            cost.add_step(prev, u, de);
            prev = u;
        }
        Some(cost)
    }

    /// The costs of the edge from `a` to `b` at the same check points as
    /// [`Space::check_edge`], without rejecting anything.
    pub fn edge_cost(&self, a: &[f64], b: &[f64]) -> EdgeCost {
        let (ua, ub) = (self.potential(a), self.potential(b));
        // With `require_usable == false` every check point yields a value.
        self.walk_edge(a, ua, b, ub, false).unwrap_or(EdgeCost {
            motion: self.motion_cost(a, b),
            safety_forward: f64::INFINITY,
            safety_backward: f64::INFINITY,
            max_potential: f64::INFINITY,
        })
    }

    fn walk_edge(
        &self,
        a: &[f64],
        ua: f64,
        b: &[f64],
        ub: f64,
        require_usable: bool,
    ) -> Option<EdgeCost> {
        let m = self.dim();
        let n = self.pieces(a, b, self.step);
        let de = distance(a, b) / n as f64;
        let mut x = [0.0f64; MAX_ROBOTS];
        let mut prev = ua;
        let mut cost = EdgeCost {
            motion: self.motion_cost(a, b),
            safety_forward: 0.0,
            safety_backward: 0.0,
            max_potential: ua.max(ub),
        };
        for j in 1..=n {
            let u = if j == n {
                ub
            } else {
                let f = j as f64 / n as f64;
                for i in 0..m {
                    x[i] = a[i] + (b[i] - a[i]) * f;
                }
                if require_usable {
                    self.usable(&x[..m])?
                } else {
                    self.potential(&x[..m])
                }
            };
            cost.add_step(prev, u, de);
            prev = u;
        }
        Some(cost)
    }
}

/// Spaces whose answers are known, for the unit tests of this module and of those built
/// on it.
#[cfg(test)]
pub(crate) mod fixtures {
    use paracord_shared::footprint::Footprint;
    use paracord_shared::path::{point, straight};
    use paracord_shared::safety::SafetyParams;

    use super::Space;

    /// The robots' disc radius, m.
    pub const RADIUS: f64 = 0.3;
    /// The check step, m.
    pub const STEP: f64 = 0.05;

    /// The default safety map (eta 1, d* 1 m, u_max 10).
    pub fn safety() -> SafetyParams {
        SafetyParams::new(1.0, 1.0, 10.0).unwrap()
    }

    /// Robots with discs of [`RADIUS`] on the straight paths `from -> to`, no margin.
    pub fn lines(ends: &[([f64; 2], [f64; 2])], speeds: &[f64]) -> Space {
        let paths = ends
            .iter()
            .map(|(a, b)| straight(point(a[0], a[1]), point(b[0], b[1])).unwrap())
            .collect();
        let footprints = ends
            .iter()
            .map(|_| Footprint::circle(RADIUS).unwrap())
            .collect();
        Space::from_parts(paths, footprints, speeds.to_vec(), 0.0, safety(), STEP)
    }

    /// Two robots whose 10 m paths cross at right angles at both midpoints (the origin): A
    /// from (-5, 0) to (5, 0), B from (0, -5) to (0, 5).
    pub fn crossing(speeds: [f64; 2]) -> Space {
        lines(
            &[([-5.0, 0.0], [5.0, 0.0]), ([0.0, -5.0], [0.0, 5.0])],
            &speeds,
        )
    }

    /// Two robots on parallel 10 m paths 100 m apart: nothing to avoid.
    pub fn apart(speeds: [f64; 2]) -> Space {
        lines(
            &[([0.0, 0.0], [10.0, 0.0]), ([0.0, 100.0], [10.0, 100.0])],
            &speeds,
        )
    }
}

#[cfg(test)]
mod tests {
    use paracord_shared::footprint::{Footprint, CIRCLE_SIDES};
    use paracord_shared::geometry::vec2;
    use paracord_shared::path::PathBuilder;

    use super::fixtures::{self, RADIUS, STEP};
    use super::*;

    /// The distance between the robots' centres in the crossing space at `s`.
    fn centres(s: &[f64]) -> f64 {
        (s[0] - 5.0).hypot(s[1] - 5.0)
    }

    #[test]
    fn the_sweep_answers_as_every_pair_does() {
        // Crowded fleets of mixed footprints on lines and arcs (inflation from curvature),
        // at random states: the sweep over x must give exactly the answers of the fleet's
        // all-pairs tests, collisions and potentials both.
        use rand_core::{Rng, SeedableRng};
        let mut gen = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut rng = || (gen.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut collisions = 0;
        let mut potentials = 0;
        for m in [2, 5, 17, 40] {
            let mut paths = Vec::new();
            let mut footprints = Vec::new();
            for k in 0..m {
                let (x, y) = (6.0 * rng() - 3.0, 6.0 * rng() - 3.0);
                let heading = 6.3 * rng();
                let mut b = PathBuilder::new(vec2(x, y), heading)
                    .line(1.0 + 3.0 * rng())
                    .unwrap();
                if k % 2 == 0 {
                    b = b.arc(0.5 + rng(), 1.5 * rng() - 0.75).unwrap();
                }
                paths.push(b.build().unwrap());
                footprints.push(if k % 3 == 0 {
                    Footprint::rectangle(0.5 + 0.4 * rng(), 0.4).unwrap()
                } else {
                    Footprint::circle(0.1 + 0.3 * rng()).unwrap()
                });
            }
            let space = Space::from_parts(
                paths,
                footprints,
                vec![1.0; m],
                0.05,
                SafetyParams::new(1.0, 1.5, 2.0).unwrap(),
                STEP,
            );
            let fleet = space.fleet();
            for _ in 0..400 {
                let s: Vec<f64> = (0..m).map(|i| space.lengths[i] * rng()).collect();
                let free = fleet
                    .first_collision(&s, space.margin, &space.inflation)
                    .is_none();
                let u = fleet.risk(&s, &space.safety).potential;
                assert_eq!(space.collision_free(&s), free, "{s:?}");
                assert_eq!(space.potential(&s), u, "{s:?}");
                let usable = (free && u <= space.safety.u_max).then_some(u);
                assert_eq!(space.usable(&s), usable, "{s:?}");
                collisions += usize::from(!free);
                potentials += usize::from(u > 0.0 && free);
            }
        }
        // The states reached both branches.
        assert!(
            collisions > 100 && potentials > 100,
            "{collisions} {potentials}"
        );
    }

    #[test]
    fn crossing_lines_collide_only_where_both_are_near_the_crossing() {
        let space = fixtures::crossing([1.0, 1.0]);
        // Straight paths: the inflation is half a step, whatever the footprint.
        assert_eq!(space.inflation, vec![STEP / 2.0; 2]);
        let need = STEP;
        // The 16-gon holds the disc and lies within its corners' circle, so states collide
        // when the discs come closer than `need` and are free when the corner circles stay
        // `need` apart.
        let corner = RADIUS / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
        let (mut colliding, mut free) = (0, 0);
        for a in 0..=200 {
            for b in 0..=200 {
                let s = [a as f64 * 0.05, b as f64 * 0.05];
                let d = centres(&s);
                let ok = space.collision_free(&s);
                if d < 2.0 * RADIUS + need - 1e-9 {
                    assert!(!ok, "{s:?} ({d} m apart) is free");
                    colliding += 1;
                } else if d >= 2.0 * corner + need {
                    assert!(ok, "{s:?} ({d} m apart) collides");
                    free += 1;
                }
            }
        }
        assert!(colliding > 100 && free > 30_000, "{colliding} {free}");
        // The crossing itself, and the robot that went first past it.
        assert!(!space.collision_free(&[5.0, 5.0]));
        assert!(space.collision_free(&[10.0, 5.0]));
        assert!(space.usable(&[5.0, 5.0]).is_none());
    }

    #[test]
    fn inflation_grows_with_the_curvature_and_the_footprint() {
        // A quarter circle of radius 2: curvature 0.5.
        let arc = PathBuilder::new(vec2(0.0, 0.0), 0.0)
            .arc(2.0, std::f64::consts::FRAC_PI_2)
            .unwrap()
            .build()
            .unwrap();
        let fp = Footprint::rectangle(0.8, 0.6).unwrap();
        let r = fp.radius();
        assert!((r - 0.5).abs() < 1e-12, "half the diagonal: {r}");
        let infl = inflation(&[arc], &[fp], 0.1);
        assert!(
            (infl[0] - 0.05 * (1.0 + 0.5 * 0.5)).abs() < 1e-12,
            "{infl:?}"
        );
    }

    #[test]
    fn motion_cost_is_the_time_of_the_slowest_to_finish_robot() {
        let space = fixtures::crossing([1.0, 2.0]);
        assert_eq!(space.motion_cost(&[0.0, 0.0], &[3.0, 4.0]), 3.0);
        assert_eq!(space.motion_cost(&[0.0, 0.0], &[1.0, 4.0]), 2.0);
        assert_eq!(space.motion_cost(&[3.0, 4.0], &[0.0, 0.0]), 3.0);
        // Pieces: no robot moves more than the step in one.
        assert_eq!(space.pieces(&[0.0, 0.0], &[1.0, 0.5], 0.1), 10);
        assert_eq!(space.pieces(&[0.0, 0.0], &[0.0, 0.0], 0.1), 1);
    }

    #[test]
    fn edge_checks_refuse_the_crossing_and_pass_around_it() {
        for space in [
            fixtures::crossing([1.0, 2.0]),
            fixtures::crossing([1.0, 2.0]).with_tables(),
        ] {
            let u = |s: &[f64]| space.usable(s).unwrap();
            let (start, goal) = (space.start(), space.goal());
            // Together along the diagonal: both at the crossing half way.
            assert_eq!(space.check_edge(&start, u(&start), &goal, u(&goal)), None);
            // A drives first, then B.
            let corner = [10.0, 0.0];
            let first = space.check_edge(&start, u(&start), &corner, u(&corner));
            let second = space.check_edge(&corner, u(&corner), &goal, u(&goal));
            let (first, second) = (first.unwrap(), second.unwrap());
            assert_eq!((first.motion, second.motion), (10.0, 5.0));
            for c in [first, second] {
                assert!(c.safety_forward >= 0.0 && c.safety_backward >= 0.0, "{c:?}");
                assert!(c.max_potential <= space.safety.u_max, "{c:?}");
            }
            // B waits until A is 0.7 m past the crossing, then both drive: free. Had A only
            // reached 0.5 m past it, B's disc would touch A's.
            let (a, b) = ([5.7, 0.0], [5.7, 10.0]);
            let c = space.check_edge(&a, u(&a), &b, u(&b));
            assert!(c.is_some());
            let (a, b) = ([5.5, 0.0], [5.5, 10.0]);
            assert!(space.check_edge(&a, u(&a), &b, u(&b)).is_none());
        }
    }

    #[test]
    fn edge_cost_is_the_checked_cost_where_the_edge_is_free() {
        let space = fixtures::crossing([1.0, 1.0]);
        // A drives past B, which waits 0.9 m short of the crossing: the potential rises and
        // falls, with no collision.
        let (a, b) = ([0.0, 4.1], [10.0, 4.1]);
        let (ua, ub) = (space.potential(&a), space.potential(&b));
        let checked = space.check_edge(&a, ua, &b, ub).expect("a free edge");
        assert_eq!(space.edge_cost(&a, &b), checked);
        assert!(checked.safety_forward > 0.0, "{checked:?}");
        assert!(checked.safety_backward > 0.0, "{checked:?}");
        assert!(checked.max_potential > 0.0, "{checked:?}");
        // Backwards, the rising and falling parts swap.
        let back = space.edge_cost(&b, &a);
        assert!((back.safety_forward - checked.safety_backward).abs() < 1e-9);
        // Through the collision: the cost of every check point, no refusal.
        let through = space.edge_cost(&space.start(), &space.goal());
        assert_eq!(through.motion, 10.0);
        assert!(through.max_potential > space.safety.u_max, "{through:?}");
    }
}
