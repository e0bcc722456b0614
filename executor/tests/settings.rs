//! The shipped runtime file documents the defaults: loading it gives exactly the defaults.

use paracord_executor::control::Config;
use paracord_executor::runner::RtSettings;
use paracord_executor::settings::load;

#[test]
fn shipped_executor_toml_holds_the_defaults() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/runtime/executor.toml"
    ));
    let (config, rt) = load(path).unwrap();
    assert_eq!(config, Config::default());
    assert_eq!(rt, RtSettings::default());
}

#[test]
fn bad_runtime_files_name_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    for (text, want) in [
        ("rate_hz = 100\nbogus = 1\n", ":2:1: unknown field `bogus`"),
        ("rate_hz = 5000\n", "rate_hz must be in (0, 1000]"),
        ("[realtime]\nlock_memory = 3\n", ":2:"),
        ("rate_hz = \n", ":1:"),
        ("stop_time = 0\n", "stop_time"),
        ("lateral_tolerance = -1\n", "lateral_tolerance"),
        ("jump_tolerance = inf\n", "jump_tolerance"),
    ] {
        let path = dir.path().join("exec.toml");
        std::fs::write(&path, text).unwrap();
        let e = load(&path).unwrap_err();
        assert!(
            e.contains("exec.toml") && e.contains(want),
            "{text:?} gave {e}"
        );
    }
}
