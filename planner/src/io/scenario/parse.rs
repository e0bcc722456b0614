//! Reading scenario TOML: the raw tables as written (every value with its position), and
//! the file, line, column and key of an error.

use std::ops::Range;
use std::path::Path as FsPath;

use serde::Deserialize;
use toml::Spanned;

use super::{ranges, Scenario, ScenarioError};

/// Parses and checks scenario text ([`Scenario::parse`]).
pub(super) fn parse(text: &str, file: &FsPath) -> Result<Scenario, ScenarioError> {
    let ctx = Ctx { text, file };
    let raw = read(&ctx)?;
    ctx.check(raw)
}

/// The raw tables of scenario text, its size and version checked.
fn read(ctx: &Ctx) -> Result<RawScenario, ScenarioError> {
    let (text, file) = (ctx.text, ctx.file);
    if text.len() as u64 > ranges::MAX_FILE_BYTES {
        return Err(ScenarioError {
            file: file.to_path_buf(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!(
                "a scenario file has at most {} bytes (1 MiB); this one is larger",
                ranges::MAX_FILE_BYTES
            ),
        });
    }
    let raw: RawScenario = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map(|s| ctx.line_col(s.start)).unwrap_or((0, 0));
        ScenarioError {
            file: file.to_path_buf(),
            line,
            column,
            key: e.span().map(|s| ctx.key_of(s)).unwrap_or_default(),
            message: e.message().trim().to_string(),
        }
    })?;
    if let Some(v) = &raw.version {
        if *v.get_ref() != i64::from(VERSION) {
            let (line, column) = ctx.line_col(v.span().start);
            return Err(ScenarioError {
                file: file.to_path_buf(),
                line,
                column,
                key: "version".into(),
                message: format!(
                    "version = {}: this paracord reads version {VERSION} of scenario files \
                     (leave the key out, or set {VERSION}; a newer format needs a newer \
                     paracord)",
                    v.get_ref()
                ),
            });
        }
    }
    Ok(raw)
}

/// Reads the text of a scenario on a route map ([`super::CellParts`]).
pub(crate) fn parse_cell(text: &str, file: &FsPath) -> Result<super::CellParts, ScenarioError> {
    let ctx = Ctx { text, file };
    let raw = read(&ctx)?;
    ctx.check_cell(raw)
}

