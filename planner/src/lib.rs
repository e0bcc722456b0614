//! The paracord planner: Pareto-optimal, safety-aware coordination of robots on fixed
//! paths, after *Pareto-optimal coordination of multiple robots with safety guarantees*
//! (sections 2 to 6).
//!
//! # The pipeline
//!
//! scenario file -> [`io::scenario`] (read and checked) -> [`space`] (the coordination
//! space: one arc length per robot, the collision and forbidden regions, the pairwise
//! tables of [`space::pairs`]) -> a method of [`methods`] (a timed coordination path at
//! top speeds) -> [`timing`] (its metrics, and the profile the robots follow within their
//! acceleration limits) -> [`io::outputs`] (`schedule.json`, `trajectory.csv`) and
//! [`figures`]. The folders:
//!
//! - [`io`]: the scenario, generated scenarios, the one definition of `schedule.json`,
//!   writing and reading back schedules, roadmaps and traces, the files of `paracord plan`;
//! - [`space`]: the coordination space and its pairwise tables;
//! - [`methods`]: [`methods::prm`] (the paper's roadmap, [`plan`]: one roadmap searched
//!   twice, time only (mu = 0) and time + safety), [`methods::orders`] (passing orders at
//!   the conflicts, [`plan_orders`], the default), [`methods::grid`] (the lattice
//!   reference, [`plan_grid`]), [`methods::delay`] (the delay plan), the shortcutting and
//!   what every method returns ([`Outcome`]);
//! - [`timing`]: the plan at top speeds and its metrics ([`timing::schedule`]), the fleet
//!   ramped as one ([`timing::ramp`]), each robot paced within its own limits
//!   ([`timing::pace`]), the room left to stop ([`timing::room`]);
//! - [`check`]: the independent check of plans and the lower bound of the best plan;
//! - [`bench`](mod@bench): the benchmarks (the planner's, the methods side by side, the
//!   heap meter); [`resources`]: the time budget and the memory estimate;
//! - [`figures`]: the figures, from the saved plans, roadmap and trace.
//!
//! # Module dependencies
//!
//! The modules depend on each other one way, with no cycle: each uses only modules of the
//! layers above its own (`tests/modules.rs` checks it; a module listed here holds the
//! modules below it that are not listed themselves).
//!
//! 1. [`resources::budget`], [`bench::meter`] and [`space::pairs`] (the pairwise tables,
//!    made from the robots' paths and footprints)
//! 2. [`space`] (the coordination space; its edge checks read the tables of
//!    [`space::pairs`])
//! 3. [`timing::schedule`], [`methods::delay`]
//! 4. [`methods::prm::roadmap`], [`io::schedule_file`] (the one definition of
//!    `schedule.json`), [`timing::ramp`] (acceleration-limited re-timing)
//! 5. [`methods::prm::search`], [`methods::shortcut`], [`methods::outcome`] (what every
//!    method returns), [`io::generate`], [`resources::need`] (the memory estimate, from
//!    the sizes of the tables, edges and roadmap), [`check::verify`] (the independent
//!    check of plans and of their ramped profiles), [`timing::pace`] (each robot timed
//!    within its own limits, for the waits of passing orders)
//! 6. [`io::scenario`] (read and check: it refuses starts and goals that collide under the
//!    inflation of [`space`] and scenarios above the memory of [`resources::need`], and
//!    makes the [`space::Space`] of a checked scenario); [`timing::room`] (the room a
//!    timed plan leaves the executor to stop, with [`timing::pace`]'s reaction time)
//! 7. [`methods::prm`] (the roadmap pipeline, from a checked scenario), [`methods::orders`]
//!    (passing orders at the conflicts, timed exactly, and their pipeline; its tests check
//!    the plans with [`check::verify`]), [`methods::grid`] (the lattice reference),
//!    [`io::export`], [`io::map`] (route maps and their routes; errors as a scenario's)
//! 8. [`bench`](mod@bench), [`check::bound`] (the lower bound of the best plan, on the
//!    conflicts of [`methods::orders`]), [`io::saved`], [`io::cell`] (a fleet on a route
//!    map)
//! 9. [`bench::compare`] (the coordination methods side by side, against
//!    [`check::bound`]), [`io::outputs`] (the files of `paracord plan`), [`io::missions`]
//! 10. [`figures`], [`lifelong`] (missions planned into a running fleet as schedule
//!     revisions, on a cell of [`io::cell`])
//!
//! The pipeline starts with the scenario, yet [`io::scenario`] comes late in this order:
//! checking a scenario needs the inflation and the memory estimate, while the space, the
//! roadmap and the searches need only paths, footprints and numbers, never the file format
//! ([`io::saved`] makes a space from a schedule file, with no scenario). A folder's
//! `mod.rs` that only declares its modules needs no place in the list.

pub mod bench;
pub mod check;
pub mod figures;
pub mod io;
pub mod lifelong;
pub mod methods;
pub mod resources;
pub mod space;
pub mod timing;

// The modules by their names before the folders, so that callers keep their paths.
pub use bench::{compare, meter};
pub use check::{bound, verify};
pub use io::{export, generate, outputs, saved, scenario, schedule_file};
pub use methods::delay as seed;
pub use methods::prm::{roadmap, search};
pub use methods::{grid, orders, shortcut};
pub use resources::{budget, need};
pub use space::pairs;
pub use timing::{pace, ramp, room, schedule};

// The methods' entry points and what they return.
pub use methods::grid::plan_grid;
pub use methods::orders::{plan_orders, Deadlocked, RAMP_ROBOTS, SAFETY_LADDER};
pub use methods::outcome::{Outcome, Solution};
pub use methods::prm::{plan, plan_within, NoPath};
