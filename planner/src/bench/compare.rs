//! The coordination methods side by side on one scenario, against the lower bound of
//! [`crate::check::bound`]: what `paracord bench methods` measures.
//!
//! Every method is judged on its plan at top speeds (speeds that jump, before re-timing
//! within acceleration limits), which is what the bound bounds: its makespan and its sum of
//! arrival times, and whether it passes the independent check ([`crate::check::verify`]).
//!
//! - `delay`: the prioritised plan of [`crate::methods::delay`] (longest drive first, each
//!   robot waits at its start until it can drive through).
//! - `fcfs`: first come, first served reservation of each conflict zone as a whole
//!   ([`orders::Rule::Fcfs`] on [`orders::Shape::Box`]), what fleet managers commonly do.
//! - `prm`: the paper's roadmap method, the scenario's own settings.
//! - `orders`: passing orders, minimising the makespan; `orders-total` minimising the sum
//!   of arrival times.
//! - `orders-x10`: passing orders with ten times the perturbation rounds (and work), the best plan
//!   measured with ten times the effort (a reference, not a method to use).

use std::fmt;
use std::str::FromStr;
use std::time::Instant;

use crate::check::bound::{lower_bound, Bound};
use crate::check::verify::verify;
use crate::io::scenario::Scenario;
use crate::methods::orders::{self, arrivals, Objective, Settings, Shape};
use crate::resources::budget::Budget;
use crate::space::Space;
use crate::timing::schedule::Plan;

/// A coordination method of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BenchMethod {
    /// The prioritised plan of [`crate::methods::delay`].
    Delay,
    /// First come, first served reservation of each conflict zone as a whole.
    Fcfs,
    /// The paper's roadmap method, the scenario's own settings.
    Prm,
    /// Passing orders, minimising the makespan.
    Orders,
    /// Passing orders, minimising the sum of arrival times.
    OrdersTotal,
    /// Passing orders with ten times the perturbation rounds and work (a reference).
    OrdersX10,
}

impl BenchMethod {
    /// Every method, in the order the comparison runs and prints them.
    pub const ALL: [BenchMethod; 6] = [
        BenchMethod::Delay,
        BenchMethod::Fcfs,
        BenchMethod::Prm,
        BenchMethod::Orders,
        BenchMethod::OrdersTotal,
        BenchMethod::OrdersX10,
    ];

    /// The method's name, as `paracord bench methods --methods` spells it and its table
    /// and JSON print it.
    pub fn name(self) -> &'static str {
        match self {
            BenchMethod::Delay => "delay",
            BenchMethod::Fcfs => "fcfs",
            BenchMethod::Prm => "prm",
            BenchMethod::Orders => "orders",
            BenchMethod::OrdersTotal => "orders-total",
            BenchMethod::OrdersX10 => "orders-x10",
        }
    }
}

impl fmt::Display for BenchMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of [`BenchMethod::ALL`]'s.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NoMethod(pub String);

impl fmt::Display for NoMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = BenchMethod::ALL.iter().map(|m| m.name()).collect();
        write!(f, "no method {:?}; one of {}", self.0, names.join(", "))
    }
}

impl std::error::Error for NoMethod {}

impl FromStr for BenchMethod {
    type Err = NoMethod;

    /// The method of this [`BenchMethod::name`] (exactly: case matters).
    fn from_str(s: &str) -> std::result::Result<Self, NoMethod> {
        BenchMethod::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| NoMethod(s.to_string()))
    }
}

/// As its name.
impl serde::Serialize for BenchMethod {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// One method's plan.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Result {
    /// The method (serialised as its name).
    pub method: BenchMethod,
    /// Time until the last robot arrives, s (`None`: no plan).
    pub makespan: Option<f64>,
    /// Sum of the robots' arrival times, s.
    pub total: Option<f64>,
    /// Planning time, ms.
    pub ms: f64,
    /// Whether the plan passes the independent check.
    pub verified: bool,
}

/// Every method on one scenario.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// The scenario's name.
    pub scenario: String,
    /// Robots.
    pub robots: usize,
    /// Conflicts on the planner's obstacle.
    pub conflicts: usize,
    /// The lower bound of the makespan, s.
    pub bound_makespan: f64,
    /// The lower bound of the sum of arrival times, s.
    pub bound_total: f64,
    /// The bound's time, ms.
    pub bound_ms: f64,
    /// The methods, in the order of [`BenchMethod::ALL`].
    pub results: Vec<Result>,
}

fn judged(space: &Space, method: BenchMethod, plan: Option<Plan>, t: Instant) -> Result {
    let ms = t.elapsed().as_secs_f64() * 1e3;
    match plan {
        Some(plan) => Result {
            method,
            makespan: Some(plan.makespan()),
            total: Some(arrivals(space, &plan).iter().sum()),
            ms,
            verified: verify(space, &plan).is_ok(),
        },
        None => Result {
            method,
            makespan: None,
            total: None,
            ms,
            verified: false,
        },
    }
}

/// Runs every method of `methods` on `sc`, in the order of [`BenchMethod::ALL`] (each
/// once, however often `methods` names it).
pub fn compare(sc: &Scenario, methods: &[BenchMethod]) -> Comparison {
    let space = Space::new(sc).with_tables();
    let t = Instant::now();
    let bound: Bound = lower_bound(&space);
    let bound_ms = t.elapsed().as_secs_f64() * 1e3;
    let u_max = sc.params.safety.u_max;
    let conflicts = orders::Problem::new(&space, u_max, Shape::Staircase)
        .conflicts
        .len();
    let unlimited = Budget::unlimited();
    let by_orders = |shape: Shape, settings: Settings| {
        orders::plan(&space, u_max, shape, &settings, &unlimited)
            .ok()
            .map(|(mut plans, _, _)| plans.swap_remove(0))
    };
    let mut results = Vec::new();
    for method in BenchMethod::ALL.into_iter().filter(|m| methods.contains(m)) {
        let t = Instant::now();
        let plan = match method {
            BenchMethod::Delay => {
                crate::methods::delay::delay_plan(&space, &unlimited).map(|path| {
                    let states: Vec<&[f64]> = path.iter().map(|x| x.as_slice()).collect();
                    Plan::timed(&space, &states)
                })
            }
            BenchMethod::Fcfs => by_orders(Shape::Box, Settings::fcfs()),
            BenchMethod::Prm => crate::methods::prm::plan(sc, &mut |_| {})
                .ok()
                .map(|o| o.time_only.plan),
            BenchMethod::Orders => by_orders(
                Shape::Staircase,
                Settings::planner(Objective::Makespan, sc.params.seed),
            ),
            BenchMethod::OrdersTotal => by_orders(
                Shape::Staircase,
                Settings::planner(Objective::Total, sc.params.seed),
            ),
            BenchMethod::OrdersX10 => {
                let mut s = Settings::planner(Objective::Makespan, sc.params.seed);
                s.rounds *= 10;
                s.work *= 10;
                by_orders(Shape::Staircase, s)
            }
        };
        results.push(judged(&space, method, plan, t));
    }
    Comparison {
        scenario: sc.name.clone(),
        robots: space.dim(),
        conflicts,
        bound_makespan: bound.makespan,
        bound_total: bound.total,
        bound_ms,
        results,
    }
}