/// The version of the scenario format this build reads (the file's optional `version`
/// key; left out, a file is of this version).
pub const VERSION: u32 = 1;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) version: Option<Spanned<i64>>,
    pub(super) name: Option<Spanned<String>>,
    pub(super) dt: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) planner: RawPlanner,
    #[serde(default)]
    pub(super) sim: RawSim,
    #[serde(default)]
    pub(super) reactive: RawReactive,
    pub(super) robots: Option<Spanned<Vec<Spanned<RawRobot>>>>,
    pub(super) map: Option<Spanned<String>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSim {
    pub(super) accel: Option<Spanned<f64>>,
    pub(super) max_turn_rate: Option<Spanned<f64>>,
    pub(super) turn_accel: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReactive {
    pub(super) d_avoid: Option<Spanned<f64>>,
    pub(super) delta_theta: Option<Spanned<f64>>,
    pub(super) v_avoid: Option<Spanned<f64>>,
    pub(super) sector: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlanner {
    pub(super) samples: Option<Spanned<i64>>,
    pub(super) neighbours: Option<Spanned<i64>>,
    pub(super) step: Option<Spanned<f64>>,
    pub(super) eta: Option<Spanned<f64>>,
    pub(super) d_star: Option<Spanned<f64>>,
    pub(super) u_max: Option<Spanned<f64>>,
    pub(super) mu: Option<Spanned<f64>>,
    pub(super) seed: Option<Spanned<i64>>,
    pub(super) margin: Option<Spanned<f64>>,
    pub(super) clearance_allowance: Option<Spanned<f64>>,
    pub(super) allow_reverse: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    pub(super) name: Spanned<String>,
    pub(super) max_speed: Spanned<f64>,
    pub(super) max_accel: Option<Spanned<f64>>,
    pub(super) max_decel: Option<Spanned<f64>>,
    pub(super) footprint: Spanned<RawFootprint>,
    pub(super) path: Option<Spanned<RawPath>>,
    pub(super) start: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFootprint {
    pub(super) length: Option<Spanned<f64>>,
    pub(super) width: Option<Spanned<f64>>,
    pub(super) radius: Option<Spanned<f64>>,
    pub(super) polygon: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPath {
    pub(super) waypoints: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
    pub(super) corner_radius: Option<Spanned<f64>>,
    pub(super) start: Option<Spanned<Vec<f64>>>,
    pub(super) heading: Option<Spanned<f64>>,
    pub(super) segments: Option<Spanned<Vec<Spanned<RawSegment>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSegment {
    pub(super) line: Option<Spanned<f64>>,
    pub(super) radius: Option<Spanned<f64>>,
    pub(super) turn: Option<Spanned<f64>>,
}

/// The text being read and its file, for the positions and the file of errors.
pub(crate) struct Ctx<'a> {
    pub(crate) text: &'a str,
    pub(crate) file: &'a FsPath,
}

impl Ctx<'_> {
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        paracord_shared::text::line_col(self.text, offset)
    }

    /// The key an error at `span` is about: the key written there when the span is a key
    /// (an unknown key, `colour` in `footprint = { radius = 1, colour = 2 }`), else the key
    /// whose value the span is ([`Ctx::key_before`]).
    pub(crate) fn key_of(&self, span: Range<usize>) -> String {
        let (Some(at), Some(after)) = (self.text.get(span.clone()), self.text.get(span.end..))
        else {
            return String::new();
        };
        let bare = |k: &str| {
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        let quoted = at.len() >= 2
            && ((at.starts_with('"') && at.ends_with('"'))
                || (at.starts_with('\'') && at.ends_with('\'')));
        if (bare(at) || quoted) && after.trim_start_matches([' ', '\t']).starts_with('=') {
            return at.to_string();
        }
        self.key_before(span.start)
    }

    /// The key whose value starts at (or contains) `offset`, as written on its line
    /// (`radius` in `footprint = { radius = 1e400 }`), or empty: names the key of a value of
    /// the wrong type.
    fn key_before(&self, offset: usize) -> String {
        let Some(before) = self.text.get(..offset) else {
            return String::new();
        };
        let line = &before[before.rfind('\n').map_or(0, |i| i + 1)..];
        let Some(eq) = line.rfind('=') else {
            return String::new();
        };
        let key = line[..eq].trim_end();
        // After the last character that cannot be in a bare key (which may be wider than
        // one byte).
        let start = key
            .char_indices()
            .rfind(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        key[start..].to_string()
    }

    /// The text read as TOML into `T`, an error placed at its span and key.
    pub(crate) fn toml<T: serde::de::DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        toml::from_str(self.text).map_err(|e| {
            let span = e.span();
            self.err(
                span.clone(),
                span.map(|s| self.key_of(s)).unwrap_or_default(),
                e.message().trim(),
            )
        })
    }

    /// An error unless the file's optional `version` is `want` (`what`: the kind of file).
    pub(crate) fn version(
        &self,
        v: Option<&Spanned<i64>>,
        want: u32,
        what: &str,
    ) -> Result<(), ScenarioError> {
        match v {
            Some(v) if *v.get_ref() != i64::from(want) => Err(self.err(
                Some(v.span()),
                "version",
                format!(
                    "version = {}: this paracord reads version {want} of {what} files (leave \
                     the key out, or set {want})",
                    v.get_ref()
                ),
            )),
            _ => Ok(()),
        }
    }

    pub(crate) fn err(
        &self,
        span: Option<Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let (line, column) = span.map(|s| self.line_col(s.start)).unwrap_or((0, 0));
        ScenarioError {
            file: self.file.to_path_buf(),
            line,
            column,
            key: key.into(),
            message: message.into(),
        }
    }
}
