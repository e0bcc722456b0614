//! Decoding schedule bytes into a [`Schedule`] in place, one record at a time, checking
//! every record and the checksum trailer.

use serde::Deserialize;

use super::{
    checksum, Knot, Schedule, WireError, WireHeader, WireKnot, WireRobot, WireSegment,
    CHECKSUM_LEN, MAGIC, MAX_KNOTS, VERSION,
};
use crate::footprint::Footprint;
use crate::geometry::vec2;
use crate::path::PathBuilder;
use crate::safety::SafetyParams;
use crate::{MAX_FOOTPRINT_VERTICES, MAX_ROBOTS};

fn take<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<(T, &'a [u8]), WireError> {
    postcard::take_from_bytes(bytes).map_err(|e| match e {
        postcard::Error::DeserializeUnexpectedEnd => WireError::Truncated,
        _ => WireError::Corrupt,
    })
}

impl Schedule {
    /// Decodes `bytes` into `self`, replacing what was there. On error `self` is empty.
    pub fn decode_from(&mut self, bytes: &[u8]) -> Result<(), WireError> {
        self.clear();
        let r = self.decode_inner(bytes);
        if r.is_err() {
            self.clear();
        }
        r
    }

    fn decode_inner(&mut self, bytes: &[u8]) -> Result<(), WireError> {
        if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
            return Err(if bytes.is_empty() {
                WireError::Truncated
            } else {
                WireError::NotASchedule
            });
        }
        let (h, mut rest): (WireHeader, _) = take(bytes)?;
        if h.version != VERSION {
            return Err(WireError::Version { found: h.version });
        }
        let m = h.robots as usize;
        if !(2..=MAX_ROBOTS).contains(&m) {
            return Err(WireError::RobotCount { found: m });
        }
        let n = h.knots as usize;
        if !(2..=MAX_KNOTS).contains(&n) {
            return Err(WireError::KnotCount { found: n });
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        for (x, what) in [
            (h.dt, "dt"),
            (h.step, "step"),
            (h.eta, "eta"),
            (h.d_star, "d_star"),
            (h.u_max, "u_max"),
        ] {
            if !positive(x) {
                return Err(WireError::BadParameter(what));
            }
        }
        if !(h.margin.is_finite() && h.margin >= 0.0) {
            return Err(WireError::BadParameter("margin"));
        }
        self.dt = h.dt;
        self.step = h.step;
        self.revision = h.revision;
        self.margin = h.margin;
        self.safety = SafetyParams {
            eta: h.eta,
            d_star: h.d_star,
            u_max: h.u_max,
        };
        for index in 0..m {
            let (r, next): (WireRobot, _) = take(rest)?;
            rest = next;
            let bad = |what| WireError::BadRobot { index, what };
            if r.name.is_empty() {
                return Err(bad("empty name"));
            }
            if !positive(r.max_speed) {
                return Err(bad("top speed is not a finite number > 0"));
            }
            let limit = |a: f64| positive(a) || a == f64::INFINITY;
            if !(limit(r.max_accel) && limit(r.max_decel)) {
                return Err(bad(
                    "acceleration limit is not a number > 0 (or infinite: none)",
                ));
            }
            let mut b = PathBuilder::new(vec2(r.start[0], r.start[1]), r.heading);
            for seg in &r.segments {
                b = match *seg {
                    WireSegment::Line(len) => b.line(len),
                    WireSegment::Arc(radius, turn) => b.arc(radius, turn),
                    WireSegment::Pivot(radius, turn) => b.pivot(radius, turn),
                }
                .map_err(|_| bad("invalid path"))?;
            }
            let path = b.build().map_err(|_| bad("invalid path"))?;
            let mut pts = [vec2(0.0, 0.0); MAX_FOOTPRINT_VERTICES];
            for (p, q) in pts.iter_mut().zip(&r.footprint) {
                *p = vec2(q[0], q[1]);
            }
            let fp = Footprint::polygon(&pts[..r.footprint.len()])
                .map_err(|_| bad("invalid footprint"))?;
            // Capacities equal MAX_ROBOTS and m <= MAX_ROBOTS: these pushes cannot fail.
            let _ = self.names.push(r.name);
            let _ = self.max_speeds.push(r.max_speed);
            let _ = self.max_accels.push(r.max_accel);
            let _ = self.max_decels.push(r.max_decel);
            let _ = self.paths.push(path);
            let _ = self.footprints.push(fp);
        }
        for index in 0..n {
            let (k, next): (WireKnot, _) = take(rest)?;
            rest = next;
            let bad = WireError::BadKnot { index };
            if k.s.len() != m || k.v.len() != m || k.a.len() != m || !k.t.is_finite() {
                return Err(bad);
            }
            if !k.v.iter().chain(&k.a).all(|x| x.is_finite()) {
                return Err(bad);
            }
            let prev_t = self.knots.last().map(|p| p.t);
            if (index == 0 && k.t != 0.0) || prev_t.is_some_and(|p| k.t <= p) {
                return Err(bad);
            }
            let mut knot = Knot {
                t: k.t,
                s: [0.0; MAX_ROBOTS],
                v: [0.0; MAX_ROBOTS],
                a: [0.0; MAX_ROBOTS],
            };
            for (i, &x) in k.s.iter().enumerate() {
                let l = self.paths[i].length();
                if !x.is_finite() || x < -1e-9 || x > l + 1e-9 {
                    return Err(bad);
                }
                knot.s[i] = x;
            }
            knot.v[..m].copy_from_slice(&k.v);
            knot.a[..m].copy_from_slice(&k.a);
            let _ = self.knots.push(knot);
        }
        if rest.len() < CHECKSUM_LEN {
            return Err(WireError::Truncated);
        }
        if rest.len() > CHECKSUM_LEN {
            return Err(WireError::TrailingBytes {
                count: rest.len() - CHECKSUM_LEN,
            });
        }
        let body = bytes.len() - CHECKSUM_LEN;
        let found = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let computed = checksum(&bytes[..body]);
        if found != computed {
            return Err(WireError::Checksum { found, computed });
        }
        Ok(())
    }
}
