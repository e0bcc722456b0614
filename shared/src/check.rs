//! The schedule checker: what `paracord publish` and `paracord-exec` run on a decoded
//! [`Schedule`] before anything moves, with the same geometry the planner used.
//!
//! [`check`] returns the first violated property as a [`CheckError`] naming the robots,
//! the knot and the time:
//!
//! - **robots and paths**: 2 to [`MAX_ROBOTS`] robots, as many names, top speeds, paths and
//!   footprints; names non-empty, without control characters and unique; top speed, path
//!   length, start point, every segment and every footprint vertex within the ranges of
//!   [`crate::limits`];
//! - **parameters**: `dt`, `step`, `eta`, `d_star`, `u_max` and `margin` within their ranges;
//! - **knots**: 2 to [`MAX_KNOTS`]; times finite, the first 0, strictly increasing, the
//!   makespan within [`limits::MAKESPAN`]; positions finite and on the path, every robot
//!   starting at 0 and ending at the end of its path;
//! - **speeds**: on every leg each robot's speed `|Δs| / Δt` is at most its top speed
//!   (backwards motion is allowed: plans of `allow_reverse = true` scenarios have it);
//! - **collisions**: along the continuous schedule (linear between knots in the
//!   coordination space) every pair of footprints keeps at least `margin` and never
//!   overlaps.
//!
//! The collision walk looks at points no further apart than `step / 10` of the fastest
//! robot's motion, as the planner's own verification does (ten times finer than the
//! planner's check points), and takes longer strides only where the clearance proves them
//! safe: a footprint point at distance `R` from the path point of a robot whose path
//! curvature is at most `K` moves at most `(1 + R K)` metres per metre of path, so a state
//! with clearance `c > margin` keeps the margin for every state whose motions `δ_i` satisfy
//! `(1 + R_i K_i) δ_i + (1 + R_j K_j) δ_j <= c - margin` for every pair. The work is
//! bounded: at most [`MAX_CHECKS`] pair checks (states times pairs of robots), and a
//! schedule that would need more is refused ([`CheckError::TooMuchWork`]).
//!
//! The planner keeps the margin along the whole continuous schedule (its check points keep
//! `margin` plus an inflation that covers the motion between them), so every plan it
//! writes passes. What the checker cannot see: a margin lowered below the clearance the plan
//! actually keeps (the plan is still collision-free with the lower margin; only the range
//! of [`limits::MARGIN`] bounds it), slower timing (safe, only later), and the safety
//! potential between knots (the planner bounds it at its check points only; the executor
//! monitors it at run time).

use core::fmt;

use crate::limits::{self, Range};
use crate::wire::{Schedule, MAX_KNOTS, MAX_NAME};
use crate::MAX_ROBOTS;

/// Largest number of pair checks of the collision walk: states checked times pairs of
/// robots (a state of a 32-robot fleet counts 496). The shipped and generated plans need a
/// few hundred states; a walk that needs more than this is refused, and the budget bounds
/// the time of a refusal to about a second.
pub const MAX_CHECKS: usize = 2_000_000;
/// Tolerance on positions at the start and the end of the paths, m (the decoded paths are
/// rebuilt from their segments and may differ from the planner's in the last bits).
pub const POSITION_TOLERANCE: f64 = 1e-6;
/// Tolerance on a position beyond the ends of its path, m (the decoder's).
pub const PATH_END_TOLERANCE: f64 = 1e-9;
/// Relative tolerance of the speed check (the knot times are sums of leg durations and
/// lose their last bits).
pub const SPEED_TOLERANCE: f64 = 1e-6;
/// Absolute tolerance of the speed check: a leg may move this much more than its top
/// speed allows, m.
pub const SPEED_SLACK: f64 = 1e-9;
/// Tolerance of the clearance check, m.
pub const CLEARANCE_TOLERANCE: f64 = 1e-6;
/// Relative tolerance on values derived from others (a path's length from its segments).
const DERIVED: f64 = 1e-9;

/// A robot name, as a schedule holds it.
pub type Name = heapless::String<MAX_NAME>;

