//! The schedule as it travels through shared memory: postcard bytes with a format
//! version, decoded in place into fixed-capacity storage ([`Schedule`]).
//!
//! The bytes are a [`WireHeader`], then one [`WireRobot`] per robot, then one [`WireKnot`]
//! per knot, each postcard-encoded, then the CRC-32 (IEEE, little-endian) of everything
//! before it. Decoding reads them one at a time, so no large value is ever built on the
//! stack, and checks everything: a truncated, corrupted, wrong-version or over-capacity
//! schedule is rejected with a [`WireError`] and leaves the destination empty. The checksum
//! catches what the structure cannot: a flipped bit in a number that is still a valid
//! number would otherwise decode as a different, valid-looking schedule.
//!
//! The records of the encoding are in `records`, the errors in `error`, the decoded
//! [`Schedule`] and its queries in `schedule`, decoding in `decode` and encoding (with the
//! checksum trailer) in `encode`.

mod decode;
mod encode;
mod error;
mod records;
mod schedule;

pub use encode::encode;
pub use error::WireError;
pub use records::{jump_velocities, WireHeader, WireKnot, WireRobot, WireSegment};
pub use schedule::{Knot, Schedule};

use crate::{MAX_FOOTPRINT_VERTICES, MAX_ROBOTS, MAX_SEGMENTS};

/// First bytes of every encoded schedule.
pub const MAGIC: [u8; 4] = *b"PCSC";
/// Version of the encoding; a decoder takes only its own version. Version 2 added the
/// checksum trailer; version 3 each knot's velocities and accelerations (the schedule is
/// piecewise quadratic in time) and each robot's acceleration limits; version 4 turns on
/// the spot (a third kind of segment, [`WireSegment::Pivot`]). The header's first fields
/// (magic, version) stay where they are, so every version refuses every other.
pub const VERSION: u16 = 4;
/// Bytes of the checksum trailer.
pub const CHECKSUM_LEN: usize = 4;
/// Largest number of knots in a schedule.
pub const MAX_KNOTS: usize = 8192;
/// Longest robot name, bytes.
pub const MAX_NAME: usize = 32;
/// Largest encoded schedule, bytes (a bound for shared-memory slices).
pub const MAX_ENCODED: usize = 64
    + MAX_ROBOTS * (MAX_NAME + 48 + MAX_SEGMENTS * 18 + MAX_FOOTPRINT_VERTICES * 16)
    + MAX_ROBOTS * 16
    + MAX_KNOTS * (12 + 8 * (3 * MAX_ROBOTS + 1))
    + CHECKSUM_LEN;

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The CRC-32 (IEEE 802.3, as zlib computes it) of `bytes`: the trailer of an encoded
/// schedule is this over every byte before it.
pub fn checksum(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

/// The identity of an encoded schedule: the 64-bit FNV-1a hash of its bytes. Setpoints
/// carry it, so a driver obeys only setpoints of the schedule it connected to.
pub fn digest(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
