//! Setpoints and feedback over datagram sockets: what a user might build instead of shared
//! memory. UDP on loopback or Unix domain datagram sockets, each message encoded with
//! postcard into a stack buffer, non-blocking on both ends. Behind the same
//! [`ExecutorLink`] and [`DriverLink`] traits as iceoryx2, so a benchmark compares the
//! executor's own code on each transport.
//!
//! Addresses are fixed by the fleet's base: over UDP the executor listens on port `base`
//! and robot `i` on `base + 1 + i` (all on 127.0.0.1); over Unix sockets they are
//! `DIR/exec.sock` and `DIR/robot-i.sock`. The status is not sent (drivers do not need it).
//!
//! Alarms, as over iceoryx2: a driver whose reports turn to a fault also sends that report
//! to the executor's alarm socket (UDP port `base + 1 + MAX_ROBOTS`, or `DIR/alarm.sock`),
//! which the executor's loop waits on along with its deadline. The alarm carries the report
//! itself, so it holds the fleet even when the feedback socket's queue is full (a Unix
//! datagram socket queues only `net.unix.max_dgram_qlen`, 10 by default, datagrams).
//! Nothing here allocates after `open`. Senders are not authenticated: any local process
//! can reach these sockets (iceoryx2's shared memory has the same trust boundary).

use std::io::ErrorKind;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::os::unix::net::{SocketAddr as UnixAddr, UnixDatagram};
use std::path::{Path, PathBuf};

use std::os::fd::{AsRawFd, RawFd};

use paracord_shared::msg::{ExecutorStatus, Feedback, Setpoint};
use paracord_shared::MAX_ROBOTS;

use crate::link::{DriverLink, ExecutorLink, FaultEdge};
use crate::transport::TransportError;

/// Largest encoded message, bytes (postcard of a Feedback is under 80).
const BUF: usize = 128;

/// Which socket family.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// UDP on 127.0.0.1 from this base port.
    Udp(u16),
    /// Unix datagram sockets in this directory.
    Unix(PathBuf),
}

enum Socket {
    Udp(UdpSocket),
    Unix(UnixDatagram),
}

enum Addr {
    Udp(SocketAddr),
    Unix(UnixAddr),
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> TransportError {
    move |source| TransportError::Socket { what, source }
}

fn udp_addr(port: u16) -> SocketAddr {
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port))
}

/// The `who` of the executor's alarm socket (one past the last robot's).
const ALARM: Option<usize> = Some(MAX_ROBOTS);

fn unix_path(dir: &Path, who: Option<usize>) -> PathBuf {
    match who {
        None => dir.join("exec.sock"),
        ALARM => dir.join("alarm.sock"),
        Some(i) => dir.join(format!("robot-{i}.sock")),
    }
}

fn port_of(base: u16, i: usize) -> Result<u16, TransportError> {
    u16::try_from(base as usize + 1 + i).map_err(|_| TransportError::PortOutOfRange {
        base,
        offset: 1 + i,
    })
}

impl Socket {
    /// Binds the socket of `who` (None: the executor), non-blocking.
    fn bind(ep: &Endpoint, who: Option<usize>) -> Result<Socket, TransportError> {
        let s = match ep {
            Endpoint::Udp(base) => {
                let port = match who {
                    None => *base,
                    Some(i) => port_of(*base, i)?,
                };
                let s = UdpSocket::bind(udp_addr(port))
                    .map_err(io(format!("cannot bind UDP port {port}")))?;
                s.set_nonblocking(true)
                    .map_err(io("cannot make a socket non-blocking".into()))?;
                Socket::Udp(s)
            }
            Endpoint::Unix(dir) => {
                let path = unix_path(dir, who);
                // A socket file left by an earlier run would make bind fail.
                let _ = std::fs::remove_file(&path);
                let s = UnixDatagram::bind(&path)
                    .map_err(io(format!("cannot bind {}", path.display())))?;
                s.set_nonblocking(true)
                    .map_err(io("cannot make a socket non-blocking".into()))?;
                Socket::Unix(s)
            }
        };
        Ok(s)
    }

