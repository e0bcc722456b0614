//! The shared-memory schedule encoding (`paracord_shared::wire`) against the planner's
//! encoder (`export::schedule_wire`): a round trip on every shipped scenario, and the
//! decoder's rejection of truncated, corrupted, wrong-version, over-capacity and invalid
//! bytes, always leaving the destination empty on error.

#![allow(clippy::needless_range_loop)] // index loops over robots read clearer in checks

use std::path::Path as FsPath;
use std::sync::OnceLock;

use paracord_planner::export::schedule_wire;
use paracord_planner::ramp::Profile;
use paracord_planner::scenario::Scenario;
use paracord_planner::space::Space;
use paracord_shared::geometry::wrap_angle;
use paracord_shared::wire::{
    checksum, Schedule, WireError, WireHeader, WireKnot, WireRobot, CHECKSUM_LEN, MAX_KNOTS,
    VERSION,
};
use proptest::prelude::*;

mod common;
use common::config_files;

const TOL: f64 = 1e-9;

/// A change made to one part of a good schedule (with an argument `A`).
type Change<T, A = ()> = Box<dyn Fn(&mut T, A)>;

/// A shipped scenario, planned (with fewer samples) and encoded.
struct Planned {
    file: String,
    names: Vec<String>,
    space: Space,
    profile: Profile,
    dt: f64,
    bytes: Vec<u8>,
}

fn plan_file(file: &FsPath) -> Planned {
    let mut sc = Scenario::load(file).unwrap();
    sc.params.samples = 300;
    let out = paracord_planner::plan(&sc, &mut |_| {})
        .unwrap_or_else(|_| panic!("{} has no plan with 300 samples", file.display()));
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let profile = out.time_safety.profile;
    let bytes = schedule_wire(&names, &out.space, &sc.accel_limits(), &profile, sc.dt).unwrap();
    Planned {
        file: file.display().to_string(),
        names,
        space: out.space,
        profile,
        dt: sc.dt,
        bytes,
    }
}

/// Every shipped scenario, planned once for all tests.
fn planned() -> &'static [Planned] {
    static PLANNED: OnceLock<Vec<Planned>> = OnceLock::new();
    PLANNED.get_or_init(|| config_files().iter().map(|f| plan_file(f)).collect())
}

fn by_dim(dim: usize) -> &'static Planned {
    planned()
        .iter()
        .find(|p| p.space.dim() == dim)
        .unwrap_or_else(|| panic!("no shipped scenario with {dim} robots"))
}

fn decoded(bytes: &[u8]) -> Box<Schedule> {
    let mut s = Schedule::boxed();
    s.decode_from(bytes).unwrap();
    s
}

fn assert_empty(s: &Schedule, what: &str) {
    assert_eq!(s.dim(), 0, "{what}: dim after an error");
    assert!(s.is_empty(), "{what}: knots left after an error");
    assert!(s.names.is_empty() && s.max_speeds.is_empty() && s.footprints.is_empty());
}

/// The encoded schedule split into its parts.
struct Parts {
    header: WireHeader,
    robots: Vec<WireRobot>,
    knots: Vec<WireKnot>,
}

impl Parts {
    fn split(bytes: &[u8]) -> Parts {
        let (header, mut rest): (WireHeader, _) = postcard::take_from_bytes(bytes).unwrap();
        let mut robots = Vec::new();
        for _ in 0..header.robots {
            let (r, next): (WireRobot, _) = postcard::take_from_bytes(rest).unwrap();
            robots.push(r);
            rest = next;
        }
        let mut knots = Vec::new();
        for _ in 0..header.knots {
            let (k, next): (WireKnot, _) = postcard::take_from_bytes(rest).unwrap();
            knots.push(k);
            rest = next;
        }
        assert_eq!(
            rest.len(),
            CHECKSUM_LEN,
            "the checksum trailer follows the knots"
        );
        let body = bytes.len() - CHECKSUM_LEN;
        assert_eq!(rest, checksum(&bytes[..body]).to_le_bytes());
        Parts {
            header,
            robots,
            knots,
        }
    }

