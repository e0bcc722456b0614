//! Lifelong operation: missions that arrive while the fleet drives, planned into the
//! running fleet as numbered schedule revisions.
//!
//! [`Lifelong`] holds a cell's state between revisions: each robot's path (its current
//! mission's, or the lane it parked by) and its committed [`Motion`] in the current
//! revision's time. Every revision starts at its handover (its time 0), where the robots
//! are predicted to be: each robot's motion is the committed one seen from its plan time at
//! the handover (the executor's snapshot says where each robot's plan time is and whether
//! it advances), so a revision takes over with continuous position, speed and
//! acceleration. A mission is dispatched when its robot is parked at the end of its last
//! one and its station is neither occupied nor another's destination (else it waits, and
//! says so); its path is the turn on the spot it needs and the route ([`io::map`]); its
//! motion is planned around everything committed ([`plan`]). The revision is checked by
//! the shared checker before it is handed over; one that fails is refused and nothing
//! changes.
//!
//! [`io::map`]: crate::io::map

pub mod motion;
pub mod plan;
mod revision;
mod summary;

use paracord_shared::geometry::wrap_angle;
use paracord_shared::path::{Path, PathBuilder, Segment};
use paracord_shared::wire::Schedule;

use crate::io::cell::Cell;
use crate::io::missions::Mission;

pub use motion::{Drive, Motion};
pub use revision::RevisionError;
pub use summary::Summary;

/// The turn rate of a turn on the spot at top speed, rad/s: a robot's pivot radius is its
/// top speed over this (or its footprint's radius, if larger).
pub const PIVOT_TURN_RATE: f64 = 1.0;

/// One robot's plan between revisions.
#[derive(Debug, Clone)]
pub struct RobotPlan {
    /// Its path: its current mission's, or the lane it parked by.
    pub path: Path,
    /// Its committed motion in the current revision's time.
    pub motion: Motion,
    /// The station at its path's end (where it is parked or bound).
    pub station: usize,
    /// The mission it drives (until its arrival is seen).
    pub mission: Option<usize>,
    /// When its last mission ended (its arrival seen), run time, s.
    pub free_since: f64,
}

/// A mission and what became of it.
#[derive(Debug, Clone)]
pub struct MissionRecord {
    /// The mission.
    pub mission: Mission,
    /// When its robot could start it: posted, and the robot's previous mission done, run
    /// time, s.
    pub ready: Option<f64>,
    /// The handover of the revision that dispatched it, run time, s.
    pub dispatched: Option<f64>,
    /// Its arrival as seen, run time, s.
    pub arrived: Option<f64>,
    /// The same drive alone (the turn and the route, each rest to rest), s.
    pub free_drive: f64,
    /// Why it waited, the first time it did.
    pub waited: Option<String>,
    /// Drives the planner checked for it.
    pub drives: usize,
    /// The revision that dispatched it.
    pub revision: u32,
}

/// What the executor reports at a moment of the run.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// Run time, s.
    pub now: f64,
    /// Each robot's plan time in the current revision, s.
    pub tau: &'a [f64],
    /// Whether each robot's plan time advances.
    pub advancing: &'a [bool],
    /// Whether each robot is at rest at its path's end.
    pub arrived: &'a [bool],
    /// The revision the executor follows.
    pub revision: u32,
    /// Each robot's newest measured heading, rad (NaN: none): a robot's turn on the spot
    /// starts from it, not from the way its path arrived (robots park a little turned).
    pub heading: &'a [f64],
    /// Whether each robot stands against its plan: not at its end, its plan time not
    /// advancing and not because it waits for another robot (stalled, lost, held). No
    /// mission starts then: where it will be is not known.
    pub standing: &'a [bool],
}

/// A schedule revision, ready to hand over.
#[derive(Debug)]
pub struct Revision {
    /// Its number (1: the first schedule).
    pub number: u32,
    /// When it takes over, run time, s.
    pub handover: f64,
    /// The plan time of the previous revision that is this one's time 0, for each robot
    /// whose path stays (one value for all: the robots keep their timing); a robot whose
    /// path changed starts at 0.
    pub from: Vec<f64>,
    /// Whether each robot's path changed (it was parked at its old path's end, the new
    /// one starts there).
    pub changed: Vec<bool>,
    /// The schedule, checked.
    pub schedule: Box<Schedule>,
}

/// A cell's missions and robots between revisions.
#[derive(Debug)]
pub struct Lifelong {
    /// The cell.
    pub cell: Cell,
    /// Each robot's plan.
    pub robots: Vec<RobotPlan>,
    /// Every mission in the order posted.
    pub missions: Vec<MissionRecord>,
    /// The current revision's number.
    pub revision: u32,
    /// What the last revision replaced, to withdraw it ([`Lifelong::withdraw`]).
    undo: Option<Undo>,
}

