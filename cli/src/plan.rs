//! `paracord plan`: plan a scenario twice (time only, time + safety) and write the files.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::scenario::Scenario;
use paracord_planner::{Outcome as Planned, Solution};
use paracord_shared::limits;

use crate::flags::{count_in, in_range, table};
use crate::Outcome;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Method {
    /// Passing orders at the conflicts, each order timed exactly (the earliest arrival of
    /// every robot), searched exhaustively for few conflicts, else greedily and by local
    /// search.
    Orders,
    /// Probabilistic roadmap and A* (sections 4 and 5 of the paper).
    Prm,
    /// Dynamic programming on a lattice whose moves are {0, 1}^m steps of v_max * dt: an
    /// upper bound of the optimum, not the optimum (a reference).
    Grid,
}

#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The scenario file (TOML), e.g. config/paper-experiment.toml.
    pub(crate) scenario: PathBuf,
    /// orders: passing orders at the conflicts (the default: the shortest plans on
    /// crossings); prm: the paper's roadmap method (its Table 2 rows); grid: the lattice
    /// reference (dynamic programming with steps v_max * dt, an upper bound of the
    /// optimum; at most 4 robots and 100 M lattice points, about 13 bytes each).
    #[arg(long, value_enum, default_value = "orders")]
    pub(crate) method: Method,
    /// What --method orders minimises: makespan (the last arrival) or total (the sum of
    /// arrival times). Each order is timed so that every robot arrives as early as it can;
    /// the objective chooses among the orders.
    #[arg(long, value_enum, default_value = "makespan")]
    pub(crate) objective: paracord_planner::orders::Objective,
    /// Output directory (created if missing).
    #[arg(long, short, default_value = "out")]
    pub(crate) out: PathBuf,
    /// Weight of the safety cost in the time + safety plan, in [0, 1000000] [scenario:
    /// planner.mu, default 1].
    #[arg(long)]
    pub(crate) mu: Option<f64>,
    /// Number of random samples n of the roadmap (--method prm), 0 to 1000000 [scenario:
    /// planner.samples, default 1000].
    #[arg(long)]
    pub(crate) samples: Option<usize>,
    /// Neighbours k per vertex and direction in the roadmap (--method prm), 1 to 1000
    /// [scenario: planner.neighbours, default 10].
    #[arg(long)]
    pub(crate) neighbours: Option<usize>,
    /// Seed of the sampler, any integer from 0 to 2^64 - 1 [scenario: planner.seed,
    /// default 1].
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Period of the trajectory.csv rows, s, in [0.001, 10] [scenario: dt, default 0.1].
    #[arg(long)]
    pub(crate) dt: Option<f64>,
    /// Print only the table, no progress.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Also write DIR/roadmap.json and draw the roadmap in the coordination-space figure
    /// (--method prm).
    #[arg(long)]
    pub(crate) roadmap: bool,
    /// Do not draw figures (SVG, PNG and GIF); `paracord report DIR` can draw them later.
    #[arg(long)]
    pub(crate) no_figures: bool,
    /// Stop planning after this many seconds, in (0, 86400], and keep the best plans found
    /// so far (sampling stops at 40% of the time, choosing the candidate edges at 60%; the
    /// delay plan, which a search cut short falls back on, stops when the time is up but
    /// not before 1 s, and is timed and evaluated before the searches, which then stop
    /// early enough to time and evaluate what they found). The output says what was cut
    /// short. Not with --method grid.
    #[arg(long, value_name = "SECONDS")]
    pub(crate) time_limit: Option<f64>,
}

