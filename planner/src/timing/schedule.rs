//! The velocity schedule (eqs. 15 to 17): constant velocities on each edge of the found
//! path, the slowest-to-finish robot at its top speed, so that at every instant at least
//! one robot moves at top speed. Also the metrics of a schedule (the paper's Table 2).

use crate::space::Space;

/// A coordination path in time: knots `(t_k, s_k)`, linear in between.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Number of robots.
    pub dim: usize,
    /// Knot times, s, strictly increasing from 0.
    pub times: Vec<f64>,
    /// Knot states, `dim` values each.
    pub states: Vec<f64>,
}

impl Plan {
    /// Times a path of states: each leg takes `L_m` (eq. 17), the time its
    /// slowest-to-finish robot needs at top speed.
    pub fn timed(space: &Space, states: &[&[f64]]) -> Plan {
        let dim = space.dim();
        let mut times = Vec::with_capacity(states.len());
        let mut flat = Vec::with_capacity(states.len() * dim);
        let mut t = 0.0;
        for (k, s) in states.iter().enumerate() {
            if k > 0 {
                t += space.motion_cost(states[k - 1], s);
            }
            times.push(t);
            flat.extend_from_slice(s);
        }
        Plan {
            dim,
            times,
            states: flat,
        }
    }

    /// Number of knots.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True without knots.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Knot `k`'s state.
    pub fn knot(&self, k: usize) -> &[f64] {
        &self.states[k * self.dim..(k + 1) * self.dim]
    }

    /// Time of the last knot.
    pub fn makespan(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The state at time `t` (clamped to the plan), written into `out`.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let n = self.len();
        if n == 0 {
            return;
        }
        if t <= 0.0 || n == 1 {
            out.copy_from_slice(self.knot(0));
            return;
        }
        if t >= self.makespan() {
            out.copy_from_slice(self.knot(n - 1));
            return;
        }
        let k = self.times.partition_point(|&tk| tk <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let f = (t - t0) / (t1 - t0);
        let (a, b) = (self.knot(k - 1), self.knot(k));
        for i in 0..self.dim {
            out[i] = a[i] + (b[i] - a[i]) * f;
        }
    }

    /// Signed velocities on leg `k` (from knot `k` to `k + 1`), m/s.
    pub fn leg_velocity(&self, k: usize) -> Vec<f64> {
        let dt = self.times[k + 1] - self.times[k];
        self.knot(k)
            .iter()
            .zip(self.knot(k + 1))
            .map(|(a, b)| (b - a) / dt)
            .collect()
    }
}

/// The quality of a schedule: the columns of the paper's Table 2, plus clearance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// Time until the last robot arrives (at rest, with acceleration limits), s.
    pub makespan: f64,
    /// The makespan of the plan that the search found, at speeds that jump (equal to
    /// `makespan` without acceleration limits), s.
    #[serde(default = "unknown")]
    pub jump_makespan: f64,
    /// `sum L_m` over the legs (eq. 17), s.
    pub motion_cost: f64,
    /// `sum L_s` over the legs (eq. 14 without the weight mu).
    pub safety_cost: f64,
    /// Largest `U_rep` at the check points.
    pub max_potential: f64,
    /// Smallest distance between two footprints, checked ten times finer than `step`, m.
    pub min_clearance: f64,
}

impl Metrics {
    /// The cost the time + safety plan minimises: `makespan + mu * safety_cost` (eq. 14,
    /// the time at the makespan of the timed plan).
    pub fn cost(&self, mu: f64) -> f64 {
        self.makespan + mu * self.safety_cost
    }
}

/// A value a `schedule.json` of version 1 does not have (NaN; the reader fills it in).
fn unknown() -> f64 {
    f64::NAN
}

/// Evaluates a plan at the planner's check points, and its clearance ten times finer.
pub fn evaluate(space: &Space, plan: &Plan) -> Metrics {
    evaluate_with(space, plan, true)
}

/// [`evaluate`] without the clearance (left infinite): the costs and the largest potential
/// alone.
pub fn evaluate_costs(space: &Space, plan: &Plan) -> Metrics {
    evaluate_with(space, plan, false)
}

