//! The fuzz targets' bodies, shared by the libFuzzer targets (`fuzz/fuzz_targets/*.rs`) and
//! the stable regression test (`tests/tests/fuzz_regressions.rs`), which replays every
//! seed (`fuzz/corpus/TARGET/`) and every input that once crashed
//! (`fuzz/regressions/TARGET/`) through the same function.
//!
//! Each takes arbitrary bytes and must return without panicking, hanging or exhausting
//! memory: bad input is an `Err` of the parser's own error type. Each returns whether the
//! input was accepted all the way (the seeds must be).

#![allow(dead_code)] // each target uses one of these

use std::path::Path;

use paracord_executor::sim::Model;
use paracord_shared::wire::{checksum, Schedule, CHECKSUM_LEN};

/// A target: whether it accepted the input.
pub type Target = fn(&[u8]) -> bool;

/// The targets, by the name of their directory in `fuzz/corpus` and `fuzz/regressions`.
pub const TARGETS: [(&str, Target); 5] = [
    ("scenario", scenario),
    ("fault_script", fault_script),
    ("runtime_settings", runtime_settings),
    ("schedule_json", schedule_json),
    ("wire_schedule", wire_schedule),
];

/// The files are read as UTF-8 text (`read_to_string`): other bytes never reach a parser.
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// A scenario file: `Scenario::parse`, then what `plan` computes from it before planning
/// (the memory and time estimate).
pub fn scenario(data: &[u8]) -> bool {
    let Some(text) = text(data) else { return false };
    match paracord_planner::scenario::Scenario::parse(text, Path::new("fuzz.toml")) {
        Ok(sc) => {
            let _ = sc.need();
            let _ = sc.max_speeds();
            let _ = sc.longest_drive();
            true
        }
        Err(e) => {
            let _ = e.to_string();
            false
        }
    }
}

/// A fault script: `faults::parse`, then the questions the executor asks of it.
pub fn fault_script(data: &[u8]) -> bool {
    let Some(text) = text(data) else { return false };
    let Ok(script) = paracord_executor::faults::parse(text, Path::new("fuzz.toml")) else {
        return false;
    };
    let _ = script.is_permanent();
    for model in [Model::Path, Model::Unicycle] {
        let _ = script.inapplicable(model);
    }
    for f in &script.faults {
        let _ = f.kind.name();
        let _ = f.kind.duration();
    }
    true
}

/// A runtime settings file (`config/runtime/executor.toml`): `settings::parse`.
pub fn runtime_settings(data: &[u8]) -> bool {
    let Some(text) = text(data) else { return false };
    paracord_executor::settings::parse(text, Path::new("fuzz.toml")).is_ok()
}

/// A `schedule.json`: what `paracord report` reads (`saved::parse_schedule`) and what
/// `paracord publish` does with it (`saved::parse_wire`, decode again, check).
pub fn schedule_json(data: &[u8]) -> bool {
    let Some(text) = text(data) else { return false };
    let file = Path::new("schedule.json");
    let read = paracord_planner::saved::parse_schedule(text, file).is_ok();
    let Ok(bytes) = paracord_planner::saved::parse_wire(text, file) else {
        return false;
    };
    read && decode_and_check(&bytes)
}

/// The shared-memory schedule: `Schedule::decode_from`, then `check::check` on what
/// decodes. The trailer is first replaced by the checksum of the bytes before it, so that
/// mutated inputs get past the checksum to the structure and the checker (a wrong checksum
/// is rejected at the end of decoding and needs no fuzzing).
pub fn wire_schedule(data: &[u8]) -> bool {
    let mut bytes = data.to_vec();
    if bytes.len() >= CHECKSUM_LEN {
        let body = bytes.len() - CHECKSUM_LEN;
        let sum = checksum(&bytes[..body]).to_le_bytes();
        bytes[body..].copy_from_slice(&sum);
    }
    decode_and_check(&bytes)
}

fn decode_and_check(bytes: &[u8]) -> bool {
    thread_local! {
        // About 25 MB: made once, not per input.
        static SCHEDULE: std::cell::RefCell<Box<Schedule>> =
            std::cell::RefCell::new(Schedule::boxed());
    }
    SCHEDULE.with(|s| {
        let mut s = s.borrow_mut();
        s.decode_from(bytes).is_ok() && paracord_shared::check::check(&s).is_ok()
    })
}
