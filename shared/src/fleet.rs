//! Whole-fleet queries on a coordination state: collision, clearance and risk.
//!
//! A coordination state is one arc length per robot (`s[i]` on `paths[i]`). A state
//! collides exactly when some pair of robots does, and `d_e` is a minimum over pairs, so
//! every query here is a loop over pairs of the same pairwise functions. Nothing allocates;
//! the planner and the executor call these same functions.

use crate::footprint::{clearance_below, collides, Footprint, Placed};
use crate::geometry::Pose;
use crate::path::Path;
use crate::safety::{pair_distance, EstimatedPath, SafetyParams};
use crate::MAX_ROBOTS;

/// Relative slack of the pruning tests of [`Fleet::closest_among`].
const SWEEP_SLACK: f64 = 1e-9;

/// The robots' geometry: one path and one footprint per robot, in robot order.
#[derive(Clone, Copy, Debug)]
pub struct Fleet<'a> {
    /// Each robot's path.
    pub paths: &'a [Path],
    /// Each robot's footprint.
    pub footprints: &'a [Footprint],
}

/// The riskiest pair at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Risk {
    /// `U_rep` at the state (eq. 9 of `d_e`).
    pub potential: f64,
    /// `d_e`, the minimum over pairs of `d_eij`, metres (infinite when no pair can meet).
    pub distance: f64,
    /// The pair that attains `d_e`, if any.
    pub pair: Option<(usize, usize)>,
}

/// The closest pair at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Smallest distance between two footprints, metres (0 when some pair overlaps).
    pub clearance: f64,
    /// The pair that attains it, if there are at least two robots.
    pub pair: Option<(usize, usize)>,
}

impl<'a> Fleet<'a> {
    /// Number of robots.
    pub fn len(&self) -> usize {
        self.paths.len().min(self.footprints.len()).min(MAX_ROBOTS)
    }

