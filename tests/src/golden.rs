//! The schedules the executor's lockstep tests run, kept as files so that a change of the
//! planner does not move what the executor is tested on: `tests/golden/schedules/NAME.bin`
//! for a scenario in `config/`, `.../hard/NAME.bin` for one in `config/hard/` (each its
//! shared-memory bytes), planned by the paper's roadmap; `.../orders/...` the same planned
//! by passing orders. With `PARACORD_BLESS=1` the scenario is planned afresh and the file
//! rewritten, once per test process however many tests ask for it at once
//! ([`bless_once`]), and what changed is printed to stderr ([`write_blessed`]).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use paracord_executor::sim::{Model, SimParams};
use paracord_planner::export::schedule_wire;
use paracord_planner::scenario::Scenario;
use paracord_shared::wire::Schedule;

use crate::workspace;

/// True when `PARACORD_BLESS=1`: golden files are rewritten rather than compared.
pub fn bless() -> bool {
    std::env::var("PARACORD_BLESS").is_ok_and(|v| v == "1")
}

/// The planner of a kept schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The paper's roadmap (`paracord plan`'s default).
    Prm,
    /// Passing orders at the conflicts (`--method orders`).
    Orders,
}

/// Where the schedule of scenario `file` planned by `method` is kept.
fn bin_of(file: &Path, name: &str, method: Method) -> PathBuf {
    let dir = workspace().join("tests/golden/schedules");
    let dir = match method {
        Method::Prm => dir,
        Method::Orders => dir.join("orders"),
    };
    match file.parent().and_then(|p| p.file_name()) {
        Some(d) if d == "hard" => dir.join(format!("hard/{name}.bin")),
        _ => dir.join(format!("{name}.bin")),
    }
}

/// The name and the kept roadmap schedule of scenario `file` (checked by the shared
/// checker).
pub fn schedule_of(file: &Path) -> (String, Box<Schedule>) {
    schedule_by(file, Method::Prm)
}

/// The name and the kept schedule of scenario `file` planned by `method` (checked by the
/// shared checker).
pub fn schedule_by(file: &Path, method: Method) -> (String, Box<Schedule>) {
    let name = file.file_stem().unwrap().to_string_lossy().into_owned();
    let bin = bin_of(file, &name, method);
    if bless() {
        bless_once(&bin, || {
            let sc = Scenario::load(file).unwrap();
            let budget = paracord_planner::budget::Budget::unlimited();
            let out = match method {
                Method::Prm => paracord_planner::plan(&sc, &mut |_| {}).unwrap(),
                Method::Orders => {
                    let objective = paracord_planner::orders::Objective::Makespan;
                    paracord_planner::plan_orders(&sc, objective, &budget, &mut |_| {})
                        .unwrap()
                        .0
                }
            };
            wire_of(&sc, &out)
        });
    }
    let bytes = std::fs::read(&bin).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; PARACORD_BLESS=1 cargo test -p paracord-tests --test hil --test noise writes it",
            bin.display()
        )
    });
    let mut sch = Schedule::boxed();
    sch.decode_from(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}; rewrite it with PARACORD_BLESS=1", bin.display()));
    paracord_shared::check::check(&sch).unwrap_or_else(|e| panic!("{}: {e}", bin.display()));
    (name, sch)
}

/// The shared-memory bytes of the time + safety plan `out` of scenario `sc`.
pub fn wire_of(sc: &Scenario, out: &paracord_planner::Outcome) -> Vec<u8> {
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    schedule_wire(
        &names,
        &out.space,
        &sc.accel_limits(),
        &out.time_safety.profile,
        sc.dt,
    )
    .unwrap()
}

/// The simulated robots of `file`'s scenario: `model` with its `[sim]` limits.
pub fn sim_of(file: &Path, model: Model) -> SimParams {
    let l = Scenario::load(file).unwrap().sim;
    SimParams::with_limits(model, l.accel, l.max_turn_rate, l.turn_accel)
}

/// Blesses `path` once per test process: the first caller runs `make` and writes its bytes
/// ([`write_blessed`]); callers at the same time wait for it, later ones find it done. (The
/// hil matrix runs in three tests at once, each asking for every scenario's schedule:
/// without this they planned and wrote the same files concurrently, and one could read a
/// file another was writing.) Returns whether this call wrote it.
pub fn bless_once(path: &Path, make: impl FnOnce() -> Vec<u8>) -> bool {
    static BLESSED: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
    // Held while planning and writing: blessing is rare, and one file at a time is simple.
    let mut done = BLESSED.lock().unwrap_or_else(|p| p.into_inner());
    if done.contains(path) {
        return false;
    }
    write_blessed(path, &make());
    done.insert(path.to_path_buf());
    true
}

