//! `paracord bench tracking`: how closely the same simulated robots follow the plan that
//! jumps and the acceleration-limited plan of each scenario, in nominal lockstep runs.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use paracord_executor::control::Config;
use paracord_executor::exit::Exit;
use paracord_executor::faults::FaultScript;
use paracord_executor::lockstep;
use paracord_executor::sim::{Model, SimParams};
use paracord_planner::scenario::Scenario;
use paracord_shared::limits::ACCEL;
use paracord_shared::wire::Schedule;

use crate::flags::{in_range, print_table};
use crate::hil::HilMethod;
use crate::sim_setup::sim_params;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchTrackingArgs {
    /// Scenarios (default: the six shipped in config/).
    scenarios: Vec<PathBuf>,
    /// Acceleration limit, m/s², in (0, 100], of the robots of a scenario without limits
    /// (default: its `[sim] accel`, else 0.5).
    #[arg(long)]
    accel: Option<f64>,
    /// Deceleration limit, m/s², in (0, 100], of the robots of a scenario without limits
    /// (default: the acceleration limit).
    #[arg(long)]
    decel: Option<f64>,
    /// The simulated robots: unicycle or path.
    #[arg(long, default_value_t = Model::Unicycle)]
    model: Model,
    /// The planner: orders (passing orders at the conflicts) or prm (the paper's roadmap
    /// method), as `paracord hil --method`.
    #[arg(long, value_enum, default_value = "orders")]
    method: HilMethod,
    /// Print the table as Markdown (for BENCHMARKS.md).
    #[arg(long)]
    markdown: bool,
}

/// The scenarios shipped in config/ (the benchmark's default).
const SHIPPED: [&str; 6] = [
    "config/paper-experiment.toml",
    "config/paper-two-robots.toml",
    "config/paper-three-robots.toml",
    "config/crossing-short.toml",
    "config/intersection-four.toml",
    "config/warehouse-eight.toml",
];

/// Acceleration limit of a scenario without limits and without `[sim] accel`, m/s².
const DEFAULT_ACCEL: f64 = 0.5;

/// One run of one plan.
struct Row {
    scenario: String,
    plan: &'static str,
    plan_ms: f64,
    makespan: f64,
    bound: f64,
    elapsed: f64,
    errors: Errors,
    holds: usize,
    lag_share: f64,
    clearance: f64,
    violations: usize,
}

/// The true tracking errors' magnitudes, m.
struct Errors {
    p50: f64,
    p99: f64,
    max: f64,
}

