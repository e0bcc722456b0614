//! The planner's benchmarks. This module is the planner benchmark behind `paracord bench
//! planner`: for each scenario, the exact lattice reference ([`crate::methods::grid`]) at
//! `dt` and `dt / 2`, and the roadmap planner at several sample counts over several seeds,
//! with the gap of each plan to the reference, the planning time, the roadmap's size and
//! the peak heap ([`meter`]); [`compare`] sets the coordination methods side by side
//! (`paracord bench methods`).

pub mod compare;
pub mod meter;

use std::fmt;
use std::time::Instant;

use serde::Serialize;

use crate::check::verify::{verify, verify_profile};
use crate::io::generate::{self, GenerateError, Layout};
use crate::io::scenario::{Scenario, ScenarioError};
use crate::methods::grid::plan_grid;
use crate::methods::outcome::Solution;
use crate::methods::prm::plan;

/// The lattice reference at one period.
#[derive(Clone, Debug, Serialize)]
pub struct GridReference {
    /// Lattice period, s.
    pub dt: f64,
    /// Lattice points, or 0 when the lattice was refused.
    pub points: usize,
    /// Makespan of the time-only lattice optimum, s.
    pub time_only_makespan: Option<f64>,
    /// `makespan + mu * safety cost` of the time + safety lattice optimum.
    pub time_safety_cost: Option<f64>,
    /// Wall time of both solves, s.
    pub seconds: f64,
    /// Peak heap of both solves, bytes.
    pub peak_bytes: usize,
    /// Why there is no reference (too many robots or points, or no lattice path).
    pub refused: Option<String>,
}

/// One roadmap plan.
#[derive(Clone, Debug, Serialize)]
pub struct Run {
    /// Sampling seed.
    pub seed: u64,
    /// Time-only makespan, s (`None` when no plan was found).
    pub time_only_makespan: Option<f64>,
    /// `makespan + mu * safety cost` of the time + safety plan.
    pub time_safety_cost: Option<f64>,
    /// Wall time of the whole plan (roadmap, both searches, shortcutting), ms.
    pub plan_ms: f64,
    /// Roadmap vertices.
    pub vertices: usize,
    /// Candidate edges.
    pub candidates: usize,
    /// Candidate edges the searches checked.
    pub checked: usize,
    /// Peak heap during the plan, bytes above what was in use before it.
    pub peak_bytes: usize,
    /// Both plans passed the independent check at `step / 10` ([`crate::check::verify`]).
    pub verified: bool,
    /// No plan can be faster than this: the slowest robot alone at top speed, s.
    pub lower_bound: f64,
}

/// All seeds at one sample count, with medians.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Samples asked for.
    pub samples: usize,
    /// One run per seed.
    pub runs: Vec<Run>,
    /// Median time-only makespan, s.
    pub time_only_makespan: Option<f64>,
    /// Median gap of the time-only makespan to the lattice optimum at `dt`, %.
    pub time_only_gap_percent: Option<f64>,
    /// Median gap of the time + safety cost to the lattice optimum at `dt`, %.
    pub time_safety_gap_percent: Option<f64>,
    /// Median planning time, ms.
    pub plan_ms: f64,
    /// Median vertices.
    pub vertices: f64,
    /// Median candidate edges.
    pub candidates: f64,
    /// Median checked edges.
    pub checked: f64,
    /// Median peak heap, bytes.
    pub peak_bytes: f64,
    /// Runs whose plans passed the independent check, of all runs.
    pub verified: usize,
    /// Median time-only makespan over the lower bound, %.
    pub over_lower_bound_percent: Option<f64>,
}

/// One scenario's results.
#[derive(Clone, Debug, Serialize)]
pub struct ScenarioBench {
    /// Scenario name.
    pub scenario: String,
    /// Robots.
    pub robots: usize,
    /// The scenario's own sample count (its default).
    pub default_samples: usize,
    /// Neighbours per vertex.
    pub neighbours: usize,
    /// Safety weight of the time + safety plans.
    pub mu: f64,
    /// The lattice references at `dt` and, when asked, `dt / 2`.
    pub grid: Vec<GridReference>,
    /// One row per sample count.
    pub rows: Vec<Row>,
}

