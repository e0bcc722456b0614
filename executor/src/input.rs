//! Errors in the executor's TOML files (the runtime settings of `settings`, the
//! fault scripts of `faults`): [`ParseError`] names the file, the line and column, the
//! entry and the key, and says what is wrong ([`Problem`]); [`LoadError`] adds a file that
//! cannot be read.

use std::fmt;
use std::path::{Path, PathBuf};

use paracord_shared::text::line_col;

use crate::control::{ConfigError, OutOfRange};

/// What is wrong in a file.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// Not TOML, a value of the wrong type, or an unknown key: the TOML parser's error
    /// (its message is shown; its `Display` would quote the file's line again).
    Toml(toml::de::Error),
    /// A number out of its range.
    OutOfRange(OutOfRange),
    /// The settings' `realtime.priority` outside SCHED_FIFO's priorities
    /// ([`crate::runner::PRIORITY`]).
    Priority(i64),
    /// The settings' `realtime.cpu` is not a CPU this process may run on.
    Cpu {
        /// The value.
        value: i64,
        /// Why ([`crate::runner::check_cpu`]).
        why: String,
    },
    /// The settings do not make a configuration the executor runs with.
    Config(ConfigError),
    /// A fault of a kind there is not.
    UnknownKind(String),
    /// A fault's kind needs a parameter that is not given.
    Missing {
        /// The kind, as written.
        kind: String,
        /// The parameter.
        key: &'static str,
    },
    /// A fault's kind takes no such parameter.
    Unexpected {
        /// The kind, as written.
        kind: String,
        /// The parameter.
        key: &'static str,
    },
    /// A fault's kind needs `robot`.
    NeedsRobot {
        /// The kind, as written.
        kind: String,
    },
    /// A drift needs exactly one of `offset` and `rate`.
    DriftNeedsOne,
    /// More than one of `at_time`, `at_plan_time` and `at_position`.
    Triggers,
    /// `robot` is neither an index below [`paracord_shared::MAX_ROBOTS`] nor a name.
    Robot(String),
    /// `robot` names no robot of the run's schedule.
    UnknownRobot {
        /// The robot as written.
        robot: String,
        /// The schedule's robots, listed.
        names: String,
    },
    /// The file's `version` is not one this build reads.
    Version {
        /// The version written.
        found: i64,
        /// The version this build reads.
        reads: u32,
    },
    /// A value the key cannot take, and why (used by files of other crates, such as the
    /// ROS 2 bridge's, whose keys have rules of their own).
    Invalid {
        /// The key, as written.
        key: String,
        /// What is wrong with its value.
        why: String,
    },
}

/// The kinds a fault script knows, for [`Problem::UnknownKind`].
const KINDS: &str = "stall, delay, dropout, noise, slow, kill-driver, kill-executor, jitter, overspeed, ignore-hold, drift, pose-jump, odometry-bias";

/// An error in a file: `FILE:LINE:COL: [ENTRY: ][KEY: ]what is wrong[: hint]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    /// The file.
    pub file: PathBuf,
    /// The 1-based line, when known.
    pub line: Option<u32>,
    /// The 1-based column, when known (an error about a whole entry names only its line).
    pub column: Option<u32>,
    /// The entry of a list the error is in (`fault[0]`).
    pub entry: Option<String>,
    /// The dotted key at fault (`realtime.cpu`, `fault.duration`), when known.
    pub key: Option<String>,
    /// What is wrong (boxed: errors travel up by value, and a TOML error is large).
    pub problem: Box<Problem>,
    /// What to do instead, when there is advice.
    pub hint: Option<&'static str>,
}

impl ParseError {
    /// `problem` in `file`, at byte `offset` of its `text` (`None`: nowhere in particular).
    pub fn at(file: &Path, text: &str, offset: Option<usize>, problem: Problem) -> ParseError {
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        let (line, column) = match offset.map(|o| line_col(text, o)) {
            Some((l, c)) => (Some(count(l)), Some(count(c))),
            None => (None, None),
        };
        ParseError {
            file: file.to_path_buf(),
            line,
            column,
            entry: None,
            key: None,
            problem: Box::new(problem),
            hint: None,
        }
    }

    /// The error of `toml` in `file` (whose text is `text`), with the key of the line it
    /// points at.
    pub fn toml(file: &Path, text: &str, e: toml::de::Error) -> ParseError {
        let start = e.span().map(|s| s.start);
        let key = start.and_then(|s| key_at(text, s));
        ParseError {
            key,
            ..ParseError::at(file, text, start, Problem::Toml(e))
        }
    }

