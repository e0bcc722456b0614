//! What a driver declares of its robot when it connects: its footprint, its top speed and
//! its acceleration limits. The executor checks the schedule against every robot's
//! declaration before anything moves ([`Body::admits`]), so that a schedule planned for
//! smaller or faster robots (edited by hand, or stale, for another robot model) is refused
//! naming the robot and the field, and its monitor judges clearance with the declared
//! bodies. `#[repr(C)]` plain old data, [`ZeroCopySend`], as the messages of
//! [`crate::msg`].

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::footprint::{Footprint, FootprintError};
use crate::geometry::{vec2, Vec2};
use crate::wire::Schedule;
use crate::MAX_FOOTPRINT_VERTICES;

/// How far a declared vertex may lie outside the schedule's footprint and still count as
/// inside it, m (rounding of a footprint written with fewer digits).
pub const CONTAINS_TOLERANCE: f64 = 1e-6;

/// A robot's body and limits as its driver declares them.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("paracord::Body")]
pub struct Body {
    /// Index of the robot in the schedule.
    pub robot: u32,
    /// How many of `footprint`'s vertices are used.
    pub vertices: u32,
    /// The footprint's vertices in the body frame (x forward, y left), m.
    pub footprint: [[f64; 2]; MAX_FOOTPRINT_VERTICES],
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Largest acceleration when speeding up, m/s² (`f64::INFINITY`: not stated).
    pub max_accel: f64,
    /// Largest deceleration when slowing down, m/s² (`f64::INFINITY`: not stated).
    pub max_decel: f64,
}

/// Why a schedule does not fit a robot's declared body, naming the field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mismatch {
    /// The declaration itself is not a body (no convex footprint, a limit not positive).
    Malformed,
    /// The schedule's footprint does not contain the declared one: the vertex of the
    /// declaration furthest outside, and by how much, m.
    Footprint {
        /// The vertex, in the body frame, m.
        vertex: Vec2,
        /// How far outside the schedule's footprint, m.
        outside: f64,
    },
    /// The schedule's top speed is above the robot's.
    MaxSpeed {
        /// The schedule's, m/s.
        schedule: f64,
        /// The robot's, m/s.
        robot: f64,
    },
    /// The schedule's acceleration limit is above the robot's.
    MaxAccel {
        /// The schedule's, m/s².
        schedule: f64,
        /// The robot's, m/s².
        robot: f64,
    },
    /// The schedule's deceleration limit is above the robot's.
    MaxDecel {
        /// The schedule's, m/s².
        schedule: f64,
        /// The robot's, m/s².
        robot: f64,
    },
}

impl core::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Mismatch::Malformed => f.write_str(
                "its declared body is malformed (a convex footprint of 3 or more vertices and positive limits)",
            ),
            Mismatch::Footprint { vertex, outside } => write!(
                f,
                "footprint: the schedule's footprint is smaller than the robot's (its corner ({:.3}, {:.3}) m is {:.3} m outside it)",
                vertex.x, vertex.y, outside
            ),
            Mismatch::MaxSpeed { schedule, robot } => write!(
                f,
                "max_speed: the schedule's {schedule} m/s is above the robot's {robot} m/s"
            ),
            Mismatch::MaxAccel { schedule, robot } => write!(
                f,
                "max_accel: the schedule's {schedule} m/s² is above the robot's {robot} m/s²"
            ),
            Mismatch::MaxDecel { schedule, robot } => write!(
                f,
                "max_decel: the schedule's {schedule} m/s² is above the robot's {robot} m/s²"
            ),
        }
    }
}

impl Body {
    /// The declaration of robot `robot` with `footprint` and its limits (`f64::INFINITY`
    /// for an acceleration limit not stated).
    pub fn new(
        robot: u32,
        footprint: &Footprint,
        max_speed: f64,
        max_accel: f64,
        max_decel: f64,
    ) -> Body {
        let mut v = [[0.0; 2]; MAX_FOOTPRINT_VERTICES];
        for (slot, p) in v.iter_mut().zip(footprint.vertices()) {
            *slot = [p.x, p.y];
        }
        Body {
            robot,
            vertices: footprint.vertices().len() as u32,
            footprint: v,
            max_speed,
            max_accel,
            max_decel,
        }
    }

