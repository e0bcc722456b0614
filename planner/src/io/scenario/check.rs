//! Checking what was read: every value in its documented range, names usable, paths and
//! footprints buildable, the memory within bounds, and starts and goals free, each error
//! naming the file, the line and the key.

use std::ops::Range;

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::Footprint;
use paracord_shared::geometry::vec2;
use paracord_shared::limits::{self, Range as Bounds};
use paracord_shared::path::{Path, PathBuilder};
use paracord_shared::safety::SafetyParams;
use paracord_shared::MAX_ROBOTS;
use toml::Spanned;

use super::parse::{
    Ctx, RawFootprint, RawPath, RawPlanner, RawReactive, RawRobot, RawScenario, RawSim,
};
use super::{
    bad_robot_name, defaults, number, ranges, unprintable, CellParts, FootprintSpec, PlannerParams,
    Reactive, Robot, Scenario, ScenarioError, SimLimits, Vehicle, Written,
};
use crate::resources::need::Largest;

/// "must be a finite number in RANGE UNIT, got X".
fn out_of_range(x: f64, range: Bounds, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    format!(
        "must be a finite number in {range}{unit}, got {}",
        number(x)
    )
}

impl Ctx<'_> {
    /// `v` when it is finite and inside `range` (`unit` follows the range in the message).
    pub(crate) fn ranged(
        &self,
        v: &Spanned<f64>,
        key: &str,
        range: Bounds,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if !range.contains(x) {
            return Err(self.err(Some(v.span()), key, out_of_range(x, range, unit)));
        }
        Ok(x)
    }

    fn count(
        &self,
        v: &Spanned<i64>,
        key: &str,
        (min, max): (i64, i64),
    ) -> Result<usize, ScenarioError> {
        let x = *v.get_ref();
        if x < min || x > max {
            return Err(self.err(
                Some(v.span()),
                key,
                format!("must be an integer in [{min}, {max}], got {x}"),
            ));
        }
        Ok(x as usize)
    }

    /// A point `[x, y]`: exactly two numbers, each inside `range`.
    pub(crate) fn point(
        &self,
        p: &Spanned<Vec<f64>>,
        key: &str,
        range: Bounds,
    ) -> Result<[f64; 2], ScenarioError> {
        let xy = p.get_ref();
        if xy.len() != 2 {
            return Err(self.err(
                Some(p.span()),
                key,
                format!("a point is [x, y], exactly two numbers; {} given", xy.len()),
            ));
        }
        for (c, &x) in ["x", "y"].iter().zip(xy) {
            if !range.contains(x) {
                return Err(self.err(
                    Some(p.span()),
                    format!("{key}.{c}"),
                    out_of_range(x, range, "m"),
                ));
            }
        }
        Ok([xy[0], xy[1]])
    }

    pub(crate) fn points(
        &self,
        pts: &Spanned<Vec<Spanned<Vec<f64>>>>,
        key: &str,
        range: Bounds,
    ) -> Result<Vec<paracord_shared::geometry::Vec2>, ScenarioError> {
        pts.get_ref()
            .iter()
            .enumerate()
            .map(|(k, p)| {
                self.point(p, &format!("{key}[{k}]"), range)
                    .map(|[x, y]| vec2(x, y))
            })
            .collect()
    }

    /// Checks everything read and makes the scenario: the name, `dt`, the planner's
    /// parameters, the simulation's and the reactive baseline's, the robots, the memory the
    /// plan needs and the robots' starts and goals, in this order (the first problem is the
    /// error).
    pub(super) fn check(&self, raw: RawScenario) -> Result<Scenario, ScenarioError> {
        if let Some(map) = &raw.map {
            return Err(self.err(
                Some(map.span()),
                "map",
                format!(
                    "this scenario drives its robots on the route map {:?}: it has no paths to \
                     plan at once; run it with missions (paracord hil FILE --missions MISSIONS)",
                    map.get_ref()
                ),
            ));
        }
        let (name, dt, params, sim, reactive) = self.common(&raw)?;
        let (robots, robots_raw) = self.robots(raw.robots, params.step)?;
        let scenario = Scenario {
            name,
            dt,
            robots,
            params,
            sim,
            reactive,
        };
        self.memory(&scenario, &raw.planner, raw.dt.as_ref())?;
        self.check_ends(&scenario, &robots_raw)?;
        Ok(scenario)
    }

    /// The scenario's name: its `name` (printable, at most [`ranges::MAX_SCENARIO_NAME`]
    /// bytes), else the file's, made printable and short enough.
    pub(crate) fn name(&self, name: Option<&Spanned<String>>) -> Result<String, ScenarioError> {
        Ok(match name {
            Some(n) => {
                let name = n.get_ref().clone();
                let bad = if name.len() > ranges::MAX_SCENARIO_NAME {
                    Some(format!(
                        "a scenario name has at most {} bytes, this one has {}",
                        ranges::MAX_SCENARIO_NAME,
                        name.len()
                    ))
                } else {
                    unprintable(&name).map(|(at, c)| {
                        format!(
                            "a scenario name must be printable: U+{:04X} at byte {at} is a \
                             control or invisible character",
                            c as u32
                        )
                    })
                };
                if let Some(message) = bad {
                    return Err(self.err(Some(n.span()), "name", message));
                }
                name
            }
            // The file name, made printable and short enough.
            None => {
                let stem: String = self
                    .file
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "scenario".into())
                    .chars()
                    .map(|c| {
                        if unprintable(c.encode_utf8(&mut [0; 4])).is_some() {
                            '_'
                        } else {
                            c
                        }
                    })
                    .collect();
                let mut end = stem.len().min(ranges::MAX_SCENARIO_NAME);
                while !stem.is_char_boundary(end) {
                    end -= 1;
                }
                stem[..end].to_string()
            }
        })
    }

    /// The `[planner]` table, each key in range or its default.
    fn planner(&self, p: &RawPlanner) -> Result<PlannerParams, ScenarioError> {
        let opt = |v: &Option<Spanned<f64>>, key: &str, range: Bounds, unit: &str, d: f64| match v {
            Some(v) => self.ranged(v, key, range, unit),
            None => Ok(d),
        };
        let step = opt(&p.step, "planner.step", limits::STEP, "m", defaults::STEP)?;
        let eta = opt(&p.eta, "planner.eta", limits::ETA, "", defaults::ETA)?;
        let d_star = opt(
            &p.d_star,
            "planner.d_star",
            limits::D_STAR,
            "m",
            defaults::D_STAR,
        )?;
        let u_max = opt(
            &p.u_max,
            "planner.u_max",
            limits::U_MAX,
            "",
            defaults::U_MAX,
        )?;
        let mu = opt(&p.mu, "planner.mu", limits::MU, "", defaults::MU)?;
        let margin = opt(
            &p.margin,
            "planner.margin",
            limits::MARGIN,
            "m",
            defaults::MARGIN,
        )?;
        let clearance_allowance = opt(
            &p.clearance_allowance,
            "planner.clearance_allowance",
            limits::MARGIN,
            "m",
            0.0,
        )?;
        let samples = match &p.samples {
            Some(v) => self.count(v, "planner.samples", ranges::SAMPLES)?,
            None => defaults::SAMPLES,
        };
        let neighbours = match &p.neighbours {
            Some(v) => self.count(v, "planner.neighbours", ranges::NEIGHBOURS)?,
            None => defaults::NEIGHBOURS,
        };
        let seed = match &p.seed {
            Some(v) => self.count(v, "planner.seed", ranges::SEED)? as u64,
            None => defaults::SEED,
        };
        Ok(PlannerParams {
            samples,
            neighbours,
            step,
            safety: SafetyParams { eta, d_star, u_max },
            mu,
            seed,
            margin,
            clearance_allowance,
            allow_reverse: p.allow_reverse.unwrap_or(defaults::ALLOW_REVERSE),
        })
    }

    /// An optional value, in range when given.
    fn optional(
        &self,
        v: &Option<Spanned<f64>>,
        key: &str,
        range: Bounds,
        unit: &str,
    ) -> Result<Option<f64>, ScenarioError> {
        v.as_ref()
            .map(|v| self.ranged(v, key, range, unit))
            .transpose()
    }

    /// The `[sim]` table: each limit in range when given.
    fn sim(&self, s: &RawSim) -> Result<SimLimits, ScenarioError> {
        Ok(SimLimits {
            accel: self.optional(&s.accel, "sim.accel", limits::ACCEL, "m/s²")?,
            max_turn_rate: self.optional(
                &s.max_turn_rate,
                "sim.max_turn_rate",
                limits::TURN_RATE,
                "rad/s",
            )?,
            turn_accel: self.optional(
                &s.turn_accel,
                "sim.turn_accel",
                limits::TURN_ACCEL,
                "rad/s²",
            )?,
        })
    }

    /// The `[reactive]` table, each key in range or its default.
    fn reactive(&self, r: &RawReactive) -> Result<Reactive, ScenarioError> {
        let or = |v: Option<f64>, default: f64| v.unwrap_or(default);
        Ok(Reactive {
            d_avoid: or(
                self.optional(&r.d_avoid, "reactive.d_avoid", limits::D_AVOID, "m")?,
                defaults::D_AVOID,
            ),
            delta_theta: or(
                self.optional(
                    &r.delta_theta,
                    "reactive.delta_theta",
                    limits::AVOID_TURN,
                    "rad",
                )?,
                defaults::DELTA_THETA,
            ),
            v_avoid: or(
                self.optional(&r.v_avoid, "reactive.v_avoid", limits::V_AVOID, "m/s")?,
                defaults::V_AVOID,
            ),
            sector: or(
                self.optional(&r.sector, "reactive.sector", limits::SECTOR, "rad")?,
                defaults::SECTOR,
            ),
        })
    }

    /// What every scenario has, fixed paths or a route map: the name, `dt`, the planner's
    /// parameters, the simulation's and the reactive baseline's, in this order.
    fn common(
        &self,
        raw: &RawScenario,
    ) -> Result<(String, f64, PlannerParams, SimLimits, Reactive), ScenarioError> {
        let name = self.name(raw.name.as_ref())?;
        let dt = match &raw.dt {
            Some(v) => self.ranged(v, "dt", limits::DT, "s")?,
            None => defaults::DT,
        };
        Ok((
            name,
            dt,
            self.planner(&raw.planner)?,
            self.sim(&raw.sim)?,
            self.reactive(&raw.reactive)?,
        ))
    }

    /// Checks a scenario on a route map: as [`Ctx::check`] but each robot with a `start`
    /// station instead of a path (the map is read by [`crate::io::cell`]).
    pub(super) fn check_cell(&self, raw: RawScenario) -> Result<CellParts, ScenarioError> {
        let Some(map) = &raw.map else {
            return Err(self.err(
                None,
                "map",
                "this scenario has no map = \"FILE.map.toml\": its robots have fixed paths; plan \
                 it with paracord plan, or give it a route map and each robot a start station",
            ));
        };
        let at = |span: Range<usize>| {
            let (line, column) = self.line_col(span.start);
            Written { line, column }
        };
        let (name, dt, params, sim, reactive) = self.common(&raw)?;
        let (vehicles, robots_raw) = self.vehicles(raw.robots, 1)?;
        let mut starts = Vec::with_capacity(robots_raw.len());
        for (i, r) in robots_raw.iter().enumerate() {
            let r = r.get_ref();
            let key = format!("robots[{i}].start ({})", vehicles[i].name);
            if let Some(p) = &r.path {
                return Err(self.err(
                    Some(p.span()),
                    format!("robots[{i}].path ({})", vehicles[i].name),
                    "on a route map a robot has no fixed path: give it start = \"STATION\" and \
                     its missions drive it along the map's routes",
                ));
            }
            let Some(start) = &r.start else {
                return Err(self.err(
                    Some(r.name.span()),
                    key,
                    "give the robot the station it starts at: start = \"STATION\"",
                ));
            };
            starts.push((start.get_ref().trim().to_string(), at(start.span())));
        }
        Ok(CellParts {
            name,
            dt,
            params,
            sim,
            reactive,
            vehicles,
            map: (map.get_ref().clone(), at(map.span())),
            starts,
        })
    }

    /// The `[[robots]]`: `min` to [`MAX_ROBOTS`] of them, each robot's body and speeds
    /// checked, no name twice; and the robots as parsed.
    fn vehicles(
        &self,
        raw: Option<Spanned<Vec<Spanned<RawRobot>>>>,
        min: usize,
    ) -> Result<(Vec<Vehicle>, Vec<Spanned<RawRobot>>), ScenarioError> {
        let Some(robots_raw) = raw else {
            return Err(self.err(
                None,
                "robots",
                if min == 2 {
                    "the scenario has no [[robots]]: give at least two robots".to_string()
                } else {
                    format!("the scenario has no [[robots]]: give at least {min}")
                },
            ));
        };
        let robots_span = robots_raw.span();
        let robots_raw = robots_raw.into_inner();
        if robots_raw.len() < min {
            return Err(self.err(
                Some(robots_span),
                "robots",
                if min == 2 {
                    "a coordination needs at least two robots".to_string()
                } else {
                    format!("give at least {min} robots")
                },
            ));
        }
        if robots_raw.len() > MAX_ROBOTS {
            return Err(self.err(
                Some(robots_span),
                "robots",
                format!(
                    "{} robots given; paracord coordinates at most {MAX_ROBOTS}",
                    robots_raw.len()
                ),
            ));
        }
        let mut vehicles: Vec<Vehicle> = Vec::with_capacity(robots_raw.len());
        for (i, r) in robots_raw.iter().enumerate() {
            let vehicle = self.vehicle(i, r.get_ref())?;
            if let Some(other) = vehicles.iter().position(|o| o.name == vehicle.name) {
                return Err(self.err(
                    Some(r.get_ref().name.span()),
                    format!("robots[{i}].name"),
                    format!(
                        "the name {:?} is already used by robots[{other}]",
                        vehicle.name
                    ),
                ));
            }
            vehicles.push(vehicle);
        }
        Ok((vehicles, robots_raw))
    }

    /// The `[[robots]]` of a scenario of fixed paths: 2 to [`MAX_ROBOTS`], each with its
    /// path checked (with the planner's `step`); and the robots as parsed, for the check of
    /// their ends.
    fn robots(
        &self,
        raw: Option<Spanned<Vec<Spanned<RawRobot>>>>,
        step: f64,
    ) -> Result<(Vec<Robot>, Vec<Spanned<RawRobot>>), ScenarioError> {
        let (vehicles, robots_raw) = self.vehicles(raw, 2)?;
        let robots = vehicles
            .into_iter()
            .zip(&robots_raw)
            .enumerate()
            .map(|(i, (v, r))| self.robot(i, r.get_ref(), v, step))
            .collect::<Result<_, _>>()?;
        Ok((robots, robots_raw))
    }

    /// The memory the plan needs, checked before anything large is allocated; blamed on
    /// the key that sets the largest part (`planner.step`, `planner.samples` or `dt`).
    fn memory(
        &self,
        scenario: &Scenario,
        p: &RawPlanner,
        dt: Option<&Spanned<f64>>,
    ) -> Result<(), ScenarioError> {
        if let Err(e) = scenario.need().check() {
            let (span, key) = match e.0.largest() {
                Largest::Tables => (p.step.as_ref().map(|v| v.span()), "planner.step"),
                Largest::Roadmap => (p.samples.as_ref().map(|v| v.span()), "planner.samples"),
                Largest::Trajectory => (dt.map(|v| v.span()), "dt"),
            };
            return Err(self.err(span, key, e.to_string()));
        }
        Ok(())
    }

    /// A robot's name, speeds, acceleration limits and footprint.
    fn vehicle(&self, i: usize, r: &RawRobot) -> Result<Vehicle, ScenarioError> {
        let name = r.name.get_ref().trim().to_string();
        if let Some(message) = bad_robot_name(&name) {
            return Err(self.err(Some(r.name.span()), format!("robots[{i}].name"), message));
        }
        let key = |k: &str| format!("robots[{i}].{k} ({name})");
        let max_speed = self.ranged(&r.max_speed, &key("max_speed"), limits::MAX_SPEED, "m/s")?;
        let limit = |v: &Option<Spanned<f64>>, k: &str| {
            v.as_ref()
                .map(|v| self.ranged(v, &key(k), limits::ACCEL, "m/s²"))
                .transpose()
        };
        let max_accel = limit(&r.max_accel, "max_accel")?;
        let max_decel = limit(&r.max_decel, "max_decel")?;
        if max_decel.is_some() && max_accel.is_none() {
            let span = r.max_decel.as_ref().map(|v| v.span());
            return Err(self.err(
                span,
                key("max_decel"),
                "max_decel needs max_accel as well (max_decel alone would leave speeding up \
                 unlimited): add max_accel"
                    .to_string(),
            ));
        }
        let (footprint, footprint_spec) =
            self.footprint(r.footprint.get_ref(), r.footprint.span(), &key("footprint"))?;
        Ok(Vehicle {
            name,
            max_speed,
            max_accel,
            max_decel: max_decel.or(max_accel),
            footprint,
            footprint_spec,
        })
    }

    /// A robot of a scenario of fixed paths: its vehicle and its path, checked.
    fn robot(
        &self,
        i: usize,
        r: &RawRobot,
        vehicle: Vehicle,
        step: f64,
    ) -> Result<Robot, ScenarioError> {
        let name = &vehicle.name;
        let max_speed = vehicle.max_speed;
        let key = |k: &str| format!("robots[{i}].{k} ({name})");
        if let Some(start) = &r.start {
            return Err(self.err(
                Some(start.span()),
                key("start"),
                "start names a station of a route map, and this scenario has no map: give the \
                 robot a path, or the scenario map = \"FILE.map.toml\"",
            ));
        }
        let Some(raw_path) = &r.path else {
            return Err(self.err(
                Some(r.name.span()),
                key("path"),
                "the robot has no path: give path = { waypoints = [[x, y], ...] } or start, \
                 heading and segments",
            ));
        };
        let path = self.path(raw_path.get_ref(), raw_path.span(), &key("path"))?;
        if !limits::PATH_LENGTH.contains(path.length()) {
            return Err(self.err(
                Some(raw_path.span()),
                key("path"),
                format!(
                    "the path is {:.4} m long; a path is at most {} m long",
                    path.length(),
                    limits::PATH_LENGTH.max
                ),
            ));
        }
        let drive = path.length() / max_speed;
        if !limits::MAKESPAN.contains(drive) {
            return Err(self.err(
                Some(r.max_speed.span()),
                key("max_speed"),
                format!(
                    "at {max_speed} m/s the {:.4} m path takes {drive:.4e} s; a schedule lasts at \
                     most {} s: raise max_speed or shorten the path",
                    path.length(),
                    limits::MAKESPAN.max
                ),
            ));
        }
        if path.length() < step {
            return Err(self.err(
                Some(raw_path.span()),
                key("path"),
                format!(
                    "the path is {:.4} m long, shorter than planner.step = {step} m: lengthen the \
                     path or lower planner.step",
                    path.length()
                ),
            ));
        }
        Ok(vehicle.with_path(path))
    }

    fn footprint(
        &self,
        f: &RawFootprint,
        span: Range<usize>,
        key: &str,
    ) -> Result<(Footprint, FootprintSpec), ScenarioError> {
        let given = [
            f.length.is_some() || f.width.is_some(),
            f.radius.is_some(),
            f.polygon.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(self.err(
                Some(span),
                key,
                "give exactly one shape: { length = .., width = .. } (a rectangle), { radius = .. } \
                 (a circle) or { polygon = [[x, y], ...] } (a convex polygon, body frame)",
            ));
        }
        let shape_err = |span: Range<usize>, e: paracord_shared::footprint::FootprintError| {
            self.err(Some(span), key, e.to_string())
        };
        let extent = |v: &Spanned<f64>, k: &str| {
            self.ranged(v, &format!("{key}.{k}"), limits::FOOTPRINT_EXTENT, "m")
        };
        if let Some(r) = &f.radius {
            let radius = extent(r, "radius")?;
            let fp = Footprint::circle(radius).map_err(|e| shape_err(r.span(), e))?;
            return Ok((fp, FootprintSpec::Circle { radius }));
        }
        if let Some(poly) = &f.polygon {
            let pts = self.points(poly, &format!("{key}.polygon"), ranges::VERTEX)?;
            let fp = Footprint::polygon(&pts).map_err(|e| shape_err(poly.span(), e))?;
            return Ok((fp, FootprintSpec::Polygon));
        }
        let (Some(l), Some(w)) = (&f.length, &f.width) else {
            return Err(self.err(Some(span), key, "a rectangle needs both length and width"));
        };
        let length = extent(l, "length")?;
        let width = extent(w, "width")?;
        let fp = Footprint::rectangle(length, width).map_err(|e| shape_err(span.clone(), e))?;
        Ok((fp, FootprintSpec::Rectangle { length, width }))
    }

    fn path(&self, p: &RawPath, span: Range<usize>, key: &str) -> Result<Path, ScenarioError> {
        match (&p.waypoints, &p.segments) {
            (Some(w), None) => {
                if p.start.is_some() || p.heading.is_some() {
                    return Err(self.err(Some(span), key, "start and heading belong to segments, not to waypoints"));
                }
                let radius = match &p.corner_radius {
                    Some(r) => self.ranged(r, &format!("{key}.corner_radius"), ranges::CORNER_RADIUS, "m")?,
                    None => 0.0,
                };
                let pts = self.points(w, &format!("{key}.waypoints"), limits::COORDINATE)?;
                Path::from_waypoints(&pts, radius).map_err(|e| self.err(Some(w.span()), format!("{key}.waypoints"), e.to_string()))
            }
            (None, Some(segs)) => {
                if p.corner_radius.is_some() {
                    return Err(self.err(Some(span), key, "corner_radius belongs to waypoints, not to segments"));
                }
                let (Some(start), Some(heading)) = (&p.start, &p.heading) else {
                    return Err(self.err(Some(span), key, "segments need start = [x, y] and heading (degrees)"));
                };
                if segs.get_ref().is_empty() {
                    return Err(self.err(Some(segs.span()), format!("{key}.segments"), "give at least one segment"));
                }
                let st = self.point(start, &format!("{key}.start"), limits::COORDINATE)?;
                let heading = self.ranged(heading, &format!("{key}.heading"), ranges::HEADING_DEGREES, "degrees")?;
                if segs.get_ref().len() > paracord_shared::MAX_SEGMENTS {
                    return Err(self.err(
                        Some(segs.span()),
                        format!("{key}.segments"),
                        format!("a path may have at most {} segments", paracord_shared::MAX_SEGMENTS),
                    ));
                }
                let mut b = PathBuilder::new(vec2(st[0], st[1]), heading.to_radians());
                for (j, s) in segs.get_ref().iter().enumerate() {
                    let sk = format!("{key}.segments[{j}]");
                    let seg = s.get_ref();
                    let built = match (&seg.line, &seg.radius, &seg.turn) {
                        (Some(len), None, None) => {
                            b.line(self.ranged(len, &format!("{sk}.line"), limits::LINE_LENGTH, "m")?)
                        }
                        (None, Some(r), Some(t)) => {
                            let r = self.ranged(r, &format!("{sk}.radius"), limits::ARC_RADIUS, "m")?;
                            let turn = *t.get_ref();
                            if !ranges::TURN_DEGREES.contains(turn.abs()) {
                                return Err(self.err(
                                    Some(t.span()),
                                    format!("{sk}.turn"),
                                    format!(
                                        "must be a finite number of degrees with absolute value in {} \
                                         (positive turns left), got {}",
                                        ranges::TURN_DEGREES,
                                        number(turn)
                                    ),
                                ));
                            }
                            b.arc(r, turn.to_radians())
                        }
                        _ => {
                            return Err(self.err(
                                Some(s.span()),
                                sk,
                                "a segment is { line = LENGTH } or { radius = R, turn = DEGREES } (positive turns left)",
                            ))
                        }
                    };
                    b = built.map_err(|e| self.err(Some(s.span()), sk, e.to_string()))?;
                }
                b.build().map_err(|e| self.err(Some(segs.span()), format!("{key}.segments"), e.to_string()))
            }
            _ => Err(self.err(
                Some(span),
                key,
                "give either waypoints = [[x, y], ...] (with optional corner_radius) or start, heading and segments",
            )),
        }
    }

    /// Robots that overlap at their starts or at their goals cannot be coordinated at all.
    fn check_ends(&self, sc: &Scenario, raw: &[Spanned<RawRobot>]) -> Result<(), ScenarioError> {
        let paths: Vec<Path> = sc.robots.iter().map(|r| r.path.clone()).collect();
        let fps: Vec<Footprint> = sc.robots.iter().map(|r| r.footprint.clone()).collect();
        let fleet = Fleet {
            paths: &paths,
            footprints: &fps,
        };
        let inflation = crate::space::inflation(&paths, &fps, sc.params.step);
        let start = vec![0.0; paths.len()];
        let goal: Vec<f64> = paths.iter().map(|p| p.length()).collect();
        for (state, which) in [(&start, "starts"), (&goal, "goals")] {
            if let Some((i, j)) =
                fleet.first_collision(state, sc.params.planning_margin(), &inflation)
            {
                let clearance = {
                    let a = fps[i].place(&paths[i].pose(state[i]));
                    let b = fps[j].place(&paths[j].pose(state[j]));
                    paracord_shared::footprint::clearance(&a, &b)
                };
                let need = sc.params.planning_margin() + inflation[i] + inflation[j];
                return Err(self.err(
                    Some(raw[j].span()),
                    "robots",
                    format!(
                        "robots {} and {} are too close at their {which}: clearance {clearance:.4} m, \
                         needed {need:.4} m (margin {} m with the clearance allowance, plus {:.4} m \
                         for motion between checks at step {} m); no coordination can exist: move \
                         their {which} apart{}",
                        sc.robots[i].name,
                        sc.robots[j].name,
                        sc.params.planning_margin(),
                        inflation[i] + inflation[j],
                        sc.params.step,
                        if clearance > sc.params.planning_margin() { " or lower planner.step" } else { "" }
                    ),
                ));
            }
            let risk = fleet.risk(state, &sc.params.safety);
            if risk.potential > sc.params.safety.u_max {
                let (i, j) = risk.pair.unwrap_or((0, 1));
                return Err(self.err(
                    Some(raw[j].span()),
                    "robots",
                    format!(
                        "robots {} and {} are too near a possible collision point at their {which}: \
                         U_rep = {:.3} > u_max = {} (d_e = {:.4} m); no coordination can exist: \
                         raise planner.u_max, lower planner.eta or planner.d_star, or move their {which}",
                        sc.robots[i].name,
                        sc.robots[j].name,
                        risk.potential,
                        sc.params.safety.u_max,
                        risk.distance
                    ),
                ));
            }
        }
        Ok(())
    }
}
