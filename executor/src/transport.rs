//! The only module that knows about IPC: iceoryx2 services of a fleet and their ports.
//!
//! Services of fleet `F` (robot names `R`):
//! - `paracord/F/schedule`: the encoded schedule (`[u8]` slice) with history 1, so an
//!   executor or driver started later still receives it;
//! - `paracord/F/executor`: held by the running executor (one publisher, never sending):
//!   the fleet's executor role;
//! - `paracord/F/setpoints/RUN`: a blackboard created by the executor for its run `RUN`
//!   (16 hex digits), key `i` holding robot i's newest [`Setpoint`] and key
//!   [`STATUS_KEY`] the executor's [`ExecutorStatus`]. Readers find it by listing the
//!   fleet's services;
//! - `paracord/F/R/feedback`: driver to executor, [`Feedback`] (publish-subscribe);
//! - `paracord/F/alarm`: an event service. A driver notifies it (event id: its robot
//!   index) when its reports turn to a fault, right after publishing that feedback, and the
//!   executor's loop, waiting on the listener's file descriptor as well as its deadline,
//!   reads the feedback and holds the fleet at once instead of at its next cycle.
//!
//! **One writer per role.** Each robot's feedback service admits one publisher, the
//! schedule service one publisher, and the blackboard has one writer by construction: a
//! second driver of a robot, a second `paracord publish` or a second executor of the fleet
//! is refused, and the error names the process holding the role. A service created by
//! someone else with room for more publishers is refused too. Every executor run has a
//! random run identifier; its setpoints carry it and the schedule's
//! [`paracord_shared::wire::digest`]. A driver obeys only setpoints of the schedule it
//! connected to, and reports the run it follows; the executor counts only reports of its
//! own run, and marks a robot's report [`DriverStatus::Replaced`] when it comes from
//! another publisher than the run started with (the fleet then holds).
//!
//! **After an executor crash** the drivers' watchdogs stop the robots. The next executor
//! removes the dead one's resources and creates the blackboard of its own run; each driver
//! that has had no new setpoint for [`REJOIN_QUIET`] looks for it (every [`SCAN_PERIOD`])
//! and joins the new run, letting the dead run's blackboard go, so no driver has to be
//! restarted.
//!
//! Every node is built from [`crate::isolation::config`]: the fleet's own directory and
//! prefix, never a configuration file.
//!
//! Setpoints and status go through a blackboard because iceoryx2 0.10's publisher
//! allocates a small reference count for every loaned sample, while a blackboard update
//! copies into shared memory without touching the heap: the executor's loop stays
//! allocation-free. A driver reads the newest setpoint; a new sequence number tells it that
//! the executor is alive. Receiving feedback drains a subscriber (safe overflow, no
//! allocation) and keeps the newest sample.

use std::fmt;
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use paracord_shared::msg::{DriverStatus, ExecutorStatus, Feedback, Setpoint};

use crate::isolation;

/// A failure of the IPC layer, with what was being done.
#[derive(Debug, Clone, PartialEq)]
pub struct TransportError(pub String);

impl fmt::Display for TransportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TransportError {}

fn err<E: fmt::Debug>(what: &str) -> impl FnOnce(E) -> TransportError + '_ {
    move |e| TransportError(format!("{what}: {e:?}"))
}

/// Subscribers per service (the executor, a monitor, tests).
const MAX_SUBSCRIBERS: usize = 8;
/// Nodes per service: the executor, every driver, monitors.
const MAX_NODES: usize = 48;

fn service_name(fleet: &str, tail: &str) -> Result<ServiceName, TransportError> {
    let name = format!("paracord/{fleet}/{tail}");
    ServiceName::new(&name).map_err(err(&format!("invalid service name {name:?}")))
}

static CONFIGS: std::sync::Mutex<Vec<(String, Config)>> = std::sync::Mutex::new(Vec::new());

