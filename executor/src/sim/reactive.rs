//! The paper's reactive case (section 7, case 2): robots on their paths without a plan.
//! The first drives straight to its goal at top speed; every other one treats the robots
//! in front of it as moving obstacles with ARIA's front-avoid behaviour (eq. 19): with
//! `d_ro` the distance to the closest robot in its front sector, it drives
//! `v_avoid d_ro / d_avoid` when `d_avoid / 2 < d_ro <= d_avoid`, stops when
//! `d_ro <= d_avoid / 2`, and either way asks for a heading `delta_theta` away from its
//! current one, away from that robot; with nothing in front within `d_avoid` it follows
//! its path at top speed (the Stanley follower of [`crate::follower`], which also brings
//! it back to its path after a detour).
//!
//! As ARIA's `ArActionAvoidFront` does: the front sector is the range devices' reading
//! from -70 to 70 degrees, the side to turn to is chosen when the avoiding starts (away
//! from the robot in front: left when it is on the right) and kept until nothing is
//! within `d_avoid`, and the heading asked for is relative to the current one at every
//! command (`setDeltaHeading`), so the base turns at its turn-rate limit while it
//! avoids (on the paper's Pioneers, 100 deg/s: 10 deg a command). Commands are renewed
//! every control period (0.1 s, the paper's), the bases ([`Base`]) move in smaller steps
//! under their limits. Pure and deterministic: no noise, time is the step count.

use paracord_shared::fleet::Fleet;
use paracord_shared::footprint::{clearance, Footprint};
use paracord_shared::geometry::{angle_of, wrap_angle, Pose};
use paracord_shared::path::Path;
use paracord_shared::projection::Projection;

use super::unicycle::{Base, Limits, TRACK_WINDOW};
use crate::follower;

/// The front-avoid behaviour's parameters (eq. 19).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontAvoid {
    /// Safety range: closer robots in front are avoided, m.
    pub d_avoid: f64,
    /// Heading asked for away from the robot in front, relative to the current one at
    /// each command, rad.
    pub delta_theta: f64,
    /// Speed at `d_avoid`, falling linearly to 0 at half of it, m/s.
    pub v_avoid: f64,
    /// Half-angle of the front sector a robot sees, rad.
    pub sector: f64,
}

impl FrontAvoid {
    /// The paper's values for A2 (d_avoid 0.6 m, delta_theta 15 degrees, v_avoid 0.08 m/s)
    /// and ARIA's front sector, 70 degrees either side (the paper does not give it).
    pub const PAPER: FrontAvoid = FrontAvoid {
        d_avoid: 0.6,
        delta_theta: 15.0 * std::f64::consts::PI / 180.0,
        v_avoid: 0.08,
        sector: 70.0 * std::f64::consts::PI / 180.0,
    };

    /// The speed of eq. 19 at distance `d` to the closest robot in front, or `None` beyond
    /// the safety range.
    pub fn speed(&self, d: f64) -> Option<f64> {
        if d > self.d_avoid {
            None
        } else if d > 0.5 * self.d_avoid {
            Some(self.v_avoid * d / self.d_avoid)
        } else {
            Some(0.0)
        }
    }
}

/// One robot of the reactive world.
#[derive(Clone, Copy, Debug)]
pub struct Robot<'a> {
    /// Its path.
    pub path: &'a Path,
    /// Its top speed, m/s.
    pub max_speed: f64,
    /// Its base's limits.
    pub limits: Limits,
    /// Whether it avoids (the first robot of the paper's case 2 does not).
    pub reactive: bool,
}

/// How the world is stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steps {
    /// Physics step, s.
    pub dt: f64,
    /// Commands are renewed every this many steps (0.1 s at `dt` = 0.01 s).
    pub per_command: usize,
    /// Simulated time after which the run stops whether or not every robot arrived, s.
    pub time_limit: f64,
}

/// What a reactive run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Times of the samples of `poses` and `clearances`, s: every physics step, or every
    /// few when the step is shorter than 10 ms (a long run at a fine step would hold every
    /// pose of every step), and the last step.
    pub times: Vec<f64>,
    /// Every robot's true pose at every sample, from time 0 (and at the end).
    pub poses: Vec<Vec<Pose>>,
    /// Smallest distance between two footprints at every sample, m.
    pub clearances: Vec<f64>,
    /// When each robot came to rest at its goal, s (`None`: not within the time limit).
    pub arrivals: Vec<Option<f64>>,
    /// Distance each robot drove, m.
    pub driven: Vec<f64>,
    /// Smallest distance between two footprints over the run, at every step, m (0: they
    /// touched).
    pub min_clearance: f64,
    /// Steps at which some reactive robot avoided (a robot in front within `d_avoid`).
    pub avoiding: usize,
    /// When two footprints first touched, and which two (`None`: never).
    pub first_contact: Option<(f64, usize, usize)>,
}