/// What is wrong with a knot's time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeProblem {
    /// Not a finite number.
    NotFinite,
    /// The first knot is not at time 0.
    NotZero,
    /// Not later than the knot before it.
    NotIncreasing,
    /// Beyond the largest makespan.
    TooLate,
}

/// Why a schedule was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum CheckError {
    /// Fewer than 2 or more than [`MAX_ROBOTS`] robots.
    RobotCount {
        /// Robots found.
        found: usize,
    },
    /// The lists of robot names, top speeds, paths and footprints differ in length.
    Inconsistent {
        /// Names.
        names: usize,
        /// Top speeds.
        speeds: usize,
        /// Paths.
        paths: usize,
        /// Footprints.
        footprints: usize,
    },
    /// Fewer than 2 or more than [`MAX_KNOTS`] knots.
    KnotCount {
        /// Knots found.
        found: usize,
    },
    /// A parameter of the schedule is outside its range.
    Parameter {
        /// Which.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Its range.
        range: Range,
    },
    /// A robot's name is empty or has a control character.
    BadName {
        /// Index of the robot.
        robot: usize,
        /// The name.
        name: Name,
    },
    /// Two robots have the same name.
    DuplicateName {
        /// Index of the first.
        first: usize,
        /// Index of the second.
        second: usize,
        /// The name.
        name: Name,
    },
    /// A number of a robot (top speed, path, footprint) is outside its range.
    Robot {
        /// The robot.
        robot: Name,
        /// Which number.
        what: &'static str,
        /// The segment or vertex, where there is one.
        index: Option<usize>,
        /// Its value.
        value: f64,
        /// Its range.
        range: Range,
    },
    /// A knot's time is wrong.
    Time {
        /// Index of the knot.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// What is wrong.
        problem: TimeProblem,
    },
    /// A position is not finite or off its path.
    OffPath {
        /// Index of the knot.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// The robot.
        robot: Name,
        /// The position, m.
        s: f64,
        /// The path's length, m.
        length: f64,
    },
    /// A robot does not start at the start of its path.
    Start {
        /// The robot.
        robot: Name,
        /// Its first position, m.
        s: f64,
    },
    /// A robot does not end at the end of its path.
    End {
        /// The robot.
        robot: Name,
        /// Its last position, m.
        s: f64,
        /// The path's length, m.
        length: f64,
    },
    /// A robot is faster than its top speed on the leg from `knot` to `knot + 1`.
    Speed {
        /// Index of the knot that starts the leg.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// The robot.
        robot: Name,
        /// The speed on the leg (negative backwards), m/s.
        speed: f64,
        /// The robot's top speed, m/s.
        max_speed: f64,
    },
    /// Two footprints overlap or come closer than the margin on the leg from `knot` to
    /// `knot + 1`, at time `t`.
    Collision {
        /// Index of the knot that starts the leg.
        knot: usize,
        /// The time of the state that fails, s.
        t: f64,
        /// The pair.
        robots: (Name, Name),
        /// Their clearance there, m (0 when they overlap).
        clearance: f64,
        /// The schedule's margin, m.
        margin: f64,
    },
    /// Checking the collisions would take more than [`MAX_CHECKS`] pair checks.
    TooMuchWork {
        /// The knot whose leg the budget ran out on.
        knot: usize,
    },
}

/// A number as the messages print it: plainly, or in exponent form when very large or
/// very small (`1e308`, not 309 digits).
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