/// The fleet's iceoryx2 configuration, prepared and checked by [`isolation::config`]. Every
/// node is created with a fresh check ([`node`]); listing and cleaning (drivers look for a
/// new executor every [`SCAN_PERIOD`] while they have none, and one process may drive many
/// robots) reuse the process's last checked one.
fn fleet_config(fleet: &str) -> Result<Config, TransportError> {
    if let Some((_, c)) = CONFIGS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(f, _)| f == fleet)
    {
        return Ok(c.clone());
    }
    checked_config(fleet)
}

/// [`isolation::config`], remembered for [`fleet_config`].
fn checked_config(fleet: &str) -> Result<Config, TransportError> {
    let config = isolation::config(fleet).map_err(|e| TransportError(e.to_string()))?;
    let mut cache = CONFIGS.lock().unwrap_or_else(|e| e.into_inner());
    cache.retain(|(f, _)| f != fleet);
    cache.push((fleet.to_string(), config.clone()));
    Ok(config)
}

/// Creates a node of `fleet` named `name` that leaves signal handling to the process,
/// with the fleet's own directory and prefix ([`crate::isolation`]).
pub fn node(fleet: &str, name: &str) -> Result<Node<ipc::Service>, TransportError> {
    set_log_level_from_env_or(LogLevel::Error);
    let config = checked_config(fleet)?;
    let node_name = NodeName::new(name).map_err(err("invalid node name"))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(err("cannot create an iceoryx2 node"))?;
    // The node created the global management file if it was the first: close it.
    isolation::guard_shared_memory(fleet).map_err(|e| TransportError(e.to_string()))?;
    Ok(node)
}

/// The process that created the node `id`, for error messages.
fn holder(id: &iceoryx2::identifiers::UniqueNodeId) -> String {
    match id.pid::<ipc::Service>() {
        Ok(pid) => format!("process {}", pid.value()),
        Err(_) => "another process".to_string(),
    }
}

/// Removes what crashed processes of `fleet` left in shared memory; returns how many dead
/// nodes.
pub fn clean_stale_resources(fleet: &str) -> usize {
    set_log_level_from_env_or(LogLevel::Error);
    let Ok(config) = fleet_config(fleet) else {
        return 0;
    };
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let n = dead.len();
    for view in dead {
        let _ = view.try_remove_stale_resources();
    }
    n
}

/// [`clean_stale_resources`] for every fleet of this user (every directory under
/// [`isolation::base_dir`]); returns how many dead nodes.
pub fn clean_all_stale_resources() -> usize {
    isolation::fleets()
        .iter()
        .map(|fleet| clean_stale_resources(fleet))
        .sum()
}

/// Removes everything `fleet` has in shared memory and its directory, once no process of
/// it runs (dead ones' resources first); true when removed, false when a process of the
/// fleet is still alive (nothing is removed then). For runs that made up a fleet of their
/// own (`paracord demo`, `paracord hil`, tests).
pub fn remove_fleet(fleet: &str) -> Result<bool, TransportError> {
    clean_stale_resources(fleet);
    let config = fleet_config(fleet)?;
    let mut alive = false;
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if !matches!(state, NodeState::Dead(_)) {
            alive = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    if alive {
        return Ok(false);
    }
    isolation::remove_fleet_files(fleet).map_err(|e| TransportError(e.to_string()))?;
    Ok(true)
}

type Pub<T> = Publisher<ipc::Service, T, ()>;
type Sub<T> = Subscriber<ipc::Service, T, ()>;

fn open_pubsub<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<PubSubFactory<ipc::Service, T, ()>, TransportError> {
    let factory = node
        .service_builder(name)
        .publish_subscribe::<T>()
        .max_publishers(1)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(err(&format!("cannot open the service {}", name.as_str())))?;
    one_publisher(&factory, name)?;
    Ok(factory)
}

/// Refuses a service that admits more than one publisher (created by something that is
/// not paracord).
fn one_publisher<T: std::fmt::Debug + IceoryxSend + ?Sized + 'static>(
    factory: &PubSubFactory<ipc::Service, T, ()>,
    name: &ServiceName,
) -> Result<(), TransportError> {
    let n = factory.static_config().max_publishers();
    if n != 1 {
        return Err(TransportError(format!(
            "{} was created by another program with room for {n} publishers; paracord admits one: stop that program",
            name.as_str()
        )));
    }
    Ok(())
}