    /// True for an empty fleet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn poses(&self, s: &[f64]) -> heapless::Vec<Pose, MAX_ROBOTS> {
        let mut out = heapless::Vec::new();
        for (path, &si) in self.paths.iter().zip(s).take(self.len()) {
            let _ = out.push(path.pose(si));
        }
        out
    }

    fn place(&self, i: usize, pose: &Pose) -> Placed {
        self.footprints[i].place(pose)
    }

    /// Lower bound on the clearance of robots `i` and `j` from their bounding circles.
    fn bound(&self, poses: &[Pose], i: usize, j: usize) -> f64 {
        (poses[i].position - poses[j].position).norm()
            - self.footprints[i].radius()
            - self.footprints[j].radius()
    }

    /// The first pair (in index order) whose footprints come closer than
    /// `margin + inflation[i] + inflation[j]`, or `None` when the state is free.
    /// `inflation` may be empty (no inflation).
    pub fn first_collision(
        &self,
        s: &[f64],
        margin: f64,
        inflation: &[f64],
    ) -> Option<(usize, usize)> {
        let poses = self.poses(s);
        let infl = |i: usize| inflation.get(i).copied().unwrap_or(0.0);
        for i in 0..poses.len() {
            for j in i + 1..poses.len() {
                let need = margin + infl(i) + infl(j);
                if self.bound(&poses, i, j) >= need {
                    continue;
                }
                if collides(&self.place(i, &poses[i]), &self.place(j, &poses[j]), need) {
                    return Some((i, j));
                }
            }
        }
        None
    }

    /// The smallest footprint clearance over all pairs.
    pub fn closest(&self, s: &[f64]) -> Closest {
        self.closest_at(&self.poses(s))
    }

    /// The smallest footprint clearance over all pairs with the robots at `poses` (which
    /// need not lie on their paths).
    pub fn closest_at(&self, poses: &[Pose]) -> Closest {
        self.closest_counted(poses).0
    }

    /// [`Fleet::closest_at`], and how many pairs needed the exact clearance of their
    /// footprints (the others were settled by their bounding circles): the work a checker
    /// counts.
    pub fn closest_counted(&self, poses: &[Pose]) -> (Closest, usize) {
        let mut exact = 0;
        let n = poses.len().min(self.len());
        let mut best = Closest {
            clearance: f64::INFINITY,
            pair: None,
        };
        for i in 0..n {
            for j in i + 1..n {
                // Pairs whose bounding circles are farther apart than the best so far
                // cannot be closer.
                if self.bound(poses, i, j) >= best.clearance {
                    continue;
                }
                exact += 1;
                let c = clearance_below(
                    &self.place(i, &poses[i]),
                    &self.place(j, &poses[j]),
                    best.clearance,
                );
                if c < best.clearance {
                    best = Closest {
                        clearance: c,
                        pair: Some((i, j)),
                    };
                }
            }
        }
        (best, exact)
    }

    /// The smallest clearance less its uncertainty over all pairs:
    /// `min over i < j of c_ij - k * sqrt(sigma_i^2 + sigma_j^2)`, with `c_ij` the footprint
    /// clearance at `poses` and `sigma_i` the standard deviation of robot `i`'s position
    /// on each axis (robots past `sigma`'s end have none). What the monitor compares
    /// with the margin, so that a pair within `k` standard deviations of it counts as
    /// within it. May be negative.
    pub fn closest_uncertain(&self, poses: &[Pose], sigma: &[f64], k: f64) -> Closest {
        let n = poses.len().min(self.len());
        let sd = |i: usize| sigma.get(i).copied().unwrap_or(0.0);
        let mut best = Closest {
            clearance: f64::INFINITY,
            pair: None,
        };
        for i in 0..n {
            for j in i + 1..n {
                let u = k * libm::sqrt(sd(i) * sd(i) + sd(j) * sd(j));
                if self.bound(poses, i, j) - u >= best.clearance {
                    continue;
                }
                let below = best.clearance + u;
                let raw =
                    clearance_below(&self.place(i, &poses[i]), &self.place(j, &poses[j]), below);
                // (`below` back means not below it; compared before subtracting, so that
                // rounding cannot name a pair that was not measured.)
                let c = raw - u;
                if raw < below && c < best.clearance {
                    best = Closest {
                        clearance: c,
                        pair: Some((i, j)),
                    };
                }
            }
        }
        best
    }

    /// The smallest footprint clearance between robot `k` at `poses[k]` and every other
    /// robot at its pose: what moving robot `k` alone can change.
    pub fn closest_to(&self, poses: &[Pose], k: usize) -> Closest {
        let n = poses.len().min(self.len());
        let mut best = Closest {
            clearance: f64::INFINITY,
            pair: None,
        };
        if k >= n {
            return best;
        }
        let placed = self.place(k, &poses[k]);
        for j in (0..n).filter(|&j| j != k) {
            if self.bound(poses, k, j) >= best.clearance {
                continue;
            }
            let c = clearance_below(&placed, &self.place(j, &poses[j]), best.clearance);
            if c < best.clearance {
                best = Closest {
                    clearance: c,
                    pair: Some((k.min(j), k.max(j))),
                };
            }
        }
        best
    }

    /// The smallest footprint clearance over the pairs with at least one robot `k` for
    /// which `involved[k]` holds (each pair once), if it is below `below`; `below`
    /// otherwise. Pairs whose bounding circles are at least `below` (or the smallest
    /// clearance found so far) apart are not measured, and a sweep along x skips most of
    /// them without a look, so the work grows with the number of close pairs rather than
    /// with the square of the fleet: what a caller that only cares about clearances under a
    /// threshold needs. Allocates nothing. Robots past `involved`'s end are not involved.
    pub fn closest_among(&self, poses: &[Pose], involved: &[bool], below: f64) -> f64 {
        let n = poses.len().min(self.len());
        let is = |k: usize| involved.get(k).copied().unwrap_or(false);
        if !(0..n).any(is) {
            return below;
        }
        // Sweep and prune: the robots in order of x, each paired only with those after it
        // whose x is within reach (a pair farther apart in x is farther apart).
        const _: () = assert!(MAX_ROBOTS <= 256, "robot indices are kept in u8");
        let mut order = [0u8; MAX_ROBOTS];
        for (k, o) in order.iter_mut().enumerate().take(n) {
            *o = k as u8;
        }
        let order = &mut order[..n];
        order.sort_unstable_by(|&a, &b| {
            poses[a as usize]
                .position
                .x
                .total_cmp(&poses[b as usize].position.x)
        });
        let r_max = (0..n)
            .map(|k| self.footprints[k].radius())
            .fold(0.0, f64::max);
        let mut best = below;
        for (a, &i) in order.iter().enumerate() {
            if best <= 0.0 {
                // Touching: no clearance is smaller.
                break;
            }
            let i = i as usize;
            let ri = self.footprints[i].radius();
            for &j in &order[a + 1..] {
                let j = j as usize;
                // Sorted by x: every later robot is at least this far apart in x.
                // (The tests of this loop keep a relative slack of SWEEP_SLACK, so that
                // rounding never drops the pair that attains the minimum.)
                let dx = poses[j].position.x - poses[i].position.x;
                if dx > (best + ri + r_max) * (1.0 + SWEEP_SLACK) {
                    break;
                }
                if !(is(i) || is(j)) {
                    continue;
                }
                // The bounding circles settle it when `|p_i - p_j| - r_i - r_j >= best`
                // (compared squared: no root for the far pairs).
                let reach = best + ri + self.footprints[j].radius();
                let d2 = (poses[i].position - poses[j].position).norm_squared();
                if d2 > reach * reach * (1.0 + SWEEP_SLACK) {
                    continue;
                }
                let c = clearance_below(&self.place(i, &poses[i]), &self.place(j, &poses[j]), best);
                best = best.min(c);
            }
        }
        best
    }

    /// The smallest `d_eij` between robot `k` and every other robot, with estimated paths
    /// as in [`Fleet::risk_at`], metres (infinite when none can meet).
    pub fn distance_to(&self, poses: &[Pose], curvatures: &[f64], k: usize) -> f64 {
        let n = poses.len().min(curvatures.len()).min(self.len());
        if k >= n {
            return f64::INFINITY;
        }
        let ek = EstimatedPath::at(&poses[k], curvatures[k]);
        (0..n)
            .filter(|&j| j != k)
            .map(|j| {
                pair_distance(
                    &ek,
                    poses[k].position,
                    &EstimatedPath::at(&poses[j], curvatures[j]),
                    poses[j].position,
                )
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// `d_e` and `U_rep` at a state (eqs. 8 and 9).
    pub fn risk(&self, s: &[f64], params: &SafetyParams) -> Risk {
        let mut poses: heapless::Vec<Pose, MAX_ROBOTS> = heapless::Vec::new();
        let mut curvatures = [0.0; MAX_ROBOTS];
        for (i, (path, &si)) in self.paths.iter().zip(s).take(self.len()).enumerate() {
            let (pose, k) = path.pose_and_curvature(si);
            let _ = poses.push(pose);
            curvatures[i] = k;
        }
        self.risk_at(&poses, &curvatures, params)
    }

    /// `d_e` and `U_rep` with the robots at `poses`, each estimated path being the circle
    /// (or line) through the pose, tangent to its heading, of curvature `curvatures[i]`
    /// (the path's curvature at the robot's projection onto it).
    pub fn risk_at(&self, poses: &[Pose], curvatures: &[f64], params: &SafetyParams) -> Risk {
        let n = poses.len().min(curvatures.len()).min(self.len());
        let mut est: heapless::Vec<EstimatedPath, MAX_ROBOTS> = heapless::Vec::new();
        for (pose, &k) in poses.iter().zip(curvatures).take(n) {
            let _ = est.push(EstimatedPath::at(pose, k));
        }
        let mut best = Risk {
            potential: 0.0,
            distance: f64::INFINITY,
            pair: None,
        };
        for i in 0..n {
            for j in i + 1..n {
                // `d_eij` is never shorter than the straight distance (the triangle
                // inequality; arcs are longer than chords), so a pair already farther
                // apart than the best cannot be nearer (the slack covers rounding).
                let straight = (poses[i].position - poses[j].position).norm();
                if straight > best.distance * (1.0 + 1e-9) {
                    continue;
                }
                let d = pair_distance(&est[i], poses[i].position, &est[j], poses[j].position);
                if d < best.distance {
                    best.distance = d;
                    best.pair = Some((i, j));
                }
            }
        }
        best.potential = params.potential(best.distance);
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::footprint::clearance;
    use crate::path::{point, straight};

    #[test]
    fn crossing_pair_collides_only_near_the_crossing() {
        let paths = [
            straight(point(-5.0, 0.0), point(5.0, 0.0)).unwrap(),
            straight(point(0.0, -5.0), point(0.0, 5.0)).unwrap(),
        ];
        let fp = Footprint::rectangle(1.0, 1.0).unwrap();
        let footprints = [fp.clone(), fp];
        let fleet = Fleet {
            paths: &paths,
            footprints: &footprints,
        };
        assert_eq!(fleet.first_collision(&[5.0, 5.0], 0.0, &[]), Some((0, 1)));
        assert_eq!(fleet.first_collision(&[0.0, 0.0], 0.0, &[]), None);
        // A at x = -1.6 spans x in [-2.1, -1.1]; B at the origin spans [-0.5, 0.5].
        let c = fleet.closest(&[3.4, 5.0]);
        assert!((c.clearance - 0.6).abs() < 1e-12);
        assert_eq!(fleet.first_collision(&[3.4, 5.0], 0.5, &[]), None);
        assert_eq!(
            fleet.first_collision(&[3.4, 5.0], 0.5, &[0.06, 0.06]),
            Some((0, 1))
        );
        let poses = [paths[0].pose(3.4), paths[1].pose(5.0)];
        assert_eq!(fleet.closest_to(&poses, 1), fleet.closest_at(&poses));
        assert_eq!(fleet.closest_to(&poses, 0).clearance, c.clearance);
        let params = SafetyParams::new(1.0, 4.0, 10.0).unwrap();
        let r = fleet.risk(&[3.0, 4.0], &params);
        assert!((r.distance - 3.0).abs() < 1e-12);
        assert!((r.potential - 0.5 * (1.0 / 3.0 - 0.25f64).powi(2)).abs() < 1e-12);
    }

    /// A pose at a uniformly random position in a `side` m square, heading any way.
    fn random_pose(next: &mut impl FnMut() -> f64, side: f64) -> Pose {
        let h = (next() - 0.5) * 2.0 * core::f64::consts::PI;
        let (x, y) = (side * next(), side * next());
        Pose {
            position: crate::geometry::vec2(x, y),
            heading: h,
            tangent: crate::geometry::vec2(libm::cos(h), libm::sin(h)),
        }
    }

    #[test]
    fn closest_among_is_the_smallest_clearance_of_the_involved_pairs_under_the_threshold() {
        // Random fleets (crate::test_rng): 12 robots of three shapes at
        // random poses in an 8 m square, random involvement and thresholds, against every
        // pair measured exactly.
        let mut next = crate::test_rng::uniform(0x9E37_79B9_7F4A_7C15u64);
        let n = 12;
        let paths: heapless::Vec<Path, 12> = (0..n)
            .map(|_| straight(point(0.0, 0.0), point(1.0, 0.0)).unwrap())
            .collect();
        let shapes = [
            Footprint::rectangle(0.4, 0.3).unwrap(),
            Footprint::rectangle(1.2, 0.5).unwrap(),
            Footprint::rectangle(0.2, 0.2).unwrap(),
        ];
        let footprints: heapless::Vec<Footprint, 12> =
            (0..n).map(|i| shapes[i % 3].clone()).collect();
        let fleet = Fleet {
            paths: &paths,
            footprints: &footprints,
        };
        let mut measured_below = 0;
        for _ in 0..2000 {
            let poses: heapless::Vec<Pose, 12> =
                (0..n).map(|_| random_pose(&mut next, 8.0)).collect();
            let involved: heapless::Vec<bool, 12> = (0..n).map(|_| next() < 0.3).collect();
            let below = 0.5 * next();
            let mut want = below;
            for i in 0..n {
                for j in i + 1..n {
                    if involved[i] || involved[j] {
                        let c = clearance(
                            &footprints[i].place(&poses[i]),
                            &footprints[j].place(&poses[j]),
                        );
                        want = want.min(c);
                    }
                }
            }
            let got = fleet.closest_among(&poses, &involved, below);
            assert_eq!(got, want);
            if want < below {
                measured_below += 1;
            }
            // No robot involved: nothing is measured.
            assert_eq!(fleet.closest_among(&poses, &[false; 12], below), below);
        }
        // The cases exercise both outcomes.
        assert!(
            measured_below > 200 && measured_below < 1800,
            "{measured_below}"
        );
    }

    #[test]
    fn closest_uncertain_is_the_smallest_clearance_less_each_pairs_uncertainty() {
        let mut next = crate::test_rng::uniform(0x2545_F491_4F6C_DD1Du64);
        let n = 10;
        let paths: heapless::Vec<Path, 10> = (0..n)
            .map(|_| straight(point(0.0, 0.0), point(1.0, 0.0)).unwrap())
            .collect();
        let shapes = [
            Footprint::rectangle(0.4, 0.3).unwrap(),
            Footprint::rectangle(1.2, 0.5).unwrap(),
        ];
        let footprints: heapless::Vec<Footprint, 10> =
            (0..n).map(|i| shapes[i % 2].clone()).collect();
        let fleet = Fleet {
            paths: &paths,
            footprints: &footprints,
        };
        let mut not_closest = 0;
        for _ in 0..1000 {
            let poses: heapless::Vec<Pose, 10> =
                (0..n).map(|_| random_pose(&mut next, 6.0)).collect();
            // Mostly small sigmas, some large: the pair that decides is then not always
            // the closest one.
            let sigma: heapless::Vec<f64, 10> = (0..n)
                .map(|_| {
                    if next() < 0.2 {
                        0.3 * next()
                    } else {
                        0.02 * next()
                    }
                })
                .collect();
            let of = |i: usize, j: usize| {
                clearance(
                    &footprints[i].place(&poses[i]),
                    &footprints[j].place(&poses[j]),
                ) - 3.0 * libm::sqrt(sigma[i] * sigma[i] + sigma[j] * sigma[j])
            };
            let mut want = f64::INFINITY;
            for i in 0..n {
                for j in i + 1..n {
                    want = want.min(of(i, j));
                }
            }
            let got = fleet.closest_uncertain(&poses, &sigma, 3.0);
            assert!(
                (got.clearance - want).abs() < 1e-12,
                "{} {want}",
                got.clearance
            );
            // The pair named is one that attains it (to rounding: two pairs may tie).
            let (i, j) = got.pair.unwrap();
            assert!((of(i, j) - want).abs() < 1e-12);
            if got.pair != fleet.closest_at(&poses).pair {
                not_closest += 1;
            }
            // Without uncertainty it is the closest pair.
            assert_eq!(
                fleet.closest_uncertain(&poses, &[], 3.0),
                fleet.closest_at(&poses)
            );
        }
        assert!(not_closest > 20, "{not_closest}");
    }
}
