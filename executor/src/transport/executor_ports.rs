//! The executor's end: the setpoint blackboard of its run, the fleet's executor role, the
//! robots' feedback and the fleet's alarm.

use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::prelude::*;
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Setpoint};

use super::board::{board_name, Board, EntryMut};
use super::errors::port;
use super::{
    alarm_service, newest_from, node, publisher, service_name, subscriber, Pub, Sub,
    TransportError, MAX_NODES, STATUS_KEY,
};

/// A run identifier: random, never 0.
fn new_run_id() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0),
    );
    h.write_u32(std::process::id());
    h.finish().max(1)
}

/// The executor's ports. (Fields drop in order: entries before their writer and service.)
pub struct ExecutorPorts {
    setpoints: Vec<EntryMut<Setpoint>>,
    status: EntryMut<ExecutorStatus>,
    _writer: iceoryx2::port::writer::Writer<ipc::Service, u64>,
    _board: Board,
    _lock: Pub<u64>,
    feedback: Vec<Sub<Feedback>>,
    /// Each robot's declared body, and the newest seen.
    bodies: Vec<(
        Sub<paracord_shared::body::Body>,
        Option<paracord_shared::body::Body>,
    )>,
    /// The publisher each robot's reports of this run came from first.
    sources: Vec<Option<UniquePublisherId>>,
    /// Robots whose reports came from a second publisher during this run.
    replaced: Vec<bool>,
    alarm: iceoryx2::port::listener::Listener<ipc::Service>,
    _alarm_service: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    _node: Node<ipc::Service>,
    run_id: u64,
    schedule_id: u64,
    /// Sends that failed, counted, never waited for (always 0 with a blackboard).
    pub failed_sends: u64,
}

/// The setpoint blackboard of `fleet`'s run `run_id` for `robots` robots, and its writer.
fn setpoint_board(
    node: &Node<ipc::Service>,
    fleet: &str,
    robots: usize,
    run_id: u64,
) -> Result<(Board, iceoryx2::port::writer::Writer<ipc::Service, u64>), TransportError> {
    let name = board_name(fleet, run_id)?;
    let mut creator = node
        .service_builder(&name)
        .blackboard_creator::<u64>()
        .max_readers(MAX_NODES)
        .max_nodes(MAX_NODES);
    for i in 0..robots {
        creator = creator.add::<Setpoint>(i as u64, Setpoint::hold(i as u32));
    }
    let board = creator
        .add::<ExecutorStatus>(STATUS_KEY, ExecutorStatus::initial(robots as u32))
        .create()
        .map_err(|e| TransportError::CreateService {
            service: name.to_string(),
            source: e.into(),
        })?;
    let writer = board
        .writer_builder()
        .create()
        .map_err(port("cannot write the setpoint blackboard"))?;
    Ok((board, writer))
}

impl ExecutorPorts {
    /// Opens the setpoint blackboard (creating it, or taking it over from a dead executor)
    /// and the feedback services of `fleet` for `robots`, for a run of the schedule whose
    /// [`paracord_shared::wire::digest`] is `schedule_id`, with a new random run
    /// identifier. Fails when another executor of the fleet is running.
    pub fn open(
        fleet: &str,
        robots: &[&str],
        schedule_id: u64,
    ) -> Result<ExecutorPorts, TransportError> {
        let node = node(fleet, &format!("paracord-exec-{fleet}"))?;
        // The fleet's executor role: one publisher, never sending, held while this lives.
        let lock = publisher::<u64>(
            &node,
            &service_name(fleet, "executor")?,
            &format!("the executor of fleet {fleet}"),
        )?;
        let run_id = new_run_id();
        let (board, writer) = setpoint_board(&node, fleet, robots.len(), run_id)?;
        let mut setpoints = Vec::with_capacity(robots.len());
        for i in 0..robots.len() {
            let entry = writer
                .entry::<Setpoint>(&(i as u64))
                .map_err(port("cannot write a setpoint entry"))?;
            // Before the first cycle: hold, but tell the drivers whose run this is.
            let mut hold = Setpoint::hold(i as u32);
            hold.run_id = run_id;
            hold.schedule_id = schedule_id;
            entry.update_with_copy(hold);
            setpoints.push(entry);
        }
        let status = writer
            .entry::<ExecutorStatus>(&STATUS_KEY)
            .map_err(port("cannot write the status entry"))?;
        let mut initial = ExecutorStatus::initial(robots.len() as u32);
        initial.run_id = run_id;
        status.update_with_copy(initial);
        let mut feedback = Vec::with_capacity(robots.len());
        for r in robots {
            feedback.push(subscriber::<Feedback>(
                &node,
                &service_name(fleet, &format!("{r}/feedback"))?,
            )?);
        }
        let mut bodies = Vec::with_capacity(robots.len());
        for r in robots {
            let sub = subscriber::<paracord_shared::body::Body>(
                &node,
                &service_name(fleet, &format!("{r}/body"))?,
            )?;
            bodies.push((sub, None));
        }
        let alarm_service = alarm_service(&node, fleet)?;
        let alarm = alarm_service
            .listener_builder()
            .create()
            .map_err(port("cannot listen for the fleet's alarms"))?;
        Ok(ExecutorPorts {
            setpoints,
            status,
            _writer: writer,
            _board: board,
            _lock: lock,
            sources: vec![None; robots.len()],
            replaced: vec![false; robots.len()],
            feedback,
            bodies,
            alarm,
            _alarm_service: alarm_service,
            _node: node,
            run_id,
            schedule_id,
            failed_sends: 0,
        })
    }