/// Who publishes on `factory` now, for error messages.
fn publisher_holder<T: std::fmt::Debug + IceoryxSend + ?Sized + 'static>(
    factory: &PubSubFactory<ipc::Service, T, ()>,
) -> String {
    let mut who = "another process".to_string();
    factory.dynamic_config().list_publishers(|p| {
        who = holder(&p.node_id);
        CallbackProgression::Stop
    });
    who
}

fn publisher<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    role: &str,
) -> Result<Pub<T>, TransportError> {
    let factory = open_pubsub::<T>(node, name)?;
    factory
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(|e| {
            TransportError(format!(
                "cannot publish on {} ({e:?}): {role} is already held by {}; stop it first",
                name.as_str(),
                publisher_holder(&factory)
            ))
        })
}

fn subscriber<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<Sub<T>, TransportError> {
    open_pubsub::<T>(node, name)?
        .subscriber_builder()
        .buffer_size(4)
        .create()
        .map_err(err(&format!("cannot subscribe to {}", name.as_str())))
}

/// Drains `sub` and returns the newest sample.
fn newest<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(sub: &Sub<T>) -> Option<T> {
    newest_from(sub).map(|(value, _)| value)
}

/// Drains `sub` and returns the newest sample and the publisher that sent it.
fn newest_from<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    sub: &Sub<T>,
) -> Option<(T, UniquePublisherId)> {
    let mut last = None;
    while let Ok(Some(sample)) = sub.receive() {
        last = Some((*sample.payload(), sample.header().publisher_id()));
    }
    last
}

/// How long a driver must have had no new setpoint before it joins another executor's
/// run (a new executor after a crash), s: its watchdog has stopped the robot by then.
pub const REJOIN_QUIET: f64 = 0.5;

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

/// The fleet's alarm event service (the same settings on every side, so any side may
/// create it).
fn alarm_service(
    node: &Node<ipc::Service>,
    fleet: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, TransportError> {
    let name = service_name(fleet, "alarm")?;
    node.service_builder(&name)
        .event()
        .max_notifiers(MAX_NODES)
        .max_listeners(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .event_id_max_value(paracord_shared::MAX_ROBOTS)
        .open_or_create()
        .map_err(err(&format!("cannot open the service {}", name.as_str())))
}

fn send<T: std::fmt::Debug + ZeroCopySend + 'static>(publisher: &Pub<T>, value: T) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(value).send().is_ok(),
        Err(_) => false,
    }
}

/// Blackboard key of the executor's status (robots use keys 0 to m - 1).
pub const STATUS_KEY: u64 = u64::MAX;

type Board = iceoryx2::service::port_factory::blackboard::PortFactory<ipc::Service, u64>;
type EntryMut<T> = iceoryx2::port::writer::EntryHandleMut<ipc::Service, u64, T>;
type Entry<T> = iceoryx2::port::reader::EntryHandle<ipc::Service, u64, T>;

