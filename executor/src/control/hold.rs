//! Why the fleet is held, and the record of each hold for the summary.

/// Why the fleet is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HoldCause {
    /// No feedback ever received from the robot.
    NoFeedback(usize),
    /// The robot's newest feedback is older than the timeout (or its driver died).
    StaleFeedback(usize),
    /// The robot's feedback is malformed (not finite, unknown status, wrong robot).
    Malformed(usize),
    /// The robot's driver reports a fault.
    DriverFault(usize),
    /// `U_rep` at the actual state is above `U_max`; the pair at risk.
    Risk(usize, usize),
    /// Two footprints overlap, or would come closer than the margin if the fleet stopped
    /// now (each robot's stopping distance from its speed, deceleration and latency).
    Clearance(usize, usize),
    /// Stopped on request (a signal).
    Stopped,
    /// The robot's reports moved further than its top speed allows (a jump of s or of
    /// the pose): its localisation cannot be trusted. Lasts for the rest of the run.
    Implausible(usize),
    /// The robot keeps moving while commanded to stand.
    Disobeying(usize),
    /// The robot is further from its path (laterally or in heading) than twice the
    /// tolerance.
    OffPath(usize),
    /// The robot's reports come from another driver process than the one the run started
    /// with (a second driver, or one restarted mid-run). Lasts for the rest of the run.
    Replaced(usize),
}

impl HoldCause {
    /// Every cause's name, in code order (code 1 first).
    pub const NAMES: [&'static str; 11] = [
        "no-feedback",
        "stale-feedback",
        "malformed",
        "driver-fault",
        "risk",
        "clearance",
        "stopped",
        "implausible",
        "disobeying",
        "off-path",
        "replaced",
    ];

    /// Wire code for `ExecutorStatus::hold_cause`.
    pub fn code(&self) -> u32 {
        match self {
            HoldCause::NoFeedback(_) => 1,
            HoldCause::StaleFeedback(_) => 2,
            HoldCause::Malformed(_) => 3,
            HoldCause::DriverFault(_) => 4,
            HoldCause::Risk(..) => 5,
            HoldCause::Clearance(..) => 6,
            HoldCause::Stopped => 7,
            HoldCause::Implausible(_) => 8,
            HoldCause::Disobeying(_) => 9,
            HoldCause::OffPath(_) => 10,
            HoldCause::Replaced(_) => 11,
        }
    }

    /// A short name (`clearance`, `disobeying`, ...).
    pub fn name(&self) -> &'static str {
        Self::NAMES[self.code() as usize - 1]
    }

    /// The name of a wire code, or `None` for 0 and unknown codes.
    pub fn name_of_code(code: u32) -> Option<&'static str> {
        (code as usize)
            .checked_sub(1)
            .and_then(|i| Self::NAMES.get(i))
            .copied()
    }

    /// The robot it names (the first of a pair), or -1.
    pub fn robot(&self) -> i32 {
        match *self {
            HoldCause::NoFeedback(i)
            | HoldCause::StaleFeedback(i)
            | HoldCause::Malformed(i)
            | HoldCause::DriverFault(i)
            | HoldCause::Implausible(i)
            | HoldCause::Disobeying(i)
            | HoldCause::OffPath(i)
            | HoldCause::Replaced(i)
            | HoldCause::Risk(i, _)
            | HoldCause::Clearance(i, _) => i as i32,
            HoldCause::Stopped => -1,
        }
    }

    /// A description naming the robots.
    pub fn describe(&self, names: &[heapless::String<32>]) -> String {
        let n = |i: usize| names.get(i).map(|s| s.as_str()).unwrap_or("?").to_string();
        match *self {
            HoldCause::NoFeedback(i) => format!("no feedback from {}", n(i)),
            HoldCause::StaleFeedback(i) => {
                format!("feedback from {} too old (driver stalled or dead)", n(i))
            }
            HoldCause::Malformed(i) => format!("malformed feedback from {}", n(i)),
            HoldCause::DriverFault(i) => format!("driver of {} reports a fault", n(i)),
            HoldCause::Risk(i, j) => format!("U_rep above U_max between {} and {}", n(i), n(j)),
            HoldCause::Clearance(i, j) => format!(
                "clearance after stopping below the margin between {} and {}",
                n(i),
                n(j)
            ),
            HoldCause::Stopped => "stopped on request".to_string(),
            HoldCause::Implausible(i) => format!(
                "{} reported motion faster than its top speed allows (localisation jump)",
                n(i)
            ),
            HoldCause::Disobeying(i) => {
                format!("{} keeps moving while commanded to stand", n(i))
            }
            HoldCause::OffPath(i) => format!("{} is off its path", n(i)),
            HoldCause::Replaced(i) => format!(
                "the reports of {} come from another driver process than at the start of the run",
                n(i)
            ),
        }
    }
}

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
}

impl HoldRecord {
    /// The cause, described with the robots' names, and how the hold was recovered from.
    pub fn describe(&self, names: &[heapless::String<32>]) -> String {
        let cause = self.cause.describe(names);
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