fn evaluate_with(space: &Space, plan: &Plan, clearance: bool) -> Metrics {
    let mut m = Metrics {
        makespan: plan.makespan(),
        jump_makespan: plan.makespan(),
        motion_cost: 0.0,
        safety_cost: 0.0,
        max_potential: if plan.is_empty() {
            0.0
        } else {
            space.potential(plan.knot(0))
        },
        min_clearance: f64::INFINITY,
    };
    let fleet = space.fleet();
    let fine = space.step / 10.0;
    let mut x = vec![0.0; plan.dim];
    for k in 1..plan.len() {
        let (a, b) = (plan.knot(k - 1), plan.knot(k));
        let c = space.edge_cost(a, b);
        m.motion_cost += c.motion;
        m.safety_cost += c.safety_forward;
        m.max_potential = m.max_potential.max(c.max_potential);
        if !clearance {
            continue;
        }
        let n = space.pieces(a, b, fine);
        for j in 0..=n {
            let f = j as f64 / n as f64;
            for i in 0..plan.dim {
                x[i] = a[i] + (b[i] - a[i]) * f;
            }
            m.min_clearance = m.min_clearance.min(fleet.closest(&x).clearance);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use paracord_shared::footprint::CIRCLE_SIDES;

    use super::*;
    use crate::space::fixtures::{self, RADIUS};

    #[test]
    fn velocities_keep_the_top_speeds_with_one_robot_at_top_speed_on_every_leg() {
        let speeds = [1.0, 2.0, 0.5];
        let space = fixtures::lines(
            &[
                ([0.0, 0.0], [10.0, 0.0]),
                ([0.0, 50.0], [10.0, 50.0]),
                ([0.0, 100.0], [10.0, 100.0]),
            ],
            &speeds,
        );
        // Waits, a robot moving back, one moving alone, all moving.
        let states: [&[f64]; 6] = [
            &[0.0, 0.0, 0.0],
            &[2.0, 8.0, 1.0],
            &[2.0, 8.0, 3.0],
            &[5.0, 6.0, 3.5],
            &[9.0, 10.0, 4.0],
            &[10.0, 10.0, 10.0],
        ];
        let plan = Plan::timed(&space, &states);
        assert_eq!((plan.dim, plan.len()), (3, 6));
        assert_eq!(plan.times[0], 0.0);
        // Leg by leg: the time of the slowest to finish at top speed.
        let expected = [4.0, 4.0, 3.0, 4.0, 12.0];
        for (k, want) in expected.iter().enumerate() {
            let dt = plan.times[k + 1] - plan.times[k];
            assert!((dt - want).abs() < 1e-12, "leg {k}: {dt} s");
            let v = plan.leg_velocity(k);
            let share: Vec<f64> = v.iter().zip(speeds).map(|(v, top)| v.abs() / top).collect();
            assert!(share.iter().all(|&r| r <= 1.0 + 1e-12), "leg {k}: {v:?}");
            let fastest = share.iter().copied().fold(0.0, f64::max);
            assert!(
                (fastest - 1.0).abs() < 1e-12,
                "leg {k}: nobody at top speed: {v:?}"
            );
        }
        assert!((plan.makespan() - expected.iter().sum::<f64>()).abs() < 1e-12);
        // The leg from knot 2 to 3 moves robot 1 backwards.
        assert!(plan.leg_velocity(2)[1] < 0.0);
    }

    #[test]
    fn the_state_at_a_time_is_on_the_plan() {
        let space = fixtures::crossing([1.0, 1.0]);
        let corner = [10.0, 0.0];
        let plan = Plan::timed(&space, &[&space.start(), &corner, &space.goal()]);
        assert_eq!(plan.times, vec![0.0, 10.0, 20.0]);
        let mut x = [0.0; 2];
        for (t, want) in [
            (-1.0, [0.0, 0.0]),
            (0.0, [0.0, 0.0]),
            (2.5, [2.5, 0.0]),
            (10.0, [10.0, 0.0]),
            (15.0, [10.0, 5.0]),
            (20.0, [10.0, 10.0]),
            (99.0, [10.0, 10.0]),
        ] {
            plan.state_at(t, &mut x);
            assert_eq!(x, want, "at {t} s");
        }
    }

    #[test]
    fn the_metrics_measure_the_plan() {
        let space = fixtures::crossing([1.0, 1.0]);
        let (start, goal) = (space.start(), space.goal());
        // A drives past the crossing, then B: the discs' centres come no nearer than 5 m
        // (A at the crossing with B at its start, and the other way round).
        let plan = Plan::timed(&space, &[&start, &[10.0, 0.0], &goal]);
        let m = evaluate(&space, &plan);
        assert_eq!((m.makespan, m.motion_cost), (20.0, 20.0));
        let corner = RADIUS / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
        assert!(
            m.min_clearance <= 5.0 - 2.0 * RADIUS + 1e-9
                && m.min_clearance >= 5.0 - 2.0 * corner - 1e-9,
            "{m:?}"
        );
        // Far from the crossing whenever the other robot is near it: no potential.
        assert_eq!((m.safety_cost, m.max_potential), (0.0, 0.0));
        // Straight through the crossing together: faster, but they touch.
        let plan = Plan::timed(&space, &[&start, &goal]);
        let m = evaluate(&space, &plan);
        assert_eq!(m.makespan, 10.0);
        assert_eq!(m.min_clearance, 0.0);
        assert!(
            m.max_potential > space.safety.u_max && m.safety_cost > 0.0,
            "{m:?}"
        );
    }
}
