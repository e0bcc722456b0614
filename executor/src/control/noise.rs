//! The noise of each robot's reports where its driver states none: the fleet's
//! `pose_sigma` and `heading_sigma`, or a robot's own from the runtime file's
//! `[robots.NAME]` tables. Fixed capacity, `Copy` (part of [`super::Config`]); resolved
//! against the schedule's robot names once, when the executor starts.

use core::fmt;

use paracord_shared::MAX_ROBOTS;

/// Most robots the runtime file may give a noise of their own.
pub const MAX_NAMED: usize = 32;
/// Longest robot name, bytes (as the schedule's).
const NAME_BYTES: usize = 32;

/// A robot's name, `Copy`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct RobotName {
    bytes: [u8; NAME_BYTES],
    len: u8,
}

impl RobotName {
    /// `name`, or `None` when it is longer than 32 bytes.
    pub fn new(name: &str) -> Option<RobotName> {
        let len = name.len();
        if len > NAME_BYTES {
            return None;
        }
        let mut bytes = [0u8; NAME_BYTES];
        bytes[..len].copy_from_slice(name.as_bytes());
        Some(RobotName {
            bytes,
            len: len as u8,
        })
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        // Built from a &str, cut at its own length.
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("?")
    }
}

impl fmt::Display for RobotName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for RobotName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// One robot's own noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotNoise {
    /// Whose.
    pub name: RobotName,
    /// Standard deviation of its reported x and y (each), m; `None`: the fleet's.
    pub pose_sigma: Option<f64>,
    /// Standard deviation of its reported heading, rad; `None`: the fleet's.
    pub heading_sigma: Option<f64>,
    /// The line of its table in the runtime file (0: not from a file), for errors.
    pub line: u32,
}

/// The robots with a noise of their own (at most [`MAX_NAMED`]).
#[derive(Clone, Copy, PartialEq)]
pub struct NamedNoise {
    entries: [Option<RobotNoise>; MAX_NAMED],
    len: usize,
}

impl Default for NamedNoise {
    fn default() -> Self {
        NamedNoise {
            entries: [None; MAX_NAMED],
            len: 0,
        }
    }
}

impl fmt::Debug for NamedNoise {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// The noise each robot's reports are taken to have where they state none.
#[derive(Clone, Copy, Debug)]
pub(super) struct Configured {
    /// Per robot, m.
    pub(super) pose_sigma: [f64; MAX_ROBOTS],
    /// Per robot, rad.
    pub(super) heading_sigma: [f64; MAX_ROBOTS],
}

impl NamedNoise {
    /// Adds `noise`; `Err` when [`MAX_NAMED`] robots have one already (or the same name
    /// is given twice: the earlier one is replaced).
    pub fn push(&mut self, noise: RobotNoise) -> Result<(), RobotNoise> {
        if let Some(e) = self.entries[..self.len]
            .iter_mut()
            .flatten()
            .find(|e| e.name == noise.name)
        {
            *e = noise;
            return Ok(());
        }
        if self.len == MAX_NAMED {
            return Err(noise);
        }
        self.entries[self.len] = Some(noise);
        self.len += 1;
        Ok(())
    }

    /// The robots with a noise of their own, in the order given.
    pub fn iter(&self) -> impl Iterator<Item = &RobotNoise> + '_ {
        self.entries[..self.len].iter().flatten()
    }

    /// Each of `names`' robots' noise: its own, else the fleet's `pose_sigma` and
    /// `heading_sigma`. `Err`: the first robot named here that `names` does not hold.
    pub(super) fn resolve<N: AsRef<str>>(
        &self,
        names: &[N],
        pose_sigma: f64,
        heading_sigma: f64,
    ) -> Result<Configured, RobotNoise> {
        let mut c = Configured {
            pose_sigma: [pose_sigma; MAX_ROBOTS],
            heading_sigma: [heading_sigma; MAX_ROBOTS],
        };
        for e in self.iter() {
            let Some(i) = names.iter().position(|n| n.as_ref() == e.name.as_str()) else {
                return Err(*e);
            };
            if let Some(s) = e.pose_sigma {
                c.pose_sigma[i] = s;
            }
            if let Some(s) = e.heading_sigma {
                c.heading_sigma[i] = s;
            }
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(name: &str, pose: Option<f64>) -> RobotNoise {
        RobotNoise {
            name: RobotName::new(name).unwrap(),
            pose_sigma: pose,
            heading_sigma: None,
            line: 3,
        }
    }

    #[test]
    fn each_robot_has_its_own_noise_or_the_fleets() {
        let mut n = NamedNoise::default();
        n.push(noise("A2", Some(0.01))).unwrap();
        let names: [heapless::String<32>; 3] = [
            "A1".try_into().unwrap(),
            "A2".try_into().unwrap(),
            "A3".try_into().unwrap(),
        ];
        let c = n.resolve(&names, 0.05, 0.04).unwrap();
        assert_eq!(&c.pose_sigma[..3], &[0.05, 0.01, 0.05]);
        assert_eq!(&c.heading_sigma[..3], &[0.04, 0.04, 0.04]);
        // A name the schedule does not hold is refused, naming it.
        n.push(noise("ZZ", None)).unwrap();
        assert_eq!(
            n.resolve(&names, 0.05, 0.04).unwrap_err().name.as_str(),
            "ZZ"
        );
    }

    #[test]
    fn names_are_kept_whole_and_the_capacity_is_kept() {
        assert!(RobotName::new(&"x".repeat(33)).is_none());
        assert_eq!(
            RobotName::new("V2-north-2").unwrap().to_string(),
            "V2-north-2"
        );
        let mut n = NamedNoise::default();
        for k in 0..MAX_NAMED {
            n.push(noise(&format!("R{k}"), None)).unwrap();
        }
        // The same name again replaces; one more is refused.
        n.push(noise("R0", Some(0.02))).unwrap();
        assert_eq!(n.iter().next().unwrap().pose_sigma, Some(0.02));
        assert!(n.push(noise("R99", None)).is_err());
    }
}
