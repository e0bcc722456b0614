//! The monitor on the pure control step: every hold cause and every mode reached by name,
//! with reports placed where the answer is known. Two robots cross at the origin: R0 along
//! +x from (-5, 0), R1 along +y from (0, -5), footprints 0.4 x 0.3 m; the plan drives R0
//! first (0 to 10 s) while R1 waits, then R1.
//!
//! The monitor's holds and slow-downs on placed reports are in `holds`, every hold cause
//! and every mode reached by name in `causes`, what the executor learns and predicts of
//! each robot in `robots`, starting and resuming part way in `start`; the reports and
//! runs they share are here.

#[path = "monitor/causes.rs"]
mod causes;
mod common;
#[path = "monitor/holds.rs"]
mod holds;
#[path = "monitor/robots.rs"]
mod robots;
#[path = "monitor/start.rs"]
mod start;

use paracord_executor::control::{Config, Executor, HoldCause};
use paracord_shared::geometry::Pose;
use paracord_shared::msg::{DriverStatus, Feedback, Mode};
use paracord_shared::wire::Schedule;

const PERIOD: u64 = 10_000_000;

/// A report of robot `robot` at `s` moving at `v`, measured at `t_ns`.
fn at(sch: &Schedule, robot: u32, seq: u64, t_ns: u64, s: f64, v: f64) -> Feedback {
    let mut fb = Feedback::at_start(robot, DriverStatus::Ok);
    fb.seq = seq;
    fb.time_ns = t_ns;
    fb.v = v;
    fb.set_path_position(&sch.paths[robot as usize], s);
    fb
}

/// A report of robot `robot` at the measured pose `pose`.
fn posed(sch: &Schedule, robot: u32, seq: u64, t_ns: u64, pose: Pose) -> Feedback {
    let mut fb = at(sch, robot, seq, t_ns, 0.0, 0.0);
    fb.set_pose(&sch.paths[robot as usize], &pose, None);
    fb
}

/// Runs cycles every period from `t0` with both robots reported by `f(k, t)`; returns the
/// executor's hold and mode after the last.
fn run(
    exec: &mut Executor,
    cycles: u64,
    mut f: impl FnMut(u64, u64) -> [Option<Feedback>; 2],
) -> (Option<HoldCause>, Mode) {
    for k in 0..cycles {
        let t = 1_000_000_000 + k * PERIOD;
        let fb = f(k, t);
        exec.cycle(t, &fb);
    }
    (
        exec.hold(),
        Mode::from_code(exec.output().status.mode).unwrap(),
    )
}

fn executor(sch: &Schedule) -> Executor {
    Executor::new(sch.boxed_copy(), Config::default()).unwrap()
}