    /// Robot `i`'s body as `schedule` has it (what a driver that knows no better declares).
    pub fn of_schedule(schedule: &Schedule, i: usize) -> Option<Body> {
        Some(Body::new(
            i as u32,
            schedule.footprints.get(i)?,
            *schedule.max_speeds.get(i)?,
            *schedule.max_accels.get(i)?,
            *schedule.max_decels.get(i)?,
        ))
    }

    /// The declared footprint.
    pub fn footprint(&self) -> Result<Footprint, FootprintError> {
        let n = (self.vertices as usize).min(MAX_FOOTPRINT_VERTICES);
        let mut points = [Vec2::zeros(); MAX_FOOTPRINT_VERTICES];
        for (p, v) in points.iter_mut().zip(&self.footprint[..n]) {
            *p = vec2(v[0], v[1]);
        }
        if self.vertices as usize > MAX_FOOTPRINT_VERTICES {
            return Err(FootprintError::TooManyVertices);
        }
        Footprint::polygon(&points[..n])
    }

    /// Checks that `schedule` fits this robot (its index `self.robot`): its footprint
    /// contains the declared one, and its top speed and acceleration limits are not
    /// above the declared ones (a schedule without acceleration limits, whose speeds may
    /// jump, fits any; the monitor then judges the motion the robot makes).
    pub fn admits(&self, schedule: &Schedule) -> Result<(), Mismatch> {
        let i = self.robot as usize;
        let (Some(planned), Some(&speed)) =
            (schedule.footprints.get(i), schedule.max_speeds.get(i))
        else {
            return Err(Mismatch::Malformed);
        };
        let positive = |x: f64| x > 0.0 && !x.is_nan();
        if !positive(self.max_speed) || !positive(self.max_accel) || !positive(self.max_decel) {
            return Err(Mismatch::Malformed);
        }
        let declared = self.footprint().map_err(|_| Mismatch::Malformed)?;
        // The declared vertex furthest outside the schedule's convex footprint.
        let edges = planned.vertices();
        let mut worst = (Vec2::zeros(), 0.0f64);
        for &p in declared.vertices() {
            let mut outside = 0.0f64;
            for k in 0..edges.len() {
                let (a, b) = (edges[k], edges[(k + 1) % edges.len()]);
                let e = b - a;
                // Distance to the right of the edge (outside, for counter-clockwise ones).
                let d = ((p - a).x * e.y - (p - a).y * e.x) / e.norm();
                outside = outside.max(d);
            }
            if outside > worst.1 {
                worst = (p, outside);
            }
        }
        if worst.1 > CONTAINS_TOLERANCE {
            return Err(Mismatch::Footprint {
                vertex: worst.0,
                outside: worst.1,
            });
        }
        if speed > self.max_speed * (1.0 + 1e-9) {
            return Err(Mismatch::MaxSpeed {
                schedule: speed,
                robot: self.max_speed,
            });
        }
        let limits = [
            (schedule.max_accels.get(i), self.max_accel, true),
            (schedule.max_decels.get(i), self.max_decel, false),
        ];
        for (planned, robot, accel) in limits {
            let planned = planned.copied().unwrap_or(f64::INFINITY);
            if planned.is_finite() && planned > robot * (1.0 + 1e-9) {
                let (schedule, robot) = (planned, robot);
                return Err(if accel {
                    Mismatch::MaxAccel { schedule, robot }
                } else {
                    Mismatch::MaxDecel { schedule, robot }
                });
            }
        }
        Ok(())
    }
}

