//! Seeded random mutations of the shipped runtime file (`config/runtime/executor.toml`)
//! and fault scripts (`config/faults/*.toml`): values replaced by extremes (0,
//! -0, ±1e308, ±1e-308, huge integers, nan and inf, as numbers and as strings, other
//! types) and keys dropped, one to three at a time. The loaders must never panic, and
//! must either load or return an error that names one of the keys mutated.
//!
//! The random numbers are SplitMix64, inline: the sequence of a seed is fixed, so a
//! failure names its seed and case and is reproduced by running the test again.

use std::path::{Path, PathBuf};

/// Cases per file.
const CASES: usize = 400;

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// What a value may be replaced by.
const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "-1e-308",
    "5e-324",
    "1.7976931348623157e308",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "99999999999999999999999",
    "nan",
    "-nan",
    "+nan",
    "inf",
    "-inf",
    "\"nan\"",
    "\"NaN\"",
    "\"inf\"",
    "\"1e308\"",
    "\"\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "{}",
    "1",
    "0.5",
    "2",
    "-1",
    "31",
    "32",
];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The key of a `key = value` line, if it is one (comments and headers are not).
fn key_of(line: &str) -> Option<&str> {
    let t = line.trim_start();
    if t.starts_with('#') || t.starts_with('[') {
        return None;
    }
    let (k, _) = t.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')).then_some(k)
}

/// The value of a `key = value` line: up to a comment outside a string, trimmed.
fn value_range(line: &str) -> Option<(usize, usize)> {
    let eq = line.find('=')?;
    let rest = &line[eq + 1..];
    let mut in_string = false;
    let mut end = rest.len();
    for (i, c) in rest.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => {
                end = i;
                break;
            }
            _ => {}
        }
    }
    let v = &rest[..end];
    let lead = v.len() - v.trim_start().len();
    Some((eq + 1 + lead, eq + 1 + v.trim_end().len()))
}

/// Applies one to three mutations to `text`; returns the new text and the keys touched.
fn mutate(text: &str, rng: &mut Rng) -> (String, Vec<String>) {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut keys = Vec::new();
    for _ in 0..1 + rng.below(3) {
        let candidates: Vec<usize> = (0..lines.len())
            .filter(|&i| key_of(&lines[i]).is_some())
            .collect();
        if candidates.is_empty() {
            break;
        }
        let i = candidates[rng.below(candidates.len())];
        let key = key_of(&lines[i]).unwrap_or_default().to_string();
        if rng.below(4) == 0 {
            // Drop the key (the line stays, empty, so that line numbers do not move).
            lines[i] = String::new();
        } else if let Some((a, b)) = value_range(&lines[i]) {
            let v = EXTREMES[rng.below(EXTREMES.len())];
            lines[i].replace_range(a..b, v);
        }
        keys.push(key);
    }
    (lines.join("\n") + "\n", keys)
}

/// Runs `load` on `cases` mutations of `text` and checks the outcome of each.
fn fuzz(file: &Path, text: &str, seed: u64, load: &dyn Fn(&str) -> Result<(), String>) {
    load(text).unwrap_or_else(|e| panic!("{}: the unmutated file fails: {e}", file.display()));
    let mut rng = Rng(seed);
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..CASES {
        let (mutated, keys) = mutate(text, &mut rng);
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load(&mutated)));
        let outcome = outcome.unwrap_or_else(|_| {
            panic!(
                "{} (seed {seed}, case {case}): the loader panicked on:\n{mutated}",
                file.display()
            )
        });
        match outcome {
            Ok(()) => loaded += 1,
            Err(e) => {
                refused += 1;
                assert!(
                    keys.iter().any(|k| e.contains(k.as_str())),
                    "{} (seed {seed}, case {case}): the error names none of {keys:?}: {e}\n{mutated}",
                    file.display()
                );
                assert!(
                    e.starts_with(&file.display().to_string()),
                    "{} (seed {seed}, case {case}): the error does not name the file: {e}",
                    file.display()
                );
            }
        }
    }
    eprintln!(
        "{}: {loaded} mutations loaded, {refused} refused naming their key",
        file.display()
    );
    assert!(refused > 0, "{}: no mutation was refused", file.display());
}

#[test]
fn mutated_runtime_files_load_or_name_the_key() {
    let file = workspace().join("config/runtime/executor.toml");
    let text = std::fs::read_to_string(&file).expect("read executor.toml");
    // The commented-out keys take part too (cpu: one this machine has).
    let cpu = paracord_executor::runner::allowed_cpus()[0];
    let text = text
        .replace("# priority = 80", "priority = 80")
        .replace("# cpu = 1", &format!("cpu = {cpu}"));
    let load = |t: &str| {
        paracord_executor::settings::parse(t, &file)
            .map(|(config, _)| {
                // What loads is within every range.
                assert_eq!(config.validate(), Ok(()));
            })
            .map_err(|e| e.to_string())
    };
    fuzz(&file, &text, 13, &load);
}

#[test]
fn mutated_fault_scripts_load_or_name_the_key() {
    let dir = workspace().join("config/faults");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("config/faults")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 13, "{} scripts", files.len());
    for (n, file) in files.iter().enumerate() {
        let text = std::fs::read_to_string(file).expect("read a fault script");
        let load = |t: &str| {
            paracord_executor::faults::parse(t, file)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        fuzz(file, &text, 1000 + n as u64, &load);
    }
}
