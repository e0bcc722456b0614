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

use core::fmt;

use serde::{Deserialize, Serialize};

use crate::fleet::Fleet;
use crate::footprint::Footprint;
use crate::geometry::vec2;
use crate::path::{Path, PathBuilder};
use crate::safety::SafetyParams;
use crate::{MAX_FOOTPRINT_VERTICES, MAX_ROBOTS, MAX_SEGMENTS};

/// First bytes of every encoded schedule.
pub const MAGIC: [u8; 4] = *b"PCSC";
/// Version of the encoding; a decoder takes only its own version. Version 2 added the
/// checksum trailer; version 3 each knot's velocities and accelerations (the schedule is
/// piecewise quadratic in time) and each robot's acceleration limits. The header's first
/// fields (magic, version) stay where they are, so every version refuses every other.
pub const VERSION: u16 = 3;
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

/// The header of an encoded schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireHeader {
    /// [`MAGIC`].
    pub magic: [u8; 4],
    /// [`VERSION`].
    pub version: u16,
    /// Number of robots that follow.
    pub robots: u16,
    /// Number of knots that follow the robots.
    pub knots: u32,
    /// Trajectory period of the plan, s.
    pub dt: f64,
    /// Safety potential eta.
    pub eta: f64,
    /// Safety potential d*, m.
    pub d_star: f64,
    /// Potential limit U_max.
    pub u_max: f64,
    /// Clearance margin, m.
    pub margin: f64,
    /// Planner step, m.
    pub step: f64,
}

/// One segment of a robot's path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WireSegment {
    /// A straight line of this length, m.
    Line(f64),
    /// An arc: radius (m) and signed turn (rad, positive left).
    Arc(f64, f64),
}

/// One robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireRobot {
    /// Name.
    pub name: heapless::String<MAX_NAME>,
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Acceleration limit when speeding up, m/s² (`f64::INFINITY`: none, the plan may
    /// jump).
    pub max_accel: f64,
    /// Acceleration limit when slowing down, m/s² (`f64::INFINITY`: none).
    pub max_decel: f64,
    /// Start of the path, m.
    pub start: [f64; 2],
    /// Heading at the start, rad.
    pub heading: f64,
    /// The path's segments.
    pub segments: heapless::Vec<WireSegment, MAX_SEGMENTS>,
    /// The footprint polygon, body frame, counter-clockwise.
    pub footprint: heapless::Vec<[f64; 2], MAX_FOOTPRINT_VERTICES>,
}

/// One knot of the schedule: where each robot is at time `t`, and its velocity and
/// (constant) acceleration on the piece of the schedule that leaves the knot, so that
/// `s + v dt + a dt² / 2` is its position `dt` later, up to the next knot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireKnot {
    /// Time, s.
    pub t: f64,
    /// Position of each robot along its path, m.
    pub s: heapless::Vec<f64, MAX_ROBOTS>,
    /// Velocity of each robot leaving the knot, m/s.
    pub v: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration of each robot until the next knot, m/s² (0 at the last).
    pub a: heapless::Vec<f64, MAX_ROBOTS>,
}

/// Fills the velocities of `knots` as a schedule that jumps: each piece at the constant
/// velocity that takes it from its knot to the next (`a = 0`), at rest after the last.
pub fn jump_velocities(knots: &mut [WireKnot]) {
    for k in 0..knots.len() {
        let m = knots[k].s.len();
        knots[k].v.clear();
        knots[k].a.clear();
        for i in 0..m {
            let v = match knots.get(k + 1) {
                Some(next) if next.t > knots[k].t => {
                    (next.s[i] - knots[k].s[i]) / (next.t - knots[k].t)
                }
                _ => 0.0,
            };
            // Both capacities are MAX_ROBOTS.
            let _ = knots[k].v.push(v);
            let _ = knots[k].a.push(0.0);
        }
    }
}

/// Why encoded schedule bytes were rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WireError {
    /// The bytes end before the schedule does.
    Truncated,
    /// The bytes do not decode (corrupted, or a list over its capacity).
    Corrupt,
    /// The bytes do not start with [`MAGIC`].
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