    fn encode(&self) -> Vec<u8> {
        let mut out = postcard::to_allocvec(&self.header).unwrap();
        for r in &self.robots {
            out.extend(postcard::to_allocvec(r).unwrap());
        }
        for k in &self.knots {
            out.extend(postcard::to_allocvec(k).unwrap());
        }
        let crc = checksum(&out);
        out.extend(crc.to_le_bytes());
        out
    }
}

/// Decodes `bad` into a schedule that holds a good one, expects `want`, and an empty
/// schedule afterwards.
fn expect_error(good: &[u8], bad: &[u8], want: WireError, what: &str) {
    let mut s = decoded(good);
    assert_eq!(s.decode_from(bad), Err(want), "{what}");
    assert_empty(&s, what);
}

#[test]
fn every_shipped_scenario_survives_the_round_trip() {
    for p in planned() {
        let f = &p.file;
        let s = decoded(&p.bytes);
        let m = p.space.dim();
        assert_eq!(s.dim(), m, "{f}");
        assert!((s.dt - p.dt).abs() < TOL, "{f}");
        assert_eq!(s.step, p.space.step, "{f}");
        assert_eq!(s.margin, p.space.margin, "{f}");
        assert_eq!(s.safety, p.space.safety, "{f}");
        for i in 0..m {
            assert_eq!(s.names[i].as_str(), p.names[i], "{f}");
            assert_eq!(s.max_speeds[i], p.space.max_speeds[i], "{f}");
            let (l, l0) = (s.paths[i].length(), p.space.paths[i].length());
            assert!((l - l0).abs() < TOL, "{f} robot {i}: length {l} vs {l0}");
            assert!((l0 - p.space.lengths[i]).abs() < TOL, "{f}");
            let (fa, fb) = (s.footprints[i].vertices(), p.space.footprints[i].vertices());
            assert_eq!(fa.len(), fb.len(), "{f} robot {i}: footprint vertices");
            for (a, b) in fa.iter().zip(fb) {
                assert!((a - b).norm() < TOL, "{f} robot {i}: vertex {a:?} vs {b:?}");
            }
            for j in 0..=50 {
                let u = l0 * j as f64 / 50.0;
                let (a, b) = (s.paths[i].pose(u), p.space.paths[i].pose(u));
                assert!(
                    (a.position - b.position).norm() < TOL
                        && wrap_angle(a.heading - b.heading).abs() < TOL,
                    "{f} robot {i} at s = {u}: {a:?} vs {b:?}"
                );
            }
        }
        let q = &p.profile;
        assert_eq!(s.knots.len(), q.len(), "{f}");
        for k in 0..q.len() {
            let knot = &s.knots[k];
            assert_eq!(knot.t, q.times[k], "{f} knot {k}");
            assert_eq!(&knot.s[..m], q.knot(k), "{f} knot {k}");
            assert_eq!(&knot.v[..m], q.velocity(k), "{f} knot {k}");
            for i in 0..m {
                assert_eq!(knot.a[i], q.acceleration(k, i), "{f} knot {k}");
            }
            for x in [&knot.s, &knot.v, &knot.a] {
                assert!(x[m..].iter().all(|&x| x == 0.0), "{f} knot {k}");
            }
        }
        assert_eq!(s.makespan(), q.makespan(), "{f}");
        let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
        for j in 0..200 {
            let t = q.makespan() * j as f64 / 199.0;
            s.state_at(t, &mut a);
            q.state_at(t, &mut b);
            for i in 0..m {
                assert!((a[i] - b[i]).abs() < TOL, "{f} at t = {t}: {a:?} vs {b:?}");
            }
            s.velocity_at(t, &mut a);
            q.velocity_at(t, &mut b);
            for i in 0..m {
                assert!(
                    (a[i] - b[i]).abs() < TOL,
                    "{f} at t = {t}: v {a:?} vs {b:?}"
                );
            }
        }
        let mut v = vec![0.0; m];
        s.velocity_at(q.makespan(), &mut v);
        assert!(v.iter().all(|&x| x == 0.0), "{f}: moving at the end");
    }
}

