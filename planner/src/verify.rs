//! An independent check of a finished plan, for tests and the benchmark: it uses only the
//! shared crate's exact geometry (no roadmap, no tables, no inflation).

// Index loops over robots read clearer in checks.
#![allow(clippy::needless_range_loop)]

use crate::schedule::Plan;
use crate::space::Space;

/// Tolerance of the speed and end-state checks.
const TOL: f64 = 1e-9;

/// Re-checks a plan and returns the first violated property: it starts at the start state
/// and ends at the goal, no robot reverses or exceeds its top speed, some robot is at top
/// speed on every leg, and every pair keeps the margin (exact footprints, no inflation) at
/// points `step / 10` apart along every leg, ten times the planner's resolution.
pub fn verify(space: &Space, plan: &Plan) -> Result<(), String> {
    let m = space.dim();
    let first = plan.knot(0);
    let last = plan.knot(plan.len() - 1);
    for i in 0..m {
        if first[i].abs() > TOL {
            return Err(format!("robot {i} starts at s = {}", first[i]));
        }
        if (last[i] - space.lengths[i]).abs() > TOL {
            return Err(format!(
                "robot {i} ends at s = {} of {}",
                last[i], space.lengths[i]
            ));
        }
    }
    let fleet = space.fleet();
    let fine = space.step / 10.0;
    let mut x = vec![0.0; m];
    for k in 0..plan.len() - 1 {
        let v = plan.leg_velocity(k);
        let mut top = 0.0f64;
        for i in 0..m {
            if v[i] < -TOL {
                return Err(format!(
                    "robot {i} moves backwards on leg {k}: v = {}",
                    v[i]
                ));
            }
            let ratio = v[i].abs() / space.max_speeds[i];
            if ratio > 1.0 + 1e-9 {
                return Err(format!(
                    "robot {i} exceeds its top speed on leg {k}: {} > {}",
                    v[i], space.max_speeds[i]
                ));
            }
            top = top.max(ratio);
        }
        if top < 1.0 - 1e-9 {
            return Err(format!("no robot at top speed on leg {k} (best {top})"));
        }
        let (a, b) = (plan.knot(k), plan.knot(k + 1));
        let n = space.pieces(a, b, fine);
        for j in 0..=n {
            let f = j as f64 / n as f64;
            for i in 0..m {
                x[i] = a[i] + (b[i] - a[i]) * f;
            }
            let c = fleet.closest(&x);
            if c.clearance < space.margin - TOL {
                return Err(format!(
                    "clearance {} < margin {} at {x:?} (pair {:?})",
                    c.clearance, space.margin, c.pair
                ));
            }
        }
    }
    Ok(())
}