impl fmt::Display for TimeProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TimeProblem::NotFinite => "is not a finite number",
            TimeProblem::NotZero => "is not 0 (the first knot starts the schedule)",
            TimeProblem::NotIncreasing => "is not later than the knot before it",
            TimeProblem::TooLate => "is beyond the largest makespan",
        })
    }
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckError::RobotCount { found } => {
                write!(f, "{found} robots: a schedule has 2 to {MAX_ROBOTS}")
            }
            CheckError::Inconsistent {
                names,
                speeds,
                paths,
                footprints,
            } => write!(
                f,
                "{names} names, {speeds} top speeds, {paths} paths and {footprints} footprints: \
                 one of each per robot"
            ),
            CheckError::KnotCount { found } => {
                write!(f, "{found} knots: a schedule has 2 to {MAX_KNOTS}")
            }
            CheckError::Parameter { what, value, range } => {
                write!(f, "{what} = {} is outside {range}", Num(*value))
            }
            CheckError::BadName { robot, name } => write!(
                f,
                "robot {robot} has the name {:?}: a name is non-empty and has no control characters",
                name.as_str()
            ),
            CheckError::DuplicateName {
                first,
                second,
                name,
            } => write!(
                f,
                "robots {first} and {second} are both named {:?}",
                name.as_str()
            ),
            CheckError::Robot {
                robot,
                what,
                index,
                value,
                range,
            } => {
                write!(f, "robot {robot}: {what}")?;
                if let Some(i) = index {
                    write!(f, " {i}")?;
                }
                write!(f, " = {} is outside {range}", Num(*value))
            }
            CheckError::Time { knot, t, problem } => {
                write!(f, "knot {knot}: the time {} s {problem}", Num(*t))
            }
            CheckError::OffPath {
                knot,
                t,
                robot,
                s,
                length,
            } => write!(
                f,
                "knot {knot} (t = {} s): robot {robot} is at s = {} m, off its path of {} m",
                Num(*t),
                Num(*s),
                Num(*length)
            ),
            CheckError::Start { robot, s } => write!(
                f,
                "robot {robot} starts at s = {} m, not at the start of its path",
                Num(*s)
            ),
            CheckError::End { robot, s, length } => write!(
                f,
                "robot {robot} ends at s = {} m, not at the end of its path ({} m)",
                Num(*s),
                Num(*length)
            ),
            CheckError::Speed {
                knot,
                t,
                robot,
                speed,
                max_speed,
            } => write!(
                f,
                "robot {robot} drives at {} m/s from knot {knot} (t = {} s), faster than its top \
                 speed {} m/s",
                Num(*speed),
                Num(*t),
                Num(*max_speed)
            ),
            CheckError::Collision {
                knot,
                t,
                robots,
                clearance,
                margin,
            } => {
                if *clearance <= 0.0 {
                    write!(
                        f,
                        "robots {} and {} collide at t = {} s (on the leg from knot {knot})",
                        robots.0,
                        robots.1,
                        Num(*t)
                    )
                } else {
                    write!(
                        f,
                        "robots {} and {} come {} m close at t = {} s (on the leg from knot \
                         {knot}), less than the margin {} m",
                        robots.0,
                        robots.1,
                        Num(*clearance),
                        Num(*t),
                        Num(*margin)
                    )
                }
            }
            CheckError::TooMuchWork { knot } => write!(
                f,
                "checking the collisions needs more than {MAX_CHECKS} pair checks (states \
                 times pairs of robots; ran out on the leg from knot {knot})"
            ),
        }
    }
}

impl core::error::Error for CheckError {}

/// What a successful check found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checked {
    /// Coordination states the collision walk checked.
    pub checks: usize,
    /// The smallest clearance at those states, m (the strides between them are proven to
    /// keep the margin or are at most `step / 10` long).
    pub min_clearance: f64,
}

fn param(what: &'static str, value: f64, range: Range) -> Result<(), CheckError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(CheckError::Parameter { what, value, range })
    }
}

/// `range` with its upper end widened by the relative tolerance of derived values.
fn derived(range: Range) -> Range {
    Range {
        max: range.max * (1.0 + DERIVED),
        ..range
    }
}

/// Checks a decoded schedule (see the module docs).
pub fn check(s: &Schedule) -> Result<Checked, CheckError> {
    check_parameters(s)?;
    check_robots(s)?;
    check_knots(s)?;
    check_collisions(s)
}

fn check_parameters(s: &Schedule) -> Result<(), CheckError> {
    param("dt", s.dt, limits::DT)?;
    param("step", s.step, limits::STEP)?;
    param("eta", s.safety.eta, limits::ETA)?;
    param("d_star", s.safety.d_star, limits::D_STAR)?;
    param("u_max", s.safety.u_max, limits::U_MAX)?;
    param("margin", s.margin, limits::MARGIN)
}