    /// This run's identifier.
    pub fn run_id(&self) -> u64 {
        self.run_id
    }

    /// Marks the start of the run proper (after waiting for the drivers): from here on a
    /// robot's reports must keep coming from the publisher of its first report. A driver
    /// restarted while the executor was still waiting is not a replacement.
    pub fn begin_run(&mut self) {
        self.sources.iter_mut().for_each(|s| *s = None);
        self.replaced.iter_mut().for_each(|r| *r = false);
    }

    /// The alarm listener's file descriptor: readable while an alarm is pending.
    pub fn alarm_fd(&self) -> std::os::fd::RawFd {
        // SAFETY: the descriptor stays open as long as the listener, which `self` owns; it
        // is only waited on, never closed or read through this copy.
        unsafe { self.alarm.file_descriptor().native_handle() }
    }

    /// Consumes every pending alarm; true when there was at least one.
    pub fn take_alarms(&mut self) -> bool {
        matches!(self.alarm.try_wait(|_| {}), Ok(n) if n > 0)
    }

    /// The body each robot's driver declared (`None`: not heard yet), the newest of each.
    pub fn read_bodies(&mut self, out: &mut [Option<paracord_shared::body::Body>]) {
        for (o, (sub, newest)) in out.iter_mut().zip(self.bodies.iter_mut()) {
            if let Some(b) = super::newest(sub) {
                *newest = Some(b);
            }
            *o = *newest;
        }
    }

    /// The newest feedback of each robot about this run since the last call (`None`:
    /// nothing new). Reports of another run (a driver that has not joined yet) do not
    /// count; a report from another publisher than this run's first is marked
    /// [`DriverStatus::Replaced`], and so is every later report of that robot.
    pub fn read_feedback(&mut self, out: &mut [Option<Feedback>]) {
        for (i, (o, sub)) in out.iter_mut().zip(&self.feedback).enumerate() {
            *o = match newest_from(sub) {
                Some((mut fb, source)) if fb.run_id == self.run_id => {
                    match self.sources[i] {
                        None => self.sources[i] = Some(source),
                        Some(first) if first != source => self.replaced[i] = true,
                        Some(_) => {}
                    }
                    if self.replaced[i] {
                        fb.status = DriverStatus::Replaced as u32;
                    }
                    Some(fb)
                }
                _ => None,
            };
        }
    }

    /// Writes one setpoint per robot, stamped `send_time_ns` and with this run's and the
    /// schedule's identifiers, and the status.
    pub fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64) {
        for (entry, sp) in self.setpoints.iter().zip(setpoints) {
            let mut sp = *sp;
            sp.send_time_ns = send_time_ns;
            sp.run_id = self.run_id;
            sp.schedule_id = self.schedule_id;
            entry.update_with_copy(sp);
        }
        let mut status = *status;
        status.run_id = self.run_id;
        self.status.update_with_copy(status);
    }
}

impl crate::link::ExecutorLink for ExecutorPorts {
    fn read_feedback(&mut self, out: &mut [Option<Feedback>]) {
        ExecutorPorts::read_feedback(self, out)
    }

    fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64) {
        ExecutorPorts::send(self, setpoints, status, send_time_ns)
    }

    fn alarm_fd(&self) -> Option<std::os::fd::RawFd> {
        Some(ExecutorPorts::alarm_fd(self))
    }

    fn take_alarms(&mut self) -> bool {
        ExecutorPorts::take_alarms(self)
    }
}
