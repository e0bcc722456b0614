//! The only module that knows about IPC: iceoryx2 services of a fleet and their ports.
//!
//! Services of fleet `F` (robot names `R`):
//! - `paracord/F/schedule`: the encoded schedule (`[u8]` slice) with history 1, so an
//!   executor or driver started later still receives it;
//! - `paracord/F/setpoints`: a blackboard created by the executor, key `i` holding robot
//!   i's newest [`Setpoint`] and key [`STATUS_KEY`] the executor's [`ExecutorStatus`];
//! - `paracord/F/R/feedback`: driver to executor, [`Feedback`] (publish-subscribe);
//! - `paracord/F/alarm`: an event service. A driver notifies it (event id: its robot
//!   index) when its reports turn to a fault, right after publishing that feedback, and the
//!   executor's loop, waiting on the listener's file descriptor as well as its deadline,
//!   reads the feedback and holds the fleet at once instead of at its next cycle.
//!
//! Setpoints and status go through a blackboard because iceoryx2 0.10's publisher
//! allocates a small reference count for every loaned sample, while a blackboard update
//! copies into shared memory without touching the heap: the executor's loop stays
//! allocation-free. A driver reads the newest setpoint; a new sequence number tells it that
//! the executor is alive. Receiving feedback drains a subscriber (safe overflow, no
//! allocation) and keeps the newest sample.

use std::fmt;
use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use paracord_shared::msg::{ExecutorStatus, Feedback, Setpoint};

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

/// Creates a node named `name` that leaves signal handling to the process.
pub fn node(name: &str) -> Result<Node<ipc::Service>, TransportError> {
    // iceoryx2 warns on stderr that no config file exists; the defaults are what we want.
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(name).map_err(err("invalid node name"))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(err("cannot create an iceoryx2 node"))
}

/// Removes what crashed processes left in shared memory; returns how many dead nodes.
pub fn clean_stale_resources() -> usize {
    set_log_level_from_env_or(LogLevel::Error);
    let mut dead = Vec::new();
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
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

type Pub<T> = Publisher<ipc::Service, T, ()>;
type Sub<T> = Subscriber<ipc::Service, T, ()>;

fn open_pubsub<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
    TransportError,
> {
    node.service_builder(name)
        .publish_subscribe::<T>()
        .max_publishers(2)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(err(&format!("cannot open the service {}", name.as_str())))
}

fn publisher<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<Pub<T>, TransportError> {
    open_pubsub::<T>(node, name)?
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(err(&format!("cannot publish on {}", name.as_str())))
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
    let mut last = None;
    while let Ok(Some(sample)) = sub.receive() {
        last = Some(*sample.payload());
    }
    last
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
    feedback: Vec<Sub<Feedback>>,
    alarm: iceoryx2::port::listener::Listener<ipc::Service>,
    _alarm_service: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    _node: Node<ipc::Service>,
    /// Sends that failed, counted, never waited for (always 0 with a blackboard).
    pub failed_sends: u64,
}

impl ExecutorPorts {
    /// Creates the setpoint blackboard and opens the feedback services of `fleet` for
    /// `robots`. Fails when another executor of the fleet is running.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<ExecutorPorts, TransportError> {
        let node = node(&format!("paracord-exec-{fleet}"))?;
        let name = service_name(fleet, "setpoints")?;
        let mut creator = node
            .service_builder(&name)
            .blackboard_creator::<u64>()
            .max_readers(MAX_NODES)
            .max_nodes(MAX_NODES);
        for i in 0..robots.len() {
            creator = creator.add::<Setpoint>(i as u64, Setpoint::hold(i as u32));
        }
        let board = creator.add::<ExecutorStatus>(STATUS_KEY, ExecutorStatus::initial(robots.len() as u32)).create().map_err(|e| {
            TransportError(format!(
                "cannot create paracord/{fleet}/setpoints ({e:?}): is another executor of fleet {fleet} running, \
                 or are drivers of an earlier run still attached? Stop them and start again"
            ))
        })?;
        let writer = board
            .writer_builder()
            .create()
            .map_err(err("cannot write the setpoint blackboard"))?;
        let mut setpoints = Vec::with_capacity(robots.len());
        for i in 0..robots.len() {
            setpoints.push(
                writer
                    .entry::<Setpoint>(&(i as u64))
                    .map_err(err("cannot write a setpoint entry"))?,
            );
        }
        let status = writer
            .entry::<ExecutorStatus>(&STATUS_KEY)
            .map_err(err("cannot write the status entry"))?;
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
            feedback,
            alarm,
            _alarm_service: alarm_service,
            _node: node,
            failed_sends: 0,
        })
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

    /// The newest feedback of each robot since the last call (`None`: nothing new).
    pub fn read_feedback(&self, out: &mut [Option<Feedback>]) {
        for (o, sub) in out.iter_mut().zip(&self.feedback) {
            *o = newest(sub);
        }
    }

    /// Writes one setpoint per robot, stamped `send_time_ns`, and the status.
    pub fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64) {
        for (entry, sp) in self.setpoints.iter().zip(setpoints) {
            let mut sp = *sp;
            sp.send_time_ns = send_time_ns;
            entry.update_with_copy(sp);
        }
        self.status.update_with_copy(*status);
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

/// Opens the fleet's setpoint blackboard for reading, if the executor has created it.
fn open_board(
    node: &Node<ipc::Service>,
    fleet: &str,
) -> Option<(Board, iceoryx2::port::reader::Reader<ipc::Service, u64>)> {
    let name = service_name(fleet, "setpoints").ok()?;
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

/// Reads one entry of the setpoint blackboard, opening it when the executor appears.
struct BoardEntry<T: Copy + ZeroCopySend + 'static> {
    entry: Option<Entry<T>>,
    reader: Option<iceoryx2::port::reader::Reader<ipc::Service, u64>>,
    board: Option<Board>,
    key: u64,
}

impl<T: Copy + ZeroCopySend + std::fmt::Debug + 'static> BoardEntry<T> {
    fn new(key: u64) -> Self {
        BoardEntry {
            entry: None,
            reader: None,
            board: None,
            key,
        }
    }

    fn get(&mut self, node: &Node<ipc::Service>, fleet: &str) -> Option<T> {
        if self.entry.is_none() {
            let (board, reader) = open_board(node, fleet)?;
            self.entry = Some(reader.entry::<T>(&self.key).ok()?);
            self.reader = Some(reader);
            self.board = Some(board);
        }
        self.entry.as_ref().map(|e| *e.get())
    }
}