/// The first robot whose declared body `schedule` does not fit, and why (`bodies[i]` is
/// robot i's declaration, `None` while it has not declared one; a declaration that names
/// another robot is malformed).
pub fn first_misfit(bodies: &[Option<Body>], schedule: &Schedule) -> Option<(usize, Mismatch)> {
    bodies.iter().enumerate().find_map(|(i, b)| {
        let b = b.as_ref()?;
        let fits = if b.robot as usize == i {
            b.admits(schedule)
        } else {
            Err(Mismatch::Malformed)
        };
        fits.err().map(|e| (i, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule(length: f64, width: f64, speed: f64, accel: f64) -> alloc::boxed::Box<Schedule> {
        let mut s = Schedule::boxed();
        let _ = s
            .footprints
            .push(Footprint::rectangle(length, width).unwrap());
        let _ = s.max_speeds.push(speed);
        let _ = s.max_accels.push(accel);
        let _ = s.max_decels.push(accel);
        s
    }

    fn robot(length: f64, width: f64, speed: f64, accel: f64) -> Body {
        Body::new(
            0,
            &Footprint::rectangle(length, width).unwrap(),
            speed,
            accel,
            accel,
        )
    }

    #[test]
    fn a_schedule_for_a_body_at_least_as_large_and_no_faster_fits() {
        let r = robot(0.4, 0.3, 1.0, 1.0);
        assert_eq!(r.admits(&schedule(0.4, 0.3, 1.0, 1.0)), Ok(()));
        assert_eq!(r.admits(&schedule(0.5, 0.4, 0.8, 0.5)), Ok(()));
        // No acceleration model in the schedule: fits (the monitor judges the motion).
        assert_eq!(r.admits(&schedule(0.4, 0.3, 1.0, f64::INFINITY)), Ok(()));
        assert_eq!(Body::of_schedule(&schedule(0.4, 0.3, 1.0, 1.0), 0), Some(r));
    }

    #[test]
    fn a_smaller_footprint_or_a_higher_limit_is_named() {
        let r = robot(0.4, 0.3, 1.0, 1.0);
        let e = r.admits(&schedule(0.02, 0.02, 1.0, 1.0)).unwrap_err();
        let Mismatch::Footprint { outside, .. } = e else {
            panic!("{e:?}");
        };
        assert!((outside - 0.19).abs() < 1e-9, "{outside}");
        use alloc::string::ToString;
        assert!(e
            .to_string()
            .starts_with("footprint: the schedule's footprint is smaller"));
        // Shorter by 2 cm at one end only.
        assert!(matches!(
            r.admits(&schedule(0.38, 0.3, 1.0, 1.0)),
            Err(Mismatch::Footprint { .. })
        ));
        assert_eq!(
            r.admits(&schedule(0.4, 0.3, 10.0, 1.0)),
            Err(Mismatch::MaxSpeed {
                schedule: 10.0,
                robot: 1.0
            })
        );
        assert!(matches!(
            r.admits(&schedule(0.4, 0.3, 1.0, 2.0)),
            Err(Mismatch::MaxAccel { .. })
        ));
        let mut bad = r;
        bad.vertices = 2;
        assert_eq!(
            bad.admits(&schedule(0.4, 0.3, 1.0, 1.0)),
            Err(Mismatch::Malformed)
        );
        bad = r;
        bad.max_speed = f64::NAN;
        assert_eq!(
            bad.admits(&schedule(0.4, 0.3, 1.0, 1.0)),
            Err(Mismatch::Malformed)
        );
        bad = r;
        bad.robot = 7;
        assert_eq!(
            bad.admits(&schedule(0.4, 0.3, 1.0, 1.0)),
            Err(Mismatch::Malformed)
        );
        // Over the fleet: undeclared robots wait, a declaration for another robot is refused.
        let sch = schedule(0.4, 0.3, 1.0, 1.0);
        assert_eq!(first_misfit(&[None], &sch), None);
        assert_eq!(first_misfit(&[Some(r)], &sch), None);
        let mut other = r;
        other.robot = 1;
        assert_eq!(
            first_misfit(&[Some(other)], &sch),
            Some((0, Mismatch::Malformed))
        );
        let slow = robot(0.4, 0.3, 0.5, 1.0);
        assert!(matches!(
            first_misfit(&[Some(slow)], &sch),
            Some((0, Mismatch::MaxSpeed { .. }))
        ));
    }
}
