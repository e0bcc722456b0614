//! The only module that knows about IPC: iceoryx2 services of a fleet and their ports.
//!
//! Services of fleet `F` (robot names `R`):
//! - `paracord/F/schedule`: the encoded schedule (`[u8]` slice) with history 1, so an
//!   executor or driver started later still receives it;
//! - `paracord/F/R/setpoint`: executor to driver, [`Setpoint`];
//! - `paracord/F/R/feedback`: driver to executor, [`Feedback`];
//! - `paracord/F/status`: the executor's [`ExecutorStatus`], for monitors.
//!
//! Real-time paths never block: publishers discard data for a full subscriber buffer and
//! subscribers use safe overflow, so a slow reader loses old samples, never the writer's
//! time. Receiving drains a subscriber and keeps the newest sample.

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

fn send<T: std::fmt::Debug + ZeroCopySend + 'static>(publisher: &Pub<T>, value: T) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(value).send().is_ok(),
        Err(_) => false,
    }
}

/// The executor's ports.
pub struct ExecutorPorts {
    _node: Node<ipc::Service>,
    setpoints: Vec<Pub<Setpoint>>,
    feedback: Vec<Sub<Feedback>>,
    status: Pub<ExecutorStatus>,
    /// Sends that failed (no memory for a sample), counted, never waited for.
    pub failed_sends: u64,
}

impl ExecutorPorts {
    /// Opens the setpoint, feedback and status services of `fleet` for `robots`.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<ExecutorPorts, TransportError> {
        let node = node(&format!("paracord-exec-{fleet}"))?;
        let mut setpoints = Vec::with_capacity(robots.len());
        let mut feedback = Vec::with_capacity(robots.len());
        for r in robots {
            setpoints.push(publisher::<Setpoint>(
                &node,
                &service_name(fleet, &format!("{r}/setpoint"))?,
            )?);
            feedback.push(subscriber::<Feedback>(
                &node,
                &service_name(fleet, &format!("{r}/feedback"))?,
            )?);
        }
        let status = publisher::<ExecutorStatus>(&node, &service_name(fleet, "status")?)?;
        Ok(ExecutorPorts {
            _node: node,
            setpoints,
            feedback,
            status,
            failed_sends: 0,
        })
    }

    /// The newest feedback of each robot since the last call (`None`: nothing new).
    pub fn read_feedback(&self, out: &mut [Option<Feedback>]) {
        for (o, sub) in out.iter_mut().zip(&self.feedback) {
            *o = newest(sub);
        }
    }

    /// Sends one setpoint per robot, stamped `send_time_ns`, and the status.
    pub fn send(&mut self, setpoints: &[Setpoint], status: &ExecutorStatus, send_time_ns: u64) {
        for (p, sp) in self.setpoints.iter().zip(setpoints) {
            let mut sp = *sp;
            sp.send_time_ns = send_time_ns;
            if !send(p, sp) {
                self.failed_sends += 1;
            }
        }
        if !send(&self.status, *status) {
            self.failed_sends += 1;
        }
    }
}

/// A driver's ports (see [`crate::driver::Driver`] for the API drivers use).
pub struct DriverPorts {
    _node: Node<ipc::Service>,
    setpoint: Sub<Setpoint>,
    feedback: Pub<Feedback>,
}

impl DriverPorts {
    /// Opens the setpoint and feedback services of `robot` in `fleet`.
    pub fn open(fleet: &str, robot: &str) -> Result<DriverPorts, TransportError> {
        let node = node(&format!("paracord-driver-{fleet}-{robot}"))?;
        let setpoint =
            subscriber::<Setpoint>(&node, &service_name(fleet, &format!("{robot}/setpoint"))?)?;
        let feedback =
            publisher::<Feedback>(&node, &service_name(fleet, &format!("{robot}/feedback"))?)?;
        Ok(DriverPorts {
            _node: node,
            setpoint,
            feedback,
        })
    }

    /// The newest setpoint since the last call.
    pub fn newest_setpoint(&self) -> Option<Setpoint> {
        newest(&self.setpoint)
    }

    /// Publishes feedback; false when it could not be sent.
    pub fn send_feedback(&self, fb: Feedback) -> bool {
        send(&self.feedback, fb)
    }
}

/// A monitor of the executor's status (tests, dashboards).
pub struct StatusMonitor {
    _node: Node<ipc::Service>,
    status: Sub<ExecutorStatus>,
    feedback: Vec<Sub<Feedback>>,
}

impl StatusMonitor {
    /// Subscribes to the status of `fleet` and the feedback of `robots`.
    pub fn open(fleet: &str, robots: &[&str]) -> Result<StatusMonitor, TransportError> {
        let node = node(&format!("paracord-monitor-{fleet}-{}", std::process::id()))?;
        let status = subscriber::<ExecutorStatus>(&node, &service_name(fleet, "status")?)?;
        let mut feedback = Vec::new();
        for r in robots {
            feedback.push(subscriber::<Feedback>(
                &node,
                &service_name(fleet, &format!("{r}/feedback"))?,
            )?);
        }
        Ok(StatusMonitor {
            _node: node,
            status,
            feedback,
        })
    }

    /// The newest status since the last call.
    pub fn newest_status(&self) -> Option<ExecutorStatus> {
        newest(&self.status)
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

/// Waits up to `timeout` for the schedule of `fleet` and returns its bytes.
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
        if t0.elapsed() > timeout {
            return Err(TransportError(format!(
                "no schedule on paracord/{fleet}/schedule after {:.1} s: publish one with `paracord publish DIR --fleet {fleet}`",
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}
