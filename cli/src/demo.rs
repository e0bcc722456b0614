//! `paracord demo`: plan a scenario and run it with the executor and simulated drivers.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_executor::sim::Model;
use paracord_planner::saved::read_schedule;
use paracord_planner::scenario::Scenario;
use paracord_shared::limits;

use crate::flags::in_range;
use crate::plan::{Method, PlanArgs};
use crate::sim_setup::sim_flags;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct DemoArgs {
    /// The scenario to run.
    #[arg(default_value = "config/paper-experiment.toml")]
    scenario: PathBuf,
    /// Where the plan's files go.
    #[arg(long, short, default_value = "out/demo")]
    out: PathBuf,
    /// Control rate of the executor, Hz, in [1, 1000].
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Fleet name (default: demo-PID, unique per run).
    #[arg(long)]
    fleet: Option<String>,
    /// Extra arguments for every simulated driver (e.g. "--noise 0.005"; see
    /// paracord-sim --help). The model (--model) and the scenario's `[sim]` limits are
    /// passed already.
    #[arg(long, allow_hyphen_values = true, default_value = "")]
    sim_args: String,
    /// The simulated robots: unicycle (differential-drive bases following their paths)
    /// or path (points always exactly on their paths).
    #[arg(long, default_value_t = Model::Unicycle)]
    model: Model,
    /// Also draw the figures of the plan.
    #[arg(long)]
    figures: bool,
    /// The planner: orders (passing orders at the conflicts), prm (the paper's roadmap
    /// method) or grid (the lattice reference, at most 4 robots), as `paracord plan
    /// --method`.
    #[arg(long, value_enum, default_value = "orders")]
    method: Method,
    /// How the executor runs plan time: clock (one plan time for the fleet), orders (each
    /// robot on its own, waiting only where the plan has it let another pass first) or
    /// reschedule (orders, changing the order at a conflict where a delay makes that
    /// gain); default: paracord-exec's (reschedule).
    #[arg(long, value_enum)]
    execution: Option<paracord_executor::control::Execution>,
    /// Run the robots through ROS 2: the bridge (paracord-ros2) as the fleet's driver and
    /// one simulated ROS 2 robot (paracord-ros2-sim) per robot, over DDS. Each simulated
    /// robot's odometry starts at its own origin; the bridge's file (written to
    /// OUT/bridge.toml) maps it onto the world frame at the robot's start.
    #[arg(long)]
    ros2: bool,
    /// With --ros2: the DDS domain, 0 to 232 (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232), requires = "ros2")]
    domain_id: Option<u16>,
    /// With --ros2: run the simulated ROS 2 robots in this network namespace (through `ip
    /// netns exec`, as root), the executor and the bridge here: the robots are across a
    /// network link.
    #[arg(long, requires = "ros2")]
    robot_netns: Option<String>,
    /// With --ros2: extra arguments for every simulated ROS 2 robot (e.g. "--delay 0.05
    /// --cmd-timeout 0.3"; see paracord-ros2-sim --help). Top speed and limits are passed
    /// already.
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "",
        requires = "ros2"
    )]
    robot_args: String,
    /// With --ros2: extra arguments for the bridge (see paracord-ros2 --help).
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "",
        requires = "ros2"
    )]
    bridge_args: String,
}

pub(crate) fn run(args: DemoArgs) -> Outcome {
    use paracord_executor::orchestrate::{self, Demo, DriverProcess};
    let input = |e: anyhow::Error| (Exit::Input, e);
    in_range("rate", args.rate, limits::RATE_HZ, " Hz").map_err(input)?;
    // The binaries first: a missing one is reported before minutes of planning.
    let drivers: &[&'static str] = if args.ros2 {
        &["paracord-ros2", "paracord-ros2-sim"]
    } else {
        &["paracord-sim"]
    };
    for name in std::iter::once(&"paracord-exec").chain(drivers) {
        orchestrate::sibling(name).map_err(|e| input(e.into()))?;
    }
    let plan_args = PlanArgs {
        method: args.method,
        objective: Default::default(),
        scenario: args.scenario.clone(),
        out: args.out.clone(),
        mu: None,
        samples: None,
        neighbours: None,
        seed: None,
        dt: None,
        quiet: true,
        roadmap: false,
        no_figures: !args.figures,
        time_limit: None,
    };
    crate::plan::run(plan_args)?;
    let scenario = Scenario::load(&args.scenario).map_err(|e| input(e.into()))?;
    let limits = scenario.sim;
    let bytes = crate::publish::wire_of(&args.out).map_err(input)?;
    let saved = read_schedule(&args.out.join("schedule.json")).map_err(|e| input(e.into()))?;
    let fleet = args
        .fleet
        .clone()
        .unwrap_or_else(|| format!("demo-{}", std::process::id()));
    let drivers = if args.ros2 {
        crate::ros2_setup::drivers(&crate::ros2_setup::Chain {
            fleet: &fleet,
            wire: &bytes,
            limits: &limits,
            robots: &scenario.robots,
            out: &args.out,
            domain_id: args.domain_id,
            robot_netns: args.robot_netns.as_deref(),
            robot_args: &args.robot_args,
            bridge_args: &args.bridge_args,
        })
        .map_err(input)?
    } else {
        let mut sim_args = sim_flags(args.model, &limits);
        sim_args.extend(args.sim_args.split_whitespace().map(String::from));
        let mut sims = DriverProcess::sims(&fleet, &saved.names, &sim_args);
        // Each simulated robot declares the scenario's body, not the schedule's: a
        // schedule that does not fit it is refused before anything moves.
        for (sim, robot) in sims.iter_mut().zip(&scenario.robots) {
            sim.args.extend(body_flags(robot));
        }
        sims
    };
    let trace = args.out.join("trace.csv");
    let record = args.out.join("run.mcap");
    let ending = orchestrate::demo(&Demo {
        fleet: &fleet,
        schedule: &bytes,
        drivers: &drivers,
        rate_hz: args.rate,
        trace: &trace,
        record: &record,
        execution: args.execution,
    })
    .map_err(|e| input(e.into()))?;
    if args.figures && trace.exists() {
        let files = crate::report::figures(&args.out, false).map_err(input)?;
        eprintln!(
            "demo: drew {} figures (planned against actual) in {}",
            files.len(),
            args.out.display()
        );
    }
    match ending {
        Exit::Success => Ok(()),
        other => Err((other, anyhow::anyhow!("the executor ended: {other}"))),
    }
}

/// `paracord-sim`'s flags declaring `robot`'s body as the scenario has it.
pub(crate) fn body_flags(robot: &paracord_planner::scenario::Robot) -> Vec<String> {
    let polygon: Vec<String> = robot
        .footprint
        .vertices()
        .iter()
        .map(|v| format!("{:?},{:?}", v.x, v.y))
        .collect();
    let mut flags = vec![
        format!("--footprint={}", polygon.join(" ")),
        "--max-speed".to_string(),
        format!("{:?}", robot.max_speed),
    ];
    if let Some(a) = robot.max_accel {
        flags.extend(["--accel".to_string(), format!("{a:?}")]);
    }
    if let Some(d) = robot.max_decel {
        flags.extend(["--decel".to_string(), format!("{d:?}")]);
    }
    flags
}