/// A knot in fixed storage: values beyond the robot count are zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knot {
    /// Time, s.
    pub t: f64,
    /// Positions, m.
    pub s: [f64; MAX_ROBOTS],
    /// Velocities leaving the knot, m/s.
    pub v: [f64; MAX_ROBOTS],
    /// Accelerations until the next knot, m/s².
    pub a: [f64; MAX_ROBOTS],
}

impl Knot {
    /// Robot `i`'s position `tau` after this knot (within its piece), m.
    pub fn position(&self, i: usize, tau: f64) -> f64 {
        self.s[i] + self.v[i] * tau + 0.5 * self.a[i] * tau * tau
    }

    /// Robot `i`'s velocity `tau` after this knot (within its piece), m/s.
    pub fn velocity(&self, i: usize, tau: f64) -> f64 {
        self.v[i] + self.a[i] * tau
    }
}

/// A decoded schedule in fixed-capacity storage (about 25 MB: keep it boxed). It is
/// not `Clone`, since a clone passes over the stack: [`Schedule::copy_from`] and
/// [`Schedule::boxed_copy`] copy in place.
#[derive(Debug)]
pub struct Schedule {
    /// Trajectory period of the plan, s.
    pub dt: f64,
    /// Safety potential parameters.
    pub safety: SafetyParams,
    /// Clearance margin, m.
    pub margin: f64,
    /// Planner step, m.
    pub step: f64,
    /// Robot names.
    pub names: heapless::Vec<heapless::String<MAX_NAME>, MAX_ROBOTS>,
    /// Top speeds, m/s.
    pub max_speeds: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration limits when speeding up, m/s² (`f64::INFINITY`: none).
    pub max_accels: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration limits when slowing down, m/s² (`f64::INFINITY`: none).
    pub max_decels: heapless::Vec<f64, MAX_ROBOTS>,
    /// Paths.
    pub paths: heapless::Vec<Path, MAX_ROBOTS>,
    /// Footprints.
    pub footprints: heapless::Vec<Footprint, MAX_ROBOTS>,
    /// Knots of the coordination path in time.
    pub knots: heapless::Vec<Knot, MAX_KNOTS>,
}

fn take<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<(T, &'a [u8]), WireError> {
    postcard::take_from_bytes(bytes).map_err(|e| match e {
        postcard::Error::DeserializeUnexpectedEnd => WireError::Truncated,
        _ => WireError::Corrupt,
    })
}

#[cfg(any(feature = "alloc", test))]
impl Schedule {
    /// An empty schedule made in place on the heap. `Box::new(Schedule::new())` builds its
    /// megabytes on the stack first (twice in a debug build), far more than a thread's
    /// 2 MB, and so would writing an empty `heapless::Vec` of knots into place (its
    /// storage is inline: about 25 MB at [`MAX_KNOTS`] knots of [`MAX_ROBOTS`] robots).
    /// So the memory comes zeroed (untouched pages of a fresh mapping, which costs
    /// nothing) and only the numbers are written: a `heapless::Vec` is its length and
    /// uninitialised storage, so zero bytes are an empty one (checked below and by a test).
    pub fn boxed() -> alloc::boxed::Box<Schedule> {
        let layout = core::alloc::Layout::new::<Schedule>();
        // SAFETY: the layout is a Schedule's (not zero-sized).
        let p = unsafe { alloc::alloc::alloc_zeroed(layout) }.cast::<Schedule>();
        if p.is_null() {
            alloc::alloc::handle_alloc_error(layout);
        }
        let empty = Schedule::new_params();
        // SAFETY: `p` is a fresh, zeroed allocation of a Schedule's layout from the global
        // allocator, so a Box may own it. The four number fields are written here; every
        // other field is a `heapless::Vec` (a length and storage of `MaybeUninit`), for
        // which zero bytes are a valid, empty value.
        let b = unsafe {
            (&raw mut (*p).dt).write(empty.0);
            (&raw mut (*p).safety).write(empty.1);
            (&raw mut (*p).margin).write(empty.2);
            (&raw mut (*p).step).write(empty.3);
            alloc::boxed::Box::from_raw(p)
        };
        // Cheap next to the allocation, and it guards the layout assumption.
        assert!(
            b.names.is_empty()
                && b.max_speeds.is_empty()
                && b.max_accels.is_empty()
                && b.max_decels.is_empty()
                && b.paths.is_empty()
                && b.footprints.is_empty()
                && b.knots.is_empty()
        );
        b
    }

