//! What the schedule checker's tests share (`check_accepts.rs`, `check_refuses.rs`,
//! `check_random.rs`): the shipped scenarios planned and encoded as `paracord publish`
//! offers them, the round trip through the bytes that `paracord-exec` makes, and the
//! tampering of a good plan.

// Each test file uses some of these.
#![allow(dead_code)]

use std::path::{Path as FsPath, PathBuf};
use std::sync::OnceLock;

use paracord_planner::export::schedule_wire;
use paracord_planner::scenario::Scenario;
use paracord_shared::check::{check, CheckError, Checked};
use paracord_shared::geometry::vec2;
use paracord_shared::path::{Path, PathBuilder, Segment};
use paracord_shared::wire::{Schedule, WireError, MAX_ENCODED};

/// The shipped scenarios, `config/*.toml`, sorted.
pub fn config_files() -> Vec<PathBuf> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../config");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no scenarios in {dir}");
    files
}

/// Decodes `bytes` into a new boxed schedule.
pub fn decoded(bytes: &[u8]) -> Box<Schedule> {
    let mut s = Schedule::boxed();
    s.decode_from(bytes).expect("a planned schedule decodes");
    s
}

/// Both plans of a shipped scenario (its own parameters), encoded as `paracord publish`
/// offers them.
pub fn plan_file(file: &FsPath) -> [Vec<u8>; 2] {
    let sc = Scenario::load(file).unwrap();
    let out = paracord_planner::plan(&sc, &mut |_| {})
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    [&out.time_only, &out.time_safety].map(|sol| {
        schedule_wire(&names, &out.space, &sc.accel_limits(), &sol.profile, sc.dt).unwrap()
    })
}

/// The time + safety plan of `paper-experiment` or `warehouse-eight`, planned once per
/// test process (when first asked for).
pub fn good(name: &str) -> &'static [u8] {
    static PAPER: OnceLock<Vec<u8>> = OnceLock::new();
    static WAREHOUSE: OnceLock<Vec<u8>> = OnceLock::new();
    let plan = match name {
        "paper-experiment" => &PAPER,
        "warehouse-eight" => &WAREHOUSE,
        _ => panic!("{name} is not a planned scenario"),
    };
    plan.get_or_init(|| {
        let file = format!("{}/../config/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let [_, bytes] = plan_file(FsPath::new(&file));
        bytes
    })
}

/// A change made to a good schedule.
pub type Change = Box<dyn Fn(&mut Schedule)>;

/// What refused a schedule.
#[derive(Debug)]
pub enum Refusal {
    /// The decoder refused the bytes.
    Decoder(WireError),
    /// The checker refused the decoded schedule.
    Checker(CheckError),
}

/// Encodes `s` again, decodes the bytes and checks them: what `paracord-exec` does with
/// the bytes of a changed schedule.
pub fn through_wire(s: &Schedule) -> Result<Checked, Refusal> {
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = s.encode_into(&mut buf).map_err(Refusal::Decoder)?;
    let mut d = Schedule::boxed();
    d.decode_from(&buf[..n]).map_err(Refusal::Decoder)?;
    check(&d).map_err(Refusal::Checker)
}

/// The paper experiment's plan (robots A1 and A2 crossing), changed by `change`.
pub fn tampered(change: impl FnOnce(&mut Schedule)) -> Box<Schedule> {
    let mut s = decoded(good("paper-experiment"));
    change(&mut s);
    // The knots' velocities follow their positions (a plan that jumps, as the paper
    // experiment's is): what is refused is the change itself, not a velocity left over.
    s.jump_velocities();
    s
}

/// Re-times the knots so that every leg has the duration its slowest robot needs at top
/// speed (or keeps a leg without motion), keeping every speed within its limit.
pub fn retime(s: &mut Schedule) {
    let m = s.dim();
    let mut t = 0.0;
    let old: Vec<f64> = s.knots.iter().map(|k| k.t).collect();
    for k in 1..s.knots.len() {
        let (a, b) = (s.knots[k - 1].s, s.knots[k].s);
        let need = (0..m)
            .map(|i| (b[i] - a[i]).abs() / s.max_speeds[i])
            .fold(0.0, f64::max);
        t += if need > 0.0 {
            need
        } else {
            old[k] - old[k - 1]
        };
        s.knots[k].t = t;
    }
}

/// A path like `p` with its start moved to `start` and its segments changed by `seg`.
pub fn rebuilt(p: &Path, start: [f64; 2], seg: impl Fn(usize, Segment) -> Segment) -> Path {
    let pose = p.pose(0.0);
    let mut b = PathBuilder::new(vec2(start[0], start[1]), pose.heading);
    for (k, s) in p.segments().iter().enumerate() {
        b = match seg(k, *s) {
            Segment::Line { length, .. } => b.line(length),
            Segment::Arc { radius, turn, .. } => b.arc(radius, turn),
            Segment::Pivot { radius, turn, .. } => b.pivot(radius, turn),
        }
        .unwrap();
    }
    b.build().unwrap()
}

pub fn length_times(p: &Path, factor: f64, extra: f64) -> Path {
    let start = p.pose(0.0).position;
    rebuilt(p, [start.x, start.y], |_, s| match s {
        Segment::Line {
            start,
            heading,
            direction,
            length,
        } => Segment::Line {
            start,
            heading,
            direction,
            length: length * factor + extra,
        },
        arc => arc,
    })
}

pub fn last(s: &Schedule) -> usize {
    s.knots.len() - 1
}

/// The checker's refusal of `s` given directly, with its message.
pub fn refused(what: &str, s: &Schedule) -> (CheckError, String) {
    let e = check(s).expect_err(what);
    let msg = e.to_string();
    eprintln!("{what}: checker: {msg}");
    (e, msg)
}

/// The checker's refusal of `s` after a round trip through the bytes (the decoder accepts
/// it), with its message.
pub fn refused_by_checker(what: &str, s: &Schedule) -> (CheckError, String) {
    match through_wire(s) {
        Err(Refusal::Checker(e)) => {
            let msg = e.to_string();
            eprintln!("{what}: decoded, then checker: {msg}");
            (e, msg)
        }
        other => panic!("{what}: expected the checker to refuse the bytes, got {other:?}"),
    }
}

/// The decoder's refusal of the bytes of `s` (it never reaches the checker).
pub fn refused_by_decoder(what: &str, s: &Schedule) -> WireError {
    match through_wire(s) {
        Err(Refusal::Decoder(e)) => {
            eprintln!("{what}: decoder: {e}");
            e
        }
        other => panic!("{what}: expected the decoder to refuse the bytes, got {other:?}"),
    }
}

pub fn has(msg: &str, what: &str) {
    assert!(msg.contains(what), "{what:?} not in {msg:?}");
}
