//! A preallocated record of a run, one row per control cycle: time, plan time, mode, the
//! monitor's risk and clearance and hold, and for every robot its driver's report
//! (position and speed along the path, pose) and the setpoint sent (speed, reference
//! position). Recording never allocates (rows beyond the capacity are counted, not
//! stored); after the run it is written as `trace.csv` (`t,plan_time,mode,robot,s,v`, a
//! row per robot and cycle) or as an MCAP file ([`crate::record`]).

use std::fmt::Write as _;
use std::path::Path;

use paracord_shared::msg::Mode;

use crate::control::Executor;

/// Values of a row before the robots': t, plan time, mode, U_rep, clearance, hold cause,
/// hold robot.
const HEAD: usize = 7;
/// Values per robot: s, v, x, y, theta, commanded speed, reference s.
const PER_ROBOT: usize = 7;

/// Rows of a run.
pub struct Trace {
    m: usize,
    values: Vec<f64>,
    capacity_rows: usize,
    /// Cycles that did not fit.
    pub dropped: u64,
}

/// One robot in one row of a [`Trace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotRow {
    /// Reported position along the path, m (NaN before the first report).
    pub s: f64,
    /// Reported speed along the path, m/s.
    pub v: f64,
    /// Reported pose: x, y (m), heading (rad).
    pub pose: [f64; 3],
    /// Commanded speed along the path, m/s.
    pub command: f64,
    /// Where the plan has the robot, m along its path.
    pub reference_s: f64,
}

/// One row of a [`Trace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row<'a> {
    /// Time since the start, s.
    pub t: f64,
    /// Plan time, s.
    pub plan_time: f64,
    /// [`Mode`] of the cycle.
    pub mode: Mode,
    /// U_rep at the reported poses.
    pub u_rep: f64,
    /// Smallest clearance at the reported poses, m.
    pub min_clearance: f64,
    /// Hold cause code (0: none) and the robot it names (-1: none).
    pub hold: (u32, i32),
    values: &'a [f64],
}

impl Row<'_> {
    /// Robot `i` in this row.
    pub fn robot(&self, i: usize) -> RobotRow {
        let r = &self.values[HEAD + i * PER_ROBOT..HEAD + (i + 1) * PER_ROBOT];
        RobotRow {
            s: r[0],
            v: r[1],
            pose: [r[2], r[3], r[4]],
            command: r[5],
            reference_s: r[6],
        }
    }
}

impl Trace {
    /// The most memory a trace takes, bytes: a run longer than fits keeps its first
    /// cycles and counts the others in [`Trace::dropped`].
    pub const MAX_BYTES: usize = 64 << 20;

    /// Room for `capacity_rows` cycles of `m` robots (at most [`Trace::MAX_BYTES`]),
    /// allocated now.
    pub fn new(m: usize, capacity_rows: usize) -> Trace {
        let width = HEAD + PER_ROBOT * m;
        let capacity_rows = capacity_rows.min(Self::MAX_BYTES / (8 * width));
        Trace {
            m,
            values: Vec::with_capacity(capacity_rows * width),
            capacity_rows,
            dropped: 0,
        }
    }

    fn width(&self) -> usize {
        HEAD + PER_ROBOT * self.m
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.m
    }

    /// Cycles recorded.
    pub fn rows(&self) -> usize {
        self.values.len() / self.width()
    }

    /// The recorded rows, in order.
    pub fn iter(&self) -> impl Iterator<Item = Row<'_>> {
        self.values.chunks_exact(self.width()).map(|v| Row {
            t: v[0],
            plan_time: v[1],
            mode: Mode::from_code(v[2] as u32).unwrap_or(Mode::Hold),
            u_rep: v[3],
            min_clearance: v[4],
            hold: (v[5] as u32, v[6] as i32),
            values: v,
        })
    }

    /// Records the executor's state after a cycle at `t` seconds since the start.
    pub fn record(&mut self, t: f64, exec: &Executor) {
        if self.rows() >= self.capacity_rows {
            self.dropped += 1;
            return;
        }
        let out = exec.output();
        let st = &out.status;
        self.values.extend_from_slice(&[
            t,
            st.plan_time,
            st.mode as f64,
            st.u_rep,
            st.min_clearance,
            st.hold_cause as f64,
            st.hold_robot as f64,
        ]);
        for i in 0..self.m {
            let f = exec.latest_feedback(i);
            let sp = &out.setpoints[i];
            let nan = f64::NAN;
            self.values.extend_from_slice(&[
                f.map(|f| f.s).unwrap_or(nan),
                f.map(|f| f.v).unwrap_or(nan),
                f.map(|f| f.x).unwrap_or(nan),
                f.map(|f| f.y).unwrap_or(nan),
                f.map(|f| f.theta).unwrap_or(nan),
                sp.velocity,
                sp.reference_s,
            ]);
        }
    }

    /// Writes `trace.csv` with the robots' names.
    pub fn write_csv(&self, path: &Path, names: &[&str]) -> std::io::Result<()> {
        let mut out = String::from("t,plan_time,mode,robot,s,v\n");
        for row in self.iter() {
            for (i, name) in names.iter().enumerate().take(self.m) {
                let r = row.robot(i);
                let _ = writeln!(
                    out,
                    "{:.4},{:.4},{},{name},{:.6},{:.6}",
                    row.t,
                    row.plan_time,
                    row.mode.name(),
                    r.s,
                    r.v
                );
            }
        }
        std::fs::write(path, out)
    }
}