    fn addr(ep: &Endpoint, who: Option<usize>) -> Result<Addr, TransportError> {
        Ok(match ep {
            Endpoint::Udp(base) => Addr::Udp(udp_addr(match who {
                None => *base,
                Some(i) => port_of(*base, i)?,
            })),
            Endpoint::Unix(dir) => {
                let path = unix_path(dir, who);
                Addr::Unix(
                    UnixAddr::from_pathname(&path)
                        .map_err(io(format!("invalid socket path {}", path.display())))?,
                )
            }
        })
    }

    /// Sends `bytes` to `to`; false when the send failed (nobody listening, buffer full).
    fn send_to(&self, bytes: &[u8], to: &Addr) -> bool {
        match (self, to) {
            (Socket::Udp(s), Addr::Udp(a)) => s.send_to(bytes, a).is_ok(),
            (Socket::Unix(s), Addr::Unix(a)) => s.send_to_addr(bytes, a).is_ok(),
            _ => false,
        }
    }

    fn raw_fd(&self) -> RawFd {
        match self {
            Socket::Udp(s) => s.as_raw_fd(),
            Socket::Unix(s) => s.as_raw_fd(),
        }
    }

    /// One datagram into `buf`, or `None` when none is waiting.
    fn recv<'b>(&self, buf: &'b mut [u8; BUF]) -> Option<&'b [u8]> {
        let r = match self {
            Socket::Udp(s) => s.recv(buf),
            Socket::Unix(s) => s.recv(buf),
        };
        match r {
            Ok(n) => Some(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::WouldBlock => None,
            // Another error (a refused earlier send on UDP): nothing to read now.
            Err(_) => None,
        }
    }
}

/// The executor's end over sockets.
pub struct SocketExecutor {
    socket: Socket,
    alarm: Socket,
    /// Fault reports that came with alarms, for the next `read_feedback`.
    alarmed: [Option<Feedback>; MAX_ROBOTS],
    robots: Vec<Addr>,
    buf: [u8; BUF],
    /// Sends that failed (a driver not listening yet, a full buffer).
    pub failed_sends: u64,
    /// Datagrams that did not decode as feedback of a known robot.
    pub rejected: u64,
}

impl SocketExecutor {
    /// Binds the executor's socket at `ep` for `robots` robots.
    pub fn open(ep: &Endpoint, robots: usize) -> Result<SocketExecutor, TransportError> {
        let socket = Socket::bind(ep, None)?;
        let alarm = Socket::bind(ep, ALARM)?;
        let robots = (0..robots)
            .map(|i| Socket::addr(ep, Some(i)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SocketExecutor {
            socket,
            alarm,
            alarmed: [None; MAX_ROBOTS],
            robots,
            buf: [0; BUF],
            failed_sends: 0,
            rejected: 0,
        })
    }
}

/// Keeps `fb` in `out` if it is newer than what is there.
fn keep_newest(out: &mut Option<Feedback>, fb: Feedback) {
    if out.is_none_or(|old| old.seq < fb.seq) {
        *out = Some(fb);
    }
}

impl ExecutorLink for SocketExecutor {
    fn read_feedback(&mut self, out: &mut [Option<Feedback>]) {
        for (o, a) in out.iter_mut().zip(self.alarmed.iter_mut()) {
            *o = a.take();
        }
        let mut buf = [0u8; BUF];
        // At most a few datagrams per robot per cycle: a flood cannot hold the loop here.
        let mut budget = 4 * out.len().max(1);
        while budget > 0 {
            budget -= 1;
            let Some(bytes) = self.socket.recv(&mut buf) else {
                break;
            };
            match postcard::from_bytes::<Feedback>(bytes) {
                Ok(fb) if (fb.robot as usize) < out.len() => {
                    keep_newest(&mut out[fb.robot as usize], fb)
                }
                _ => self.rejected += 1,
            }
        }
    }

