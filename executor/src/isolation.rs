//! Where a fleet's shared memory lives, and who can reach it.
//!
//! Every paracord process builds its iceoryx2 configuration here, never from a file: not
//! from `./config/iceoryx2.toml` in the current directory (which iceoryx2 reads by default),
//! nor from the user's or the system's iceoryx2 configuration. Each fleet gets
//! - a **root directory** of its own, `<base>/<tag>/`, where iceoryx2 keeps the static
//!   descriptions of services and nodes and its sockets; `<tag>` is 8 hex digits of a hash
//!   of the fleet name (a file `fleet` in the directory holds the name), so that socket
//!   paths stay within the 108 bytes Unix allows. `<base>` is `$PARACORD_IPC_DIR` if set,
//!   else `$XDG_RUNTIME_DIR/paracord`, else `/tmp/paracord-<uid>`. Both directories must
//!   belong to the effective user and be closed to everyone else (mode `0700`); a
//!   directory that does not, or a symbolic link in their place, is refused rather than
//!   used.
//! - a **prefix** of its own, `pc<uid>_<tag>_`, for the files iceoryx2 creates in
//!   `/dev/shm`. The uid in the name keeps two users' fleets of the same name apart.
//!
//! iceoryx2 creates its global management file in `/dev/shm` readable and writable by
//! everyone (mode `0666`). Another user who writes into it makes every new node of that
//! prefix fail. paracord closes it to the owner (`0600`) as soon as it exists and refuses
//! to start when a file of its prefix in `/dev/shm` belongs to someone else (another user
//! created it first to squat on the fleet's names); the error names the file to remove.

use std::fmt;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path as IoxPath, SemanticString};

/// Longest fleet name, bytes.
pub const MAX_FLEET: usize = 64;

/// Where the shared-memory files of every iceoryx2 prefix live.
const SHM_DIR: &str = "/dev/shm";

/// Why a fleet's shared memory cannot be used safely.
#[derive(Debug, Clone, PartialEq)]
pub enum IsolationError {
    /// The fleet name is empty, too long or has characters other than ASCII letters,
    /// digits, `-` and `_`.
    FleetName(String),
    /// A directory could not be created or inspected.
    Directory {
        /// The directory.
        path: PathBuf,
        /// What went wrong.
        error: String,
    },
    /// A directory exists but is not safe: a symbolic link, another user's, or open to
    /// others.
    Unsafe {
        /// The directory or file.
        path: PathBuf,
        /// Why it is refused.
        why: String,
    },
    /// The path is too long for iceoryx2.
    TooLong(PathBuf),
}

impl fmt::Display for IsolationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IsolationError::FleetName(name) => write!(
                f,
                "invalid fleet name {name:?}: use 1 to {MAX_FLEET} ASCII letters, digits, '-' or '_'"
            ),
            IsolationError::Directory { path, error } => {
                write!(f, "cannot prepare {}: {error}", path.display())
            }
            IsolationError::Unsafe { path, why } => write!(
                f,
                "refusing {}: {why}; remove it (or set PARACORD_IPC_DIR to a directory of your own)",
                path.display()
            ),
            IsolationError::TooLong(path) => write!(
                f,
                "{} is too long for the sockets of iceoryx2 (at most about 40 bytes): set PARACORD_IPC_DIR to a shorter directory",
                path.display()
            ),
        }
    }
}

impl std::error::Error for IsolationError {}

/// Checks a fleet name: 1 to [`MAX_FLEET`] ASCII letters, digits, `-` or `_`.
pub fn check_fleet(fleet: &str) -> Result<(), IsolationError> {
    let ok = !fleet.is_empty()
        && fleet.len() <= MAX_FLEET
        && fleet
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok {
        Ok(())
    } else {
        Err(IsolationError::FleetName(fleet.to_string()))
    }
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// The directory under which every fleet of this user has its root directory.
pub fn base_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("PARACORD_IPC_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    if let Some(dir) = std::env::var_os("XDG_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        return Path::new(&dir).join("paracord");
    }
    PathBuf::from(format!("/tmp/paracord-{}", euid()))
}

/// Longest root directory plus prefix, bytes: iceoryx2 appends about 40 bytes to them for
/// a socket's path, which Unix limits to 107.
const MAX_ROOT_AND_PREFIX: usize = 64;

/// The fleet's tag: 8 hex digits of the FNV-1a hash of its name.
fn tag(fleet: &str) -> String {
    let mut h: u32 = 0x811c_9dc5;
    for b in fleet.bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    format!("{h:08x}")
}

/// The root directory of `fleet`'s iceoryx2 files.
pub fn fleet_dir(fleet: &str) -> PathBuf {
    base_dir().join(tag(fleet))
}

/// The prefix of `fleet`'s files in `/dev/shm`.
pub fn prefix(fleet: &str) -> String {
    format!("pc{}_{}_", euid(), tag(fleet))
}

