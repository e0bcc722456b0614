//! The schedule's parameters and its robots: counts, names, and every number within its
//! range.

use super::CheckError;
use crate::limits::{self, Range};
use crate::wire::Schedule;
use crate::MAX_ROBOTS;

/// Relative tolerance on values derived from others (a path's length from its segments).
const DERIVED: f64 = 1e-9;

/// `range` with its upper end widened by the relative tolerance of derived values.
fn derived(range: Range) -> Range {
    Range {
        max: range.max * (1.0 + DERIVED),
        ..range
    }
}

fn param(what: &'static str, value: f64, range: Range) -> Result<(), CheckError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(CheckError::Parameter { what, value, range })
    }
}

/// `dt`, `step`, the safety parameters and `margin` within their ranges.
pub(super) fn check_parameters(s: &Schedule) -> Result<(), CheckError> {
    param("dt", s.dt, limits::DT)?;
    param("step", s.step, limits::STEP)?;
    param("eta", s.safety.eta, limits::ETA)?;
    param("d_star", s.safety.d_star, limits::D_STAR)?;
    param("u_max", s.safety.u_max, limits::U_MAX)?;
    param("margin", s.margin, limits::MARGIN)
}

/// As many names, top speeds (and acceleration limits), paths and footprints; 2 to [`MAX_ROBOTS`] robots; names
/// non-empty, printable and unique; every number of a robot within its range.
pub(super) fn check_robots(s: &Schedule) -> Result<(), CheckError> {
    let m = s.names.len();
    let speeds = [s.max_speeds.len(), s.max_accels.len(), s.max_decels.len()]
        .into_iter()
        .find(|&n| n != m)
        .unwrap_or(m);
    if (m, m, m) != (speeds, s.paths.len(), s.footprints.len()) {
        return Err(CheckError::Inconsistent {
            names: m,
            speeds,
            paths: s.paths.len(),
            footprints: s.footprints.len(),
        });
    }
    if !(2..=MAX_ROBOTS).contains(&m) {
        return Err(CheckError::RobotCount { found: m });
    }
    for (i, name) in s.names.iter().enumerate() {
        if name.is_empty() || name.chars().any(char::is_control) {
            return Err(CheckError::BadName {
                robot: i,
                name: name.clone(),
            });
        }
        if let Some(j) = s.names[..i].iter().position(|other| other == name) {
            return Err(CheckError::DuplicateName {
                first: j,
                second: i,
                name: name.clone(),
            });
        }
    }
    // A circle of the largest radius is a circumscribed polygon whose vertices lie
    // 1 / cos(pi / sides) further out.
    let reach = limits::FOOTPRINT_EXTENT.max * (1.0 + DERIVED)
        / libm::cos(core::f64::consts::PI / crate::footprint::CIRCLE_SIDES as f64);
    let vertex = Range::within(-reach, reach);
    for i in 0..m {
        let robot = || s.names[i].clone();
        let bad = |what, index, value, range| {
            Err(CheckError::Robot {
                robot: robot(),
                what,
                index,
                value,
                range,
            })
        };
        if !limits::MAX_SPEED.contains(s.max_speeds[i]) {
            return bad("top speed", None, s.max_speeds[i], limits::MAX_SPEED);
        }
        for (what, a) in [
            ("acceleration limit", s.max_accels[i]),
            ("deceleration limit", s.max_decels[i]),
        ] {
            // Infinite: no limit (the plan may jump).
            if a != f64::INFINITY && !limits::ACCEL.contains(a) {
                return bad(what, None, a, limits::ACCEL);
            }
        }
        let path = &s.paths[i];
        if !derived(limits::PATH_LENGTH).contains(path.length()) {
            return bad("path length", None, path.length(), limits::PATH_LENGTH);
        }
        let start = path.pose(0.0).position;
        for (what, x) in [("start x", start.x), ("start y", start.y)] {
            if !limits::COORDINATE.contains(x) {
                return bad(what, None, x, limits::COORDINATE);
            }
        }
        for (k, seg) in path.segments().iter().enumerate() {
            match *seg {
                crate::path::Segment::Line { length, .. } => {
                    if !limits::LINE_LENGTH.contains(length) {
                        return bad("length of segment", Some(k), length, limits::LINE_LENGTH);
                    }
                }
                crate::path::Segment::Arc { radius, turn, .. }
                | crate::path::Segment::Pivot { radius, turn, .. } => {
                    if !limits::ARC_RADIUS.contains(radius) {
                        return bad("radius of segment", Some(k), radius, limits::ARC_RADIUS);
                    }
                    if !limits::ARC_TURN.contains(turn.abs()) {
                        return bad("turn of segment", Some(k), turn, limits::ARC_TURN);
                    }
                }
            }
        }
        for (k, v) in s.footprints[i].vertices().iter().enumerate() {
            for x in [v.x, v.y] {
                if !vertex.contains(x) {
                    return bad("coordinate of footprint vertex", Some(k), x, vertex);
                }
            }
        }
    }
    Ok(())
}