    fn send(&mut self, setpoints: &[Setpoint], _status: &ExecutorStatus, send_time_ns: u64) {
        for (sp, addr) in setpoints.iter().zip(&self.robots) {
            let mut sp = *sp;
            sp.send_time_ns = send_time_ns;
            let sent = match postcard::to_slice(&sp, &mut self.buf) {
                Ok(bytes) => self.socket.send_to(bytes, addr),
                Err(_) => false,
            };
            if !sent {
                self.failed_sends += 1;
            }
        }
    }

    fn alarm_fd(&self) -> Option<RawFd> {
        Some(self.alarm.raw_fd())
    }

    fn take_alarms(&mut self) -> bool {
        let mut buf = [0u8; BUF];
        let mut any = false;
        // Bounded like the feedback: a flood cannot hold the loop here.
        for _ in 0..4 * MAX_ROBOTS {
            let Some(bytes) = self.alarm.recv(&mut buf) else {
                break;
            };
            match postcard::from_bytes::<Feedback>(bytes) {
                Ok(fb) if (fb.robot as usize) < self.robots.len() => {
                    keep_newest(&mut self.alarmed[fb.robot as usize], fb);
                    any = true;
                }
                _ => self.rejected += 1,
            }
        }
        any
    }
}

/// A driver's end over sockets.
pub struct SocketDriver {
    socket: Socket,
    executor: Addr,
    alarm: Addr,
    faulted: FaultEdge,
    index: u32,
    last_seq: Option<u64>,
    buf: [u8; BUF],
    /// Datagrams that did not decode as a setpoint of this robot.
    pub rejected: u64,
}

impl SocketDriver {
    /// Binds robot `index`'s socket at `ep`.
    pub fn open(ep: &Endpoint, index: u32) -> Result<SocketDriver, TransportError> {
        Ok(SocketDriver {
            socket: Socket::bind(ep, Some(index as usize))?,
            executor: Socket::addr(ep, None)?,
            alarm: Socket::addr(ep, ALARM)?,
            faulted: FaultEdge::default(),
            index,
            last_seq: None,
            buf: [0; BUF],
            rejected: 0,
        })
    }
}

impl DriverLink for SocketDriver {
    fn newest_setpoint(&mut self) -> Option<Setpoint> {
        let mut newest: Option<Setpoint> = None;
        let mut buf = [0u8; BUF];
        while let Some(bytes) = self.socket.recv(&mut buf) {
            match postcard::from_bytes::<Setpoint>(bytes) {
                Ok(sp) if sp.robot == self.index => {
                    if newest.is_none_or(|n| n.seq < sp.seq) {
                        newest = Some(sp);
                    }
                }
                _ => self.rejected += 1,
            }
        }
        let sp = newest?;
        // The same rule as over iceoryx2: a sequence number other than the last is new (an
        // executor started again counts from 1).
        if sp.seq == 0 || self.last_seq == Some(sp.seq) {
            return None;
        }
        self.last_seq = Some(sp.seq);
        Some(sp)
    }

    fn send_feedback(&mut self, fb: Feedback) -> bool {
        let Ok(bytes) = postcard::to_slice(&fb, &mut self.buf) else {
            return false;
        };
        let sent = self.socket.send_to(bytes, &self.executor);
        // The alarm carries the report, so it does not depend on the feedback getting
        // through.
        let (socket, alarm) = (&self.socket, &self.alarm);
        self.faulted.report(&fb, || socket.send_to(bytes, alarm));
        sent
    }
}

/// Removes the socket files of a Unix endpoint for `robots` robots.
pub fn remove_unix_sockets(dir: &Path, robots: usize) {
    let _ = std::fs::remove_file(unix_path(dir, None));
    let _ = std::fs::remove_file(unix_path(dir, ALARM));
    for i in 0..robots {
        let _ = std::fs::remove_file(unix_path(dir, Some(i)));
    }
}
