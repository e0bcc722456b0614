//! The collision walk along the continuous schedule (see the module docs of
//! [`crate::check`]).

use super::{CheckError, Checked, CLEARANCE_TOLERANCE, MAX_CHECKS, MAX_STATES};
use crate::wire::Schedule;
use crate::MAX_ROBOTS;

/// The collision walk (see the docs of [`crate::check`]). Needs the robots and knots checked.
// Index loops over robots read clearer here.
#[allow(clippy::needless_range_loop)]
pub(super) fn check_collisions(s: &Schedule) -> Result<Checked, CheckError> {
    let m = s.dim();
    let fleet = s.fleet();
    let fine = s.step / 10.0;
    let margin = s.margin;
    // How fast a footprint point moves per metre of path.
    let mut lip = [0.0f64; MAX_ROBOTS];
    for i in 0..m {
        lip[i] = 1.0 + s.footprints[i].radius() * s.paths[i].max_abs_curvature();
    }
    let mut out = Checked {
        checks: 0,
        min_clearance: f64::INFINITY,
    };
    let mut x = [0.0f64; MAX_ROBOTS];
    let mut exact = 0usize;
    // Checks the state `x` at time `t` of the leg from knot `k`; returns its clearance.
    let mut at = |x: &[f64], k: usize, t: f64, out: &mut Checked| -> Result<f64, CheckError> {
        if out.checks + 1 > MAX_STATES || exact > MAX_CHECKS {
            return Err(CheckError::TooMuchWork { knot: k });
        }
        out.checks += 1;
        let mut poses: heapless::Vec<crate::geometry::Pose, MAX_ROBOTS> = heapless::Vec::new();
        for (path, &si) in s.paths.iter().zip(x) {
            // At most MAX_ROBOTS robots: the push cannot fail.
            let _ = poses.push(path.pose(si));
        }
        let (c, n) = fleet.closest_counted(&poses);
        exact += n;
        out.min_clearance = out.min_clearance.min(c.clearance);
        if c.clearance <= 0.0 || c.clearance < margin - CLEARANCE_TOLERANCE {
            let (i, j) = c.pair.unwrap_or((0, 1));
            return Err(CheckError::Collision {
                knot: k,
                t,
                robots: (s.names[i].clone(), s.names[j].clone()),
                clearance: c.clearance.max(0.0),
                margin,
            });
        }
        Ok(c.clearance)
    };
    let first = &s.knots[0];
    let mut c = at(&first.s[..m], 0, first.t, &mut out)?;
    for k in 0..s.knots.len() - 1 {
        let (a, b) = (&s.knots[k], &s.knots[k + 1]);
        let dt = b.t - a.t;
        // The fastest speed of the piece (at one of its ends: speeds are linear on it) and
        // the two fastest-moving footprints.
        let mut fastest = 0.0f64;
        let (mut r1, mut r2) = (0.0f64, 0.0f64);
        for i in 0..m {
            let w = a.v[i].abs().max(a.velocity(i, dt).abs());
            fastest = fastest.max(w);
            let r = lip[i] * w;
            if r > r1 {
                r2 = r1;
                r1 = r;
            } else if r > r2 {
                r2 = r;
            }
        }
        if fastest == 0.0 {
            // Everyone waits: the state is the one already checked.
            continue;
        }
        // `rate` bounds how fast any pair's clearance changes per second of the piece;
        // `min_dt` is the stride of `fine` for the fastest robot.
        let rate = r1 + r2;
        let min_dt = fine / fastest;
        let mut tau = 0.0f64;
        loop {
            let proven = (c - margin - CLEARANCE_TOLERANCE) / rate;
            tau = (tau + proven.max(min_dt)).min(dt);
            if tau >= dt {
                c = at(&b.s[..m], k, b.t, &mut out)?;
                break;
            }
            for i in 0..m {
                x[i] = a.position(i, tau);
            }
            c = at(&x[..m], k, a.t + tau, &mut out)?;
        }
    }
    Ok(out)
}
