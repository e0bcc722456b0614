//! Reading a route map's TOML and checking it: the raw tables as written (every value with
//! its position), then the names, positions, lanes, stations, corners and routes, each
//! error naming the file, the line and the key.

use std::ops::Range;
use std::path::Path as FsPath;

use paracord_shared::geometry::vec2;
use paracord_shared::limits::{self, Range as Bounds};
use serde::Deserialize;
use toml::Spanned;

use super::{Lane, Node, RouteMap, DEFAULT_CORNER_RADIUS, MAX_FILE_BYTES, MAX_NODES, VERSION};
use crate::io::scenario::parse::Ctx;
use crate::io::scenario::{bad_robot_name, ScenarioError};

/// `corner_radius`, m.
const CORNER_RADIUS: Bounds = Bounds::above(0.0, 100.0);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    version: Option<Spanned<i64>>,
    name: Option<Spanned<String>>,
    corner_radius: Option<Spanned<f64>>,
    #[serde(default)]
    node: Vec<Spanned<RawNode>>,
    #[serde(default)]
    lane: Vec<Spanned<RawLane>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    name: Spanned<String>,
    at: Spanned<Vec<f64>>,
    station: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLane {
    from: Option<Spanned<String>>,
    to: Option<Spanned<String>>,
    between: Option<Spanned<Vec<Spanned<String>>>>,
}

/// Parses and checks map text ([`RouteMap::parse`]).
pub(super) fn parse(text: &str, file: &FsPath) -> Result<RouteMap, ScenarioError> {
    let ctx = Ctx { text, file };
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(ctx.err(
            None,
            "",
            format!("a route map file has at most {MAX_FILE_BYTES} bytes; this one is larger"),
        ));
    }
    let raw: RawMap = ctx.toml()?;
    ctx.version(raw.version.as_ref(), VERSION, "route map")?;
    let name = ctx.name(raw.name.as_ref())?;
    let corner_radius = match &raw.corner_radius {
        Some(r) => ctx.ranged(r, "corner_radius", CORNER_RADIUS, "m")?,
        None => DEFAULT_CORNER_RADIUS,
    };
    let nodes = nodes(&ctx, &raw.node)?;
    let lanes = lanes(&ctx, &raw.lane, &nodes)?;
    let map = RouteMap {
        name,
        file: file.to_path_buf(),
        corner_radius,
        nodes,
        lanes,
    };
    stations(&ctx, &map, &raw.node)?;
    routes(&ctx, &map, &raw.node)?;
    Ok(map)
}

/// The `[[node]]` tables: at least two, at most [`MAX_NODES`], each name usable and
/// unique, each position in range; at least one station.
fn nodes(ctx: &Ctx, raw: &[Spanned<RawNode>]) -> Result<Vec<Node>, ScenarioError> {
    if raw.len() < 2 {
        return Err(ctx.err(
            None,
            "node",
            "a route map needs at least two [[node]] tables (name = .., at = [x, y])",
        ));
    }
    if raw.len() > MAX_NODES {
        return Err(ctx.err(
            Some(raw[MAX_NODES].span()),
            "node",
            format!("a route map has at most {MAX_NODES} nodes"),
        ));
    }
    let mut nodes: Vec<Node> = Vec::with_capacity(raw.len());
    for (i, n) in raw.iter().enumerate() {
        let n = n.get_ref();
        let name = n.name.get_ref().trim().to_string();
        if let Some(problem) = bad_robot_name(&name) {
            let problem = problem.replace("a robot name", "a node name");
            return Err(ctx.err(Some(n.name.span()), format!("node[{i}].name"), problem));
        }
        if let Some(other) = nodes.iter().position(|o| o.name == name) {
            return Err(ctx.err(
                Some(n.name.span()),
                format!("node[{i}].name"),
                format!("the name {name:?} is already used by node[{other}]"),
            ));
        }
        let [x, y] = ctx.point(&n.at, &format!("node[{i}].at ({name})"), limits::COORDINATE)?;
        nodes.push(Node {
            name,
            at: vec2(x, y),
            station: n.station.unwrap_or(false),
        });
    }
    if !nodes.iter().any(|n| n.station) {
        return Err(ctx.err(
            None,
            "node",
            "the map has no station: mark the nodes where robots park and take missions with \
             station = true",
        ));
    }
    Ok(nodes)
}

/// The node a lane names, or an error naming the key.
fn known(
    ctx: &Ctx,
    nodes: &[Node],
    name: &Spanned<String>,
    key: String,
) -> Result<usize, ScenarioError> {
    let wanted = name.get_ref().trim();
    nodes.iter().position(|n| n.name == wanted).ok_or_else(|| {
        ctx.err(
            Some(name.span()),
            key,
            format!(
                "there is no node named {wanted:?}: add a [[node]] of that name or fix the name"
            ),
        )
    })
}