/// What `paracord publish` offers (`schedule.json` read back by `saved::parse_wire`, with
/// no coordination space built) is byte for byte what the planner encodes in process, for
/// both plans of every shipped scenario.
#[test]
fn the_schedule_json_gives_the_bytes_of_the_plan() {
    use paracord_planner::export::{schedule_json, RoadmapSize};
    for file in config_files() {
        let mut sc = Scenario::load(&file).unwrap();
        sc.params.samples = 300;
        let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
        let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
        let size = RoadmapSize {
            vertices: out.roadmap.len(),
            edges: out.roadmap.edges.len(),
        };
        for sol in [&out.time_only, &out.time_safety] {
            let text = schedule_json(&sc, &sol.profile, &sol.metrics, "time-only", sol.mu, size);
            let offered =
                paracord_planner::saved::parse_wire(&text, FsPath::new("schedule.json")).unwrap();
            let limits = sc.accel_limits();
            let planned = schedule_wire(&names, &out.space, &limits, &sol.profile, sc.dt).unwrap();
            assert!(offered == planned, "{}: the bytes differ", file.display());
        }
    }
}

#[test]
fn every_truncation_is_rejected_and_leaves_the_schedule_empty() {
    for p in planned() {
        let mut s = Schedule::boxed();
        for len in 0..p.bytes.len() {
            s.decode_from(&p.bytes).unwrap();
            let what = format!("{} cut to {len} of {} bytes", p.file, p.bytes.len());
            let r = s.decode_from(&p.bytes[..len]);
            assert!(r.is_err(), "{what}: accepted");
            assert_empty(&s, &what);
        }
    }
}

#[test]
fn a_truncation_after_the_magic_is_reported_as_truncated() {
    for p in planned() {
        let mut s = Schedule::boxed();
        for len in 4..p.bytes.len() {
            let r = s.decode_from(&p.bytes[..len]);
            assert_eq!(
                r,
                Err(WireError::Truncated),
                "{} cut to {len} of {} bytes",
                p.file,
                p.bytes.len()
            );
        }
        assert_eq!(s.decode_from(&[]), Err(WireError::Truncated));
    }
}

fn corruption_target() -> &'static Planned {
    by_dim(2)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The checksum makes this strict: every changed byte, wherever it is and whatever
    /// its new value, is rejected, and the schedule that was there is gone.
    #[test]
    fn a_corrupted_byte_is_always_rejected_and_leaves_the_schedule_empty(
        at in any::<prop::sample::Index>(),
        value in any::<u8>(),
    ) {
        let p = corruption_target();
        let mut bytes = p.bytes.clone();
        let at = at.index(bytes.len());
        prop_assume!(bytes[at] != value);
        bytes[at] = value;
        let mut s = decoded(&p.bytes);
        let r = s.decode_from(&bytes);
        prop_assert!(r.is_err(), "byte {} = {}: accepted", at, value);
        prop_assert_eq!(s.dim(), 0, "byte {} = {}: {:?}", at, value, r);
        prop_assert!(s.is_empty(), "byte {} = {}: {:?}", at, value, r);
    }
}

#[test]
fn the_checksum_is_the_standard_crc32() {
    // The check value of CRC-32/ISO-HDLC (zlib's crc32) for the ASCII digits 1 to 9.
    assert_eq!(checksum(b"123456789"), 0xcbf4_3926);
}