    /// A copy of `self` on the heap, made in place (see [`Schedule::boxed`]).
    pub fn boxed_copy(&self) -> alloc::boxed::Box<Schedule> {
        let mut b = Schedule::boxed();
        b.copy_from(self);
        b
    }
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::new()
    }
}

impl Schedule {
    /// The parameters of an empty schedule: dt, safety, margin, step.
    const fn new_params() -> (f64, SafetyParams, f64, f64) {
        let safety = SafetyParams {
            eta: 1.0,
            d_star: 1.0,
            u_max: 1.0,
        };
        (0.0, safety, 0.0, 0.0)
    }

    /// An empty schedule (about 25 MB: with `alloc`, [`Schedule::boxed`] makes one on
    /// the heap without passing it over the stack).
    pub fn new() -> Schedule {
        let (dt, safety, margin, step) = Schedule::new_params();
        Schedule {
            dt,
            safety,
            margin,
            step,
            names: heapless::Vec::new(),
            max_speeds: heapless::Vec::new(),
            max_accels: heapless::Vec::new(),
            max_decels: heapless::Vec::new(),
            paths: heapless::Vec::new(),
            footprints: heapless::Vec::new(),
            knots: heapless::Vec::new(),
        }
    }

    /// Makes `self` a copy of `other` without building one on the stack (as `clone` does).
    pub fn copy_from(&mut self, other: &Schedule) {
        self.clear();
        self.dt = other.dt;
        self.safety = other.safety;
        self.margin = other.margin;
        self.step = other.step;
        // Same capacities: nothing is lost.
        let _ = self.names.extend_from_slice(&other.names);
        let _ = self.max_speeds.extend_from_slice(&other.max_speeds);
        let _ = self.max_accels.extend_from_slice(&other.max_accels);
        let _ = self.max_decels.extend_from_slice(&other.max_decels);
        let _ = self.paths.extend_from_slice(&other.paths);
        let _ = self.footprints.extend_from_slice(&other.footprints);
        let _ = self.knots.extend_from_slice(&other.knots);
    }

    fn clear(&mut self) {
        self.names.clear();
        self.max_speeds.clear();
        self.max_accels.clear();
        self.max_decels.clear();
        self.paths.clear();
        self.footprints.clear();
        self.knots.clear();
    }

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

    /// Number of robots (0 when empty).
    pub fn dim(&self) -> usize {
        self.paths.len()
    }

    /// True when no schedule is loaded.
    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// The plan's duration, s.
    pub fn makespan(&self) -> f64 {
        self.knots.last().map(|k| k.t).unwrap_or(0.0)
    }

