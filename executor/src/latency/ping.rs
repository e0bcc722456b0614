//! Raw iceoryx2 ping-pong ends with the Setpoint type: the floor's transport.

use super::*;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

type Pub = Publisher<ipc::Service, Setpoint, ()>;
type Sub = Subscriber<ipc::Service, Setpoint, ()>;

pub(super) struct Ends {
    pub(super) publisher: Pub,
    pub(super) subscriber: Sub,
    pub(super) notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    pub(super) listener: iceoryx2::port::listener::Listener<ipc::Service>,
    pub(super) _node: Node<ipc::Service>,
}

fn name(tag: &str, tail: &str) -> Result<ServiceName, BenchError> {
    ServiceName::new(&format!("paracord-bench/{tag}/{tail}")).map_err(e("invalid service name"))
}

/// `map_err` for iceoryx2's error doing `what`.
fn e<X: Into<Iceoryx2Error>>(what: &'static str) -> impl FnOnce(X) -> BenchError {
    move |x| BenchError::Iceoryx2 {
        what,
        source: x.into(),
    }
}

/// The ends of one side: publish on `out`, subscribe to `inp`, notify `out`'s event,
/// listen on `inp`'s.
pub(super) fn open(tag: &str, out: &str, inp: &str) -> Result<Ends, BenchError> {
    // The fleet's own directory and prefix, never a configuration file, as every
    // paracord node (the floor's services live in the fleet `floor-TAG`).
    let node = crate::transport::node(&format!("floor-{tag}"), "floor")
        .map_err(fail("cannot create the floor's node"))?;
    let service = |tail: &str| -> Result<_, BenchError> {
        node.service_builder(&name(tag, tail)?)
            .publish_subscribe::<Setpoint>()
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(e("cannot open the floor's pub-sub service"))
    };
    let event = |tail: &str| -> Result<_, BenchError> {
        node.service_builder(&name(tag, &format!("{tail}-event"))?)
            .event()
            .open_or_create()
            .map_err(e("cannot open the floor's event service"))
    };
    let publisher = service(out)?
        .publisher_builder()
        .create()
        .map_err(e("cannot create the floor's publisher"))?;
    let subscriber = service(inp)?
        .subscriber_builder()
        .buffer_size(4)
        .create()
        .map_err(e("cannot create the floor's subscriber"))?;
    let notifier = event(out)?
        .notifier_builder()
        .create()
        .map_err(e("cannot create the floor's notifier"))?;
    let listener = event(inp)?
        .listener_builder()
        .create()
        .map_err(e("cannot create the floor's listener"))?;
    Ok(Ends {
        publisher,
        subscriber,
        notifier,
        listener,
        _node: node,
    })
}

pub(super) fn send(ends: &Ends, sp: Setpoint, notify: bool) {
    if let Ok(s) = ends.publisher.loan_uninit() {
        let _ = s.write_payload(sp).send();
    }
    if notify {
        let _ = ends.notifier.notify();
    }
}

/// The next sample, busy-polling, up to `timeout`.
pub(super) fn receive(ends: &Ends, timeout: Duration) -> Option<Setpoint> {
    let t0 = Instant::now();
    loop {
        if let Ok(Some(s)) = ends.subscriber.receive() {
            return Some(*s.payload());
        }
        if t0.elapsed() > timeout {
            return None;
        }
    }
}

/// The peer's loop: answers each ping as it arrives, busy-polling or asleep in a
/// WaitSet until the ping's event, until `answer` says to stop.
pub(super) fn serve(
    ends: &Ends,
    wake: Wake,
    mut answer: impl FnMut(Setpoint) -> bool,
) -> Result<(), BenchError> {
    match wake {
        Wake::Busy => loop {
            let Some(sp) = receive(ends, Duration::from_secs(30)) else {
                return Err(BenchError::NoPing);
            };
            if !answer(sp) {
                return Ok(());
            }
        },
        Wake::WaitSet => {
            let ws = WaitSetBuilder::new()
                .create::<ipc::Service>()
                .map_err(e("cannot create the floor's waitset"))?;
            let guard = ws
                .attach_notification(&ends.listener)
                .map_err(e("cannot attach the floor's listener to its waitset"))?;
            let mut going = true;
            while going {
                ws.wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&guard) {
                            let _ = ends.listener.try_wait(|_| {});
                        }
                        while let Ok(Some(s)) = ends.subscriber.receive() {
                            if !answer(*s.payload()) {
                                going = false;
                            }
                        }
                        CallbackProgression::Stop
                    },
                    Duration::from_secs(30),
                )
                .map_err(e("cannot wait in the floor's waitset"))?;
            }
            Ok(())
        }
    }
}
