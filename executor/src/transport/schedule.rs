//! The fleet's schedule on offer, with history, for executors and drivers started later.

use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use super::errors::{open, port};
use super::{node, one_publisher, publisher_holder, service_name, TransportError, MAX_NODES};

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
        .map_err(open(name.as_str()))?;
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
            .map_err(|e| TransportError::ScheduleOnOffer {
                fleet: fleet.to_string(),
                holder: publisher_holder(&service),
                source: e.into(),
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
            .map_err(port("cannot loan memory for the schedule"))?;
        sample
            .write_from_slice(bytes)
            .send()
            .map_err(port("cannot send the schedule"))?;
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
        .map_err(port("cannot subscribe to the schedule"))?;
    let t0 = Instant::now();
    loop {
        if let Ok(Some(sample)) = sub.receive() {
            return Ok(sample.payload().to_vec());
        }
        if crate::runner::stop_requested() {
            return Err(TransportError::StoppedWaiting {
                fleet: fleet.to_string(),
            });
        }
        if t0.elapsed() > timeout {
            return Err(TransportError::NoSchedule {
                fleet: fleet.to_string(),
                waited: timeout,
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}