    /// The robots' geometry.
    pub fn fleet(&self) -> Fleet<'_> {
        Fleet {
            paths: &self.paths,
            footprints: &self.footprints,
        }
    }

    /// Index of the leg (knot pair `k`, `k + 1`) that contains time `t`.
    fn leg(&self, t: f64) -> usize {
        let n = self.knots.len();
        let k = self.knots.partition_point(|knot| knot.t <= t);
        k.clamp(1, n - 1) - 1
    }

    /// The earliest time at which the plan has robot `i` at `s` or beyond (0 for `s` at or
    /// before the start; the makespan when the plan never gets there).
    pub fn time_reaching(&self, i: usize, s: f64) -> f64 {
        let Some(first) = self.knots.first() else {
            return 0.0;
        };
        if i >= self.dim() || first.s[i] >= s {
            return 0.0;
        }
        for w in self.knots.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let dt = b.t - a.t;
            // The piece's extremes are at its ends or where its velocity is zero.
            let turn = if a.a[i] != 0.0 {
                (-a.v[i] / a.a[i]).clamp(0.0, dt)
            } else {
                0.0
            };
            let highest = a.position(i, dt).max(a.position(i, turn)).max(b.s[i]);
            if highest >= s {
                // Bisection for the first time at or beyond `s` (the piece may go back).
                let (mut lo, mut hi) = (0.0, if a.position(i, turn) >= s { turn } else { dt });
                if a.position(i, hi) < s {
                    return b.t;
                }
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if a.position(i, mid) >= s {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return a.t + hi;
            }
        }
        self.makespan()
    }

    /// The knot of the piece holding `t` and the time into it, `None` at and after the end.
    fn piece(&self, t: f64) -> Option<(&Knot, f64)> {
        if self.knots.len() < 2 || t >= self.makespan() {
            return None;
        }
        let a = &self.knots[self.leg(t.max(0.0))];
        Some((a, (t - a.t).max(0.0)))
    }

    /// Robot `i`'s planned position at time `t` (clamped to the plan), m.
    pub fn position_at(&self, i: usize, t: f64) -> f64 {
        match self.piece(t) {
            Some((a, tau)) => a.position(i, tau),
            None => self.knots.last().map(|k| k.s[i]).unwrap_or(0.0),
        }
    }

    /// Robot `i`'s planned velocity at time `t` (leaving a knot at `t`; zero at and after
    /// the end), m/s.
    pub fn velocity_of(&self, i: usize, t: f64) -> f64 {
        self.piece(t)
            .map(|(a, tau)| a.velocity(i, tau))
            .unwrap_or(0.0)
    }

    /// Robot `i`'s planned acceleration at time `t` (zero at and after the end), m/s².
    pub fn acceleration_of(&self, i: usize, t: f64) -> f64 {
        self.piece(t).map(|(a, _)| a.a[i]).unwrap_or(0.0)
    }

    /// The planned state at time `t` (clamped to the plan) into `out[..dim]`.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, tau)) => {
                for (i, o) in out[..m].iter_mut().enumerate() {
                    *o = a.position(i, tau);
                }
            }
            None => {
                if let Some(last) = self.knots.last() {
                    out[..m].copy_from_slice(&last.s[..m]);
                }
            }
        }
    }

    /// The planned velocities at time `t` (those leaving a knot at `t`; zero at and after
    /// the end) into `out[..dim]`.
    pub fn velocity_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, tau)) => {
                for (i, o) in out[..m].iter_mut().enumerate() {
                    *o = a.velocity(i, tau);
                }
            }
            None => out[..m].iter_mut().for_each(|v| *v = 0.0),
        }
    }

    /// The planned accelerations at time `t` (zero at and after the end) into `out[..dim]`.
    pub fn acceleration_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, _)) => out[..m].copy_from_slice(&a.a[..m]),
            None => out[..m].iter_mut().for_each(|v| *v = 0.0),
        }
    }

    /// True when robot `i` has an acceleration limit (its speed must be continuous).
    pub fn is_limited(&self, i: usize) -> bool {
        self.max_accels.get(i).is_some_and(|a| a.is_finite())
            || self.max_decels.get(i).is_some_and(|a| a.is_finite())
    }

    /// Sets every knot's velocities to those of a schedule that jumps: the constant
    /// velocity to the next knot (`a = 0`), at rest at the last (for tools and tests that
    /// move knots).
    pub fn jump_velocities(&mut self) {
        let m = self.dim();
        for k in 0..self.knots.len() {
            let next = self.knots.get(k + 1).copied();
            let knot = &mut self.knots[k];
            for i in 0..m {
                knot.v[i] = match next {
                    Some(n) if n.t > knot.t => (n.s[i] - knot.s[i]) / (n.t - knot.t),
                    _ => 0.0,
                };
                knot.a[i] = 0.0;
            }
        }
    }
}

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

impl core::error::Error for WireError {}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;

    #[test]
    fn a_boxed_schedule_is_empty_and_fills_to_capacity_off_the_stack() {
        // On a thread with a small stack, far smaller than a schedule: nothing may pass over it.
        let filled = std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(|| {
                let mut b = Schedule::boxed();
                assert!(b.names.is_empty() && b.paths.is_empty() && b.knots.is_empty());
                assert_eq!((b.dt, b.margin, b.step), (0.0, 0.0, 0.0));
                let knot = Knot {
                    t: 0.0,
                    s: [0.0; MAX_ROBOTS],
                    v: [0.0; MAX_ROBOTS],
                    a: [0.0; MAX_ROBOTS],
                };
                // Every slot of the zeroed storage is writable; one more is handed back.
                for k in 0..MAX_KNOTS {
                    let mut at = knot;
                    at.t = k as f64;
                    assert!(b.knots.push(at).is_ok());
                }
                assert!(b.knots.push(knot).is_err());
                b.knots.len()
            })
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(filled, MAX_KNOTS);
    }
}