/// The state a revision replaced.
#[derive(Debug)]
struct Undo {
    robots: Vec<RobotPlan>,
    revision: u32,
    missions: Vec<(usize, MissionRecord)>,
}

impl Lifelong {
    /// A cell with every robot parked at its start station and `missions` to come.
    pub fn new(cell: Cell, missions: Vec<Mission>) -> Lifelong {
        let robots = (0..cell.vehicles.len())
            .map(|i| {
                let path = parked_path(&cell, cell.starts[i]);
                RobotPlan {
                    motion: Motion::resting(path.length()),
                    path,
                    station: cell.starts[i],
                    mission: None,
                    free_since: 0.0,
                }
            })
            .collect();
        let missions = missions
            .into_iter()
            .map(|mission| MissionRecord {
                mission,
                ready: None,
                dispatched: None,
                arrived: None,
                free_drive: 0.0,
                waited: None,
                drives: 0,
                revision: 0,
            })
            .collect();
        Lifelong {
            cell,
            robots,
            missions,
            revision: 0,
            undo: None,
        }
    }

    /// The first schedule: every robot parked, as revision 1.
    pub fn first(&mut self) -> Result<Revision, RevisionError> {
        let m = self.robots.len();
        let schedule = self.schedule(&self.robots, 1)?;
        self.revision = 1;
        Ok(Revision {
            number: 1,
            handover: 0.0,
            from: vec![0.0; m],
            changed: vec![false; m],
            schedule,
        })
    }

    /// True when every mission has arrived.
    pub fn done(&self) -> bool {
        self.missions.iter().all(|r| r.arrived.is_some())
    }

    /// Takes in what the snapshot shows: arrivals end missions.
    pub fn observe(&mut self, snap: &Snapshot) {
        for (i, r) in self.robots.iter_mut().enumerate() {
            // (At its end in an older revision is where the mission started.)
            let seen = snap.arrived.get(i).copied().unwrap_or(false);
            if let (Some(k), true) = (r.mission, seen) {
                if self.missions[k].revision > snap.revision {
                    continue;
                }
                self.missions[k].arrived = Some(snap.now);
                r.mission = None;
                r.free_since = snap.now;
            }
        }
    }

