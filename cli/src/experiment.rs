//! `paracord experiment`: the paper's section 7 comparison in simulation. Case 1, planned:
//! the scenario's time + safety plan executed in lockstep by the real executor and the
//! simulated unicycle drivers. Case 2, reactive: no plan; the first robot drives straight
//! to its goal at top speed, every other one avoids the robots in front of it with the
//! front-avoid behaviour of eq. 19 (`[reactive]` keys), on the same unicycle bases.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_executor::faults::FaultScript;
use paracord_executor::sim::reactive::{self, FrontAvoid, Steps};
use paracord_executor::sim::Model;
use paracord_planner::scenario::Scenario;
use paracord_shared::geometry::Pose;
use paracord_shared::limits;

use crate::flags::{in_range, table};
use crate::sim_setup::sim_params;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct ExperimentArgs {
    /// The scenario (config/paper-experiment.toml is the paper's; its reactive keys set
    /// the front-avoid behaviour).
    scenario: PathBuf,
    /// Directory of the figure (experiment-NAME.svg and .png).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Do not draw the figure.
    #[arg(long)]
    no_figures: bool,
    /// Control rate of the planned case's executor and step of both cases' bases, Hz, in
    /// [10, 1000] (the reactive robots renew their commands every 0.1 s, as the paper's).
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Longest simulated time of the reactive case, s, in (0, 3600] (default: 5 times the
    /// planned makespan, at least 120 s); a robot not at its goal by then did not arrive.
    #[arg(long)]
    time_limit: Option<f64>,
    /// Make the first robot reactive too (the paper's first robot drives blind: with more
    /// than two robots it runs into those that stop in its way).
    #[arg(long)]
    all_reactive: bool,
}

/// One case as run: per robot its arrival and the distance it drove, the smallest
/// distance between two footprints, and samples for the figure.
pub(crate) struct Case {
    pub(crate) label: &'static str,
    pub(crate) arrivals: Vec<Option<f64>>,
    pub(crate) driven: Vec<f64>,
    pub(crate) min_clearance: f64,
    /// Times of the samples, s.
    pub(crate) times: Vec<f64>,
    /// Every robot's pose at each sample.
    pub(crate) poses: Vec<Vec<Pose>>,
    /// The smallest distance between two footprints at each sample, m.
    pub(crate) clearances: Vec<f64>,
    /// When two footprints first touched, and which two.
    pub(crate) first_contact: Option<(f64, usize, usize)>,
}

impl Case {
    /// Each robot's arrival: the first sample at which it is within `tolerance` of its
    /// goal (the executor's goal tolerance, for both cases alike).
    fn arrive(&mut self, sc: &Scenario, tolerance: f64) {
        for (i, r) in sc.robots.iter().enumerate() {
            let goal = r.path.pose(r.path.length()).position;
            self.arrivals[i] = self
                .poses
                .iter()
                .zip(&self.times)
                .find(|(p, _)| (p[i].position - goal).norm() <= tolerance)
                .map(|(_, &t)| t);
        }
    }

    /// The farthest robot `i` strayed from its path, m.
    fn off_path(&self, sc: &Scenario, i: usize) -> f64 {
        let path = &sc.robots[i].path;
        self.poses
            .iter()
            .map(|p| path.project(&p[i], None).lateral.abs())
            .fold(0.0, f64::max)
    }

    /// How far robot `i` ended from its goal, m.
    fn miss(&self, sc: &Scenario, i: usize) -> f64 {
        let r = &sc.robots[i];
        let goal = r.path.pose(r.path.length()).position;
        self.poses
            .last()
            .map_or(f64::INFINITY, |p| (p[i].position - goal).norm())
    }

    /// Robot `i`'s arrival for the table, or how far from its goal it ended.
    fn at_goal(&self, sc: &Scenario, i: usize) -> String {
        match self.arrivals[i] {
            Some(t) => format!("{t:.2}"),
            None => format!("not there ({:.3} m off)", self.miss(sc, i)),
        }
    }

    /// When the last robot arrived, or `None` if one did not.
    pub(crate) fn makespan(&self) -> Option<f64> {
        self.arrivals
            .iter()
            .try_fold(0.0f64, |m, a| a.map(|a| m.max(a)))
    }
}

/// Case 1: the plan through the executor and simulated drivers in lockstep.
fn planned(sc: &Scenario, rate: f64) -> Result<Case, (Exit, anyhow::Error)> {
    let input = |e: anyhow::Error| (Exit::Input, e);
    let (_, _, schedule) = crate::hil::planned_schedule(sc, crate::hil::HilMethod::Prm)?;
    let mut config = paracord_executor::control::Config::default();
    config.set_rate(rate);
    config.validate().map_err(|e| input(e.into()))?;
    let sim = sim_params(&sc.sim, Model::Unicycle);
    let (out, _) =
        paracord_executor::lockstep::run_recording(&schedule, &FaultScript::none(), config, sim, 1);
    if !out.violations.is_empty() {
        return Err((
            Exit::Violation,
            anyhow::anyhow!("the planned case broke: {}", out.violations.join("; ")),
        ));
    }
    let m = sc.robots.len();
    let mut case = Case {
        label: "planned",
        arrivals: vec![None; m],
        driven: vec![0.0; m],
        min_clearance: out.min_clearance,
        times: Vec::new(),
        poses: Vec::new(),
        clearances: Vec::new(),
        // (A contact is a violation: the case would have failed above.)
        first_contact: None,
    };
    // The simulated robots' true poses (what the reactive case records too), not what
    // they reported.
    let fleet = schedule.fleet();
    for (t, poses) in out.true_poses {
        for i in 0..m {
            if let Some(last) = case.poses.last() {
                case.driven[i] += (poses[i].position - last[i].position).norm();
            }
        }
        case.clearances.push(fleet.closest_at(&poses).clearance);
        case.times.push(t);
        case.poses.push(poses);
    }
    case.arrive(sc, config.goal_tolerance);
    Ok(case)
}

/// Case 2: the first robot straight to its goal (or reactive too, with `all`), the others
/// reactive.
fn reacting(sc: &Scenario, rate: f64, time_limit: f64, all: bool) -> Case {
    let sim = sim_params(&sc.sim, Model::Unicycle);
    let robots: Vec<reactive::Robot> = sc
        .robots
        .iter()
        .enumerate()
        .map(|(i, r)| reactive::Robot {
            path: &r.path,
            max_speed: r.max_speed,
            limits: sim.base_limits(r.max_speed),
            reactive: all || i > 0,
        })
        .collect();
    let footprints: Vec<_> = sc.robots.iter().map(|r| r.footprint.clone()).collect();
    let k = &sc.reactive;
    let avoid = FrontAvoid {
        d_avoid: k.d_avoid,
        delta_theta: k.delta_theta,
        v_avoid: k.v_avoid,
        sector: k.sector,
    };
    let dt = 1.0 / rate;
    let steps = Steps {
        dt,
        per_command: (0.1 / dt).round().max(1.0) as usize,
        time_limit,
    };
    let run = reactive::run(&robots, &footprints, &avoid, &steps);
    let mut case = Case {
        label: "reactive",
        arrivals: run.arrivals.clone(),
        driven: run.driven.clone(),
        min_clearance: run.min_clearance,
        times: run.times,
        poses: run.poses,
        clearances: run.clearances,
        first_contact: run.first_contact,
    };
    case.arrive(
        sc,
        paracord_executor::control::Config::default().goal_tolerance,
    );
    case
}

fn fmt_time(t: Option<f64>) -> String {
    t.map_or("not arrived".into(), |t| format!("{t:.2}"))
}

pub(crate) fn run(args: ExperimentArgs) -> Outcome {
    let input = |e: anyhow::Error| (Exit::Input, e);
    in_range(
        "rate",
        args.rate,
        limits::Range::within(10.0, 1000.0),
        " Hz",
    )
    .map_err(input)?;
    if let Some(t) = args.time_limit {
        in_range("time-limit", t, limits::Range::above(0.0, 3_600.0), " s").map_err(input)?;
    }
    let sc = Scenario::load(&args.scenario).map_err(|e| input(e.into()))?;
    let plan = planned(&sc, args.rate)?;
    let limit = args
        .time_limit
        .unwrap_or_else(|| (5.0 * plan.makespan().unwrap_or(0.0)).max(120.0));
    let react = reacting(&sc, args.rate, limit, args.all_reactive);
    println!(
        "experiment {} ({} robots): planned (the time + safety plan, executor and simulated \
         unicycles in lockstep at {} Hz) against reactive ({}: d_avoid {} m, delta_theta \
         {:.1} deg, v_avoid {} m/s, front sector +-{:.0} deg)",
        sc.name,
        sc.robots.len(),
        args.rate,
        if args.all_reactive {
            "every robot front-avoids"
        } else {
            "the first robot straight to its goal at top speed, the others front-avoid"
        },
        sc.reactive.d_avoid,
        sc.reactive.delta_theta.to_degrees(),
        sc.reactive.v_avoid,
        sc.reactive.sector.to_degrees(),
    );
    let mut t = table(
        &[
            "case",
            "robot",
            "at goal [s]",
            "driven [m]",
            "path [m]",
            "off path [m]",
        ],
        2,
    );
    for case in [&plan, &react] {
        for (i, r) in sc.robots.iter().enumerate() {
            t.add_row(vec![
                case.label.to_string(),
                r.name.clone(),
                case.at_goal(&sc, i),
                format!("{:.3}", case.driven[i]),
                format!("{:.3}", r.path.length()),
                format!("{:.3}", case.off_path(&sc, i)),
            ]);
        }
    }
    println!("{t}");
    let mut t = table(
        &[
            "case",
            "all at goals [s]",
            "min distance [m]",
            "first contact",
        ],
        1,
    );
    let name = |i: usize| sc.robots[i].name.as_str();
    for case in [&plan, &react] {
        t.add_row(vec![
            case.label.to_string(),
            fmt_time(case.makespan()),
            format!("{:.4}", case.min_clearance),
            match case.first_contact {
                Some((t, a, b)) => format!("{t:.2} s, {} and {}", name(a), name(b)),
                None if case.min_clearance <= 0.0 => "yes".into(),
                None => "none".into(),
            },
        ]);
    }
    println!("{t}");
    match (plan.makespan(), react.makespan()) {
        (Some(p), Some(r)) => println!(
            "reactive / planned: {:.2} (the paper: 83.3 s / 27.6 s = {:.2}){}",
            r / p,
            83.3 / 27.6,
            if react.min_clearance <= 0.0 {
                format!(
                    "; but robots touched (a collision{}), so its time is no result",
                    if args.all_reactive {
                        String::new()
                    } else {
                        format!("; {} drives blind", name(0))
                    }
                )
            } else {
                String::new()
            }
        ),
        (Some(_), None) => println!(
            "reactive / planned: the reactive robots did not all reach their goals (within \
             {:.2} m) in {limit:.0} s",
            paracord_executor::control::Config::default().goal_tolerance
        ),
        _ => println!("reactive / planned: the planned case did not finish"),
    }
    if !args.no_figures {
        let stem = args.out.join(format!("experiment-{}", sc.name));
        std::fs::create_dir_all(&args.out)
            .map_err(|e| input(anyhow::anyhow!("cannot create {}: {e}", args.out.display())))?;
        let space = paracord_planner::space::Space::new(&sc);
        let cases: Vec<paracord_planner::figures::experiment::Case> = [&plan, &react]
            .iter()
            .map(|c| paracord_planner::figures::experiment::Case {
                label: c.label,
                times: &c.times,
                poses: &c.poses,
                clearances: &c.clearances,
            })
            .collect();
        let files = paracord_planner::figures::experiment::write(&stem, &space, &cases)
            .map_err(|e| input(anyhow::Error::new(e)))?;
        for f in files {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}