/// The executor's ports. (Fields drop in order: entries before their writer and service.)
pub struct ExecutorPorts {
    setpoints: Vec<EntryMut<Setpoint>>,
    status: EntryMut<ExecutorStatus>,
    _writer: iceoryx2::port::writer::Writer<ipc::Service, u64>,
    _board: Board,
    _lock: Pub<u64>,
    feedback: Vec<Sub<Feedback>>,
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
        .map_err(err(&format!("cannot create {}", name.as_str())))?;
    let writer = board
        .writer_builder()
        .create()
        .map_err(err("cannot write the setpoint blackboard"))?;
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
                .map_err(err("cannot write a setpoint entry"))?;
            // Before the first cycle: hold, but tell the drivers whose run this is.
            let mut hold = Setpoint::hold(i as u32);
            hold.run_id = run_id;
            hold.schedule_id = schedule_id;
            entry.update_with_copy(hold);
            setpoints.push(entry);
        }
        let status = writer
            .entry::<ExecutorStatus>(&STATUS_KEY)
            .map_err(err("cannot write the status entry"))?;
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
        let alarm_service = alarm_service(&node, fleet)?;
        let alarm = alarm_service
            .listener_builder()
            .create()
            .map_err(err("cannot listen for the fleet's alarms"))?;
        Ok(ExecutorPorts {
            setpoints,
            status,
            _writer: writer,
            _board: board,
            _lock: lock,
            sources: vec![None; robots.len()],
            replaced: vec![false; robots.len()],
            feedback,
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

/// The name of the setpoint blackboard of `fleet`'s run `run_id` (one per run, so that a
/// new executor never needs the blackboard of a dead one).
fn board_name(fleet: &str, run_id: u64) -> Result<ServiceName, TransportError> {
    service_name(fleet, &format!("setpoints/{run_id:016x}"))
}

/// The names of `fleet`'s setpoint blackboards still in shared memory, after removing what
/// dead processes left (a dead executor's writer counts until then). One scan per fleet
/// and [`SCAN_PERIOD`] serves every reader of the process.
fn scan_boards(fleet: &str) -> Vec<String> {
    type Scans = Vec<(String, Instant, Vec<String>)>;
    static SCANS: std::sync::Mutex<Scans> = std::sync::Mutex::new(Vec::new());
    let mut scans = SCANS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, at, names)) = scans.iter().find(|(f, _, _)| f == fleet) {
        if at.elapsed().as_secs_f64() < SCAN_PERIOD {
            return names.clone();
        }
    }
    clean_stale_resources(fleet);
    let names = boards(fleet);
    scans.retain(|(f, _, _)| f != fleet);
    scans.push((fleet.to_string(), Instant::now(), names.clone()));
    names
}

/// The names of `fleet`'s setpoint blackboards still in shared memory.
fn boards(fleet: &str) -> Vec<String> {
    let Ok(config) = fleet_config(fleet) else {
        return Vec::new();
    };
    let prefix = format!("paracord/{fleet}/setpoints/");
    let mut out = Vec::new();
    let _ = ipc::Service::list(&config, |details| {
        let name = details.static_details.name().as_str();
        if name.starts_with(&prefix) {
            out.push(name.to_string());
        }
        CallbackProgression::Continue
    });
    out
}

/// Opens the setpoint blackboard `name` for reading.
fn open_board(
    node: &Node<ipc::Service>,
    name: &str,
) -> Option<(Board, iceoryx2::port::reader::Reader<ipc::Service, u64>)> {
    let name = ServiceName::new(name).ok()?;
    let board = node
        .service_builder(&name)
        .blackboard_opener::<u64>()
        .max_readers(MAX_NODES)
        .max_nodes(MAX_NODES)
        .open()
        .ok()?;
    let reader = board.reader_builder().create().ok()?;
    Some((board, reader))
}

/// How often a reader that has lost its executor looks for another, s.
pub const SCAN_PERIOD: f64 = 0.1;

/// Reads one entry of the fleet's setpoint blackboard: the one of the running executor,
/// found when it appears, and another one's when that executor is gone.
struct BoardEntry<T: Copy + ZeroCopySend + 'static> {
    entry: Option<Entry<T>>,
    reader: Option<iceoryx2::port::reader::Reader<ipc::Service, u64>>,
    board: Option<Board>,
    /// The blackboard read.
    name: Option<String>,
    key: u64,
    last_scan: Option<Instant>,
}