fn load(args: &PlanArgs) -> anyhow::Result<Scenario> {
    // The flags first: a bad flag is reported whatever the scenario holds.
    if let Some(mu) = args.mu {
        in_range("mu", mu, limits::MU, "")?;
    }
    if let Some(n) = args.samples {
        count_in("samples", n, 0, limits::MAX_SAMPLES as usize)?;
    }
    if let Some(k) = args.neighbours {
        count_in("neighbours", k, 1, limits::MAX_NEIGHBOURS as usize)?;
    }
    if let Some(dt) = args.dt {
        in_range("dt", dt, limits::DT, " s")?;
    }
    if let Some(t) = args.time_limit {
        in_range("time-limit", t, limits::WAIT, " s")?;
        anyhow::ensure!(
            !matches!(args.method, Method::Grid),
            "--time-limit is for --method prm and orders; the lattice of --method grid is bounded by its size"
        );
    }
    if !matches!(args.method, Method::Prm) {
        let roadmap_flags = [
            ("--samples", args.samples.is_some()),
            ("--neighbours", args.neighbours.is_some()),
            ("--roadmap", args.roadmap),
        ];
        for (flag, given) in roadmap_flags {
            anyhow::ensure!(
                !given,
                "{flag} is a setting of the roadmap, which only --method prm builds: add \
                 --method prm, or leave {flag} out (the default method, orders, and grid \
                 sample no roadmap)"
            );
        }
    }
    let mut sc = Scenario::load(&args.scenario)?;
    if let Some(mu) = args.mu {
        sc.params.mu = mu;
    }
    if let Some(n) = args.samples {
        sc.params.samples = n;
    }
    if let Some(k) = args.neighbours {
        sc.params.neighbours = k;
    }
    if let Some(seed) = args.seed {
        sc.params.seed = seed;
    }
    if let Some(dt) = args.dt {
        sc.dt = dt;
    }
    // The scenario was within bounds with its own parameters; the flags may change that.
    sc.need().check().map_err(|e| {
        anyhow::anyhow!(
            "{}: with the command-line overrides: {e} (or lower --samples / --neighbours, raise --dt)",
            args.scenario.display()
        )
    })?;
    Ok(sc)
}

/// The cells of one plan's row.
fn row(label: &str, s: &Solution, roadmap_ms: f64, involved_safety: bool) -> Vec<String> {
    let m = &s.metrics;
    let safety = if involved_safety {
        format!("{:.4}", m.safety_cost)
    } else {
        format!("({:.4})", m.safety_cost)
    };
    vec![
        label.to_string(),
        format!("{:.3}", m.makespan),
        format!("{:.3}", m.motion_cost),
        safety,
        format!("{:.4}", m.max_potential),
        format!("{:.4}", m.min_clearance),
        format!("{:.1}", roadmap_ms + s.search_time.as_secs_f64() * 1e3),
        s.profile.len().to_string(),
    ]
}

fn print_table(sc: &Scenario, o: &Planned, method: Method) {
    let ms = o.roadmap_time.as_secs_f64() * 1e3;
    if o.roadmap.is_empty() {
        let how = match method {
            Method::Orders => "passing orders (method orders)",
            _ => "lattice reference, an upper bound of the optimum (method grid)",
        };
        println!("scenario {}: {} robots; {how}", sc.name, sc.robots.len());
    } else {
        let p = &sc.params;
        println!(
            "scenario {}: {} robots; roadmap {} vertices, {} candidate edges ({} checked, {} feasible), \
             sampled in {ms:.1} ms (n = {}, k = {}, step = {} m, seed = {})",
            sc.name,
            sc.robots.len(),
            o.roadmap.len(),
            o.roadmap.stats.candidates,
            o.roadmap.stats.checked,
            o.roadmap.edges.len(),
            p.samples,
            p.neighbours,
            p.step,
            p.seed
        );
    }
    let mut t = table(
        &[
            "plan",
            "makespan [s]",
            "motion cost",
            "safety cost",
            "max U_rep",
            "min clear. [m]",
            "plan [ms]",
            "knots",
        ],
        1,
    );
    t.add_row(row("time only", &o.time_only, ms, false));
    let label = format!("time+safety({})", o.time_safety.mu);
    t.add_row(row(&label, &o.time_safety, ms, true));
    println!("{t}");
    println!("(safety cost: eq. 14 without mu; in brackets where it was not optimised; plan time includes the shared roadmap)");
}

/// With acceleration limits (robots' `max_accel`): the makespans of both plans as written
/// (re-timed within the limits) against the plans that jump the search found and against
/// each robot alone on its trapezoid.
fn print_ramped(sc: &Scenario, o: &Planned) {
    let limits = sc.accel_limits();
    if limits.is_none() {
        return;
    }
    let bound = paracord_planner::ramp::lower_bound(&o.space, &limits);
    for (label, sol) in [("time only", &o.time_only), ("time+safety", &o.time_safety)] {
        let (ramped, jumps) = (sol.metrics.makespan, sol.metrics.jump_makespan);
        println!(
            "{label:<14} within the acceleration limits: makespan {ramped:.3} s ({:+.1}% over \
             the plan that jumps, {jumps:.3} s; {:+.1}% over the robots alone on their \
             trapezoids, {bound:.3} s)",
            100.0 * (ramped / jumps - 1.0),
            100.0 * (ramped / bound - 1.0)
        );
    }
}

