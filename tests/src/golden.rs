//! The schedules the executor's lockstep tests run, kept as files so that a change of the
//! planner does not move what the executor is tested on: `tests/golden/schedules/NAME.bin`
//! for a scenario in `config/`, `.../hard/NAME.bin` for one in `config/hard/` (each its
//! shared-memory bytes), planned by the paper's roadmap; `.../orders/...` the same planned
//! by passing orders. With `PARACORD_BLESS=1` the scenario is planned afresh and the file
//! rewritten.

use std::path::{Path, PathBuf};

use paracord_executor::sim::{Model, SimParams};
use paracord_planner::export::schedule_wire;
use paracord_planner::scenario::Scenario;
use paracord_shared::wire::Schedule;

use crate::workspace;

/// True when `PARACORD_BLESS=1`: golden files are rewritten rather than compared.
pub fn bless() -> bool {
    std::env::var("PARACORD_BLESS").is_ok_and(|v| v == "1")
}

/// The planner of a kept schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The paper's roadmap (`paracord plan`'s default).
    Prm,
    /// Passing orders at the conflicts (`--method orders`).
    Orders,
}

/// Where the schedule of scenario `file` planned by `method` is kept.
fn bin_of(file: &Path, name: &str, method: Method) -> PathBuf {
    let dir = workspace().join("tests/golden/schedules");
    let dir = match method {
        Method::Prm => dir,
        Method::Orders => dir.join("orders"),
    };
    match file.parent().and_then(|p| p.file_name()) {
        Some(d) if d == "hard" => dir.join(format!("hard/{name}.bin")),
        _ => dir.join(format!("{name}.bin")),
    }
}

/// The name and the kept roadmap schedule of scenario `file` (checked by the shared
/// checker).
pub fn schedule_of(file: &Path) -> (String, Box<Schedule>) {
    schedule_by(file, Method::Prm)
}

/// The name and the kept schedule of scenario `file` planned by `method` (checked by the
/// shared checker).
pub fn schedule_by(file: &Path, method: Method) -> (String, Box<Schedule>) {
    let name = file.file_stem().unwrap().to_string_lossy().into_owned();
    let bin = bin_of(file, &name, method);
    if bless() {
        let sc = Scenario::load(file).unwrap();
        let budget = paracord_planner::budget::Budget::unlimited();
        let out = match method {
            Method::Prm => paracord_planner::plan(&sc, &mut |_| {}).unwrap(),
            Method::Orders => {
                let objective = paracord_planner::orders::Objective::Makespan;
                paracord_planner::plan_orders(&sc, objective, &budget, &mut |_| {})
                    .unwrap()
                    .0
            }
        };
        let bytes = wire_of(&sc, &out);
        std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
        std::fs::write(&bin, bytes).unwrap();
    }
    let bytes = std::fs::read(&bin).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; PARACORD_BLESS=1 cargo test -p paracord-tests --test hil --test noise writes it",
            bin.display()
        )
    });
    let mut sch = Schedule::boxed();
    sch.decode_from(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}; rewrite it with PARACORD_BLESS=1", bin.display()));
    paracord_shared::check::check(&sch).unwrap_or_else(|e| panic!("{}: {e}", bin.display()));
    (name, sch)
}

/// The shared-memory bytes of the time + safety plan `out` of scenario `sc`.
pub fn wire_of(sc: &Scenario, out: &paracord_planner::Outcome) -> Vec<u8> {
    let names: Vec<String> = sc.robots.iter().map(|r| r.name.clone()).collect();
    schedule_wire(
        &names,
        &out.space,
        &sc.accel_limits(),
        &out.time_safety.profile,
        sc.dt,
    )
    .unwrap()
}

/// The simulated robots of `file`'s scenario: `model` with its `[sim]` limits.
pub fn sim_of(file: &Path, model: Model) -> SimParams {
    let l = Scenario::load(file).unwrap().sim;
    SimParams::with_limits(model, l.accel, l.max_turn_rate, l.turn_accel)
}
