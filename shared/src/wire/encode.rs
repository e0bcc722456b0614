//! Encoding a schedule into bytes, from its records ([`encode`]) or from a decoded
//! [`Schedule`] ([`Schedule::encode_into`]), with the checksum trailer.

use serde::Serialize;

use super::{
    checksum, Schedule, WireError, WireHeader, WireKnot, WireRobot, WireSegment, CHECKSUM_LEN,
    MAGIC, VERSION,
};
use crate::MAX_ROBOTS;

/// Encodes a schedule into `buf`, with its checksum trailer, and returns the number of
/// bytes written. `robots` and `knots` must hold as many items as the header says.
pub fn encode(
    buf: &mut [u8],
    header: &WireHeader,
    robots: &[WireRobot],
    knots: &[WireKnot],
) -> Result<usize, WireError> {
    if robots.len() != header.robots as usize {
        return Err(WireError::RobotCount {
            found: robots.len(),
        });
    }
    if knots.len() != header.knots as usize {
        return Err(WireError::KnotCount { found: knots.len() });
    }
    let mut used = 0;
    put(header, buf, &mut used)?;
    for r in robots {
        put(r, buf, &mut used)?;
    }
    for k in knots {
        put(k, buf, &mut used)?;
    }
    seal(buf, used)
}

impl Schedule {
    /// Encodes this schedule (as [`encode`] does, with its checksum trailer) into `buf` and
    /// returns the number of bytes written: for tools and tests that change a decoded
    /// schedule. Each robot starts at its path's pose at `s = 0`.
    pub fn encode_into(&self, buf: &mut [u8]) -> Result<usize, WireError> {
        let m = self.names.len();
        let header = WireHeader {
            magic: MAGIC,
            version: VERSION,
            robots: u16::try_from(m).map_err(|_| WireError::RobotCount { found: m })?,
            knots: u32::try_from(self.knots.len()).map_err(|_| WireError::KnotCount {
                found: self.knots.len(),
            })?,
            dt: self.dt,
            eta: self.safety.eta,
            d_star: self.safety.d_star,
            u_max: self.safety.u_max,
            margin: self.margin,
            step: self.step,
            revision: self.revision,
        };
        if (
            self.max_speeds.len(),
            self.max_accels.len(),
            self.max_decels.len(),
            self.paths.len(),
            self.footprints.len(),
        ) != (m, m, m, m, m)
        {
            return Err(WireError::RobotCount { found: m });
        }
        let mut used = 0;
        put(&header, buf, &mut used)?;
        for i in 0..m {
            let start = self.paths[i].pose(0.0);
            let mut segments = heapless::Vec::new();
            for seg in self.paths[i].segments() {
                let w = match *seg {
                    crate::path::Segment::Line { length, .. } => WireSegment::Line(length),
                    crate::path::Segment::Arc { radius, turn, .. } => {
                        WireSegment::Arc(radius, turn)
                    }
                    crate::path::Segment::Pivot { radius, turn, .. } => {
                        WireSegment::Pivot(radius, turn)
                    }
                };
                // Both capacities are MAX_SEGMENTS.
                let _ = segments.push(w);
            }
            let mut footprint = heapless::Vec::new();
            for v in self.footprints[i].vertices() {
                // Both capacities are MAX_FOOTPRINT_VERTICES.
                let _ = footprint.push([v.x, v.y]);
            }
            let robot = WireRobot {
                name: self.names[i].clone(),
                max_speed: self.max_speeds[i],
                max_accel: self.max_accels[i],
                max_decel: self.max_decels[i],
                start: [start.position.x, start.position.y],
                heading: start.heading,
                segments,
                footprint,
            };
            put(&robot, buf, &mut used)?;
        }
        for k in &self.knots {
            let m = m.min(MAX_ROBOTS);
            let list = |x: &[f64; MAX_ROBOTS]| {
                heapless::Vec::from_slice(&x[..m]).map_err(|_| WireError::RobotCount { found: m })
            };
            let knot = WireKnot {
                t: k.t,
                s: list(&k.s)?,
                v: list(&k.v)?,
                a: list(&k.a)?,
            };
            put(&knot, buf, &mut used)?;
        }
        seal(buf, used)
    }
}

/// Appends the checksum trailer of the `used` bytes of `buf` and returns the encoding's
/// length: the one place the trailer is written.
fn seal(buf: &mut [u8], used: usize) -> Result<usize, WireError> {
    let crc = checksum(&buf[..used]).to_le_bytes();
    buf.get_mut(used..used + CHECKSUM_LEN)
        .ok_or(WireError::Truncated)?
        .copy_from_slice(&crc);
    Ok(used + CHECKSUM_LEN)
}

fn put<T: Serialize>(item: &T, buf: &mut [u8], used: &mut usize) -> Result<(), WireError> {
    let n = postcard::to_slice(item, buf.get_mut(*used..).ok_or(WireError::Truncated)?)
        .map_err(|_| WireError::Truncated)?
        .len();
    *used += n;
    Ok(())
}