pub(crate) fn run(args: PlanArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let sc = load(&args).map_err(input)?;
    let quiet = args.quiet;
    let budget = match args.time_limit {
        None => paracord_planner::budget::Budget::unlimited(),
        // In range (checked by `load`), so a valid duration.
        Some(t) => paracord_planner::budget::Budget::of(std::time::Duration::from_secs_f64(t)),
    };
    let start = Instant::now();
    // A spinner with the current stage while planning runs (hidden when stderr is not a
    // terminal); the stage lines stay above it as a log.
    let spinner = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new_spinner().with_style(
            indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(std::time::Duration::from_millis(100));
        bar
    };
    let mut progress = |msg: &str| {
        if !quiet {
            let line = format!("[{:>7.1} ms] {msg}", start.elapsed().as_secs_f64() * 1e3);
            // A hidden spinner (stderr not a terminal) would swallow the line.
            if spinner.is_hidden() {
                eprintln!("{line}");
            } else {
                spinner.println(line);
            }
            spinner.set_message(msg.to_string());
        }
    };
    progress(&format!(
        "planning {} ({} robots)",
        sc.name,
        sc.robots.len()
    ));
    let mut outcome = match args.method {
        Method::Prm => paracord_planner::plan_within(&sc, &budget, &mut progress).map_err(|e| {
            spinner.finish_and_clear();
            (Exit::NoPlan, anyhow::Error::new(e))
        })?,
        Method::Grid => {
            let (o, points) =
                paracord_planner::plan_grid(&sc, sc.dt, &mut progress).map_err(|e| match e {
                    paracord_planner::grid::GridError::NoPath => {
                        (Exit::NoPlan, anyhow::Error::new(e))
                    }
                    _ => (Exit::Input, anyhow::Error::new(e)),
                })?;
            println!(
                "grid reference: lattice of {points} points at dt = {} s",
                sc.dt
            );
            o
        }
        Method::Orders => {
            let (o, report) =
                paracord_planner::plan_orders(&sc, args.objective, &budget, &mut progress)
                    .map_err(|e| {
                        spinner.finish_and_clear();
                        (Exit::NoPlan, anyhow::Error::new(e))
                    })?;
            let total: f64 = report.arrivals.iter().sum();
            println!(
                "passing orders ({}): {} conflicts, {} orders evaluated in {:.1} ms after {:.1} ms \
                 reading the tables; sum of arrival times {total:.3} s",
                report.how,
                report.conflicts,
                report.evaluated,
                report.search_time * 1e3,
                report.build_time * 1e3,
            );
            o
        }
    };
    spinner.finish_and_clear();
    print_table(&sc, &outcome, args.method);
    if !outcome.cut_short.is_empty() {
        let line = format!(
            "cut short by --time-limit: {}; these are the best plans found in time",
            outcome.cut_short.join("; ")
        );
        println!("{line}");
        if quiet {
            eprintln!("warning: {line}");
        }
    }
    // The plans are known now: their files must fit as well.
    paracord_planner::outputs::write_all(&args.out, &sc, &mut outcome, args.roadmap).map_err(
        |e| {
            let e = anyhow::Error::new(e);
            input(e.context(format!("{}", args.scenario.display())))
        },
    )?;
    print_ramped(&sc, &outcome);
    for (label, sol) in [
        ("time-only", &outcome.time_only),
        ("time+safety", &outcome.time_safety),
    ] {
        let knots = sol.profile.len();
        if knots > paracord_shared::wire::MAX_KNOTS {
            eprintln!(
                "warning: the {label} schedule has {knots} knots; the executor takes at most {} \
                 (paracord publish will refuse it): split the fleet or the paths",
                paracord_shared::wire::MAX_KNOTS
            );
        }
    }
    progress(&format!(
        "wrote {}/schedule.json, schedule-time-only.json, trajectory.csv, trajectory-time-only.csv{}",
        args.out.display(),
        if args.roadmap { ", roadmap.json" } else { "" }
    ));
    if !args.no_figures {
        let files = crate::report::figures(&args.out, false).map_err(input)?;
        progress(&format!("drew {} figures", files.len()));
    }
    Ok(())
}
