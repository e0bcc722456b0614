//! What goes wrong in the IPC layer: [`TransportError`], with iceoryx2's own typed error
//! kept as its source ([`Iceoryx2Error`]).
//!
//! An error's `Display` says what failed in words of its own and does not repeat its
//! source: print it with its chain (`anyhow`'s `{:#}`) to see both, as the binaries do.

use std::time::Duration;

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::ListenerCreateError;
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::writer::{EntryHandleMutError, WriterCreateError};
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::builder::blackboard::BlackboardCreateError;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::service_name::ServiceNameError;
use iceoryx2::waitset::{WaitSetAttachmentError, WaitSetCreateError, WaitSetRunError};

use crate::isolation::IsolationError;

/// An error of iceoryx2, as iceoryx2 typed it (its `Display` and `source` are iceoryx2's).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[allow(missing_docs)]
pub enum Iceoryx2Error {
    #[error(transparent)]
    ServiceName(#[from] ServiceNameError),
    #[error(transparent)]
    NodeName(#[from] SemanticStringError),
    #[error(transparent)]
    Node(#[from] NodeCreationFailure),
    #[error(transparent)]
    PublishSubscribe(#[from] PublishSubscribeOpenOrCreateError),
    #[error(transparent)]
    Event(#[from] EventOpenOrCreateError),
    #[error(transparent)]
    Blackboard(#[from] BlackboardCreateError),
    #[error(transparent)]
    Writer(#[from] WriterCreateError),
    #[error(transparent)]
    Entry(#[from] EntryHandleMutError),
    #[error(transparent)]
    Publisher(#[from] PublisherCreateError),
    #[error(transparent)]
    Subscriber(#[from] SubscriberCreateError),
    #[error(transparent)]
    Notifier(#[from] NotifierCreateError),
    #[error(transparent)]
    Listener(#[from] ListenerCreateError),
    #[error(transparent)]
    Loan(#[from] LoanError),
    #[error(transparent)]
    Send(#[from] SendError),
    #[error(transparent)]
    WaitSet(#[from] WaitSetCreateError),
    #[error(transparent)]
    WaitSetAttachment(#[from] WaitSetAttachmentError),
    #[error(transparent)]
    WaitSetRun(#[from] WaitSetRunError),
}

/// Who holds a role: the process, when iceoryx2 can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Holder(pub Option<u32>);

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(pid) => write!(f, "process {pid}"),
            None => f.write_str("another process"),
        }
    }
}

/// A failure of the IPC layer (iceoryx2, or the sockets of [`crate::sockets`]), with what
/// was being done.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The fleet's directory or shared memory cannot be used safely.
    #[error(transparent)]
    Isolation(#[from] IsolationError),
    /// A service name iceoryx2 does not take.
    #[error("invalid service name {name:?}")]
    ServiceName {
        /// The name.
        name: String,
        /// Why.
        source: Iceoryx2Error,
    },
    /// A node name iceoryx2 does not take.
    #[error("invalid node name {name:?}")]
    NodeName {
        /// The name.
        name: String,
        /// Why.
        source: Iceoryx2Error,
    },
    /// The node could not be created.
    #[error("cannot create an iceoryx2 node")]
    Node {
        /// Why.
        source: Iceoryx2Error,
    },
    /// A service could not be opened (or created).
    #[error("cannot open the service {service}")]
    OpenService {
        /// The service.
        service: String,
        /// Why.
        source: Iceoryx2Error,
    },
    /// A service could not be created.
    #[error("cannot create {service}")]
    CreateService {
        /// The service.
        service: String,
        /// Why.
        source: Iceoryx2Error,
    },
    /// A service was created by another program for more publishers than paracord admits.
    #[error("{service} was created by another program with room for {publishers} publishers; paracord admits one: stop that program")]
    NotOnePublisher {
        /// The service.
        service: String,
        /// The publishers it admits.
        publishers: usize,
    },
    /// A role (a robot's driver, the fleet's executor) is held by another process.
    #[error("cannot publish on {service}: {role} is already held by {holder}; stop it first")]
    Held {
        /// The role's service.
        service: String,
        /// The role, in words (`the executor of fleet F`).
        role: String,
        /// Who holds it.
        holder: Holder,
        /// iceoryx2's refusal.
        source: Iceoryx2Error,
    },
    /// Another schedule is on offer for the fleet.
    #[error("cannot offer the schedule: another schedule is on offer for fleet {fleet} ({holder}); stop it first")]
    ScheduleOnOffer {
        /// The fleet.
        fleet: String,
        /// Who offers it.
        holder: Holder,
        /// iceoryx2's refusal.
        source: Iceoryx2Error,
    },
    /// A port (publisher, subscriber, writer, entry, notifier, listener) could not be
    /// created, or a sample not loaned or sent.
    #[error("{what}")]
    Port {
        /// What was being done (`cannot write the status entry`).
        what: String,
        /// Why.
        source: Iceoryx2Error,
    },
    /// No schedule came before the time-out.
    #[error("no schedule on paracord/{fleet}/schedule after {:.1} s: publish one with `paracord publish DIR --fleet {fleet}`", .waited.as_secs_f64())]
    NoSchedule {
        /// The fleet.
        fleet: String,
        /// How long it waited.
        waited: Duration,
    },
    /// SIGINT or SIGTERM came while waiting for a schedule.
    #[error("stopped by a signal while waiting for a schedule on paracord/{fleet}/schedule")]
    StoppedWaiting {
        /// The fleet.
        fleet: String,
    },
    /// A socket could not be bound or addressed.
    #[error("{what}")]
    Socket {
        /// What was being done (`cannot bind UDP port 40000`).
        what: String,
        /// Why.
        source: std::io::Error,
    },
    /// A robot's UDP port would be past 65535.
    #[error("UDP port {base} + {offset} is out of range")]
    PortOutOfRange {
        /// The fleet's base port.
        base: u16,
        /// The robot's offset from it.
        offset: usize,
    },
}

/// `map_err` for a port: [`TransportError::Port`] doing `what`.
pub(super) fn port<E: Into<Iceoryx2Error>>(what: &str) -> impl FnOnce(E) -> TransportError + '_ {
    move |e| TransportError::Port {
        what: what.to_string(),
        source: e.into(),
    }
}

/// `map_err` for opening `service`: [`TransportError::OpenService`].
pub(super) fn open<E: Into<Iceoryx2Error>>(service: &str) -> impl FnOnce(E) -> TransportError + '_ {
    move |e| TransportError::OpenService {
        service: service.to_string(),
        source: e.into(),
    }
}
