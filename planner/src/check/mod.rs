//! Judging plans apart from the methods that made them: [`verify`] (an independent check
//! of a plan and its profile on the shared crate's exact geometry) and [`bound`] (a lower
//! bound of the best plan's makespan and sum of arrivals).

pub mod bound;
pub mod verify;
