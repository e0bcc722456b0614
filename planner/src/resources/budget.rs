//! A time budget for planning (`paracord plan --time-limit`): each stage asks whether its
//! share of the budget is spent, stops early when it is, and leaves a note saying what it
//! cut short, so the plan that comes back is the best found in time and says so.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Share of the budget the sampling may use; the rest is for the later stages.
pub const SAMPLING_SHARE: f64 = 0.4;
/// The delay plan ([`crate::methods::delay`]) is the fallback of every search cut short, so
/// it may run until the whole budget is spent, and at least this long.
pub const SEEDING_FLOOR: Duration = Duration::from_secs(1);
/// Share of the budget by which the candidate edges must be chosen; the rest is for the
/// searches.
pub const CANDIDATES_SHARE: f64 = 0.6;

/// A deadline, or none, and the notes of what was cut short.
#[derive(Debug, Default)]
pub struct Budget {
    start: Option<Instant>,
    limit: Option<Duration>,
    notes: Mutex<Vec<String>>,
    /// The longest a plan's timing and evaluation took so far (see [`Budget::reserve`]).
    finishing: Mutex<Duration>,
}

impl Budget {
    /// No limit: nothing is ever cut short.
    pub fn unlimited() -> Budget {
        Budget::default()
    }

    /// A budget of `limit` from now.
    pub fn of(limit: Duration) -> Budget {
        Budget {
            start: Some(Instant::now()),
            limit: Some(limit),
            notes: Mutex::new(Vec::new()),
            finishing: Mutex::new(Duration::ZERO),
        }
    }

    /// A budget of `limit` counted from `start` (which may be in the past).
    pub fn since(start: Instant, limit: Duration) -> Budget {
        Budget {
            start: Some(start),
            limit: Some(limit),
            notes: Mutex::new(Vec::new()),
            finishing: Mutex::new(Duration::ZERO),
        }
    }

    /// True once the delay plan must stop: the whole budget and [`SEEDING_FLOOR`] are spent.
    pub fn seeding_over(&self) -> bool {
        match (self.start, self.limit) {
            (Some(s), Some(l)) => s.elapsed() >= l.max(SEEDING_FLOOR),
            _ => false,
        }
    }

    /// True once `share` (0 to 1) of the budget is spent.
    pub fn spent(&self, share: f64) -> bool {
        match (self.start, self.limit) {
            (Some(s), Some(l)) => s.elapsed().as_secs_f64() >= l.as_secs_f64() * share,
            _ => false,
        }
    }

    /// True when there is a limit at all.
    pub fn limited(&self) -> bool {
        self.limit.is_some()
    }

    /// True when less than `time` of the budget is left (never without a limit): a stage
    /// that takes about `time` would overrun it.
    pub fn short_of(&self, time: Duration) -> bool {
        match (self.start, self.limit) {
            (Some(s), Some(l)) => s.elapsed() + time > l,
            _ => false,
        }
    }

    /// True once the whole budget is spent.
    pub fn over(&self) -> bool {
        self.spent(1.0)
    }

    /// Records that timing and evaluating a plan took `took`: the stages before it (the
    /// shortcutting) stop early enough to leave that much for each plan still to finish.
    pub fn reserve(&self, took: Duration) {
        if let Ok(mut f) = self.finishing.lock() {
            *f = (*f).max(took);
        }
    }

    /// The longest a plan's timing and evaluation took so far ([`Duration::ZERO`] before
    /// the first).
    pub fn reserved(&self) -> Duration {
        self.finishing.lock().map(|f| *f).unwrap_or_default()
    }

    /// Records that a stage was cut short (each distinct note once).
    pub fn note(&self, what: impl Into<String>) {
        let what = what.into();
        if let Ok(mut notes) = self.notes.lock() {
            if !notes.contains(&what) {
                notes.push(what);
            }
        }
    }

    /// What was cut short, in the order it happened (empty when nothing was).
    pub fn notes(&self) -> Vec<String> {
        self.notes.lock().map(|n| n.clone()).unwrap_or_default()
    }
}
