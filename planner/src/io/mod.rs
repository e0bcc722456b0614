//! The planner's files: [`scenario`] (the input, read and checked), [`generate`] (scenario
//! files of generated layouts), [`map`] (route maps: nodes, lanes, stations and the routes
//! between them), [`cell`] (a fleet on a route map), [`missions`] (which robot goes
//! where when), [`schedule_file`] (the one definition of `schedule.json`),
//! [`export`] (writing it, `trajectory.csv` and the schedule's wire bytes), [`saved`]
//! (reading schedules, roadmaps and traces back) and [`outputs`] (the files of `paracord
//! plan`).

pub mod cell;
pub mod export;
pub mod generate;
pub mod map;
pub mod missions;
pub mod outputs;
pub mod saved;
pub mod scenario;
pub mod schedule_file;