fn check_robots(s: &Schedule) -> Result<(), CheckError> {
    let m = s.names.len();
    if (m, m, m) != (s.max_speeds.len(), s.paths.len(), s.footprints.len()) {
        return Err(CheckError::Inconsistent {
            names: m,
            speeds: s.max_speeds.len(),
            paths: s.paths.len(),
            footprints: s.footprints.len(),
        });
    }
    if !(2..=MAX_ROBOTS).contains(&m) {
        return Err(CheckError::RobotCount { found: m });
    }
    for (i, name) in s.names.iter().enumerate() {
        if name.is_empty() || name.chars().any(char::is_control) {
            return Err(CheckError::BadName {
                robot: i,
                name: name.clone(),
            });
        }
        if let Some(j) = s.names[..i].iter().position(|other| other == name) {
            return Err(CheckError::DuplicateName {
                first: j,
                second: i,
                name: name.clone(),
            });
        }
    }
    // A circle of the largest radius is a circumscribed polygon whose vertices lie
    // 1 / cos(pi / sides) further out.
    let reach = limits::FOOTPRINT_EXTENT.max * (1.0 + DERIVED)
        / libm::cos(core::f64::consts::PI / crate::footprint::CIRCLE_SIDES as f64);
    let vertex = Range::within(-reach, reach);
    for i in 0..m {
        let robot = || s.names[i].clone();
        let bad = |what, index, value, range| {
            Err(CheckError::Robot {
                robot: robot(),
                what,
                index,
                value,
                range,
            })
        };
        if !limits::MAX_SPEED.contains(s.max_speeds[i]) {
            return bad("top speed", None, s.max_speeds[i], limits::MAX_SPEED);
        }
        let path = &s.paths[i];
        if !derived(limits::PATH_LENGTH).contains(path.length()) {
            return bad("path length", None, path.length(), limits::PATH_LENGTH);
        }
        let start = path.pose(0.0).position;
        for (what, x) in [("start x", start.x), ("start y", start.y)] {
            if !limits::COORDINATE.contains(x) {
                return bad(what, None, x, limits::COORDINATE);
            }
        }
        for (k, seg) in path.segments().iter().enumerate() {
            match *seg {
                crate::path::Segment::Line { length, .. } => {
                    if !limits::LINE_LENGTH.contains(length) {
                        return bad("length of segment", Some(k), length, limits::LINE_LENGTH);
                    }
                }
                crate::path::Segment::Arc { radius, turn, .. } => {
                    if !limits::ARC_RADIUS.contains(radius) {
                        return bad("radius of segment", Some(k), radius, limits::ARC_RADIUS);
                    }
                    if !limits::ARC_TURN.contains(turn.abs()) {
                        return bad("turn of segment", Some(k), turn, limits::ARC_TURN);
                    }
                }
            }
        }
        for (k, v) in s.footprints[i].vertices().iter().enumerate() {
            for x in [v.x, v.y] {
                if !vertex.contains(x) {
                    return bad("coordinate of footprint vertex", Some(k), x, vertex);
                }
            }
        }
    }
    Ok(())
}

