//! `paracord bench delays`: what one robot's delay costs the fleet under each way of
//! running plan time, in lockstep runs checked at the simulated true poses.
//!
//! For each scenario the passing-orders plan is made once; the delayed robot is the one
//! that passes first at the most conflicts (its delay matters most), and its faults are
//! placed from the plan's own conflicts: a stall before the first conflict it passes
//! first, one inside it and one after it, a long one before it, a short one inside it,
//! the robot at half speed, and its driver's reports lost for 3 s (a driver that dies and
//! is restarted: the fleet holds meanwhile). Every case runs with one plan clock, with
//! passing orders and with rescheduling; the table gives the robot-seconds lost against
//! the plan (each robot's arrival less its planned arrival, summed), the makespan, the
//! holds, the true minimum clearance less the margin and the violated properties.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::control::{Config, Execution};
use paracord_executor::exit::Exit;
use paracord_executor::faults::{Fault, FaultScript, Kind, RobotRef, Trigger};
use paracord_executor::lockstep;
use paracord_executor::sim::Model;
use paracord_planner::budget::Budget;
use paracord_planner::generate::{scenario, Layout};
use paracord_planner::scenario::Scenario;
use paracord_shared::precedence::{Derivation, Precedence};
use paracord_shared::wire::Schedule;

use crate::flags::{in_range, print_table};
use crate::hil::{planned_within, HilMethod};
use crate::sim_setup::sim_params;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchDelaysArgs {
    /// Scenarios (default: config/intersection-four.toml, config/warehouse-eight.toml and
    /// the three of config/hard/).
    scenarios: Vec<PathBuf>,
    /// Also a generated scenario, as LAYOUT:ROBOTS:SEED (the layouts of `paracord gen`),
    /// for example crossing-corridors:12:11 or dense-warehouse:100:1; repeatable.
    #[arg(long, value_name = "LAYOUT:ROBOTS:SEED")]
    generate: Vec<String>,
    /// The ways of running plan time to compare (default: clock, orders and reschedule).
    #[arg(long, value_enum, num_args = 1..)]
    execution: Vec<Execution>,
    /// Stop planning each scenario after this many seconds, in (0, 86400] (for large
    /// fleets; the runs then depend on the machine's speed).
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// Print the table as Markdown (for BENCHMARKS.md).
    #[arg(long)]
    markdown: bool,
}

/// The default scenarios.
const DEFAULT: [&str; 5] = [
    "config/intersection-four.toml",
    "config/warehouse-eight.toml",
    "config/hard/crossing-corridors-eight.toml",
    "config/hard/dense-warehouse-sixteen.toml",
    "config/hard/star-six.toml",
];

/// One run.
struct Row {
    scenario: String,
    robots: usize,
    fault: String,
    mode: Execution,
    lost: f64,
    makespan: f64,
    planned: f64,
    holds: usize,
    reschedules: u64,
    clearance: f64,
    violations: usize,
}

/// A generated scenario from `LAYOUT:ROBOTS:SEED`.
fn generated(spec: &str) -> anyhow::Result<Scenario> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [layout, robots, seed] = parts[..] else {
        anyhow::bail!("--generate {spec}: expected LAYOUT:ROBOTS:SEED, e.g. dense-warehouse:100:1");
    };
    let layout = <Layout as clap::ValueEnum>::from_str(layout, false).map_err(|_| {
        anyhow::anyhow!("--generate {spec}: no layout {layout:?} (see paracord gen --help)")
    })?;
    let robots: usize = robots
        .parse()
        .map_err(|_| anyhow::anyhow!("--generate {spec}: {robots:?} is not a robot count"))?;
    let seed: u64 = seed
        .parse()
        .map_err(|_| anyhow::anyhow!("--generate {spec}: {seed:?} is not a seed"))?;
    let text =
        scenario(layout, robots, seed).map_err(|e| anyhow::anyhow!("--generate {spec}: {e}"))?;
    Ok(Scenario::parse(&text, std::path::Path::new(spec))?)
}

