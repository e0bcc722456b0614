//! The fleet's shared memory as a user runs the binaries: iceoryx2's configuration is never
//! read from the current directory, and a file of the fleet's prefix in `/dev/shm` that
//! belongs to another user is refused, naming it (one of the user's own that is open to all is
//! closed to others).

use std::os::unix::fs::{MetadataExt, PermissionsExt};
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

/// A file of the fleet's prefix in `/dev/shm` that belongs to another user is refused,
/// naming it; one of the user's own that is open to all is closed to the owner (0600).
/// Giving a file to another user needs root (CI runs as root): without it the refusal is
/// not checked and the test says so on stderr, but it still checks the guard's other half
/// on the same scan of `/dev/shm`.
#[test]
fn a_shared_memory_file_of_another_user_is_refused_by_name() {
    let plan = paracord_tests::plan("config/crossing-short.toml");
    let publish = |f: &str| {
        paracord_tests::paracord(&[
            "publish",
            plan.path().to_str().unwrap(),
            "--fleet",
            f,
            "--for",
            "0.3",
        ])
    };
    // The user's own file, open to all (as iceoryx2 creates its management file): used,
    // and closed to others.
    let f = fleet("open");
    let open = format!("/dev/shm/{}opened", isolation::prefix(&f));
    std::fs::write(&open, b"").unwrap();
    std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o666)).unwrap();
    assert_eq!(std::fs::metadata(&open).unwrap().mode() & 0o777, 0o666);
    let out = publish(&f);
    let mode = std::fs::metadata(&open).map(|m| m.mode() & 0o777);
    let _ = std::fs::remove_file(&open);
    let _ = remove_fleet(&f);
    assert!(
        out.status.success(),
        "refused its own file: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(mode.ok(), Some(0o600), "{open} was left open to others");
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!(
            "\n*** NOT CHECKED (not root): that a file of the fleet's prefix in /dev/shm owned by \
             another user is refused by name. Giving a file to another user needs root; run \
             this test as root (CI does). Checked without root: the user's own file open to \
             all was closed to 0600. ***\n"
        );
        return;
    }
    let f = fleet("squat");
    // Another user (nobody) was first: a file of the fleet's prefix, open to all.
    let squat = format!("/dev/shm/{}squatted", isolation::prefix(&f));
    std::fs::write(&squat, b"").unwrap();
    std::os::unix::fs::chown(&squat, Some(65534), Some(65534)).unwrap();
    assert_eq!(std::fs::metadata(&squat).unwrap().uid(), 65534);
    let out = publish(&f);
    let _ = std::fs::remove_file(&squat);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "published with a squatted prefix");
    assert!(
        err.contains(&squat) && err.contains("belongs to uid 65534"),
        "the error does not name the file: {err}"
    );
    let _ = remove_fleet(&f);
}