fn check_knots(s: &Schedule) -> Result<(), CheckError> {
    let n = s.knots.len();
    if !(2..=MAX_KNOTS).contains(&n) {
        return Err(CheckError::KnotCount { found: n });
    }
    let m = s.dim();
    for (k, knot) in s.knots.iter().enumerate() {
        let t = knot.t;
        let time = |problem| {
            Err(CheckError::Time {
                knot: k,
                t,
                problem,
            })
        };
        if !t.is_finite() {
            return time(TimeProblem::NotFinite);
        }
        if k == 0 && t != 0.0 {
            return time(TimeProblem::NotZero);
        }
        if k > 0 && t <= s.knots[k - 1].t {
            return time(TimeProblem::NotIncreasing);
        }
        if t > limits::MAKESPAN.max {
            return time(TimeProblem::TooLate);
        }
        for i in 0..m {
            let (x, length) = (knot.s[i], s.paths[i].length());
            if !(x.is_finite() && x >= -PATH_END_TOLERANCE && x <= length + PATH_END_TOLERANCE) {
                return Err(CheckError::OffPath {
                    knot: k,
                    t,
                    robot: s.names[i].clone(),
                    s: x,
                    length,
                });
            }
        }
    }
    let (first, last) = (&s.knots[0], &s.knots[n - 1]);
    for i in 0..m {
        if first.s[i].abs() > POSITION_TOLERANCE {
            return Err(CheckError::Start {
                robot: s.names[i].clone(),
                s: first.s[i],
            });
        }
        let length = s.paths[i].length();
        if (last.s[i] - length).abs() > POSITION_TOLERANCE {
            return Err(CheckError::End {
                robot: s.names[i].clone(),
                s: last.s[i],
                length,
            });
        }
    }
    for k in 0..n - 1 {
        let (a, b) = (&s.knots[k], &s.knots[k + 1]);
        let dt = b.t - a.t;
        for i in 0..m {
            let ds = b.s[i] - a.s[i];
            let v = s.max_speeds[i];
            // Knot times are finite and increasing and within the makespan, so `dt` is a
            // finite number > 0.
            if ds.abs() > v * dt * (1.0 + SPEED_TOLERANCE) + SPEED_SLACK {
                return Err(CheckError::Speed {
                    knot: k,
                    t: a.t,
                    robot: s.names[i].clone(),
                    speed: ds / dt,
                    max_speed: v,
                });
            }
        }
    }
    Ok(())
}

