//! Route maps: the nodes and lanes a cell's robots drive on (Open-RMF's navigation graph
//! is the model), read from TOML and checked before any mission is planned.
//!
//! ```toml
//! name = "ring-cell"
//! corner_radius = 0.6      # corners between lanes are rounded with this radius (m)
//! [[node]]
//! name = "SW"
//! at = [0.0, 0.0]
//! [[node]]
//! name = "P1"
//! at = [4.0, -1.2]
//! station = true           # robots park and take missions here
//! [[lane]]
//! from = "SW"              # one way
//! to = "S1"
//! [[lane]]
//! between = ["S1", "P1"]   # both ways
//! ```
//!
//! A route ([`RouteMap::route`]) is the shortest drive from one station to another along
//! the lanes, never turning back on a lane and never passing through a station (a robot
//! may stand there), its corners rounded with `corner_radius`. What the check guarantees
//! (`parse`): names unique and known, no lane of zero length or twice, every station
//! reached by a lane and left by one, every corner a route can take fitting its two
//! lanes, and a route from every station to every other.
//!
//! Every error names the file, the line and the key ([`ScenarioError`]).

use std::path::{Path as FsPath, PathBuf};

use paracord_shared::geometry::Vec2;

use crate::io::scenario::ScenarioError;

mod parse;
mod route;

pub use route::Route;

/// Largest route map file, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;
/// Most nodes in a map.
pub const MAX_NODES: usize = 4096;
/// The version of the route map format this build reads (the optional `version` key).
pub const VERSION: u32 = 1;
/// `corner_radius` when the file leaves it out, m.
pub const DEFAULT_CORNER_RADIUS: f64 = 0.5;

/// A place on the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Unique name.
    pub name: String,
    /// Position, m.
    pub at: Vec2,
    /// Whether robots park and take missions here.
    pub station: bool,
}

/// A one-way lane between two nodes (`between` makes two).
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    /// Index of the node it leaves.
    pub from: usize,
    /// Index of the node it reaches.
    pub to: usize,
    /// Straight-line length, m.
    pub length: f64,
    /// Line of its `[[lane]]` table in the file (for messages).
    pub line: usize,
}

/// A checked route map.
#[derive(Debug, Clone)]
pub struct RouteMap {
    /// Name (the file stem unless given).
    pub name: String,
    /// The file it was read from.
    pub file: PathBuf,
    /// Radius of the arcs that round the corners between lanes, m.
    pub corner_radius: f64,
    /// Nodes in file order.
    pub nodes: Vec<Node>,
    /// One-way lanes in file order (`between` gives two, forward first).
    pub lanes: Vec<Lane>,
}

impl RouteMap {
    /// Reads and checks a route map file.
    pub fn load(file: &FsPath) -> Result<RouteMap, ScenarioError> {
        let text = read_limited(file, MAX_FILE_BYTES, "route map")?;
        RouteMap::parse(&text, file)
    }

    /// Parses and checks route map text; `file` is used in error messages and for the
    /// default name.
    pub fn parse(text: &str, file: &FsPath) -> Result<RouteMap, ScenarioError> {
        parse::parse(text, file)
    }

    /// The index of the node called `name`.
    pub fn node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// The stations' node indices in file order.
    pub fn stations(&self) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| self.nodes[i].station)
            .collect()
    }

    /// The direction of lane `k`, radians.
    pub fn heading(&self, k: usize) -> f64 {
        let l = &self.lanes[k];
        paracord_shared::geometry::angle_of(self.nodes[l.to].at - self.nodes[l.from].at)
    }
}

/// Reads at most `limit` bytes of `file` (one more to tell it is larger), naming `what` the
/// file is in the error.
pub(crate) fn read_limited(file: &FsPath, limit: u64, what: &str) -> Result<String, ScenarioError> {
    use std::io::Read as _;
    let whole = |message: String| ScenarioError {
        file: file.to_path_buf(),
        line: 0,
        column: 0,
        key: String::new(),
        message,
    };
    let mut text = String::new();
    std::fs::File::open(file)
        .and_then(|f| f.take(limit + 1).read_to_string(&mut text))
        .map_err(|e| whole(format!("cannot read the {what} file: {e}")))?;
    if text.len() as u64 > limit {
        return Err(whole(format!(
            "a {what} file has at most {limit} bytes; this one is larger"
        )));
    }
    Ok(text)
}
