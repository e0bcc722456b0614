//! Missions files: which robot is sent to which station when.
//!
//! ```toml
//! [[mission]]
//! at = 0.0          # s from the start of the run
//! robot = "r1"      # a robot of the cell
//! to = "P3"         # a station of its map
//! ```
//!
//! A mission for a robot that is busy starts when its current one ends; the missions are
//! taken in the order of `at` (the file's order among equal times). Every error names the
//! file, the line and the key.

use std::path::Path as FsPath;

use paracord_shared::limits;
use serde::Deserialize;
use toml::Spanned;

use crate::io::cell::Cell;
use crate::io::scenario::parse::Ctx;
use crate::io::scenario::ScenarioError;

/// Largest missions file, bytes.
pub const MAX_FILE_BYTES: u64 = 4 << 20;
/// Most missions in a file.
pub const MAX_MISSIONS: usize = 100_000;
/// The version of the missions format this build reads (the optional `version` key).
pub const VERSION: u32 = 1;

/// One mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// When it is posted, s from the start of the run.
    pub at: f64,
    /// The robot (index in the cell).
    pub robot: usize,
    /// The station it is sent to (a node of the map).
    pub to: usize,
    /// Its index in the file.
    pub index: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMissions {
    version: Option<Spanned<i64>>,
    #[serde(default)]
    mission: Vec<RawMission>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMission {
    at: Spanned<f64>,
    robot: Spanned<String>,
    to: Spanned<String>,
}

/// Reads and checks a missions file for `cell`.
pub fn load(file: &FsPath, cell: &Cell) -> Result<Vec<Mission>, ScenarioError> {
    let text = crate::io::map::read_limited(file, MAX_FILE_BYTES, "missions")?;
    parse(&text, file, cell)
}

/// Parses and checks missions text for `cell`, in the order they are posted.
pub fn parse(text: &str, file: &FsPath, cell: &Cell) -> Result<Vec<Mission>, ScenarioError> {
    let ctx = Ctx { text, file };
    let raw: RawMissions = ctx.toml()?;
    ctx.version(raw.version.as_ref(), VERSION, "missions")?;
    if raw.mission.is_empty() {
        return Err(ctx.err(
            None,
            "mission",
            "the file has no [[mission]]: give at = SECONDS, robot = \"NAME\", to = \"STATION\"",
        ));
    }
    if raw.mission.len() > MAX_MISSIONS {
        return Err(ctx.err(
            None,
            "mission",
            format!("a missions file has at most {MAX_MISSIONS} missions"),
        ));
    }
    let map = &cell.map;
    let mut missions = Vec::with_capacity(raw.mission.len());
    for (k, m) in raw.mission.iter().enumerate() {
        let key = |k2: &str| format!("mission[{k}].{k2}");
        let at = ctx.ranged(&m.at, &key("at"), limits::MAKESPAN, "s")?;
        let name = m.robot.get_ref().trim();
        let Some(robot) = cell.vehicles.iter().position(|v| v.name == name) else {
            let names: Vec<&str> = cell.vehicles.iter().map(|v| v.name.as_str()).collect();
            return Err(ctx.err(
                Some(m.robot.span()),
                key("robot"),
                format!(
                    "the cell has no robot named {name:?} (its robots: {})",
                    names.join(", ")
                ),
            ));
        };
        let station = m.to.get_ref().trim();
        let Some(to) = map.node(station).filter(|&n| map.nodes[n].station) else {
            let names: Vec<&str> = map
                .stations()
                .into_iter()
                .map(|n| map.nodes[n].name.as_str())
                .collect();
            return Err(ctx.err(
                Some(m.to.span()),
                key("to"),
                format!(
                    "{station:?} is not a station of the map {} (its stations: {})",
                    map.name,
                    names.join(", ")
                ),
            ));
        };
        missions.push(Mission {
            at,
            robot,
            to,
            index: k,
        });
    }
    // Stable: equal times keep the file's order.
    missions.sort_by(|a, b| a.at.total_cmp(&b.at));
    Ok(missions)
}

/// A random stream of `n` missions over `span` seconds for `cell`'s robots (seeded): the
/// robots take turns, each mission posted about `span / n` after the one before, and each
/// sent to a station that is no other robot's latest destination (nor start, before its
/// first mission), so every mission can be completed: a station is never promised twice,
/// and a robot parked at a mission's station is always bound elsewhere.
pub fn generate(cell: &Cell, n: usize, span: f64, seed: u64) -> Vec<Mission> {
    let mut rng = paracord_shared::rng::XorShift64Star::new(seed ^ 0x6d69_7373_696f_6e73);
    let stations = cell.map.stations();
    let m = cell.vehicles.len();
    let mut latest: Vec<usize> = cell.starts.clone();
    let gap = span / n.max(1) as f64;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let robot = k % m;
        let free: Vec<usize> = stations
            .iter()
            .copied()
            .filter(|s| !latest.contains(s))
            .collect();
        let Some(&to) = free.get(rng.below(free.len().max(1) as u64) as usize) else {
            // As many robots as stations: nowhere to send one.
            break;
        };
        latest[robot] = to;
        let at = (k as f64 * gap + gap * rng.unit()).min(span);
        out.push(Mission {
            at: (at * 10.0).round() / 10.0,
            robot,
            to,
            index: k,
        });
    }
    out.sort_by(|a, b| a.at.total_cmp(&b.at));
    for (k, mission) in out.iter_mut().enumerate() {
        mission.index = k;
    }
    out
}

/// `missions` as a missions file for `cell`, with a `header` comment.
pub fn to_toml(cell: &Cell, missions: &[Mission], header: &str) -> String {
    use std::fmt::Write as _;
    let mut text = String::new();
    for line in header.lines() {
        let _ = writeln!(text, "# {line}");
    }
    let _ = writeln!(text, "version = {VERSION}");
    for m in missions {
        let _ = write!(
            text,
            "\n[[mission]]\nat = {:?}\nrobot = \"{}\"\nto = \"{}\"\n",
            m.at, cell.vehicles[m.robot].name, cell.map.nodes[m.to].name
        );
    }
    text
}