impl<T: Copy + ZeroCopySend + 'static> Drop for BoardEntry<T> {
    fn drop(&mut self) {
        // The entry before its reader, the reader before the service.
        self.entry = None;
        self.reader = None;
        self.board = None;
    }
}

/// A driver's ports (see [`crate::driver::Driver`] for the API drivers use).
pub struct DriverPorts {
    setpoint: BoardEntry<Setpoint>,
    last_seq: Option<u64>,
    feedback: Pub<Feedback>,
    alarm: iceoryx2::port::notifier::Notifier<ipc::Service>,
    _alarm_service: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    faulted: std::cell::Cell<crate::link::FaultEdge>,
    fleet: String,
    node: Node<ipc::Service>,
}

impl DriverPorts {
    /// Opens the feedback service of robot `index` (`robot`) in `fleet`; the setpoints are
    /// read once the executor has created them.
    pub fn open(fleet: &str, robot: &str, index: u32) -> Result<DriverPorts, TransportError> {
        let node = node(&format!("paracord-driver-{fleet}-{robot}"))?;
        let feedback =
            publisher::<Feedback>(&node, &service_name(fleet, &format!("{robot}/feedback"))?)?;
        let alarm_service = alarm_service(&node, fleet)?;
        let alarm = alarm_service
            .notifier_builder()
            .default_event_id(EventId::new(index as usize))
            .create()
            .map_err(err("cannot raise the fleet's alarms"))?;
        Ok(DriverPorts {
            setpoint: BoardEntry::new(index as u64),
            last_seq: None,
            feedback,
            alarm,
            _alarm_service: alarm_service,
            faulted: std::cell::Cell::default(),
            fleet: fleet.to_string(),
            node,
        })
    }

    /// The newest setpoint, if the executor wrote a new one since the last call.
    pub fn newest_setpoint(&mut self) -> Option<Setpoint> {
        let sp = self.setpoint.get(&self.node, &self.fleet)?;
        if sp.seq == 0 || Some(sp.seq) == self.last_seq {
            return None;
        }
        self.last_seq = Some(sp.seq);
        Some(sp)
    }

    /// Publishes feedback; false when it could not be sent. When this robot's reports turn
    /// to a fault, it then raises the fleet's alarm, so the executor holds at once.
    pub fn send_feedback(&self, fb: Feedback) -> bool {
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
    feedback: Vec<Sub<Feedback>>,
    fleet: String,
    node: Node<ipc::Service>,
}

impl StatusMonitor {
    /// Watches the status of `fleet` and the feedback of `robots`.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<StatusMonitor, TransportError> {
        let node = node(&format!("paracord-monitor-{fleet}-{}", std::process::id()))?;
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
            feedback,
            fleet: fleet.to_string(),
            node,
        })
    }

    /// The newest status, if the executor wrote a new one since the last call.
    pub fn newest_status(&mut self) -> Option<ExecutorStatus> {
        let st = self.status.get(&self.node, &self.fleet)?;
        if st.cycle == 0 || Some(st.cycle) == self.last_cycle {
            return None;
        }
        self.last_cycle = Some(st.cycle);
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
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>,
    TransportError,
> {
    let name = service_name(fleet, "schedule")?;
    node.service_builder(&name)
        .publish_subscribe::<[u8]>()
        .max_publishers(2)
        .max_subscribers(MAX_NODES)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(1)
        .history_size(1)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(err(&format!("cannot open the service {}", name.as_str())))
}

/// Keeps a schedule on offer: while this lives, every subscriber that joins gets it.
pub struct SchedulePublisher {
    _node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, [u8], ()>,
}

impl SchedulePublisher {
    /// Offers `bytes` (an encoded schedule) to the fleet.
    pub fn offer(fleet: &str, bytes: &[u8]) -> Result<SchedulePublisher, TransportError> {
        let node = node(&format!("paracord-publish-{fleet}-{}", std::process::id()))?;
        let publisher = schedule_service(&node, fleet)?
            .publisher_builder()
            .initial_max_slice_len(bytes.len().max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(err("cannot publish the schedule"))?;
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
    let node = node(&format!("paracord-{who}-{fleet}-{}", std::process::id()))?;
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
