//! A preallocated record of a run, one row per control cycle: time, plan time, mode and
//! every robot's position and speed as its driver reported them. Recording never
//! allocates (rows beyond the capacity are counted, not stored); the file is written after
//! the run as `trace.csv`: `t,plan_time,mode,robot,s,v`, a row per robot and cycle.

use std::fmt::Write as _;
use std::path::Path;

use paracord_shared::msg::Mode;

use crate::control::Executor;

/// Rows of a run.
pub struct Trace {
    m: usize,
    values: Vec<f64>,
    capacity_rows: usize,
    /// Cycles that did not fit.
    pub dropped: u64,
}

impl Trace {
    /// The most memory a trace takes, bytes: a run longer than fits keeps its first
    /// cycles and counts the others in [`Trace::dropped`].
    pub const MAX_BYTES: usize = 64 << 20;

    /// Room for `capacity_rows` cycles of `m` robots (at most [`Trace::MAX_BYTES`]),
    /// allocated now.
    pub fn new(m: usize, capacity_rows: usize) -> Trace {
        let width = 3 + 2 * m;
        let capacity_rows = capacity_rows.min(Self::MAX_BYTES / (8 * width));
        Trace {
            m,
            values: Vec::with_capacity(capacity_rows * width),
            capacity_rows,
            dropped: 0,
        }
    }

    /// Cycles recorded.
    pub fn rows(&self) -> usize {
        self.values.len() / (3 + 2 * self.m)
    }

    /// Records the executor's state after a cycle at `t` seconds since the start.
    pub fn record(&mut self, t: f64, exec: &Executor) {
        if self.rows() >= self.capacity_rows {
            self.dropped += 1;
            return;
        }
        let st = &exec.output().status;
        self.values.push(t);
        self.values.push(st.plan_time);
        self.values.push(st.mode as f64);
        for i in 0..self.m {
            self.values
                .push(exec.latest_feedback(i).map(|f| f.s).unwrap_or(f64::NAN));
        }
        for i in 0..self.m {
            self.values
                .push(exec.latest_feedback(i).map(|f| f.v).unwrap_or(f64::NAN));
        }
    }

    /// Writes `trace.csv` with the robots' names.
    pub fn write_csv(&self, path: &Path, names: &[&str]) -> std::io::Result<()> {
        let w = 3 + 2 * self.m;
        let mut out = String::from("t,plan_time,mode,robot,s,v\n");
        for row in self.values.chunks_exact(w) {
            let mode = Mode::from_code(row[2] as u32)
                .map(|m| m.name())
                .unwrap_or("?");
            for (i, name) in names.iter().enumerate().take(self.m) {
                let _ = writeln!(
                    out,
                    "{:.4},{:.4},{mode},{name},{:.6},{:.6}",
                    row[0],
                    row[1],
                    row[3 + i],
                    row[3 + self.m + i]
                );
            }
        }
        std::fs::write(path, out)
    }
}