/// Writes a blessed golden file (through a temporary file and a rename, so that no reader
/// sees it half written) and prints to stderr what changed ([`change`]).
pub fn write_blessed(path: &Path, new: &[u8]) {
    let old = std::fs::read(path).ok();
    eprintln!(
        "PARACORD_BLESS: {}: {}",
        path.display(),
        change(old.as_deref(), new)
    );
    let dir = path.parent().expect("a golden file's folder");
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let name = path.file_name().expect("a file name").to_string_lossy();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, new).unwrap_or_else(|e| panic!("{}: {e}", tmp.display()));
    std::fs::rename(&tmp, path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// What blessing changes, for a person to read: "new file", "unchanged", or the old and
/// new sizes and FNV-1a hashes, then for text the first differing lines (up to three,
/// numbered from 1, old and new), for bytes the first differing offset.
pub fn change(old: Option<&[u8]>, new: &[u8]) -> String {
    let Some(old) = old else {
        return format!("new file, {} bytes, hash {:016x}", new.len(), fnv1a(new));
    };
    if old == new {
        return "unchanged".into();
    }
    let mut s = format!(
        "changed: {} -> {} bytes, hash {:016x} -> {:016x}",
        old.len(),
        new.len(),
        fnv1a(old),
        fnv1a(new)
    );
    match (std::str::from_utf8(old), std::str::from_utf8(new)) {
        (Ok(a), Ok(b)) => {
            let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
            let differ = (0..a.len().max(b.len()))
                .filter(|&k| a.get(k) != b.get(k))
                .take(3);
            for k in differ {
                let line = |l: Option<&&str>| l.map_or("(none)".to_string(), |l| l.to_string());
                s.push_str(&format!(
                    "\n  line {}\n    old: {}\n    new: {}",
                    k + 1,
                    line(a.get(k)),
                    line(b.get(k))
                ));
            }
        }
        _ => {
            let at = old
                .iter()
                .zip(new)
                .position(|(a, b)| a != b)
                .unwrap_or(old.len().min(new.len()));
            s.push_str(&format!(", first difference at byte {at}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn a_change_names_sizes_hashes_and_the_first_differing_lines_or_byte() {
        assert_eq!(change(Some(b"a\nb\n"), b"a\nb\n"), "unchanged");
        assert!(change(None, b"xy").starts_with("new file, 2 bytes, hash "));
        let text = change(Some(b"hash 1\nsame\nend\n"), b"hash 2\nsame\nend\nmore\n");
        assert!(text.starts_with("changed: 16 -> 21 bytes, hash "), "{text}");
        assert!(
            text.contains("line 1\n    old: hash 1\n    new: hash 2"),
            "{text}"
        );
        assert!(
            text.contains("line 4\n    old: (none)\n    new: more"),
            "{text}"
        );
        assert!(!text.contains("line 2"), "{text}");
        let bytes = change(Some(&[0, 1, 2, 0xff]), &[0, 1, 3, 0xff]);
        assert!(bytes.ends_with(", first difference at byte 2"), "{bytes}");
        assert_ne!(fnv1a(&[0, 1, 2, 0xff]), fnv1a(&[0, 1, 3, 0xff]));
    }

    #[test]
    fn blessing_writes_each_file_once_while_many_threads_ask_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.bin"), dir.path().join("b.bin"));
        std::fs::write(&a, b"old").unwrap();
        let made = AtomicUsize::new(0);
        let wrote = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for k in 0..8 {
                let (path, made, wrote) = (if k % 2 == 0 { &a } else { &b }, &made, &wrote);
                s.spawn(move || {
                    let w = bless_once(path, || {
                        made.fetch_add(1, Ordering::SeqCst);
                        // Slow enough that the other threads ask while it plans.
                        std::thread::sleep(std::time::Duration::from_millis(50));
                        path.file_name().unwrap().as_encoded_bytes().to_vec()
                    });
                    wrote.fetch_add(usize::from(w), Ordering::SeqCst);
                    // Whoever asked finds the file whole.
                    assert_eq!(
                        std::fs::read(path).unwrap(),
                        path.file_name().unwrap().as_encoded_bytes()
                    );
                });
            }
        });
        assert_eq!(made.load(Ordering::SeqCst), 2, "each file made once");
        assert_eq!(wrote.load(Ordering::SeqCst), 2, "each file written once");
        // No temporary file left beside them.
        let mut left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        left.sort();
        assert_eq!(left, ["a.bin", "b.bin"]);
    }
}
