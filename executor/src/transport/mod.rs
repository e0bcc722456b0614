//! The only module that knows about IPC: iceoryx2 services of a fleet and their ports.
//!
//! Services of fleet `F` (robot names `R`):
//! - `paracord/F/schedule`: the encoded schedule (`[u8]` slice) with history 1, so an
//!   executor or driver started later still receives it;
//! - `paracord/F/executor`: held by the running executor (one publisher, never sending):
//!   the fleet's executor role;
//! - `paracord/F/setpoints/RUN`: a blackboard created by the executor for its run `RUN`
//!   (16 hex digits), key `i` holding robot i's newest [`Setpoint`](paracord_shared::msg::Setpoint) and key
//!   [`STATUS_KEY`] the executor's [`ExecutorStatus`](paracord_shared::msg::ExecutorStatus). Readers find it by listing the
//!   fleet's services;
//! - `paracord/F/R/feedback`: driver to executor, [`Feedback`](paracord_shared::msg::Feedback) (publish-subscribe);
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
//! own run, and marks a robot's report [`DriverStatus::Replaced`](paracord_shared::msg::DriverStatus::Replaced) when it comes from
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

mod board;
mod driver_ports;
mod errors;
mod executor_ports;
mod monitor;
mod schedule;

pub use driver_ports::{DriverPorts, BODY_PERIOD};
pub use errors::{Holder, Iceoryx2Error, TransportError};
pub use executor_ports::ExecutorPorts;
pub use monitor::StatusMonitor;
pub use schedule::{receive_schedule, SchedulePublisher};

use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::isolation;
use errors::{open, port};

/// Subscribers per service (the executor, a monitor, tests).
pub(super) const MAX_SUBSCRIBERS: usize = 8;
/// Nodes per service: the executor, every driver (up to [`paracord_shared::MAX_ROBOTS`]),
/// monitors and tests.
const MAX_NODES: usize = paracord_shared::MAX_ROBOTS + 16;

fn service_name(fleet: &str, tail: &str) -> Result<ServiceName, TransportError> {
    let name = format!("paracord/{fleet}/{tail}");
    ServiceName::new(&name).map_err(|e| TransportError::ServiceName {
        source: e.into(),
        name,
    })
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
    let config = isolation::config(fleet)?;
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
    let node_name = NodeName::new(name).map_err(|e| TransportError::NodeName {
        name: name.to_string(),
        source: e.into(),
    })?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| TransportError::Node { source: e.into() })?;
    // The node created the global management file if it was the first: close it.
    isolation::guard_shared_memory(fleet)?;
    Ok(node)
}

/// The process that created the node `id`, for error messages.
pub(super) fn holder(id: &iceoryx2::identifiers::UniqueNodeId) -> Holder {
    Holder(
        id.pid::<ipc::Service>()
            .ok()
            .and_then(|pid| u32::try_from(pid.value()).ok()),
    )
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
    isolation::remove_fleet_files(fleet)?;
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
        .map_err(open(name.as_str()))?;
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
        return Err(TransportError::NotOnePublisher {
            service: name.to_string(),
            publishers: n,
        });
    }
    Ok(())
}

/// Who publishes on `factory` now, for error messages.
fn publisher_holder<T: std::fmt::Debug + IceoryxSend + ?Sized + 'static>(
    factory: &PubSubFactory<ipc::Service, T, ()>,
) -> Holder {
    let mut who = Holder(None);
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
        .map_err(|e| TransportError::Held {
            service: name.to_string(),
            role: role.to_string(),
            holder: publisher_holder(&factory),
            source: e.into(),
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
        .map_err(port(&format!("cannot subscribe to {}", name.as_str())))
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
        .map_err(open(name.as_str()))
}

fn send<T: std::fmt::Debug + ZeroCopySend + 'static>(publisher: &Pub<T>, value: T) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(value).send().is_ok(),
        Err(_) => false,
    }
}

/// Blackboard key of the executor's status (robots use keys 0 to m - 1).
pub const STATUS_KEY: u64 = u64::MAX;

/// How often a reader that has lost its executor looks for another, s.
pub const SCAN_PERIOD: f64 = 0.1;
