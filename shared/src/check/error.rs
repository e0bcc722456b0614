//! Why a schedule was refused, and the messages that say it.

use core::fmt;

use super::{Name, MAX_CHECKS, MAX_STATES};
use crate::limits::Range;
use crate::wire::MAX_KNOTS;
use crate::MAX_ROBOTS;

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
    /// A robot's piece from `knot` does not arrive where knot `knot + 1` has it.
    Discontinuous {
        /// Index of the knot that starts the piece.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// The robot.
        robot: Name,
        /// Where the piece ends, m.
        arrives: f64,
        /// Where the next knot has the robot, m.
        next: f64,
    },
    /// A robot with acceleration limits accelerates beyond them on the piece from `knot`.
    Acceleration {
        /// Index of the knot that starts the piece.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// The robot.
        robot: Name,
        /// Its acceleration on the piece, m/s².
        accel: f64,
        /// The limit that applies (speeding up or slowing down), m/s².
        limit: f64,
    },
    /// A robot with acceleration limits changes speed in no time at knot `knot`.
    SpeedJump {
        /// Index of the knot.
        knot: usize,
        /// Its time, s.
        t: f64,
        /// The robot.
        robot: Name,
        /// Speed arriving, m/s.
        from: f64,
        /// Speed leaving, m/s.
        to: f64,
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
    /// Checking the collisions would take more than [`MAX_STATES`] states or
    /// [`MAX_CHECKS`] exact pair clearances.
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
            CheckError::Discontinuous {
                knot,
                t,
                robot,
                arrives,
                next,
            } => write!(
                f,
                "robot {robot}'s piece from knot {knot} (t = {} s) ends at s = {} m, but knot {} \
                 has it at s = {} m",
                Num(*t),
                Num(*arrives),
                knot + 1,
                Num(*next)
            ),
            CheckError::Acceleration {
                knot,
                t,
                robot,
                accel,
                limit,
            } => write!(
                f,
                "robot {robot} accelerates at {} m/s² from knot {knot} (t = {} s), beyond its \
                 limit {} m/s²",
                Num(*accel),
                Num(*t),
                Num(*limit)
            ),
            CheckError::SpeedJump {
                knot,
                t,
                robot,
                from,
                to,
            } => write!(
                f,
                "robot {robot} has acceleration limits but its speed jumps from {} to {} m/s at \
                 knot {knot} (t = {} s)",
                Num(*from),
                Num(*to),
                Num(*t)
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
                "checking the collisions needs more than {MAX_STATES} states or {MAX_CHECKS} \
                 exact pair clearances (ran out on the leg from knot {knot})"
            ),
        }
    }
}

impl core::error::Error for CheckError {}