/// What to run.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Sample counts.
    pub samples: Vec<usize>,
    /// Seeds 1..=seeds.
    pub seeds: u64,
    /// Also solve the lattice at `dt / 2`.
    pub half_dt: bool,
    /// Skip the lattice reference altogether.
    pub no_grid: bool,
}

/// The median of some values (`None` for none).
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    paracord_shared::stats::median(&mut values.into_iter().collect::<Vec<f64>>())
}

/// The cost its own search minimised: `makespan + mu * safety_cost` at its `mu`.
fn cost(s: &Solution) -> f64 {
    s.cost(s.mu)
}

/// The lattice reference of `sc` at period `dt`.
pub fn grid_reference(sc: &Scenario, dt: f64) -> GridReference {
    let base = meter::current();
    meter::reset_peak();
    let t = Instant::now();
    let result = plan_grid(sc, dt, &mut |_| {});
    let seconds = t.elapsed().as_secs_f64();
    let peak_bytes = meter::peak().saturating_sub(base);
    match result {
        Ok((o, points)) => GridReference {
            dt,
            points,
            time_only_makespan: Some(o.time_only.metrics.makespan),
            time_safety_cost: Some(cost(&o.time_safety)),
            seconds,
            peak_bytes,
            refused: None,
        },
        Err(e) => GridReference {
            dt,
            points: 0,
            time_only_makespan: None,
            time_safety_cost: None,
            seconds,
            peak_bytes,
            refused: Some(e.to_string()),
        },
    }
}

/// One roadmap plan of `sc` with `samples` and `seed`.
pub fn run(sc: &Scenario, samples: usize, seed: u64) -> Run {
    let mut sc = sc.clone();
    sc.params.samples = samples;
    sc.params.seed = seed;
    let base = meter::current();
    meter::reset_peak();
    let t = Instant::now();
    let result = plan(&sc, &mut |_| {});
    let plan_ms = t.elapsed().as_secs_f64() * 1e3;
    let peak_bytes = meter::peak().saturating_sub(base);
    let lower_bound = sc
        .robots
        .iter()
        .map(|r| r.path.length() / r.max_speed)
        .fold(0.0, f64::max);
    match result {
        Ok(o) => Run {
            seed,
            time_only_makespan: Some(o.time_only.metrics.makespan),
            time_safety_cost: Some(cost(&o.time_safety)),
            plan_ms,
            vertices: o.roadmap.len(),
            candidates: o.roadmap.stats.candidates,
            checked: o.roadmap.stats.checked,
            peak_bytes,
            verified: [&o.time_only, &o.time_safety].iter().all(|s| {
                verify(&o.space, &s.plan).is_ok()
                    && verify_profile(&o.space, &s.profile, &sc.accel_limits()).is_ok()
            }),
            lower_bound,
        },
        Err(e) => Run {
            seed,
            time_only_makespan: None,
            time_safety_cost: None,
            plan_ms,
            vertices: e.vertices,
            candidates: 0,
            checked: e.edges,
            peak_bytes,
            verified: false,
            lower_bound,
        },
    }
}

fn gap(value: Option<f64>, reference: Option<f64>) -> Option<f64> {
    Some((value? / reference? - 1.0) * 100.0)
}