/// The collision walk (see the module docs). Needs the robots and knots checked.
// Index loops over robots read clearer here.
#[allow(clippy::needless_range_loop)]
fn check_collisions(s: &Schedule) -> Result<Checked, CheckError> {
    let m = s.dim();
    let fleet = s.fleet();
    let fine = s.step / 10.0;
    let margin = s.margin;
    // How fast a footprint point moves per metre of path.
    let mut lip = [0.0f64; MAX_ROBOTS];
    for i in 0..m {
        lip[i] = 1.0 + s.footprints[i].radius() * s.paths[i].max_abs_curvature();
    }
    let mut out = Checked {
        checks: 0,
        min_clearance: f64::INFINITY,
    };
    let mut x = [0.0f64; MAX_ROBOTS];
    // Checks the state `x` at time `t` of the leg from knot `k`; returns its clearance.
    let pairs = m * (m - 1) / 2;
    let at = |x: &[f64], k: usize, t: f64, out: &mut Checked| -> Result<f64, CheckError> {
        if (out.checks + 1).saturating_mul(pairs) > MAX_CHECKS {
            return Err(CheckError::TooMuchWork { knot: k });
        }
        out.checks += 1;
        let c = fleet.closest(x);
        out.min_clearance = out.min_clearance.min(c.clearance);
        if c.clearance <= 0.0 || c.clearance < margin - CLEARANCE_TOLERANCE {
            let (i, j) = c.pair.unwrap_or((0, 1));
            return Err(CheckError::Collision {
                knot: k,
                t,
                robots: (s.names[i].clone(), s.names[j].clone()),
                clearance: c.clearance.max(0.0),
                margin,
            });
        }
        Ok(c.clearance)
    };
    let first = &s.knots[0];
    let mut c = at(&first.s[..m], 0, first.t, &mut out)?;
    for k in 0..s.knots.len() - 1 {
        let (a, b) = (&s.knots[k], &s.knots[k + 1]);
        // The longest motion and the two fastest-moving footprints of the leg.
        let mut longest = 0.0f64;
        let (mut r1, mut r2) = (0.0f64, 0.0f64);
        for i in 0..m {
            let d = (b.s[i] - a.s[i]).abs();
            longest = longest.max(d);
            let r = lip[i] * d;
            if r > r1 {
                r2 = r1;
                r1 = r;
            } else if r > r2 {
                r2 = r;
            }
        }
        if longest == 0.0 {
            // Everyone waits: the state is the one already checked.
            continue;
        }
        // `rate` bounds how fast any pair's clearance changes per unit of the leg's
        // fraction `f`; `min_df` is the stride of `fine` for the fastest robot.
        let rate = r1 + r2;
        let min_df = fine / longest;
        let mut f = 0.0f64;
        loop {
            let proven = (c - margin - CLEARANCE_TOLERANCE) / rate;
            f = (f + proven.max(min_df)).min(1.0);
            if f >= 1.0 {
                c = at(&b.s[..m], k, b.t, &mut out)?;
                break;
            }
            for i in 0..m {
                x[i] = a.s[i] + (b.s[i] - a.s[i]) * f;
            }
            c = at(&x[..m], k, a.t + (b.t - a.t) * f, &mut out)?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{
        encode, WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, MAX_ENCODED, VERSION,
    };
    use core::f64::consts::FRAC_PI_2;

    extern crate std;
    use std::boxed::Box;
    use std::string::ToString;
    use std::vec;
    use std::vec::Vec;

    /// A robot with a 0.2 m square footprint on a straight line.
    fn robot(name: &str, start: [f64; 2], heading: f64, length: f64) -> WireRobot {
        let h = 0.1;
        WireRobot {
            name: Name::try_from(name).unwrap(),
            max_speed: 1.0,
            start,
            heading,
            segments: heapless::Vec::from_slice(&[WireSegment::Line(length)]).unwrap(),
            footprint: heapless::Vec::from_slice(&[[-h, -h], [h, -h], [h, h], [-h, h]]).unwrap(),
        }
    }

    /// A drives 100 m east through the origin, B 10 m north from the origin.
    fn crossing() -> [WireRobot; 2] {
        [
            robot("A", [-50.0, 0.0], 0.0, 100.0),
            robot("B", [0.0, 0.0], FRAC_PI_2, 10.0),
        ]
    }

    fn schedule(
        robots: &[WireRobot; 2],
        knots: &[(f64, [f64; 2])],
        step: f64,
        margin: f64,
    ) -> Box<Schedule> {
        let header = WireHeader {
            magic: MAGIC,
            version: VERSION,
            robots: 2,
            knots: knots.len() as u32,
            dt: 0.1,
            eta: 1.0,
            d_star: 1.0,
            u_max: 10.0,
            margin,
            step,
        };
        let knots: Vec<WireKnot> = knots
            .iter()
            .map(|(t, s)| WireKnot {
                t: *t,
                s: heapless::Vec::from_slice(s).unwrap(),
            })
            .collect();
        let mut buf = vec![0u8; MAX_ENCODED];
        let n = encode(&mut buf, &header, robots, &knots).unwrap();
        let mut s = Box::new(Schedule::new());
        s.decode_from(&buf[..n]).unwrap();
        s
    }

    #[test]
    fn one_long_leg_through_a_standing_robot_is_found_between_its_knots() {
        // B waits on A's line while A drives through it in a single 100 m leg.
        let knots = [
            (0.0, [0.0, 0.0]),
            (100.0, [100.0, 0.0]),
            (110.0, [100.0, 10.0]),
        ];
        let s = schedule(&crossing(), &knots, 0.05, 0.0);
        match check(&s) {
            Err(CheckError::Collision {
                knot, t, robots, ..
            }) => {
                assert_eq!(knot, 0);
                assert!((49.0..51.0).contains(&t), "t = {t}");
                assert_eq!((robots.0.as_str(), robots.1.as_str()), ("A", "B"));
            }
            other => panic!("expected a collision, got {other:?}"),
        }
        let e = check(&s).unwrap_err().to_string();
        assert!(e.contains("robots A and B collide at t = 4"), "{e}");
        // B leaves first: free, with long strides where the robots are far apart.
        let knots = [
            (0.0, [0.0, 0.0]),
            (10.0, [0.0, 10.0]),
            (110.0, [100.0, 10.0]),
        ];
        let ok = check(&schedule(&crossing(), &knots, 0.05, 0.0)).unwrap();
        assert!(ok.checks < 1000, "{ok:?}");
    }

    #[test]
    fn the_margin_is_kept_along_the_leg() {
        // B waits 1 m north of A's line: A passes it at a clearance of 0.8 m.
        let knots = [
            (0.0, [0.0, 0.0]),
            (1.0, [0.0, 1.0]),
            (101.0, [100.0, 1.0]),
            (110.0, [100.0, 10.0]),
        ];
        let ok = check(&schedule(&crossing(), &knots, 0.05, 0.75)).unwrap();
        // The clearance at the checked states; the strides prove the rest.
        assert!(ok.min_clearance >= 0.8 - 1e-9, "{ok:?}");
        match check(&schedule(&crossing(), &knots, 0.05, 0.85)) {
            Err(CheckError::Collision {
                clearance, margin, ..
            }) => {
                assert!((0.8 - 1e-9..0.85).contains(&clearance), "{clearance}");
                assert_eq!(margin, 0.85);
            }
            other => panic!("expected the margin to fail, got {other:?}"),
        }
        let mut s = schedule(&crossing(), &knots, 0.05, 0.75);
        s.margin = 5.0;
        assert!(matches!(
            check(&s),
            Err(CheckError::Parameter { what: "margin", .. })
        ));
    }

    #[test]
    fn a_walk_that_needs_too_many_checks_is_refused() {
        // A and B drive 1000 m side by side 1e-7 m beyond the margin with the finest step:
        // no stride is proven, so the walk needs 10^7 strides of step / 10 = 0.1 mm, more
        // than the budget allows.
        let robots = [
            robot("A", [0.0, 0.0], 0.0, 1000.0),
            robot("B", [0.0, 0.7 + 1e-7], 0.0, 1000.0),
        ];
        let knots = [(0.0, [0.0, 0.0]), (1000.0, [1000.0, 1000.0])];
        let s = schedule(&robots, &knots, 0.001, 0.5);
        let e = check(&s).unwrap_err();
        assert_eq!(e, CheckError::TooMuchWork { knot: 0 });
        assert!(
            e.to_string().contains("more than 2000000 pair checks"),
            "{e}"
        );
        // With the margin 0.4 m below the clearance the strides are proven and long.
        let ok = check(&schedule(&robots, &knots, 0.001, 0.1)).unwrap();
        assert!(ok.checks < 10_000, "{ok:?}");
    }

    /// The smallest clearance along the schedule at points `h` apart for the fastest robot.
    fn dense_min(s: &Schedule, h: f64) -> f64 {
        let fleet = s.fleet();
        let mut best = f64::INFINITY;
        for w in s.knots.windows(2) {
            let (a, b) = (&w[0].s, &w[1].s);
            let longest = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
            let n = ((longest / h).ceil() as usize).max(1);
            for j in 0..=n {
                let f = j as f64 / n as f64;
                let x = [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f];
                best = best.min(fleet.closest(&x).clearance);
            }
        }
        best
    }

    #[test]
    fn proven_strides_never_skip_what_dense_sampling_finds() {
        // B crosses A's line while A drives through, at many offsets in time: some pass,
        // some do not. Whatever the checker accepts keeps the margin at points 2 mm apart,
        // but for what the fine strides (step / 10 = 5 mm) may miss between two of them.
        let (step, margin) = (0.05, 0.1);
        let (mut passed, mut refused) = (0, 0);
        for k in 0..60 {
            let wait = 40.0 + 0.25 * k as f64;
            let knots = [
                (0.0, [0.0, 0.0]),
                (wait, [wait, 0.0]),
                (wait + 10.0, [wait + 10.0, 10.0]),
                (110.0, [100.0, 10.0]),
            ];
            let s = schedule(&crossing(), &knots, step, margin);
            let dense = dense_min(&s, 0.002);
            match check(&s) {
                Ok(c) => {
                    passed += 1;
                    assert!(
                        dense >= margin - step / 10.0,
                        "wait {wait}: {c:?}, dense {dense}"
                    );
                }
                Err(CheckError::Collision { clearance, .. }) => {
                    refused += 1;
                    assert!(dense <= clearance + 1e-12, "wait {wait}: dense {dense}");
                }
                Err(e) => panic!("wait {wait}: {e}"),
            }
        }
        assert!(
            passed > 5 && refused > 5,
            "{passed} passed, {refused} refused"
        );
    }
}
