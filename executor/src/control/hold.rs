//! The record of each hold for the summary. Why the fleet is held, [`HoldCause`], is
//! defined in `paracord_shared::msg` beside the status message that carries its code.

use paracord_shared::msg::HoldCause;

/// One hold, for the summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldRecord {
    /// Why.
    pub cause: HoldCause,
    /// Plan time when it began, s.
    pub plan_time: f64,
    /// Cycles it lasted (so far).
    pub cycles: u64,
    /// The robot moved to end it (a hold on clearance, risk or off path with every robot
    /// at rest), if any.
    pub recovered_by: Option<usize>,
    /// Only the cause's robot was held (with passing orders, a robot whose reports stopped
    /// or turned malformed, or whose driver reports a fault): the others went on where
    /// they cannot meet it.
    pub alone: bool,
}

impl HoldRecord {
    /// The cause, described with the robots' names, and how the hold was recovered from.
    pub fn describe(&self, names: &[heapless::String<32>]) -> String {
        let mut cause = self.cause.describe(names).to_string();
        if self.alone {
            cause.push_str(" (held alone)");
        }
        match self.recovered_by {
            Some(k) => format!(
                "{cause}; recovered by moving {} on alone",
                names.get(k).map(|s| s.as_str()).unwrap_or("?")
            ),
            None => cause,
        }
    }
}

/// Largest number of distinct holds recorded for the summary (later ones are counted).
pub const MAX_HOLD_RECORDS: usize = 64;
