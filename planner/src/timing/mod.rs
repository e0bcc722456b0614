//! Timing a coordination path: [`schedule`] (the plan at top speeds, speeds that jump, and
//! the metrics of a plan), [`ramp`] (the fleet re-timed as one within the robots'
//! acceleration limits: a `Profile` of knots `(t, s, v, a)`), [`pace`] (each robot timed
//! within its own limits, for the waits of passing orders) and [`room`] (the room a timed
//! plan leaves the executor to stop the fleet).

pub mod pace;
pub mod ramp;
pub mod room;
pub mod schedule;