impl<T: Copy + ZeroCopySend + std::fmt::Debug + 'static> BoardEntry<T> {
    fn new(key: u64) -> Self {
        BoardEntry {
            entry: None,
            reader: None,
            board: None,
            name: None,
            key,
            last_scan: None,
        }
    }

    /// The entry's value, looking for a blackboard when none is read.
    fn get(&mut self, node: &Node<ipc::Service>, fleet: &str) -> Option<T> {
        if self.entry.is_none() {
            self.look_for_another(node, fleet);
        }
        self.entry.as_ref().map(|e| *e.get())
    }

    fn release(&mut self) {
        // The entry before its reader, the reader before the service.
        self.entry = None;
        self.reader = None;
        self.board = None;
        self.name = None;
    }

    /// Switches to a blackboard with a live writer other than the one read (looking at
    /// most every [`SCAN_PERIOD`]); lets the one read go when its writer is gone, so that
    /// it can be removed. True when it switched.
    fn look_for_another(&mut self, node: &Node<ipc::Service>, fleet: &str) -> bool {
        if self
            .last_scan
            .is_some_and(|t| t.elapsed().as_secs_f64() < SCAN_PERIOD)
        {
            return false;
        }
        self.last_scan = Some(Instant::now());
        let names = scan_boards(fleet);
        if self
            .board
            .as_ref()
            .is_some_and(|b| b.dynamic_config().number_of_writers() == 0)
        {
            self.release();
        }
        for name in names {
            if self.name.as_deref() == Some(name.as_str()) {
                continue;
            }
            let Some((board, reader)) = open_board(node, &name) else {
                continue;
            };
            if board.dynamic_config().number_of_writers() == 0 {
                continue;
            }
            let Ok(entry) = reader.entry::<T>(&self.key) else {
                continue;
            };
            self.release();
            self.entry = Some(entry);
            self.reader = Some(reader);
            self.board = Some(board);
            self.name = Some(name);
            return true;
        }
        false
    }
}

impl<T: Copy + ZeroCopySend + 'static> Drop for BoardEntry<T> {
    fn drop(&mut self) {
        self.entry = None;
        self.reader = None;
        self.board = None;
    }
}

/// A driver's ports (see [`crate::driver::Driver`] for the API drivers use).
pub struct DriverPorts {
    setpoint: BoardEntry<Setpoint>,
    last_seq: Option<u64>,
    /// The run whose setpoints this driver follows.
    run: Option<u64>,
    /// When the last new setpoint of that run arrived.
    last_new: Option<Instant>,
    schedule_id: u64,
    feedback: Pub<Feedback>,
    alarm: iceoryx2::port::notifier::Notifier<ipc::Service>,
    _alarm_service: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    faulted: std::cell::Cell<crate::link::FaultEdge>,
    fleet: String,
    node: Node<ipc::Service>,
}

impl DriverPorts {
    /// Opens the feedback service of robot `index` (`robot`) in `fleet`, for the schedule
    /// whose [`paracord_shared::wire::digest`] is `schedule_id`; the setpoints are read
    /// once an executor has created them. Fails when another driver of the robot runs.
    pub fn open(
        fleet: &str,
        robot: &str,
        index: u32,
        schedule_id: u64,
    ) -> Result<DriverPorts, TransportError> {
        // A driver of this robot that crashed still holds the publisher: remove it.
        clean_stale_resources(fleet);
        let node = node(fleet, &format!("paracord-driver-{fleet}-{robot}"))?;
        let feedback = publisher::<Feedback>(
            &node,
            &service_name(fleet, &format!("{robot}/feedback"))?,
            &format!("the driver of robot {robot} in fleet {fleet}"),
        )?;
        let alarm_service = alarm_service(&node, fleet)?;
        let alarm = alarm_service
            .notifier_builder()
            .default_event_id(EventId::new(index as usize))
            .create()
            .map_err(err("cannot raise the fleet's alarms"))?;
        Ok(DriverPorts {
            setpoint: BoardEntry::new(index as u64),
            last_seq: None,
            run: None,
            last_new: None,
            schedule_id,
            feedback,
            alarm,
            _alarm_service: alarm_service,
            faulted: std::cell::Cell::default(),
            fleet: fleet.to_string(),
            node,
        })
    }

