//! A revision's schedule: every robot's motion merged onto the knots where any piece
//! starts, in the shared-memory format, encoded, decoded and checked by the shared checker
//! before it is handed over.

use std::fmt;

use paracord_shared::check::{check, CheckError};
use paracord_shared::path::PathError;
use paracord_shared::wire::{Knot, Schedule, WireError, MAX_ENCODED, MAX_KNOTS};

use super::{Lifelong, RobotPlan};

/// Why a revision could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum RevisionError {
    /// A mission's route could not be found.
    Route(String),
    /// A mission's path could not be built.
    Path(PathError),
    /// More knots than a schedule holds.
    TooManyKnots(usize),
    /// The schedule could not be encoded or decoded.
    Wire(WireError),
    /// The shared checker refused it.
    Check(CheckError),
}

impl fmt::Display for RevisionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RevisionError::Route(e) => write!(f, "no route: {e}"),
            RevisionError::Path(e) => write!(f, "the mission's path cannot be built: {e}"),
            RevisionError::TooManyKnots(n) => {
                write!(
                    f,
                    "the revision needs {n} knots; a schedule holds {MAX_KNOTS}"
                )
            }
            RevisionError::Wire(e) => write!(f, "the revision cannot be encoded: {e}"),
            RevisionError::Check(e) => write!(f, "the revision fails the schedule check: {e}"),
        }
    }
}

impl std::error::Error for RevisionError {}

impl Lifelong {
    /// The schedule of `robots` as revision `number`, checked.
    pub(super) fn schedule(
        &self,
        robots: &[RobotPlan],
        number: u32,
    ) -> Result<Box<Schedule>, RevisionError> {
        let cell = &self.cell;
        let mut times: Vec<f64> = robots
            .iter()
            .flat_map(|r| r.motion.breaks())
            .filter(|&t| t > 0.0)
            .collect();
        times.push(0.0);
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        if times.len() < 2 {
            times.push(cell.dt);
        }
        if times.len() > MAX_KNOTS {
            return Err(RevisionError::TooManyKnots(times.len()));
        }
        let mut s = Schedule::boxed();
        s.dt = cell.dt;
        s.safety = cell.params.safety;
        s.margin = cell.params.margin;
        s.step = cell.params.step;
        s.revision = number;
        for (v, r) in cell.vehicles.iter().zip(robots) {
            // Names are checked to fit; the capacities are MAX_ROBOTS, as the cell's.
            let name = heapless::String::try_from(v.name.as_str())
                .map_err(|_| RevisionError::Wire(WireError::Corrupt))?;
            let _ = s.names.push(name);
            let _ = s.max_speeds.push(v.max_speed);
            let _ = s.max_accels.push(v.max_accel.unwrap_or(f64::INFINITY));
            let _ = s.max_decels.push(v.max_decel.unwrap_or(f64::INFINITY));
            let _ = s.paths.push(r.path.clone());
            let _ = s.footprints.push(v.footprint.clone());
        }
        let last = times.len() - 1;
        for (k, &t) in times.iter().enumerate() {
            let mut knot = Knot {
                t,
                s: [0.0; paracord_shared::MAX_ROBOTS],
                v: [0.0; paracord_shared::MAX_ROBOTS],
                a: [0.0; paracord_shared::MAX_ROBOTS],
            };
            for (i, r) in robots.iter().enumerate() {
                let (x, v, a) = match times.get(k + 1) {
                    Some(&until) => r.motion.leaving(t, until),
                    None => r.motion.at(t),
                };
                knot.s[i] = x.clamp(0.0, r.path.length());
                if k < last {
                    knot.v[i] = v;
                    knot.a[i] = a;
                } else {
                    knot.s[i] = r.motion.end;
                }
            }
            let _ = s.knots.push(knot);
        }
        // Through the wire and back: what the executor will decode.
        let mut buf = vec![0u8; MAX_ENCODED.min(1 << 24)];
        let n = s.encode_into(&mut buf).map_err(RevisionError::Wire)?;
        let mut decoded = Schedule::boxed();
        decoded
            .decode_from(&buf[..n])
            .map_err(RevisionError::Wire)?;
        check(&decoded).map_err(RevisionError::Check)?;
        Ok(decoded)
    }
}
