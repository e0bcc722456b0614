//! A minimal robot driver: connect, follow setpoints, report the measured pose, and end
//! with the run (the executor's setpoints turn to mode `stop` when every robot has
//! arrived, or when it is stopped; the driver ends once they have said so for half a
//! second with the robot at rest).
//!
//! Replace `Robot` with your hardware. Run with a schedule on offer:
//! `cargo run -p paracord-executor --example driver -- FLEET ROBOT [LENGTH WIDTH MAX_SPEED]`.
//! With the robot's size (m) and top speed (m/s) it declares them, and the executor
//! refuses a schedule planned for a smaller or faster robot; without, it declares the
//! schedule's own.

use std::time::Duration;

use paracord_executor::clock::monotonic_ns;
use paracord_executor::driver::{Driver, RobotBody};
use paracord_shared::footprint::Footprint;
use paracord_shared::msg::Mode;

/// Stands in for a real robot: drives exactly along its path at the commanded speed and
/// localises itself perfectly (a real one reads its localisation here).
struct Robot {
    s: f64,
    v: f64,
}

impl Robot {
    fn drive(&mut self, speed: f64, dt: f64, length: f64) {
        self.v = speed;
        self.s = (self.s + speed * dt).clamp(0.0, length);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let fleet = args.next().unwrap_or_else(|| "paracord".into());
    let name = args
        .next()
        .ok_or("usage: driver FLEET ROBOT [LENGTH WIDTH MAX_SPEED]")?;
    let numbers: Vec<f64> = args.map(|a| a.parse()).collect::<Result<_, _>>()?;
    let wait = Duration::from_secs(10);
    let mut driver = match numbers[..] {
        [length, width, max_speed] => {
            let body = RobotBody {
                footprint: Footprint::rectangle(length, width)?,
                max_speed,
                max_accel: f64::INFINITY,
                max_decel: f64::INFINITY,
            };
            Driver::connect_as(&fleet, &name, &body, wait)?
        }
        [] => Driver::connect(&fleet, &name, wait)?,
        _ => return Err("give LENGTH WIDTH MAX_SPEED, all three or none".into()),
    };
    let mut robot = Robot { s: 0.0, v: 0.0 };
    let period = Duration::from_millis(10);
    // Since when the setpoints have said the run is over.
    let mut stop_since: Option<u64> = None;
    loop {
        let now = monotonic_ns();
        if let Some(sp) = driver.poll(now) {
            stop_since = if sp.mode == Mode::Stop as u32 {
                stop_since.or(Some(now))
            } else {
                None
            };
        }
        // 0 when no fresh setpoint arrived within the watchdog time (0.5 s).
        let speed = driver.command(now);
        robot.drive(speed, period.as_secs_f64(), driver.path().length());
        // The measured pose in the scenario's world frame; the driver API projects it onto
        // the path (s, lateral and heading error). A robot that knows only s would call
        // `driver.report(now, s, v, false)` instead.
        let pose = driver.path().pose(robot.s);
        let (x, y) = (pose.position.x, pose.position.y);
        driver.report_pose(now, x, y, pose.heading, robot.v, false);
        if stop_since.is_some_and(|t| now.saturating_sub(t) > 500_000_000) && robot.v == 0.0 {
            eprintln!(
                "driver {name}: the run is over, stopped at s = {:.3} m",
                robot.s
            );
            return Ok(());
        }
        std::thread::sleep(period);
    }
}
