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
    /// Time until the last robot arrives, s.
    pub makespan: f64,
    /// `sum L_m` over the legs (eq. 17), s.
    pub motion_cost: f64,
    /// `sum L_s` over the legs (eq. 14 without the weight mu).
    pub safety_cost: f64,
    /// Largest `U_rep` at the check points.
    pub max_potential: f64,
    /// Smallest distance between two footprints, checked ten times finer than `step`, m.
    pub min_clearance: f64,
}

/// Evaluates a plan at the planner's check points, and its clearance ten times finer.
pub fn evaluate(space: &Space, plan: &Plan) -> Metrics {
    let mut m = Metrics {
        makespan: plan.makespan(),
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