    /// The run this driver follows (`None` before it has seen an executor).
    pub fn run_id(&self) -> Option<u64> {
        self.run
    }

    /// The newest setpoint, if the executor wrote a new one since the last call. Only
    /// setpoints of this driver's schedule count. A run other than the one followed is
    /// joined (a new executor after a crash) once no new setpoint has come for
    /// [`REJOIN_QUIET`].
    pub fn newest_setpoint(&mut self) -> Option<Setpoint> {
        let quiet = self
            .last_new
            .is_none_or(|t| t.elapsed().as_secs_f64() >= REJOIN_QUIET);
        if quiet {
            self.setpoint.look_for_another(&self.node, &self.fleet);
        }
        let sp = self.setpoint.get(&self.node, &self.fleet)?;
        if sp.schedule_id != self.schedule_id || sp.run_id == 0 {
            return None;
        }
        if self.run != Some(sp.run_id) {
            if !quiet {
                return None;
            }
            self.run = Some(sp.run_id);
            self.last_seq = None;
        }
        if sp.seq == 0 || Some(sp.seq) == self.last_seq {
            return None;
        }
        self.last_seq = Some(sp.seq);
        self.last_new = Some(Instant::now());
        Some(sp)
    }

    /// Publishes feedback, stamped with the run this driver follows; false when it could
    /// not be sent. When this robot's reports turn to a fault, it then raises the fleet's
    /// alarm, so the executor holds at once.
    pub fn send_feedback(&self, mut fb: Feedback) -> bool {
        fb.run_id = self.run.unwrap_or(0);
        let sent = send(&self.feedback, fb);
        // The alarm points at the feedback, so it goes out only after the feedback did.
        let mut edge = self.faulted.get();
        edge.report(&fb, || {
            if sent {
                let _ = self.alarm.notify();
            }
            sent
        });
        self.faulted.set(edge);
        sent
    }
}

impl crate::link::DriverLink for DriverPorts {
    fn newest_setpoint(&mut self) -> Option<Setpoint> {
        DriverPorts::newest_setpoint(self)
    }

    fn send_feedback(&mut self, fb: Feedback) -> bool {
        DriverPorts::send_feedback(self, fb)
    }
}

/// A monitor of the executor's status and the robots' feedback (tests, dashboards).
pub struct StatusMonitor {
    status: BoardEntry<ExecutorStatus>,
    last_cycle: Option<u64>,
    last_new: Option<Instant>,
    feedback: Vec<Sub<Feedback>>,
    fleet: String,
    node: Node<ipc::Service>,
}

impl StatusMonitor {
    /// Watches the status of `fleet` and the feedback of `robots`.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<StatusMonitor, TransportError> {
        let node = node(
            fleet,
            &format!("paracord-monitor-{fleet}-{}", std::process::id()),
        )?;
        let mut feedback = Vec::new();
        for r in robots {
            feedback.push(subscriber::<Feedback>(
                &node,
                &service_name(fleet, &format!("{r}/feedback"))?,
            )?);
        }
        Ok(StatusMonitor {
            status: BoardEntry::new(STATUS_KEY),
            last_cycle: None,
            last_new: None,
            feedback,
            fleet: fleet.to_string(),
            node,
        })
    }

    /// The newest status, if the executor wrote a new one since the last call.
    /// (After [`REJOIN_QUIET`] without one, it looks for the status of another executor
    /// of the fleet: the next one after a crash.)
    pub fn newest_status(&mut self) -> Option<ExecutorStatus> {
        let quiet = self
            .last_new
            .is_none_or(|t| t.elapsed().as_secs_f64() >= REJOIN_QUIET);
        if quiet && self.status.look_for_another(&self.node, &self.fleet) {
            self.last_cycle = None;
        }
        let st = self.status.get(&self.node, &self.fleet)?;
        if st.cycle == 0 || Some(st.cycle) == self.last_cycle {
            return None;
        }
        self.last_cycle = Some(st.cycle);
        self.last_new = Some(Instant::now());
        Some(st)
    }

    /// The newest feedback of robot `i` since the last call.
    pub fn newest_feedback(&self, i: usize) -> Option<Feedback> {
        self.feedback.get(i).and_then(newest)
    }
}

