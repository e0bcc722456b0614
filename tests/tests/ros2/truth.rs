//! What the simulated ROS 2 robots truly did: their traces' rows mapped from their
//! odometry frames into the world, and the least clearance between their footprints.

use std::path::Path;

use paracord_shared::footprint::{clearance, Footprint};
use paracord_shared::geometry::{vec2, wrap_angle, Pose};
use paracord_tests::ScheduleFile;

/// One row of a simulated robot's trace, in the world frame.
#[derive(Clone, Copy, Debug)]
pub struct TrueState {
    pub t_ns: u64,
    pub pose: Pose,
    pub v: f64,
}

/// A robot's odometry frame as the demo's bridge file has it.
pub fn frames(out: &Path) -> Vec<(String, [f64; 3])> {
    let text = std::fs::read_to_string(out.join("bridge.toml")).expect("bridge.toml");
    let mut v = Vec::new();
    let mut name = None;
    for line in text.lines() {
        if let Some(n) = line
            .strip_prefix("[robot.")
            .and_then(|l| l.strip_suffix(']'))
        {
            name = Some(n.to_string());
        } else if let Some(rest) = line.strip_prefix("odom_to_world = [") {
            let nums: Vec<f64> = rest
                .trim_end_matches(']')
                .split(',')
                .map(|x| x.trim().parse().expect("a number"))
                .collect();
            v.push((
                name.clone().expect("a robot table"),
                [nums[0], nums[1], nums[2]],
            ));
        }
    }
    v
}

/// Robot `name`'s true states from its trace, mapped into the world by `frame`.
pub fn true_states(out: &Path, name: &str, frame: [f64; 3]) -> Vec<TrueState> {
    let path = out.join("ros2").join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (s, c) = frame[2].sin_cos();
    text.lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            let (x, y) = (f[1], f[2]);
            TrueState {
                t_ns: f[0] as u64,
                pose: Pose::new(
                    vec2(frame[0] + c * x - s * y, frame[1] + s * x + c * y),
                    wrap_angle(frame[2] + f[3]),
                ),
                v: f[4],
            }
        })
        .collect()
}

/// The least clearance between any two robots' footprints over the run, on their true
/// poses (each robot's sample against the others' samples nearest in time).
pub fn least_clearance(sched: &ScheduleFile, states: &[Vec<TrueState>]) -> (f64, String) {
    let fps: Vec<Footprint> = sched.robots.iter().map(|r| r.rebuild_footprint()).collect();
    let mut least = (f64::INFINITY, String::new());
    for i in 0..states.len() {
        for j in i + 1..states.len() {
            let mut k = 0;
            for a in states[i].iter().step_by(5) {
                while k + 1 < states[j].len() && states[j][k + 1].t_ns <= a.t_ns {
                    k += 1;
                }
                let b = &states[j][k];
                let d = clearance(&fps[i].place(&a.pose), &fps[j].place(&b.pose));
                if d < least.0 {
                    least = (
                        d,
                        format!(
                            "{} and {} at t = {:.2} s",
                            sched.robots[i].name,
                            sched.robots[j].name,
                            (a.t_ns - states[i][0].t_ns) as f64 * 1e-9
                        ),
                    );
                }
            }
        }
    }
    least
}
