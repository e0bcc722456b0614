//! A cell: a fleet on a route map. Its scenario file is a scenario's (footprints, speeds,
//! limits, `[planner]`) with `map = "FILE.map.toml"` (relative to the scenario) and each
//! robot's `start = "STATION"` instead of a path; missions then drive the robots along the
//! map's routes.
//!
//! Checked here, beyond the scenario's and the map's own checks: every start a station of
//! the map, no two robots at one station, parked robots clear of each other, and a robot
//! parked at a station clear of every route that neither starts nor ends there (so a
//! parked robot never blocks another's mission).

use std::path::{Path as FsPath, PathBuf};

use crate::io::map::RouteMap;
use crate::io::scenario::{
    CellParts, PlannerParams, Reactive, ScenarioError, SimLimits, Vehicle, Written,
};

/// A checked cell.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The scenario file.
    pub file: PathBuf,
    /// Name (the file stem unless given).
    pub name: String,
    /// Trajectory sample period, s.
    pub dt: f64,
    /// Planner parameters.
    pub params: PlannerParams,
    /// The simulated robots' limits.
    pub sim: SimLimits,
    /// The reactive robots' behaviour (unused on a map; kept as the scenario has it).
    pub reactive: Reactive,
    /// The robots in order.
    pub vehicles: Vec<Vehicle>,
    /// The route map.
    pub map: RouteMap,
    /// Each robot's start station (a node of the map).
    pub starts: Vec<usize>,
}

impl Cell {
    /// Reads and checks a cell's scenario file and its map.
    pub fn load(file: &FsPath) -> Result<Cell, ScenarioError> {
        let text = crate::io::map::read_limited(
            file,
            crate::io::scenario::ranges::MAX_FILE_BYTES,
            "scenario",
        )?;
        Cell::parse(&text, file)
    }

    /// Parses and checks a cell's scenario text; its map is read from `map`, relative to
    /// the directory of `file`.
    pub fn parse(text: &str, file: &FsPath) -> Result<Cell, ScenarioError> {
        let parts = CellParts::parse(text, file)?;
        let err = |at: Written, key: String, message: String| ScenarioError {
            file: file.to_path_buf(),
            line: at.line,
            column: at.column,
            key,
            message,
        };
        let (map_name, map_at) = &parts.map;
        let map_file = file
            .parent()
            .unwrap_or_else(|| FsPath::new(""))
            .join(map_name);
        if !map_file.is_file() {
            return Err(err(
                *map_at,
                "map".into(),
                format!(
                    "there is no route map file {} (map is relative to the scenario's folder)",
                    map_file.display()
                ),
            ));
        }
        let map = RouteMap::load(&map_file)?;
        let mut starts: Vec<usize> = Vec::with_capacity(parts.starts.len());
        for (i, (name, at)) in parts.starts.iter().enumerate() {
            let robot = &parts.vehicles[i].name;
            let key = format!("robots[{i}].start ({robot})");
            let Some(node) = map.node(name).filter(|&n| map.nodes[n].station) else {
                let stations: Vec<&str> = map
                    .stations()
                    .into_iter()
                    .map(|n| map.nodes[n].name.as_str())
                    .collect();
                return Err(err(
                    *at,
                    key,
                    format!(
                        "{name:?} is not a station of the map {} (its stations: {})",
                        map.name,
                        stations.join(", ")
                    ),
                ));
            };
            if let Some(other) = starts.iter().position(|&s| s == node) {
                return Err(err(
                    *at,
                    key,
                    format!(
                        "robot {} starts at {name} already: one robot per station",
                        parts.vehicles[other].name
                    ),
                ));
            }
            starts.push(node);
        }
        let cell = Cell {
            file: file.to_path_buf(),
            name: parts.name,
            dt: parts.dt,
            params: parts.params,
            sim: parts.sim,
            reactive: parts.reactive,
            vehicles: parts.vehicles,
            map,
            starts,
        };
        if let Some(problem) = cell.blocked_station() {
            return Err(err(*map_at, "map".into(), problem));
        }
        Ok(cell)
    }

    /// The largest footprint radius of the fleet, m: a robot turning on the spot at a
    /// station sweeps a disc of its radius.
    pub fn largest_radius(&self) -> f64 {
        self.vehicles
            .iter()
            .map(|v| v.footprint.radius())
            .fold(0.0, f64::max)
    }

    /// How near a route may come to a station where a robot is parked, m: two of the
    /// fleet's largest radii and the planning margin.
    pub fn parking_clearance(&self) -> f64 {
        2.0 * self.largest_radius() + self.params.planning_margin()
    }

    /// The first station a parked robot would block (another station too near, or a route
    /// between two other stations passing too near), said as an error, or `None`.
    fn blocked_station(&self) -> Option<String> {
        let map = &self.map;
        let need = self.parking_clearance();
        let stations = map.stations();
        let advice = format!(
            "robots of this fleet need {need:.3} m (twice the largest footprint radius, {:.3} m, \
             plus the margin {} m): move the station further away",
            self.largest_radius(),
            self.params.planning_margin()
        );
        for (k, &a) in stations.iter().enumerate() {
            for &b in &stations[k + 1..] {
                let d = (map.nodes[a].at - map.nodes[b].at).norm();
                if d < need {
                    return Some(format!(
                        "stations {} and {} are {d:.3} m apart, too near for two parked robots: \
                         {advice}",
                        map.nodes[a].name, map.nodes[b].name
                    ));
                }
            }
        }
        let step = self.params.step;
        for &a in &stations {
            for &b in &stations {
                if a == b {
                    continue;
                }
                // The map's check found every route.
                let Ok(route) = map.route(a, b) else { continue };
                let n = (route.path.length() / step).ceil() as usize;
                for &x in &stations {
                    if x == a || x == b {
                        continue;
                    }
                    let at = map.nodes[x].at;
                    let nearest = (0..=n)
                        .map(|k| (route.path.pose(k as f64 * step).position - at).norm())
                        .fold(f64::INFINITY, f64::min);
                    if nearest < need {
                        return Some(format!(
                            "a robot parked at station {} would block the route from {} to {}: \
                             it passes {nearest:.3} m from the station, and {advice}",
                            map.nodes[x].name, map.nodes[a].name, map.nodes[b].name
                        ));
                    }
                }
            }
        }
        None
    }
}