/// The `[[lane]]` tables: each `from` and `to`, or `between` two nodes (both ways), the
/// nodes known and apart, no lane given twice.
fn lanes(ctx: &Ctx, raw: &[Spanned<RawLane>], nodes: &[Node]) -> Result<Vec<Lane>, ScenarioError> {
    if raw.is_empty() {
        return Err(ctx.err(
            None,
            "lane",
            "the map has no [[lane]]: give lanes as from = \"A\", to = \"B\" (one way) or \
             between = [\"A\", \"B\"] (both ways)",
        ));
    }
    let mut lanes: Vec<Lane> = Vec::new();
    for (k, l) in raw.iter().enumerate() {
        let span = l.span();
        let l = l.get_ref();
        let key = format!("lane[{k}]");
        let (a, b, both) = match (&l.from, &l.to, &l.between) {
            (Some(f), Some(t), None) => (
                known(ctx, nodes, f, format!("{key}.from"))?,
                known(ctx, nodes, t, format!("{key}.to"))?,
                false,
            ),
            (None, None, Some(pair)) if pair.get_ref().len() == 2 => {
                let p = pair.get_ref();
                (
                    known(ctx, nodes, &p[0], format!("{key}.between[0]"))?,
                    known(ctx, nodes, &p[1], format!("{key}.between[1]"))?,
                    true,
                )
            }
            _ => {
                return Err(ctx.err(
                    Some(span),
                    key,
                    "a lane is from = \"A\", to = \"B\" (one way) or between = [\"A\", \"B\"] \
                     (both ways)",
                ))
            }
        };
        let line = ctx.line_col(span.start).0;
        let length = (nodes[b].at - nodes[a].at).norm();
        if a == b || length < 1e-6 {
            return Err(ctx.err(
                Some(span),
                key,
                format!(
                    "the lane from {} to {} has zero length: a lane joins two nodes at \
                     different places",
                    nodes[a].name, nodes[b].name
                ),
            ));
        }
        if !limits::LINE_LENGTH.contains(length) {
            return Err(ctx.err(
                Some(span),
                key,
                format!(
                    "the lane from {} to {} is {length:.1} m long; a lane is at most {} m",
                    nodes[a].name,
                    nodes[b].name,
                    limits::LINE_LENGTH.max
                ),
            ));
        }
        let directions: &[(usize, usize)] = if both { &[(a, b), (b, a)] } else { &[(a, b)] };
        for &(from, to) in directions {
            if let Some(other) = lanes.iter().find(|o| o.from == from && o.to == to) {
                return Err(ctx.err(
                    Some(span.clone()),
                    key.clone(),
                    format!(
                        "the lane from {} to {} is given twice (also on line {})",
                        nodes[from].name, nodes[to].name, other.line
                    ),
                ));
            }
            lanes.push(Lane {
                from,
                to,
                length,
                line,
            });
        }
    }
    Ok(lanes)
}

/// Where node `i` is written (its name), for errors about it.
fn node_span(raw: &[Spanned<RawNode>], i: usize) -> Option<Range<usize>> {
    raw.get(i).map(|n| n.get_ref().name.span())
}

/// Every station reached by a lane and left by one.
fn stations(ctx: &Ctx, map: &RouteMap, raw: &[Spanned<RawNode>]) -> Result<(), ScenarioError> {
    for i in map.stations() {
        let name = &map.nodes[i].name;
        let key = format!("node[{i}].station");
        if !map.lanes.iter().any(|l| l.to == i) {
            return Err(ctx.err(
                node_span(raw, i),
                key,
                format!("no lane reaches station {name}: add a lane to it"),
            ));
        }
        if !map.lanes.iter().any(|l| l.from == i) {
            return Err(ctx.err(
                node_span(raw, i),
                key,
                format!(
                    "no lane leaves station {name}: a robot parked there could never leave; add \
                     a lane from it (or make the lane to it `between`)"
                ),
            ));
        }
    }
    Ok(())
}

/// A route from every station to every other, each a path a robot can follow.
fn routes(ctx: &Ctx, map: &RouteMap, raw: &[Spanned<RawNode>]) -> Result<(), ScenarioError> {
    let stations = map.stations();
    for &a in &stations {
        for &b in &stations {
            if a == b {
                continue;
            }
            if let Err(e) = map.route(a, b) {
                let mut message = format!(
                    "no route from station {} to station {}: {e}",
                    map.nodes[a].name, map.nodes[b].name
                );
                let sharp = map.sharp_corners();
                if !sharp.is_empty() && matches!(e, super::route::RouteError::NoRoute) {
                    message.push_str(&format!(
                        " (corners no route takes, their arcs of corner_radius {} m being longer \
                         than the lanes allow: {})",
                        map.corner_radius,
                        sharp.join("; ")
                    ));
                }
                return Err(ctx.err(node_span(raw, b), format!("node[{b}]"), message));
            }
        }
    }
    Ok(())
}