impl Run {
    /// When the last robot arrived, or `None` if one did not.
    pub fn makespan(&self) -> Option<f64> {
        self.arrivals
            .iter()
            .try_fold(0.0f64, |m, a| a.map(|a| m.max(a)))
    }
}

/// A base, where it is on its path, whether it has arrived, and the side it turns to
/// while it avoids (+1 left, -1 right, 0 not avoiding).
struct Tracked {
    base: Base,
    at: Projection,
    done: bool,
    command: (f64, f64),
    turning: f64,
}

/// Poses are kept about this often, s (every step when the step is longer).
const SAMPLE: f64 = 0.01;

/// The distance from robot `i` at `poses` to the closest other robot whose centre lies in
/// its front sector, and that robot's bearing from its heading (left positive).
fn in_front(i: usize, poses: &[Pose], footprints: &[Footprint], sector: f64) -> Option<(f64, f64)> {
    let me = footprints[i].place(&poses[i]);
    let mut best: Option<(f64, f64)> = None;
    for (j, pose) in poses.iter().enumerate() {
        if j == i {
            continue;
        }
        let bearing = wrap_angle(angle_of(pose.position - poses[i].position) - poses[i].heading);
        if bearing.abs() > sector {
            continue;
        }
        let d = clearance(&me, &footprints[j].place(pose));
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, bearing));
        }
    }
    best
}

