//! The ROS 2 chain of `paracord demo --ros2`: the bridge's file (each robot's odometry
//! frame at its start in the world, and its body from the scenario) and the driver processes: one `paracord-ros2` bridge
//! for the fleet and one `paracord-ros2-sim` per robot, with the robot's top speed and
//! limits from the schedule (the scenario's `[sim]` limits where the schedule has none).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use paracord_executor::orchestrate::DriverProcess;
use paracord_executor::sim::SimParams;
use paracord_planner::scenario::SimLimits;
use paracord_shared::wire::Schedule;

/// What the chain is made of.
pub(crate) struct Chain<'a> {
    /// The fleet.
    pub fleet: &'a str,
    /// The schedule's wire bytes.
    pub wire: &'a [u8],
    /// The scenario's simulated limits.
    pub limits: &'a SimLimits,
    /// The scenario's robots, whose bodies the bridge declares.
    pub robots: &'a [paracord_planner::scenario::Robot],
    /// Where the bridge's file and the robots' traces go.
    pub out: &'a Path,
    /// The DDS domain (`None`: every process reads ROS_DOMAIN_ID).
    pub domain_id: Option<u16>,
    /// The network namespace of the simulated robots.
    pub robot_netns: Option<&'a str>,
    /// Extra flags of every simulated robot.
    pub robot_args: &'a str,
    /// Extra flags of the bridge.
    pub bridge_args: &'a str,
}

/// The bridge's file for `schedule`: every robot's odometry frame at the start of its
/// path (where a robot switched on there has its odometry origin).
pub(crate) fn bridge_file(
    schedule: &Schedule,
    robots: &[paracord_planner::scenario::Robot],
) -> String {
    let mut text = String::from(
        "# Written by `paracord demo --ros2`: each simulated ROS 2 robot's odometry starts at\n\
         # its own origin, which is the start of its path in the world frame.\n",
    );
    for (i, name) in schedule.names.iter().enumerate() {
        let start = schedule.paths[i].pose(0.0);
        let _ = write!(
            text,
            "\n[robot.{name}]\nodom_to_world = [{:?}, {:?}, {:?}]\n",
            start.position.x, start.position.y, start.heading
        );
        // Its body as the scenario has it: the executor checks the schedule against it.
        if let Some(r) = robots.iter().find(|r| r.name == name.as_str()) {
            let vertices: Vec<String> = r
                .footprint
                .vertices()
                .iter()
                .map(|v| format!("[{:?}, {:?}]", v.x, v.y))
                .collect();
            let _ = writeln!(
                text,
                "footprint = [{}]\nmax_speed = {:?}",
                vertices.join(", "),
                r.max_speed
            );
            if let Some(a) = r.max_accel {
                let _ = writeln!(text, "max_accel = {a:?}");
            }
            if let Some(d) = r.max_decel {
                let _ = writeln!(text, "max_decel = {d:?}");
            }
        }
    }
    text
}

/// The bridge and the simulated robots of `c`; writes OUT/bridge.toml.
pub(crate) fn drivers(c: &Chain) -> anyhow::Result<Vec<DriverProcess>> {
    let mut schedule = Schedule::boxed();
    schedule
        .decode_from(c.wire)
        .context("the plan's schedule does not decode")?;
    let config = c.out.join("bridge.toml");
    std::fs::write(&config, bridge_file(&schedule, c.robots))
        .with_context(|| format!("cannot write {}", config.display()))?;
    let robots_dir = c.out.join("ros2");
    std::fs::create_dir_all(&robots_dir)
        .with_context(|| format!("cannot create {}", robots_dir.display()))?;
    let domain: Vec<String> = c
        .domain_id
        .map(|d| vec!["--domain-id".to_string(), d.to_string()])
        .unwrap_or_default();
    let mut bridge_args: Vec<String> = vec![
        "--fleet".into(),
        c.fleet.into(),
        "--config".into(),
        config.display().to_string(),
    ];
    bridge_args.extend(domain.iter().cloned());
    bridge_args.extend(c.bridge_args.split_whitespace().map(String::from));
    let mut out = vec![DriverProcess {
        program: "paracord-ros2",
        args: bridge_args,
        prefix: Vec::new(),
    }];
    let prefix: Vec<String> = c
        .robot_netns
        .map(|ns| ["ip", "netns", "exec", ns].map(String::from).to_vec())
        .unwrap_or_default();
    let defaults = SimParams::default();
    for (i, name) in schedule.names.iter().enumerate() {
        let max_speed = schedule.max_speeds[i];
        let accel = Some(schedule.max_accels[i])
            .filter(|a| a.is_finite())
            .or(c.limits.accel)
            .unwrap_or(max_speed / defaults.accel_time);
        let decel = Some(schedule.max_decels[i])
            .filter(|a| a.is_finite())
            .unwrap_or(accel);
        let mut args: Vec<String> = vec![
            "--robot".into(),
            name.to_string(),
            "--max-speed".into(),
            max_speed.to_string(),
            "--accel".into(),
            accel.to_string(),
            "--decel".into(),
            decel.to_string(),
            "--max-turn-rate".into(),
            c.limits
                .max_turn_rate
                .unwrap_or(defaults.max_turn_rate)
                .to_string(),
            "--turn-accel".into(),
            c.limits
                .turn_accel
                .unwrap_or(defaults.turn_accel)
                .to_string(),
            "--trace".into(),
            robots_dir.join(format!("{name}.csv")).display().to_string(),
            "--summary".into(),
            robots_dir
                .join(format!("{name}.json"))
                .display()
                .to_string(),
        ];
        args.extend(domain.iter().cloned());
        args.extend(c.robot_args.split_whitespace().map(String::from));
        out.push(DriverProcess {
            program: "paracord-ros2-sim",
            args,
            prefix: prefix.clone(),
        });
    }
    Ok(out)
}
