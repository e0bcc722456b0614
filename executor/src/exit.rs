//! One table of exit codes for every paracord binary (`paracord`, `paracord-exec`,
//! `paracord-sim`): a code means the same whichever binary ends with it, and `paracord demo`
//! and `paracord hil` map their children's endings onto it. The README lists it.

use std::fmt;

/// How a paracord process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Exit {
    /// Done: the plan was written, every robot reached its goal, every property held.
    Success = 0,
    /// Bad input: a flag, a file, a scenario, a schedule or a resource that is refused; the
    /// message says what to fix.
    Input = 1,
    /// Stopped by SIGINT or SIGTERM (the robots were held first).
    Stopped = 2,
    /// The planner found no collision-free coordination.
    NoPlan = 3,
    /// A run broke a checked property (hardware-in-the-loop), or a benchmark's plan failed
    /// its check.
    Violation = 4,
    /// The run took longer than allowed, or a driver stopped answering (the robots were
    /// held).
    TimedOut = 5,
    /// A child process (executor or driver) crashed or ended with a code outside this
    /// table.
    ChildFailed = 6,
}

impl Exit {
    /// Every exit code, in order.
    pub const ALL: [Exit; 7] = [
        Exit::Success,
        Exit::Input,
        Exit::Stopped,
        Exit::NoPlan,
        Exit::Violation,
        Exit::TimedOut,
        Exit::ChildFailed,
    ];

    /// The process exit code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The ending a code stands for (`None` outside the table).
    pub fn from_code(code: i32) -> Option<Exit> {
        Exit::ALL.into_iter().find(|e| i32::from(e.code()) == code)
    }

    /// How a child process ended, mapped onto the table: its own code when it is one of
    /// the table's, [`Exit::Stopped`] when a signal ended it, [`Exit::ChildFailed`]
    /// otherwise.
    pub fn of_child(status: std::process::ExitStatus) -> Exit {
        use std::os::unix::process::ExitStatusExt as _;
        match status.code() {
            Some(code) => Exit::from_code(code).unwrap_or(Exit::ChildFailed),
            None => match status.signal() {
                Some(libc::SIGINT) | Some(libc::SIGTERM) => Exit::Stopped,
                _ => Exit::ChildFailed,
            },
        }
    }
}

impl From<Exit> for std::process::ExitCode {
    fn from(e: Exit) -> Self {
        std::process::ExitCode::from(e.code())
    }
}

impl fmt::Display for Exit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Exit::Success => "success",
            Exit::Input => "bad input",
            Exit::Stopped => "stopped by a signal",
            Exit::NoPlan => "no collision-free coordination found",
            Exit::Violation => "a checked property was broken",
            Exit::TimedOut => "timed out",
            Exit::ChildFailed => "a child process failed",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Exit;
    use std::os::unix::process::ExitStatusExt as _;
    use std::process::ExitStatus;

    #[test]
    fn codes_are_distinct_and_round_trip() {
        for (i, e) in Exit::ALL.iter().enumerate() {
            assert_eq!(e.code() as usize, i);
            assert_eq!(Exit::from_code(i as i32), Some(*e));
        }
        assert_eq!(Exit::from_code(7), None);
        assert_eq!(Exit::from_code(-1), None);
    }

    #[test]
    fn children_map_onto_the_table() {
        // A wait status holds the exit code in bits 8..16, or the signal in the low bits.
        assert_eq!(Exit::of_child(ExitStatus::from_raw(0)), Exit::Success);
        assert_eq!(Exit::of_child(ExitStatus::from_raw(5 << 8)), Exit::TimedOut);
        assert_eq!(
            Exit::of_child(ExitStatus::from_raw(101 << 8)),
            Exit::ChildFailed
        );
        assert_eq!(
            Exit::of_child(ExitStatus::from_raw(libc::SIGTERM)),
            Exit::Stopped
        );
        assert_eq!(
            Exit::of_child(ExitStatus::from_raw(libc::SIGSEGV)),
            Exit::ChildFailed
        );
    }
}