/// A flipped low bit of a position is still a valid number on its path: only the checksum
/// can tell, and it does.
#[test]
fn a_changed_number_that_still_makes_sense_fails_the_checksum() {
    let good = &corruption_target().bytes;
    let body = good.len() - CHECKSUM_LEN;
    // The body ends with the last knot's positions, velocities and accelerations, each a
    // list of `m` f64 (postcard writes a length byte, then each as 8 little-endian bytes):
    // the last position's lowest byte is `2 (8 m + 1) + 8` bytes before the end, and
    // changes it by about 1e-15 m.
    let m = decoded(good).dim();
    let mut bad = good.clone();
    bad[body - 2 * (8 * m + 1) - 8] ^= 1;
    let found = u32::from_le_bytes(good[body..].try_into().unwrap());
    let want = WireError::Checksum {
        found,
        computed: checksum(&bad[..body]),
    };
    expect_error(good, &bad, want, "lowest bit of the last position");
    // The same bytes with their checksum recomputed decode: the structure was fine.
    let crc = checksum(&bad[..body]).to_le_bytes();
    bad[body..].copy_from_slice(&crc);
    let mut s = decoded(good);
    s.decode_from(&bad).unwrap();
    assert_ne!(
        s.knots[s.knots.len() - 1].s[s.dim() - 1],
        decoded(good).knots[s.knots.len() - 1].s[s.dim() - 1]
    );
}

#[test]
fn wrong_magic_is_not_a_schedule() {
    let good = &corruption_target().bytes;
    let mut bad = good.clone();
    bad[0] ^= 0xff;
    expect_error(good, &bad, WireError::NotASchedule, "first byte changed");
    let mut bad = good.clone();
    bad[3] = b'X';
    expect_error(good, &bad, WireError::NotASchedule, "fourth byte changed");
}

#[test]
fn another_version_is_rejected_with_its_number() {
    let good = &corruption_target().bytes;
    let (mut header, rest): (WireHeader, _) = postcard::take_from_bytes(good).unwrap();
    assert_eq!(header.version, VERSION);
    // Version 1 (before the checksum) and a version from the future.
    for version in [1, VERSION + 1] {
        header.version = version;
        let mut bad = postcard::to_allocvec(&header).unwrap();
        bad.extend_from_slice(rest);
        let want = WireError::Version { found: version };
        expect_error(good, &bad, want, &format!("version {version}"));
    }
}

#[test]
fn robot_and_knot_counts_out_of_range_are_rejected() {
    let good = &corruption_target().bytes;
    let parts = Parts::split(good);
    assert_eq!(
        parts.encode(),
        *good,
        "split and re-encode must give the same bytes"
    );
    for robots in [0u16, 1, 129, u16::MAX] {
        let mut p = Parts::split(good);
        p.header.robots = robots;
        let want = WireError::RobotCount {
            found: robots as usize,
        };
        expect_error(good, &p.encode(), want, &format!("{robots} robots"));
    }
    for knots in [0u32, 1, MAX_KNOTS as u32 + 1, u32::MAX] {
        let mut p = Parts::split(good);
        p.header.knots = knots;
        let want = WireError::KnotCount {
            found: knots as usize,
        };
        expect_error(good, &p.encode(), want, &format!("{knots} knots"));
    }
}

#[test]
fn trailing_bytes_are_rejected_with_their_count() {
    let good = &corruption_target().bytes;
    for extra in [1usize, 3, 100] {
        let mut bad = good.clone();
        bad.extend(std::iter::repeat_n(0u8, extra));
        let want = WireError::TrailingBytes { count: extra };
        expect_error(good, &bad, want, &format!("{extra} extra bytes"));
    }
}

#[test]
fn invalid_knots_are_rejected_with_their_index() {
    let good = &corruption_target().bytes;
    let n = Parts::split(good).knots.len();
    assert!(n >= 3, "the plan needs 3 knots for this test, has {n}");
    let cases: Vec<(&str, usize, Change<WireKnot, f64>)> = vec![
        ("NaN position", 1, Box::new(|k, _| k.s[0] = f64::NAN)),
        (
            "infinite position",
            1,
            Box::new(|k, _| k.s[1] = f64::INFINITY),
        ),
        ("negative position", 1, Box::new(|k, _| k.s[0] = -0.01)),
        (
            "position beyond the path",
            n - 1,
            Box::new(|k, _| k.s[0] += 0.01),
        ),
        ("time repeated", 2, Box::new(|k, prev| k.t = prev)),
        ("time going back", 2, Box::new(|k, prev| k.t = prev - 0.001)),
        ("time NaN", 1, Box::new(|k, _| k.t = f64::NAN)),
        ("first time not zero", 0, Box::new(|k, _| k.t = 0.5)),
        (
            "a robot missing",
            1,
            Box::new(|k, _| {
                k.s.pop();
            }),
        ),
        (
            "a robot too many",
            1,
            Box::new(|k, _| {
                k.s.push(0.0).unwrap();
            }),
        ),
    ];
    for (what, index, change) in cases {
        let mut p = Parts::split(good);
        let prev = if index > 0 { p.knots[index - 1].t } else { 0.0 };
        change(&mut p.knots[index], prev);
        expect_error(good, &p.encode(), WireError::BadKnot { index }, what);
    }
}