/// The robot that passes first at the most conflicts, and where its first such conflict
/// begins and ends along its path (m).
fn delayed_robot(s: &Schedule) -> anyhow::Result<(usize, f64, f64)> {
    let p = Precedence::derive(s, Derivation::default())?;
    let m = s.dim();
    let mut firsts = vec![0usize; m];
    for c in p.conflicts() {
        firsts[c.first] += 1;
    }
    let r = (0..m)
        .max_by_key(|&i| (firsts[i], std::cmp::Reverse(i)))
        .unwrap_or(0);
    let first = p
        .conflicts()
        .iter()
        .filter(|c| c.first == r)
        .min_by(|a, b| a.first_from.total_cmp(&b.first_from));
    let Some(c) = first else {
        return Ok((r, 0.5 * s.paths[r].length(), 0.5 * s.paths[r].length()));
    };
    // The conflict's end along its path: the last need of its staircase.
    let end = p
        .planned_steps(c)
        .last()
        .map(|st| st.need)
        .unwrap_or(c.first_from)
        .min(s.paths[r].length());
    Ok((r, c.first_from, end))
}

/// The fault cases of robot `r` whose first conflict spans `from` to `end` along its path.
fn cases(r: usize, from: f64, end: f64, len: f64) -> Vec<FaultScript> {
    let place = |x: f64| x.clamp(0.05, (len - 0.05).max(0.05));
    let at = |x: f64| Trigger::Position(place(x));
    let (before, inside, after) = (
        place(from - 0.5),
        place(0.5 * (from + end)),
        place(end + 0.3),
    );
    let one = |name: String, kind: Kind, trigger: Trigger| FaultScript {
        description: name.clone(),
        name,
        faults: vec![Fault {
            kind,
            robot: Some(RobotRef::Index(r)),
            trigger,
        }],
    };
    let stall = |d: f64| Kind::Stall { duration: d };
    vec![
        one(
            format!("stall 10 s before ({before:.2} m)"),
            stall(10.0),
            at(before),
        ),
        one(
            format!("stall 10 s in ({inside:.2} m)"),
            stall(10.0),
            at(inside),
        ),
        one(
            format!("stall 10 s after ({after:.2} m)"),
            stall(10.0),
            at(after),
        ),
        one(
            format!("stall 20 s before ({before:.2} m)"),
            stall(20.0),
            at(before),
        ),
        one(
            format!("stall 5 s in ({inside:.2} m)"),
            stall(5.0),
            at(inside),
        ),
        one(
            "50% speed".into(),
            Kind::Slow { factor: 0.5 },
            Trigger::Time(0.0),
        ),
        one(
            "driver lost 3 s".into(),
            Kind::Dropout { duration: 3.0 },
            at(before),
        ),
    ]
}