/// The row of `runs` against the lattice reference `grid` (at `dt`).
pub fn row(samples: usize, runs: Vec<Run>, grid: Option<&GridReference>) -> Row {
    let reference_time = grid.and_then(|g| g.time_only_makespan);
    let reference_cost = grid.and_then(|g| g.time_safety_cost);
    let med = |f: &dyn Fn(&Run) -> f64| median(runs.iter().map(f)).unwrap_or(f64::NAN);
    Row {
        samples,
        time_only_makespan: median(runs.iter().filter_map(|r| r.time_only_makespan)),
        time_only_gap_percent: median(
            runs.iter()
                .filter_map(|r| gap(r.time_only_makespan, reference_time)),
        ),
        time_safety_gap_percent: median(
            runs.iter()
                .filter_map(|r| gap(r.time_safety_cost, reference_cost)),
        ),
        plan_ms: med(&|r| r.plan_ms),
        vertices: med(&|r| r.vertices as f64),
        candidates: med(&|r| r.candidates as f64),
        checked: med(&|r| r.checked as f64),
        peak_bytes: med(&|r| r.peak_bytes as f64),
        verified: runs.iter().filter(|r| r.verified).count(),
        over_lower_bound_percent: median(
            runs.iter()
                .filter_map(|r| gap(r.time_only_makespan, Some(r.lower_bound))),
        ),
        runs,
    }
}

/// One generated scenario size in the scaling benchmark.
#[derive(Clone, Debug, Serialize)]
pub struct ScaleRow {
    /// `warehouse` or `intersection`.
    pub layout: String,
    /// Robots.
    pub robots: usize,
    /// Pairs of robots whose paths meet somewhere (the others cost nothing).
    pub meeting_pairs: usize,
    /// The medians over the seeds at this sample count.
    pub row: Row,
}

/// Why the scaling benchmark could not make one of its scenarios.
#[derive(Clone, Debug, PartialEq)]
pub enum ScaleError {
    /// The generator refused the size.
    Generate {
        /// The layout.
        layout: Layout,
        /// Robots asked for.
        robots: usize,
        /// The generator's error.
        source: GenerateError,
    },
    /// The generated scenario does not parse (a bug of the generator).
    Parse {
        /// The layout.
        layout: Layout,
        /// Robots asked for.
        robots: usize,
        /// The parser's error (it names the line and the key).
        source: ScenarioError,
    },
}

impl fmt::Display for ScaleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScaleError::Generate { layout, robots, .. } => write!(
                f,
                "cannot generate the {} scenario of {robots} robots",
                layout.name()
            ),
            ScaleError::Parse { layout, robots, .. } => write!(
                f,
                "the generated {} scenario of {robots} robots does not parse",
                layout.name()
            ),
        }
    }
}

impl std::error::Error for ScaleError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ScaleError::Generate { source, .. } => Some(source),
            ScaleError::Parse { source, .. } => Some(source),
        }
    }
}

/// The scaling benchmark: generated `layouts` with each of `robots` robots (scenario seed
/// 1), planned at each sample count over `seeds` planner seeds.
pub fn scale(
    layouts: &[Layout],
    robots: &[usize],
    samples: &[usize],
    seeds: u64,
    on_run: &mut dyn FnMut(&str),
) -> Result<Vec<ScaleRow>, ScaleError> {
    let mut out = Vec::new();
    for &layout in layouts {
        for &m in robots {
            let text = generate::scenario(layout, m, 1).map_err(|source| ScaleError::Generate {
                layout,
                robots: m,
                source,
            })?;
            let name = format!("{}-{m}.toml", layout.name());
            let sc = Scenario::parse(&text, std::path::Path::new(&name)).map_err(|source| {
                ScaleError::Parse {
                    layout,
                    robots: m,
                    source,
                }
            })?;
            let meeting_pairs = {
                let space = crate::space::Space::new(&sc).with_tables();
                let t = space.tables.as_ref().map(|t| t.stats()).unwrap_or_default();
                t.near_pairs
            };
            for &n in samples {
                let mut runs = Vec::new();
                for seed in 1..=seeds {
                    on_run(&format!("{}-{m}: n = {n}, seed {seed}", layout.name()));
                    runs.push(run(&sc, n, seed));
                }
                out.push(ScaleRow {
                    layout: layout.name().to_string(),
                    robots: m,
                    meeting_pairs,
                    row: row(n, runs, None),
                });
            }
        }
    }
    Ok(out)
}