#[test]
fn invalid_robots_and_parameters_are_rejected() {
    let good = &corruption_target().bytes;
    for speed in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut p = Parts::split(good);
        p.robots[1].max_speed = speed;
        let mut s = decoded(good);
        let r = s.decode_from(&p.encode());
        assert!(
            matches!(r, Err(WireError::BadRobot { index: 1, .. })),
            "max_speed {speed}: {r:?}"
        );
        assert_empty(&s, "bad max_speed");
    }
    let robot_cases: Vec<(&str, Change<WireRobot>)> = vec![
        ("empty name", Box::new(|r, _| r.name.clear())),
        ("no segments", Box::new(|r, _| r.segments.clear())),
        ("NaN start", Box::new(|r, _| r.start[0] = f64::NAN)),
        (
            "two footprint vertices",
            Box::new(|r, _| r.footprint.truncate(2)),
        ),
        (
            "NaN footprint vertex",
            Box::new(|r, _| r.footprint[0][1] = f64::NAN),
        ),
    ];
    for (what, change) in robot_cases {
        let mut p = Parts::split(good);
        change(&mut p.robots[0], ());
        let mut s = decoded(good);
        let r = s.decode_from(&p.encode());
        assert!(
            matches!(r, Err(WireError::BadRobot { index: 0, .. })),
            "{what}: {r:?}"
        );
        assert_empty(&s, what);
    }
    let header_cases: Vec<(&str, Change<WireHeader>)> = vec![
        ("dt", Box::new(|h, _| h.dt = 0.0)),
        ("step", Box::new(|h, _| h.step = f64::NAN)),
        ("eta", Box::new(|h, _| h.eta = -1.0)),
        ("d_star", Box::new(|h, _| h.d_star = f64::INFINITY)),
        ("u_max", Box::new(|h, _| h.u_max = 0.0)),
        ("margin", Box::new(|h, _| h.margin = -0.1)),
    ];
    for (what, change) in header_cases {
        let mut p = Parts::split(good);
        change(&mut p.header, ());
        expect_error(good, &p.encode(), WireError::BadParameter(what), what);
    }
}

#[test]
fn decoding_replaces_a_previous_schedule_completely() {
    let (two, three) = (by_dim(2), by_dim(3));
    for (first, second) in [(three, two), (two, three)] {
        let mut s = decoded(&first.bytes);
        assert_eq!(s.dim(), first.space.dim());
        s.decode_from(&second.bytes).unwrap();
        let fresh = decoded(&second.bytes);
        let m = second.space.dim();
        assert_eq!(s.dim(), m);
        assert_eq!(s.names, fresh.names);
        assert_eq!(s.max_speeds, fresh.max_speeds);
        assert_eq!(s.paths, fresh.paths);
        assert_eq!(s.footprints, fresh.footprints);
        assert_eq!(s.knots, fresh.knots);
        assert_eq!(s.knots.len(), second.profile.len());
        for k in 0..second.profile.len() {
            assert_eq!(s.knots[k].t, second.profile.times[k]);
            assert_eq!(&s.knots[k].s[..m], second.profile.knot(k));
            assert!(s.knots[k].s[m..].iter().all(|&x| x == 0.0));
        }
        assert_eq!(s.dt, fresh.dt);
        assert_eq!(s.safety, fresh.safety);
        assert_eq!(s.margin, fresh.margin);
        assert_eq!(s.step, fresh.step);
    }
}