/// The fleets that have a directory under [`base_dir`] (read from their `fleet` files).
pub fn fleets() -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(base_dir()) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("fleet")).ok())
        .map(|name| name.trim().to_string())
        .filter(|name| check_fleet(name).is_ok())
        .collect()
}

/// Removes `fleet`'s directory and its files in `/dev/shm`. Only call it when no process
/// of the fleet runs (see `transport::remove_fleet`).
pub fn remove_fleet_files(fleet: &str) -> Result<(), IsolationError> {
    check_fleet(fleet)?;
    let prefix = prefix(fleet);
    if let Ok(entries) = std::fs::read_dir(SHM_DIR) {
        for entry in entries.flatten() {
            let own = std::fs::symlink_metadata(entry.path()).is_ok_and(|m| m.uid() == euid());
            if own && entry.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    let dir = fleet_dir(fleet);
    match std::fs::remove_dir_all(&dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(IsolationError::Directory {
            path: dir,
            error: e.to_string(),
        }),
    }
}

/// Creates `dir` closed to others if it is missing, and checks that it is a real directory
/// of the effective user that nobody else can open.
fn private_dir(dir: &Path) -> Result<(), IsolationError> {
    match std::fs::DirBuilder::new().mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(IsolationError::Directory {
                path: dir.to_path_buf(),
                error: e.to_string(),
            })
        }
    }
    let meta = std::fs::symlink_metadata(dir).map_err(|e| IsolationError::Directory {
        path: dir.to_path_buf(),
        error: e.to_string(),
    })?;
    let unsafe_because = |why: String| IsolationError::Unsafe {
        path: dir.to_path_buf(),
        why,
    };
    if meta.file_type().is_symlink() || !meta.is_dir() {
        return Err(unsafe_because(
            "it is not a directory but a link or a file".into(),
        ));
    }
    if meta.uid() != euid() {
        return Err(unsafe_because(format!(
            "it belongs to uid {}, not to uid {}",
            meta.uid(),
            euid()
        )));
    }
    if meta.mode() & 0o077 != 0 {
        return Err(unsafe_because(format!(
            "others may open it (mode {:04o}, must be 0700)",
            meta.mode() & 0o7777
        )));
    }
    Ok(())
}

/// The fleet's files in `/dev/shm`: refuses any that belongs to another user, and closes
/// those of the effective user to everyone else.
pub fn guard_shared_memory(fleet: &str) -> Result<(), IsolationError> {
    let prefix = prefix(fleet);
    let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if !name.to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue; // removed meanwhile
        };
        if meta.uid() != euid() {
            return Err(IsolationError::Unsafe {
                path,
                why: format!(
                    "it belongs to uid {}, who could corrupt fleet {fleet:?}",
                    meta.uid()
                ),
            });
        }
        if meta.mode() & 0o077 != 0 {
            let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600));
        }
    }
    Ok(())
}

/// The iceoryx2 configuration of `fleet`: its own root directory and prefix, no file read.
/// Prepares the directories and checks them and the fleet's files in `/dev/shm`.
pub fn config(fleet: &str) -> Result<Config, IsolationError> {
    check_fleet(fleet)?;
    let base = base_dir();
    private_dir(&base)?;
    let root = fleet_dir(fleet);
    let mut text = root.to_string_lossy().into_owned();
    if !text.ends_with('/') {
        text.push('/');
    }
    if text.len() + prefix(fleet).len() > MAX_ROOT_AND_PREFIX {
        return Err(IsolationError::TooLong(base));
    }
    private_dir(&root)?;
    let name_file = root.join("fleet");
    if !name_file.exists() {
        std::fs::write(&name_file, format!("{fleet}\n")).map_err(|e| {
            IsolationError::Directory {
                path: name_file.clone(),
                error: e.to_string(),
            }
        })?;
    }
    guard_shared_memory(fleet)?;
    let mut config = Config::default();
    let path = IoxPath::new(text.as_bytes()).map_err(|_| IsolationError::TooLong(root.clone()))?;
    config.global.set_root_path(&path);
    config.global.prefix =
        FileName::new(prefix(fleet).as_bytes()).map_err(|_| IsolationError::TooLong(root))?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fleet_names_are_plain() {
        assert!(check_fleet("demo-1_a").is_ok());
        for bad in ["", "a/b", "a b", "a\nb", "..", &"x".repeat(MAX_FLEET + 1)] {
            assert!(check_fleet(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn a_directory_open_to_others_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("open");
        std::fs::create_dir(&dir).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        let e = private_dir(&dir).unwrap_err();
        assert!(e.to_string().contains("mode 0755"), "{e}");
        let link = tmp.path().join("link");
        let own = tmp.path().join("own");
        private_dir(&own).unwrap();
        std::os::unix::fs::symlink(&own, &link).unwrap();
        assert!(matches!(
            private_dir(&link),
            Err(IsolationError::Unsafe { .. })
        ));
        let meta = std::fs::metadata(&own).unwrap();
        assert_eq!(meta.mode() & 0o777, 0o700);
    }
}