    /// The missions that can start at the snapshot: for each idle robot its first mission
    /// posted by now, when its station is free or its occupant leaves in the same revision
    /// (else it waits, with the reason noted); no two to one station.
    fn dispatchable(&mut self, snap: &Snapshot) -> Vec<usize> {
        let m = self.robots.len();
        // (robot, mission) of every idle robot with a mission posted.
        let mut wanted: Vec<(usize, usize)> = Vec::new();
        for i in 0..m {
            if self.robots[i].mission.is_some() || !snap.arrived.get(i).copied().unwrap_or(false) {
                continue;
            }
            let Some(k) = self.missions.iter().position(|r| {
                r.mission.robot == i && r.dispatched.is_none() && r.mission.at <= snap.now
            }) else {
                continue;
            };
            let ready = self.missions[k].mission.at.max(self.robots[i].free_since);
            self.missions[k].ready.get_or_insert(ready);
            if self.missions[k].mission.to == self.robots[i].station {
                // Already there: done at once.
                self.missions[k].dispatched = Some(snap.now);
                self.missions[k].arrived = Some(snap.now);
                continue;
            }
            wanted.push((i, k));
        }
        // Keep those whose station is free or left by another kept one, no station twice:
        // where two are sent to one station, the one that lets most start (the earliest
        // posted among equals).
        wanted.sort_by(|a, b| {
            self.missions[a.1]
                .mission
                .at
                .total_cmp(&self.missions[b.1].mission.at)
        });
        let to_of = |k: usize| self.missions[k].mission.to;
        let mut keep = vec![true; wanted.len()];
        for a in 0..wanted.len() {
            if !keep[a] {
                continue;
            }
            let rivals: Vec<usize> = (a..wanted.len())
                .filter(|&b| keep[b] && to_of(wanted[b].1) == to_of(wanted[a].1))
                .collect();
            if rivals.len() < 2 {
                continue;
            }
            let best = rivals
                .iter()
                .copied()
                .max_by_key(|&c| {
                    let mut trial = keep.clone();
                    for &r in &rivals {
                        trial[r] = r == c;
                    }
                    let n = self
                        .feasible(&wanted, &mut trial)
                        .iter()
                        .filter(|&&k| k)
                        .count();
                    // More kept first; among equals the earliest posted.
                    (n, usize::MAX - c)
                })
                .unwrap_or(a);
            for &r in &rivals {
                keep[r] = r == best;
            }
        }
        let keep = self.feasible(&wanted, &mut keep.clone());
        for (n, &(i, k)) in wanted.iter().enumerate() {
            if keep[n] || self.missions[k].waited.is_some() {
                continue;
            }
            let to = self.missions[k].mission.to;
            let cell = &self.cell;
            let why = match (0..m).find(|&j| j != i && self.robots[j].station == to) {
                Some(j) if self.robots[j].mission.is_some() => {
                    format!("it is {}'s destination", cell.vehicles[j].name)
                }
                Some(j) => format!("{} is parked there", cell.vehicles[j].name),
                None => "another robot is sent there first".to_string(),
            };
            self.missions[k].waited = Some(format!(
                "mission {} ({} to {}) waits at {:.1} s: {why}",
                self.missions[k].mission.index,
                cell.vehicles[i].name,
                cell.map.nodes[to].name,
                snap.now
            ));
        }
        wanted
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(&(_, k), _)| k)
            .collect()
    }

    /// Which of `wanted` (robot, mission) can start together, starting from `keep`: those
    /// whose station no robot occupies but one that starts too (repeatedly dropping the
    /// others).
    fn feasible(&self, wanted: &[(usize, usize)], keep: &mut [bool]) -> Vec<bool> {
        loop {
            let mut changed = false;
            for a in 0..wanted.len() {
                if !keep[a] {
                    continue;
                }
                let (i, k) = wanted[a];
                let to = self.missions[k].mission.to;
                let blocked = (0..self.robots.len()).any(|j| {
                    j != i
                        && self.robots[j].station == to
                        && !wanted
                            .iter()
                            .zip(keep.iter())
                            .any(|(&(r, _), &kept)| kept && r == j)
                });
                if blocked {
                    keep[a] = false;
                    changed = true;
                }
            }
            if !changed {
                return keep.to_vec();
            }
        }
    }

    /// The next revision at the snapshot, taking over at `handover` (run time): `None`
    /// when no mission can start; an error when the revision fails its check (nothing
    /// changes then).
    pub fn revise(
        &mut self,
        snap: &Snapshot,
        handover: f64,
    ) -> Option<Result<Revision, RevisionError>> {
        self.observe(snap);
        if snap.standing.iter().any(|&x| x) {
            return None;
        }
        let starting = self.dispatchable(snap);
        if starting.is_empty() {
            return None;
        }
        let m = self.robots.len();
        let ahead = (handover - snap.now).max(0.0);
        // Each robot's plan time at the handover, predicted; the revision's time 0 is the
        // earliest of those still moving in their plans (the others rest, whatever their
        // plan time), so that no robot's plan time is before the revision's start and the
        // robots keep the timing between them that their plans have: who is behind stays
        // behind, and the executor's passing orders keep them apart.
        let predicted: Vec<f64> = (0..m)
            .map(|i| snap.tau[i] + if snap.advancing[i] { ahead } else { 0.0 })
            .collect();
        let origin = (0..m)
            .filter(|&i| predicted[i] < self.robots[i].motion.end_time)
            .map(|i| predicted[i])
            .fold(f64::INFINITY, f64::min);
        let origin = if origin.is_finite() { origin } else { 0.0 };
        let from = vec![origin; m];
        let mut next: Vec<RobotPlan> = self
            .robots
            .iter()
            .map(|r| RobotPlan {
                motion: r.motion.shifted(origin),
                ..r.clone()
            })
            .collect();
        let mut changed = vec![false; m];
        // Every starting robot's path, and a first motion: its drive alone from the
        // handover (what those planned before it see of it, until it is planned).
        let mut pivots = vec![0.0; m];
        for &k in &starting {
            let i = self.missions[k].mission.robot;
            let to = self.missions[k].mission.to;
            let measured = snap.heading.get(i).copied().filter(|h| h.is_finite());
            let (path, pivot_end) = match self.mission_path(i, &next[i], to, measured) {
                Ok(p) => p,
                Err(e) => return Some(Err(e)),
            };
            let drive = self.drive(i);
            self.missions[k].free_drive =
                drive.duration(pivot_end) + drive.duration(path.length() - pivot_end);
            let mut legs = Vec::new();
            if pivot_end > 0.0 {
                legs.push((pivot_end, 0.0));
            }
            legs.push((path.length(), 0.0));
            next[i] = RobotPlan {
                motion: Motion::drives(0.0, 0.0, &legs, &drive),
                path,
                station: to,
                mission: Some(k),
                free_since: next[i].free_since,
            };
            pivots[i] = pivot_end;
            changed[i] = true;
        }
        // Each planned around all the others, twice over: the second pass sees the motions
        // the first one chose for those planned after it.
        let mut drives = vec![0usize; starting.len()];
        for _pass in 0..2 {
            for (n, &k) in starting.iter().enumerate() {
                let i = self.missions[k].mission.robot;
                let p = self.plan_one(&next, i, pivots[i]);
                drives[n] += p.drives;
                next[i].motion = p.motion;
            }
        }
        let number = self.revision + 1;
        let schedule = match self.schedule(&next, number) {
            Ok(s) => s,
            Err(e) => return Some(Err(e)),
        };
        self.undo = Some(Undo {
            robots: self.robots.clone(),
            revision: self.revision,
            missions: starting
                .iter()
                .map(|&k| (k, self.missions[k].clone()))
                .collect(),
        });
        for (&k, d) in starting.iter().zip(drives) {
            self.missions[k].dispatched = Some(handover);
            self.missions[k].drives = d;
            self.missions[k].revision = number;
        }
        self.robots = next;
        self.revision = number;
        Some(Ok(Revision {
            number,
            handover,
            from,
            changed,
            schedule,
        }))
    }

    /// Withdraws revision `rev`, the last one made, when it cannot be handed over (its
    /// executor refused it): the plans before it are the current ones again and its
    /// missions wait to be dispatched anew.
    pub fn withdraw(&mut self, rev: &Revision) {
        if rev.number != self.revision {
            return;
        }
        if let Some(u) = self.undo.take() {
            self.robots = u.robots;
            self.revision = u.revision;
            for (k, r) in u.missions {
                self.missions[k] = r;
            }
        }
    }

    /// Robot `i`'s motion along its (new) path in `robots`, planned around every other
    /// robot's motion there.
    fn plan_one(&self, robots: &[RobotPlan], i: usize, pivot_end: f64) -> plan::Plan {
        let others: Vec<plan::Other> = (0..robots.len())
            .filter(|&j| j != i)
            .map(|j| plan::Other {
                path: &robots[j].path,
                footprint: &self.cell.vehicles[j].footprint,
                motion: &robots[j].motion,
            })
            .collect();
        let me = plan::Planned {
            path: &robots[i].path,
            footprint: &self.cell.vehicles[i].footprint,
            drive: self.drive(i),
            pivot_end,
        };
        plan::plan(
            &me,
            &others,
            0.0,
            self.cell.params.planning_margin(),
            self.cell.params.step,
        )
    }

    /// Robot `i`'s drive limits.
    pub fn drive(&self, i: usize) -> Drive {
        let v = &self.cell.vehicles[i];
        Drive {
            max_speed: v.max_speed,
            accel: v.max_accel.unwrap_or(f64::INFINITY),
            decel: v.max_decel.unwrap_or(f64::INFINITY),
        }
    }

    /// The path of a mission to `to` for robot `i`, parked at the end of `r.path` facing
    /// `measured` (or the way the path arrived): a turn on the spot to the route's heading
    /// (when it needs one; its radius the robot's top speed over [`PIVOT_TURN_RATE`], or
    /// its footprint's radius if larger), then the route; and where the turn ends.
    fn mission_path(
        &self,
        i: usize,
        r: &RobotPlan,
        to: usize,
        measured: Option<f64>,
    ) -> Result<(Path, f64), RevisionError> {
        let map = &self.cell.map;
        let route = map
            .route(r.station, to)
            .map_err(|e| RevisionError::Route(e.to_string()))?;
        let arrival = r.path.pose(r.path.length());
        let facing = measured.unwrap_or(arrival.heading);
        let turn = wrap_angle(route.start_heading() - facing);
        let mut b = PathBuilder::new(arrival.position, facing);
        let mut pivot_end = 0.0;
        if turn.abs() > 1e-6 {
            let v = &self.cell.vehicles[i];
            let radius = v.footprint.radius().max(v.max_speed / PIVOT_TURN_RATE);
            b = b.pivot(radius, turn).map_err(RevisionError::Path)?;
            pivot_end = radius * turn.abs();
        }
        for seg in route.path.segments() {
            b = match *seg {
                Segment::Line { length, .. } => b.line(length),
                Segment::Arc { radius, turn, .. } => b.arc(radius, turn),
                Segment::Pivot { radius, turn, .. } => b.pivot(radius, turn),
            }
            .map_err(RevisionError::Path)?;
        }
        Ok((b.build().map_err(RevisionError::Path)?, pivot_end))
    }
}

/// The path a robot parked at `station` is seen to have come by: the first lane that
/// reaches it, straight, the robot at its end.
fn parked_path(cell: &Cell, station: usize) -> Path {
    let map = &cell.map;
    // The map's check found a lane into every station.
    let lane = map
        .lanes
        .iter()
        .find(|l| l.to == station)
        .expect("a lane reaches every station");
    Path::from_waypoints(&[map.nodes[lane.from].at, map.nodes[station].at], 0.0)
        .expect("a lane has a length")
}