    /// In list entry `entry` (`fault[0]`).
    pub fn in_entry(mut self, entry: String) -> ParseError {
        self.entry = Some(entry);
        self
    }

    /// Of the key `key`.
    pub fn of_key(mut self, key: &str) -> ParseError {
        self.key = Some(key.to_string());
        self
    }

    /// With a line but no column (an error about a whole entry).
    pub fn line_only(mut self) -> ParseError {
        self.column = None;
        self
    }

    /// With advice.
    pub fn with_hint(mut self, hint: &'static str) -> ParseError {
        self.hint = Some(hint);
        self
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        f.write_str(": ")?;
        if let Some(entry) = &self.entry {
            write!(f, "{entry}: ")?;
        }
        match &*self.problem {
            Problem::Toml(e) => {
                let message = e.message().trim();
                // The key, unless the message names it already.
                if let Some(key) = self.key.as_deref().filter(|key| {
                    !message.contains(&format!("`{key}`"))
                        && !message.contains(key.rsplit('.').next().unwrap_or(key))
                }) {
                    write!(f, "{key}: ")?;
                }
                f.write_str(message)?;
            }
            Problem::OutOfRange(e) => write!(f, "{e}")?,
            Problem::Priority(p) => write!(
                f,
                "realtime.priority = {p} is out of range [{}, {}] (SCHED_FIFO)",
                crate::runner::PRIORITY.start(),
                crate::runner::PRIORITY.end()
            )?,
            Problem::Cpu { value, why } => write!(f, "realtime.cpu = {value}: {why}")?,
            Problem::Version { found, reads } => write!(
                f,
                "version = {found}: this paracord reads version {reads} of this file (leave \
                 the key out, or set {reads}; a newer format needs a newer paracord)"
            )?,
            Problem::Config(e) => write!(f, "{e}")?,
            Problem::UnknownKind(kind) => write!(f, "unknown kind {kind:?}: one of {KINDS}")?,
            Problem::Missing { kind, key } => write!(f, "kind = {kind:?} needs {key}")?,
            Problem::Unexpected { kind, key } => write!(f, "kind = {kind:?} takes no {key}")?,
            Problem::NeedsRobot { kind } => write!(f, "kind = {kind:?} needs robot = NAME")?,
            Problem::DriftNeedsOne => f.write_str(
                "kind = \"drift\" needs exactly one of offset (m) and rate (m/s)",
            )?,
            Problem::Triggers => f.write_str("give at most one of at_time, at_plan_time, at_position")?,
            Problem::Robot(value) => write!(
                f,
                "robot = {value} must be an index 0 to {} or a robot's name (1 to {} bytes, no control characters)",
                paracord_shared::MAX_ROBOTS - 1,
                paracord_shared::wire::MAX_NAME
            )?,
            Problem::UnknownRobot { robot, names } => write!(
                f,
                "robot = {robot} is no robot of this schedule: its robots are {names} (or an index 0 to {})",
                names.split(", ").count().saturating_sub(1)
            )?,
            Problem::Invalid { key, why } => write!(f, "{key}: {why}")?,
        }
        if let Some(hint) = self.hint {
            write!(f, ": {hint}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ParseError {}

/// A file that could not be read or is not right.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: cannot read", .file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not right.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

/// The text of `file`.
/// Checks a file's optional top-level `version` key against `reads`, the format version
/// this build reads (left out: the file is taken to be of that version).
pub fn check_version(
    version: &Option<toml::Spanned<i64>>,
    reads: u32,
    file: &Path,
    text: &str,
) -> Result<(), ParseError> {
    match version {
        Some(v) if *v.get_ref() != i64::from(reads) => Err(ParseError::at(
            file,
            text,
            Some(v.span().start),
            Problem::Version {
                found: *v.get_ref(),
                reads,
            },
        )
        .of_key("version")),
        _ => Ok(()),
    }
}

pub(crate) fn read(file: &Path) -> Result<String, LoadError> {
    std::fs::read_to_string(file).map_err(|source| LoadError::Read {
        file: file.to_path_buf(),
        source,
    })
}

/// The dotted key (`realtime.cpu`, `fault.duration`) whose `key = value` line holds byte
/// `offset` of `text`, if that line has one.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line = text[line_start..].lines().next().unwrap_or("");
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
    };
    if !bare(key) {
        return None;
    }
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) if bare(&t) => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}
