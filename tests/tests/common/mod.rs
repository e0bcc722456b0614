//! What the tests of bad input to `paracord` share (`bad_scenarios.rs`, `bad_ranges.rs`,
//! `bad_paracord_flags.rs`): a scenario file in its own temporary directory, run through
//! `paracord plan`, and the robots to write one from.

// Each test file uses some of these.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Output;

use paracord_tests::paracord;
use tempfile::TempDir;

/// A scenario file written into its own temporary directory, with an output directory
/// next to it.
pub struct Case {
    _dir: TempDir,
    /// The scenario file.
    pub file: PathBuf,
    /// The output directory (not created).
    pub out: PathBuf,
    /// The scenario's text.
    pub text: String,
}

impl Case {
    pub fn new(text: &str) -> Case {
        Case::named("scenario.toml", text)
    }

    pub fn named(name: &str, text: &str) -> Case {
        let dir = tempfile::tempdir().expect("temporary directory");
        let file = dir.path().join(name);
        std::fs::write(&file, text).expect("write the scenario");
        let out = dir.path().join("out");
        Case {
            _dir: dir,
            file,
            out,
            text: text.to_string(),
        }
    }

    /// Runs `paracord plan FILE --out DIR -q`.
    pub fn run(&self) -> Output {
        self.run_with(&[])
    }

    /// `paracord plan` on the scenario with `extra` flags (for example `--method prm`).
    pub fn run_with(&self, extra: &[&str]) -> Output {
        let mut args = vec![
            "plan",
            self.file.to_str().expect("utf-8 temp path"),
            "--out",
            self.out.to_str().expect("utf-8 temp path"),
            "-q",
        ];
        args.extend_from_slice(extra);
        paracord(&args)
    }

    /// 1-based line of the `nth` (0-based) line that contains `needle`.
    pub fn line_of(&self, needle: &str, nth: usize) -> usize {
        self.text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.contains(needle))
            .nth(nth)
            .map(|(i, _)| i + 1)
            .unwrap_or_else(|| panic!("{needle:?} (#{nth}) not in the scenario text"))
    }

    /// `FILE:LINE:` as the error messages print it.
    pub fn at(&self, line: usize) -> String {
        format!("{}:{line}:", self.file.display())
    }

    pub fn schedule_written(&self) -> bool {
        self.out.join("schedule.json").exists()
    }

    /// Runs the case, checks exit code 1, no panic and no schedule, and returns stderr.
    pub fn expect_input_error(&self) -> String {
        let out = self.run();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(
            out.status.code(),
            Some(1),
            "expected exit code 1 for {}\nstderr:\n{stderr}",
            self.file.display()
        );
        assert!(!stderr.contains("panicked"), "paracord panicked:\n{stderr}");
        assert!(
            !self.schedule_written(),
            "schedule.json was written for bad input"
        );
        assert!(
            stderr.contains(&self.file.display().to_string()),
            "stderr does not name the file {}:\n{stderr}",
            self.file.display()
        );
        stderr
    }
}

pub fn assert_has(stderr: &str, what: &str) {
    assert!(
        stderr.contains(what),
        "stderr does not contain {what:?}:\n{stderr}"
    );
}

/// A robot table with a top speed of 1 m/s.
pub fn robot(name: &str, footprint: &str, path: &str) -> String {
    robot_at_speed(name, "1.0", footprint, path)
}

pub fn robot_at_speed(name: &str, max_speed: &str, footprint: &str, path: &str) -> String {
    format!(
        "[[robots]]\nname = \"{name}\"\nmax_speed = {max_speed}\nfootprint = {footprint}\npath = {path}\n\n"
    )
}

pub const DISC: &str = "{ radius = 0.3 }";

/// Two robots on parallel lines 5 m apart: a valid fleet to break one thing in.
pub fn two_robots() -> String {
    robot("A", DISC, "{ waypoints = [[0.0, 0.0], [5.0, 0.0]] }")
        + &robot("B", DISC, "{ waypoints = [[0.0, 5.0], [5.0, 5.0]] }")
}

/// Runs a case that must be refused at `needle`'s line, naming `key` and saying `what`.
pub fn refused_at(case: &Case, needle: &str, key: &str, what: &str) {
    let stderr = case.expect_input_error();
    assert_has(&stderr, &case.at(case.line_of(needle, 0)));
    assert_has(&stderr, key);
    assert_has(&stderr, what);
}