/// Runs the reactive world of `robots` (footprints `footprints`), each from rest at the
/// start of its path, until every robot has come to rest at its goal or the time limit.
pub fn run(robots: &[Robot], footprints: &[Footprint], avoid: &FrontAvoid, steps: &Steps) -> Run {
    let m = robots.len();
    let paths: Vec<Path> = robots.iter().map(|r| r.path.clone()).collect();
    let fleet = Fleet {
        paths: &paths,
        footprints,
    };
    let mut state: Vec<Tracked> = robots
        .iter()
        .map(|r| {
            let pose = r.path.pose(0.0);
            Tracked {
                base: Base::at_rest(pose),
                at: r.path.project(&pose, Some((0.0, TRACK_WINDOW))),
                done: r.path.length() <= 0.0,
                command: (0.0, 0.0),
                turning: 0.0,
            }
        })
        .collect();
    let stride = ((SAMPLE / steps.dt).round() as usize).max(1);
    let mut out = Run {
        times: Vec::new(),
        poses: Vec::new(),
        clearances: Vec::new(),
        arrivals: state.iter().map(|s| s.done.then_some(0.0)).collect(),
        driven: vec![0.0; m],
        min_clearance: f64::INFINITY,
        avoiding: 0,
        first_contact: None,
    };
    let n = (steps.time_limit / steps.dt).ceil() as usize;
    let period = steps.dt * steps.per_command.max(1) as f64;
    for k in 0..=n {
        let poses: Vec<Pose> = state.iter().map(|s| s.base.pose()).collect();
        let closest = fleet.closest_at(&poses);
        let c = closest.clearance;
        out.min_clearance = out.min_clearance.min(c);
        if let (true, None, Some((a, b))) = (c <= 0.0, out.first_contact, closest.pair) {
            out.first_contact = Some((k as f64 * steps.dt, a, b));
        }
        let last = state.iter().all(|s| s.done) || k == n;
        if k % stride == 0 || last {
            out.times.push(k as f64 * steps.dt);
            out.clearances.push(c);
            out.poses.push(poses.clone());
        }
        if last {
            break;
        }
        if k % steps.per_command.max(1) == 0 {
            let mut avoided = false;
            for (i, r) in robots.iter().enumerate() {
                let s = &mut state[i];
                if s.done {
                    s.command = (0.0, 0.0);
                    continue;
                }
                let front = if r.reactive {
                    in_front(i, &poses, footprints, avoid.sector)
                } else {
                    None
                };
                s.command = match front.and_then(|(d, b)| avoid.speed(d).map(|v| (v, b))) {
                    Some((v, bearing)) => {
                        avoided = true;
                        // Away from the robot in front, chosen once, and a heading
                        // delta_theta from the current one: at the base's turn limit.
                        if s.turning == 0.0 {
                            s.turning = if bearing > 0.0 { -1.0 } else { 1.0 };
                        }
                        (v, s.turning * avoid.delta_theta / period)
                    }
                    None => {
                        s.turning = 0.0;
                        let d = follower::follow(r.path, &s.at, s.base.v, r.max_speed, 0.0);
                        (d.v, d.omega)
                    }
                };
            }
            if avoided {
                out.avoiding += 1;
            }
        }
        for (i, r) in robots.iter().enumerate() {
            let s = &mut state[i];
            if s.done {
                continue;
            }
            let lim = &r.limits;
            let (v, w) = s.command;
            s.base.actuate(
                v.clamp(-r.max_speed, r.max_speed),
                w.clamp(-lim.max_turn_rate, lim.max_turn_rate),
                steps.dt,
                lim,
            );
            let (mut p, theta) = s.base.advance(steps.dt);
            // A base that crosses the line square to its path's end, near it, stops there.
            let end = r.path.pose(r.path.length());
            let past = (p - end.position).dot(&end.tangent);
            let near = TRACK_WINDOW + s.base.v.abs() * steps.dt;
            let arrived = past >= 0.0 && s.base.v > 0.0 && s.at.s >= r.path.length() - near;
            if arrived {
                p -= end.tangent * past;
            }
            out.driven[i] += (p - s.base.position).norm();
            let moved = (p - s.base.position).norm();
            s.base.position = p;
            s.base.theta = theta;
            s.at = r
                .path
                .project(&s.base.pose(), Some((s.at.s, moved + TRACK_WINDOW)));
            if arrived {
                s.base.v = 0.0;
                s.base.omega = 0.0;
                s.done = true;
                out.arrivals[i] = Some((k + 1) as f64 * steps.dt);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use paracord_shared::geometry::{vec2, Vec2};

    fn line(a: Vec2, b: Vec2) -> Path {
        Path::from_waypoints(&[a, b], 0.0).expect("a line")
    }

    fn disc(r: f64) -> Footprint {
        Footprint::circle(r).expect("a disc")
    }

    const LIMITS: Limits = Limits {
        max_speed: 1.0,
        accel: 0.5,
        decel: 0.5,
        max_turn_rate: 1.5,
        turn_accel: 3.0,
        lag: 0.05,
    };

    const STEPS: Steps = Steps {
        dt: 0.01,
        per_command: 10,
        time_limit: 120.0,
    };

    #[test]
    fn eq_19_slows_within_the_range_and_stops_within_half_of_it() {
        let a = FrontAvoid::PAPER;
        assert_eq!(a.speed(0.61), None);
        assert!((a.speed(0.6).unwrap() - 0.08).abs() < 1e-12);
        assert!((a.speed(0.45).unwrap() - 0.06).abs() < 1e-12);
        assert_eq!(a.speed(0.3), Some(0.0));
        assert_eq!(a.speed(0.0), Some(0.0));
    }

    #[test]
    fn a_robot_alone_drives_its_path_and_stops_at_its_goal() {
        let path = line(vec2(0.0, 0.0), vec2(3.0, 0.0));
        let robots = [Robot {
            path: &path,
            max_speed: 0.5,
            limits: LIMITS,
            reactive: true,
        }];
        let r = run(&robots, &[disc(0.2)], &FrontAvoid::PAPER, &STEPS);
        let t = r.arrivals[0].expect("arrives");
        // 3 m at 0.5 m/s after a ramp of about 1 s (and the lag).
        assert!(t > 6.0 && t < 7.5, "{t}");
        assert!((r.driven[0] - 3.0).abs() < 1e-6, "{}", r.driven[0]);
        let last = r.poses.last().unwrap()[0];
        assert!((last.position - vec2(3.0, 0.0)).norm() < 1e-6);
        assert_eq!(r.avoiding, 0);
    }

    #[test]
    fn a_reactive_robot_meeting_another_head_on_turns_away_and_gets_past() {
        // Two robots on lines 0.4 m apart towards each other (discs of 0.3 m): the first
        // drives blindly, the second avoids, turns away (north: the other passes on its
        // left), leaves its path and comes back to it, and they never touch.
        let a = line(vec2(0.0, 0.0), vec2(6.0, 0.0));
        let b = line(vec2(6.0, 0.4), vec2(0.0, 0.4));
        let robots = [
            Robot {
                path: &a,
                max_speed: 0.3,
                limits: LIMITS,
                reactive: false,
            },
            Robot {
                path: &b,
                max_speed: 0.3,
                limits: LIMITS,
                reactive: true,
            },
        ];
        let fp = [disc(0.15), disc(0.15)];
        let r = run(&robots, &fp, &FrontAvoid::PAPER, &STEPS);
        assert!(r.avoiding > 0, "it met the other");
        assert!(r.arrivals.iter().all(Option::is_some), "{:?}", r.arrivals);
        // The detour is longer than the path and moved the robot off it.
        assert!(r.driven[1] > b.length() + 0.05, "{}", r.driven[1]);
        let ys = r.poses.iter().map(|p| p[1].position.y);
        let (low, high) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
            (l.min(y), h.max(y))
        });
        assert!(
            high > 0.5,
            "left its path away from the other by {} m",
            high - 0.4
        );
        assert!(low > 0.4 - 0.02, "never towards the other: {low}");
        assert!(r.min_clearance > 0.0, "touched: {}", r.min_clearance);
        assert_eq!(r.first_contact, None);
        let last = r.poses.last().unwrap()[1];
        assert!((last.position - vec2(0.0, 0.4)).norm() < 0.05);
    }
}