impl Errors {
    fn of(values: &[f64]) -> Errors {
        let mut v: Vec<f64> = values.iter().map(|e| e.abs()).collect();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            if v.is_empty() {
                f64::NAN
            } else {
                v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
            }
        };
        Errors {
            p50: at(0.5),
            p99: at(0.99),
            max: v.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// The scenario with every robot limited: its own limits, or `accel` and `decel` for the
/// robots without.
fn limited(sc: &Scenario, accel: f64, decel: f64) -> Scenario {
    let mut out = sc.clone();
    for r in &mut out.robots {
        if r.max_accel.is_none() {
            r.max_accel = Some(accel);
            r.max_decel = Some(decel);
        }
    }
    out
}

/// The scenario's plan that jumps: no robot limited.
fn jumping(sc: &Scenario) -> Scenario {
    let mut out = sc.clone();
    for r in &mut out.robots {
        r.max_accel = None;
        r.max_decel = None;
    }
    out
}

/// Plans `sc` and returns the decoded schedule of its time + safety plan, the planning
/// time (ms) and the lower bound of its limits (each robot alone on its trapezoid), s.
fn schedule(sc: &Scenario, method: HilMethod) -> anyhow::Result<(Box<Schedule>, f64, f64)> {
    let start = Instant::now();
    let no_plan = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", sc.name);
    let out = match method {
        HilMethod::Prm => paracord_planner::plan(sc, &mut |_| {}).map_err(|e| no_plan(&e))?,
        HilMethod::Orders => {
            let objective = paracord_planner::orders::Objective::Makespan;
            let unlimited = paracord_planner::budget::Budget::unlimited();
            paracord_planner::plan_orders(sc, objective, &unlimited, &mut |_| {})
                .map_err(|e| no_plan(&e))?
                .0
        }
    };
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    let limits = sc.accel_limits();
    let bytes = paracord_planner::export::schedule_wire(
        &names,
        &out.space,
        &limits,
        &out.time_safety.profile,
        sc.dt,
    )
    .with_context(|| format!("{}: encoding the schedule", sc.name))?;
    let mut s = Schedule::boxed();
    s.decode_from(&bytes)
        .with_context(|| format!("{}: decoding the schedule", sc.name))?;
    let bound = paracord_planner::ramp::lower_bound(&out.space, &limits);
    Ok((s, ms, bound))
}

pub(crate) fn run(args: BenchTrackingArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    for (name, x) in [("--accel", args.accel), ("--decel", args.decel)] {
        if let Some(x) = x {
            in_range(name, x, ACCEL, "m/s²").map_err(input)?;
        }
    }
    let files: Vec<PathBuf> = if args.scenarios.is_empty() {
        SHIPPED.iter().map(PathBuf::from).collect()
    } else {
        args.scenarios.clone()
    };
    let mut rows = Vec::new();
    for file in &files {
        let sc = Scenario::load(file).map_err(|e| input(e.into()))?;
        let accel = args.accel.or(sc.sim.accel).unwrap_or(DEFAULT_ACCEL);
        let decel = args.decel.unwrap_or(accel);
        let ramps = limited(&sc, accel, decel);
        // The very same simulated robots for both plans: the scenario's [sim] model with
        // each robot's limits of the limited plan.
        let base = sim_params(&sc.sim, args.model);
        let sims: Vec<SimParams> = ramps
            .robots
            .iter()
            .map(|r| {
                SimParams {
                    accel: None,
                    ..base
                }
                .with_schedule_limits(
                    r.max_accel.unwrap_or(f64::INFINITY),
                    r.max_decel.unwrap_or(f64::INFINITY),
                )
            })
            .collect();
        let stop_time = ramps
            .robots
            .iter()
            .map(|r| r.max_speed / r.max_decel.unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max);
        for (label, plan) in [("jumps", jumping(&sc)), ("ramps", ramps.clone())] {
            eprintln!("bench tracking: {} ({label})", sc.name);
            let (s, plan_ms, bound) = schedule(&plan, args.method).map_err(input)?;
            // The executor knows a limited robot's braking from its schedule; for the plan
            // that jumps it is told as an operator would: the slowest robot's stop time.
            let config = Config {
                stop_time: if label == "jumps" {
                    stop_time
                } else {
                    Config::default().stop_time
                },
                ..Config::default()
            };
            let out = lockstep::run_robots(&s, &FaultScript::none(), config, &sims, 1);
            let cycles = out.cycles.max(1) as f64;
            for v in &out.violations {
                eprintln!("  {}: {v}", out.ending);
            }
            for h in &out.holds {
                eprintln!("  hold: {}", h.describe(&s.names));
            }
            rows.push(Row {
                scenario: sc.name.clone(),
                plan: label,
                plan_ms,
                makespan: s.makespan(),
                bound,
                elapsed: out.elapsed,
                errors: Errors::of(&out.tracking_errors),
                holds: out.holds.len(),
                lag_share: out.lag_cycles as f64 / cycles,
                clearance: out.min_clearance - s.margin,
                violations: out.violations.len(),
            });
        }
    }
    print_rows(&rows, args.markdown, args.model);
    Ok(())
}

fn print_rows(rows: &[Row], markdown: bool, model: Model) {
    let header = [
        "scenario",
        "plan",
        "plan [ms]",
        "makespan [s]",
        "bound [s]",
        "run [s]",
        "error p50 [mm]",
        "p99 [mm]",
        "max [mm]",
        "holds",
        "lag-slowed",
        "clearance - margin [m]",
        "violations",
    ];
    let cells = |r: &Row| {
        vec![
            r.scenario.clone(),
            r.plan.to_string(),
            format!("{:.0}", r.plan_ms),
            format!("{:.2}", r.makespan),
            format!("{:.2}", r.bound),
            format!("{:.2}", r.elapsed),
            format!("{:.1}", r.errors.p50 * 1e3),
            format!("{:.1}", r.errors.p99 * 1e3),
            format!("{:.1}", r.errors.max * 1e3),
            r.holds.to_string(),
            format!("{:.1}%", 100.0 * r.lag_share),
            format!("{:+.3}", r.clearance),
            r.violations.to_string(),
        ]
    };
    println!(
        "tracking: nominal lockstep runs ({model} model, default executor), the same \
         simulated robots (each with its limited plan's limits) on the plan that jumps and \
         on the limited plan; bound: each robot alone on its profile"
    );
    let cells: Vec<Vec<String>> = rows.iter().map(cells).collect();
    print_table(&header, &cells, markdown, 2);
}
