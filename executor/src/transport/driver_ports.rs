//! A driver's end: its robot's feedback, the fleet's alarm, and the setpoints of the run
//! it follows.

use std::time::Instant;

use iceoryx2::prelude::*;
use paracord_shared::body::Body;
use paracord_shared::msg::{Feedback, Setpoint};

use super::board::BoardEntry;
use super::errors::port;
use super::{
    alarm_service, clean_stale_resources, node, publisher, send, service_name, Pub, TransportError,
    REJOIN_QUIET,
};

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
    /// The robot's declared body, its publisher and when it was last sent.
    body: Option<(Pub<Body>, Body, std::cell::Cell<Instant>)>,
    robot: String,
    fleet: String,
    node: Node<ipc::Service>,
}

/// How often a driver sends its declared body again, s (an executor that starts later
/// hears it within this).
pub const BODY_PERIOD: f64 = 0.25;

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
            .map_err(port("cannot raise the fleet's alarms"))?;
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
            body: None,
            robot: robot.to_string(),
            fleet: fleet.to_string(),
            node,
        })
    }

    /// Declares the robot's body (footprint, top speed, acceleration limits) to the
    /// executor, which refuses a schedule that does not fit it; sent now and every
    /// [`BODY_PERIOD`] with the feedback.
    pub fn declare(&mut self, body: Body) -> Result<(), TransportError> {
        let robot = &self.robot;
        let publisher = publisher::<Body>(
            &self.node,
            &service_name(&self.fleet, &format!("{robot}/body"))?,
            &format!("the driver of robot {robot} in fleet {}", self.fleet),
        )?;
        send(&publisher, body);
        self.body = Some((publisher, body, std::cell::Cell::new(Instant::now())));
        Ok(())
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
        if let Some((publisher, body, at)) = &self.body {
            if at.get().elapsed().as_secs_f64() >= BODY_PERIOD {
                send(publisher, *body);
                at.set(Instant::now());
            }
        }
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