pub(crate) fn run(args: BenchDelaysArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let budget = match args.time_limit {
        None => Budget::unlimited(),
        Some(t) => {
            in_range("time-limit", t, paracord_shared::limits::WAIT, " s").map_err(input)?;
            Budget::of(std::time::Duration::from_secs_f64(t))
        }
    };
    let modes = if args.execution.is_empty() {
        vec![Execution::Clock, Execution::Orders, Execution::Reschedule]
    } else {
        args.execution.clone()
    };
    let mut scenarios = Vec::new();
    let files: Vec<PathBuf> = if args.scenarios.is_empty() && args.generate.is_empty() {
        DEFAULT.iter().map(PathBuf::from).collect()
    } else {
        args.scenarios.clone()
    };
    for f in &files {
        scenarios.push(Scenario::load(f).map_err(|e| input(e.into()))?);
    }
    for g in &args.generate {
        scenarios.push(generated(g).map_err(input)?);
    }
    let mut rows = Vec::new();
    for sc in &scenarios {
        eprintln!(
            "bench delays: planning {} ({} robots) ...",
            sc.name,
            sc.robots.len()
        );
        let ((_, _, schedule), _) = planned_within(sc, HilMethod::Orders, &budget)?;
        let (r, from, end) = delayed_robot(&schedule).map_err(input)?;
        let sim = sim_params(&sc.sim, Model::Unicycle);
        for script in cases(r, from, end, schedule.paths[r].length()) {
            for &mode in &modes {
                eprintln!(
                    "bench delays: {} x {} ({}) x {}",
                    sc.name,
                    script.name,
                    schedule.names[r],
                    mode.name()
                );
                let config = Config {
                    execution: mode,
                    ..Config::default()
                };
                let out = lockstep::run(&schedule, &script, config, sim, 1);
                for v in &out.violations {
                    eprintln!("  violated: {v}");
                }
                rows.push(Row {
                    scenario: sc.name.clone(),
                    robots: schedule.dim(),
                    fault: format!("{} {}", schedule.names[r], script.name),
                    mode,
                    lost: out.robot_seconds_lost(),
                    makespan: out.elapsed,
                    planned: out.makespan,
                    holds: out.holds.len(),
                    reschedules: out.reschedules.1,
                    clearance: out.min_clearance - schedule.margin,
                    violations: out.violations.len(),
                });
            }
        }
    }
    print_rows(&rows, &modes, args.markdown);
    if rows.iter().any(|r| r.violations > 0) {
        return Err((
            Exit::Violation,
            anyhow::anyhow!("some runs violated properties (listed above)"),
        ));
    }
    Ok(())
}

fn print_rows(rows: &[Row], modes: &[Execution], markdown: bool) {
    let header = [
        "scenario",
        "robots",
        "fault",
        "execution",
        "robot-s lost",
        "vs clock",
        "makespan [s]",
        "planned [s]",
        "holds",
        "reschedules",
        "clearance - margin [m]",
        "violations",
    ];
    let clock_of = |r: &Row| {
        rows.iter()
            .find(|o| o.scenario == r.scenario && o.fault == r.fault && o.mode == Execution::Clock)
            .map(|o| o.lost)
    };
    let cells = |r: &Row| {
        let share = match clock_of(r) {
            Some(c) if c > 0.05 => format!("{:.0}%", 100.0 * r.lost / c),
            _ => "-".to_string(),
        };
        vec![
            r.scenario.clone(),
            r.robots.to_string(),
            r.fault.clone(),
            r.mode.name().to_string(),
            format!("{:.1}", r.lost),
            share,
            format!("{:.2}", r.makespan),
            format!("{:.2}", r.planned),
            r.holds.to_string(),
            r.reschedules.to_string(),
            format!("{:+.3}", r.clearance),
            r.violations.to_string(),
        ]
    };
    println!(
        "delays: lockstep runs (unicycle model) of each scenario's passing-orders plan, one \
         robot delayed; robot-seconds lost = the sum over robots of arrival less planned \
         arrival; vs clock = that share of what one plan clock loses"
    );
    let cells: Vec<Vec<String>> = rows.iter().map(cells).collect();
    print_table(&header, &cells, markdown, 4);
    // The totals per mode: what the figures are about.
    for &mode in modes {
        let lost: f64 = rows.iter().filter(|r| r.mode == mode).map(|r| r.lost).sum();
        let clock: f64 = rows
            .iter()
            .filter(|r| r.mode == Execution::Clock)
            .map(|r| r.lost)
            .sum();
        let worst = rows
            .iter()
            .filter(|r| r.mode == mode)
            .filter_map(|r| clock_of(r).filter(|&c| c > 0.05).map(|c| r.lost / c))
            .fold(0.0, f64::max);
        println!(
            "  {}: {lost:.1} robot-seconds lost in all ({}; worst case {:.0}% of one clock's)",
            mode.name(),
            if clock > 0.0 {
                format!("{:.0}% of one clock's", 100.0 * lost / clock)
            } else {
                "one clock lost none".to_string()
            },
            100.0 * worst
        );
    }
}
