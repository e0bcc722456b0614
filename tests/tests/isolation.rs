//! The fleet's shared memory as a user runs the binaries: iceoryx2's configuration is never
//! read from the current directory, and a file of the fleet's prefix in `/dev/shm` that
//! belongs to another user is refused, naming it.

use std::os::unix::fs::MetadataExt;
use std::process::Command;

use paracord_executor::isolation;
use paracord_executor::transport::remove_fleet;
use paracord_tests::paracord_bin;

fn fleet(tag: &str) -> String {
    format!("iso-{tag}-{}", std::process::id())
}

fn shm_files(prefix: &str) -> Vec<std::fs::DirEntry> {
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .collect()
}

#[test]
fn an_iceoryx2_config_in_the_current_directory_is_not_read() {
    let plan = paracord_tests::plan("config/crossing-short.toml");
    let cwd = tempfile::tempdir().unwrap();
    std::fs::create_dir(cwd.path().join("config")).unwrap();
    let evil = format!("evil{}_", std::process::id());
    std::fs::write(
        cwd.path().join("config/iceoryx2.toml"),
        format!("[global]\nroot-path = \"/tmp/\"\nprefix = \"{evil}\"\n"),
    )
    .unwrap();
    let f = fleet("cwd");
    let out = Command::new(paracord_bin())
        .current_dir(cwd.path())
        .args([
            "publish",
            plan.path().to_str().unwrap(),
            "--fleet",
            &f,
            "--for",
            "0.3",
        ])
        .output()
        .expect("run paracord publish");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        shm_files(&evil).is_empty(),
        "the config in the current directory was used"
    );
    assert!(
        !shm_files(&isolation::prefix(&f)).is_empty(),
        "nothing with the fleet's own prefix in /dev/shm"
    );
    assert!(isolation::fleet_dir(&f).join("fleet").exists());
    assert_eq!(remove_fleet(&f).ok(), Some(true));
}

#[test]
fn a_shared_memory_file_of_another_user_is_refused_by_name() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: giving a file to another user needs root (CI runs as root)");
        return;
    }
    let plan = paracord_tests::plan("config/crossing-short.toml");
    let f = fleet("squat");
    // Another user (nobody) was first: a file of the fleet's prefix, open to all.
    let squat = format!("/dev/shm/{}squatted", isolation::prefix(&f));
    std::fs::write(&squat, b"").unwrap();
    std::os::unix::fs::chown(&squat, Some(65534), Some(65534)).unwrap();
    assert_eq!(std::fs::metadata(&squat).unwrap().uid(), 65534);
    let out = paracord_tests::paracord(&[
        "publish",
        plan.path().to_str().unwrap(),
        "--fleet",
        &f,
        "--for",
        "0.3",
    ]);
    let _ = std::fs::remove_file(&squat);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "published with a squatted prefix");
    assert!(
        err.contains(&squat) && err.contains("belongs to uid 65534"),
        "the error does not name the file: {err}"
    );
    let _ = remove_fleet(&f);
}