fn schedule_service(
    node: &Node<ipc::Service>,
    fleet: &str,
) -> Result<PubSubFactory<ipc::Service, [u8], ()>, TransportError> {
    let name = service_name(fleet, "schedule")?;
    let factory = node
        .service_builder(&name)
        .publish_subscribe::<[u8]>()
        .max_publishers(1)
        .max_subscribers(MAX_NODES)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(1)
        .history_size(1)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(err(&format!("cannot open the service {}", name.as_str())))?;
    one_publisher(&factory, &name)?;
    Ok(factory)
}

/// Keeps a schedule on offer: while this lives, every subscriber that joins gets it.
pub struct SchedulePublisher {
    _node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, [u8], ()>,
}

impl SchedulePublisher {
    /// Offers `bytes` (an encoded schedule) to the fleet. Fails when another schedule is
    /// on offer for the fleet (one publisher per fleet), naming the process offering it.
    pub fn offer(fleet: &str, bytes: &[u8]) -> Result<SchedulePublisher, TransportError> {
        let node = node(
            fleet,
            &format!("paracord-publish-{fleet}-{}", std::process::id()),
        )?;
        let service = schedule_service(&node, fleet)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(bytes.len().max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| {
                TransportError(format!(
                    "cannot offer the schedule ({e:?}): another schedule is on offer for fleet {fleet} ({}); stop it first",
                    publisher_holder(&service)
                ))
            })?;
        let p = SchedulePublisher {
            _node: node,
            publisher,
        };
        p.publish(bytes)?;
        Ok(p)
    }

    /// Connects subscribers that joined since the last call and hands them the schedule.
    /// Call it every few milliseconds while offering.
    pub fn serve(&self) {
        use iceoryx2::port::update_connections::UpdateConnections;
        let _ = self.publisher.update_connections();
    }

    /// Replaces the offered schedule.
    pub fn publish(&self, bytes: &[u8]) -> Result<(), TransportError> {
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(err("cannot loan memory for the schedule"))?;
        sample
            .write_from_slice(bytes)
            .send()
            .map_err(err("cannot send the schedule"))?;
        Ok(())
    }
}

/// Waits up to `timeout` for the schedule of `fleet` and returns its bytes. Gives up at
/// once, with an error saying so, when SIGINT or SIGTERM arrives while it waits (after
/// [`crate::runner::stop_on_signals`]; callers tell it from a time-out by
/// [`crate::runner::stop_requested`]).
pub fn receive_schedule(
    fleet: &str,
    who: &str,
    timeout: Duration,
) -> Result<Vec<u8>, TransportError> {
    let node = node(
        fleet,
        &format!("paracord-{who}-{fleet}-{}", std::process::id()),
    )?;
    let sub = schedule_service(&node, fleet)?
        .subscriber_builder()
        .buffer_size(1)
        .history_request(1)
        .create()
        .map_err(err("cannot subscribe to the schedule"))?;
    let t0 = Instant::now();
    loop {
        if let Ok(Some(sample)) = sub.receive() {
            return Ok(sample.payload().to_vec());
        }
        if crate::runner::stop_requested() {
            return Err(TransportError(format!(
                "stopped by a signal while waiting for a schedule on paracord/{fleet}/schedule"
            )));
        }
        if t0.elapsed() > timeout {
            return Err(TransportError(format!(
                "no schedule on paracord/{fleet}/schedule after {:.1} s: publish one with `paracord publish DIR --fleet {fleet}`",
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}
