//! The fuzz targets' inputs on stable, in the normal test suite: every seed of the corpus
//! (`fuzz/corpus/TARGET/seed-*`, each of which must be accepted) and every input that once
//! crashed, hung or exhausted memory under `cargo fuzz` (`fuzz/regressions/TARGET/*`, each of
//! which must now return, Ok or Err, without a panic and quickly), fed to the same function
//! the libFuzzer target calls (`fuzz/harness.rs`). `fuzz/run` runs the targets themselves.

#[path = "../../fuzz/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An input that takes longer than this (in this test profile) counts as a hang.
const SLOW: Duration = Duration::from_secs(10);

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz")
}

/// The files of `dir` whose names start with `prefix`, sorted (none when `dir` is absent).
fn files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with(prefix) && !name.starts_with('.')
        })
        .collect();
    v.sort();
    v
}

/// Runs `target` on `file`; the failure, if any, as a message.
fn replay(name: &str, target: harness::Target, file: &Path) -> Result<bool, String> {
    let data = std::fs::read(file).unwrap();
    let t0 = Instant::now();
    let r = std::panic::catch_unwind(|| target(&data));
    let took = t0.elapsed();
    let what = format!("{name}: {}", file.display());
    match r {
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied())
                .unwrap_or("(not a string)");
            Err(format!("{what}: panicked: {msg}"))
        }
        Ok(_) if took > SLOW => Err(format!("{what}: took {took:?} (more than {SLOW:?})")),
        Ok(accepted) => Ok(accepted),
    }
}

#[test]
fn every_seed_is_accepted_without_a_panic() {
    let mut failures = Vec::new();
    for (name, target) in harness::TARGETS {
        let seeds = files(&fuzz_dir().join("corpus").join(name), "seed-");
        assert!(!seeds.is_empty(), "no seeds in fuzz/corpus/{name}");
        for file in &seeds {
            match replay(name, target, file) {
                Ok(true) => {}
                Ok(false) => failures.push(format!(
                    "{name}: {} is rejected: a seed must be a valid input (regenerate it)",
                    file.display()
                )),
                Err(e) => failures.push(e),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_crashing_input_found_by_fuzzing_now_returns() {
    let mut failures = Vec::new();
    let mut count = 0;
    for (name, target) in harness::TARGETS {
        for file in files(&fuzz_dir().join("regressions").join(name), "") {
            count += 1;
            if let Err(e) = replay(name, target, &file) {
                failures.push(e);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    eprintln!("{count} regression inputs replayed");
}
