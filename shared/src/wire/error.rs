//! Why encoded schedule bytes were rejected ([`WireError`]) and the messages that say so.

use core::fmt;

use super::{MAX_KNOTS, VERSION};
use crate::MAX_ROBOTS;

/// Why encoded schedule bytes were rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WireError {
    /// The bytes end before the schedule does.
    Truncated,
    /// The bytes do not decode (corrupted, or a list over its capacity).
    Corrupt,
    /// The bytes do not start with [`MAGIC`](super::MAGIC).
    NotASchedule,
    /// Another version of the encoding.
    Version {
        /// The version found.
        found: u16,
    },
    /// More robots than [`MAX_ROBOTS`], or fewer than two.
    RobotCount {
        /// The count found.
        found: usize,
    },
    /// More knots than [`MAX_KNOTS`], or fewer than two.
    KnotCount {
        /// The count found.
        found: usize,
    },
    /// A parameter of the header is not a finite positive number.
    BadParameter(&'static str),
    /// Robot `index` is invalid (name, speed, path or footprint).
    BadRobot {
        /// Index of the robot.
        index: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// Knot `index` is invalid (wrong length, not finite, time not increasing, off a path).
    BadKnot {
        /// Index of the knot.
        index: usize,
    },
    /// The checksum trailer does not match the bytes before it.
    Checksum {
        /// The trailer found.
        found: u32,
        /// The checksum of the bytes.
        computed: u32,
    },
    /// Bytes are left after the checksum.
    TrailingBytes {
        /// How many.
        count: usize,
    },
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            WireError::Truncated => write!(f, "the schedule is truncated"),
            WireError::Corrupt => write!(f, "the schedule is corrupted (or a list exceeds its capacity)"),
            WireError::NotASchedule => write!(f, "the bytes are not a paracord schedule"),
            WireError::Version { found } => write!(
                f,
                "schedule format version {found}, this executor reads version {VERSION} ({})",
                if found < VERSION {
                    "an older planner wrote it: publish it again with this version's `paracord publish`"
                } else {
                    "a newer planner wrote it: update paracord-exec and the drivers"
                }
            ),
            WireError::RobotCount { found } => write!(f, "{found} robots: a schedule has 2 to {MAX_ROBOTS}"),
            WireError::KnotCount { found } => write!(f, "{found} knots: a schedule has 2 to {MAX_KNOTS}"),
            WireError::BadParameter(what) => write!(f, "the schedule's {what} is not a finite number > 0"),
            WireError::BadRobot { index, what } => write!(f, "robot {index} of the schedule: {what}"),
            WireError::BadKnot { index } => write!(
                f,
                "knot {index} of the schedule is invalid (wrong length, not finite, time not increasing, or off a path)"
            ),
            WireError::Checksum { found, computed } => write!(
                f,
                "the schedule's checksum is {found:08x} but its bytes give {computed:08x}: it was corrupted on the way"
            ),
            WireError::TrailingBytes { count } => write!(f, "{count} unexpected bytes after the schedule"),
        }
    }
}

impl core::error::Error for WireError {}
