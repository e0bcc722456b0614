//! The setpoint blackboards of a fleet's runs, found and read by drivers and monitors.

use std::time::Instant;

use iceoryx2::prelude::*;

use super::{
    clean_stale_resources, fleet_config, holder, service_name, TransportError, MAX_NODES,
    MAX_SUBSCRIBERS, SCAN_PERIOD,
};

pub(super) type Board = iceoryx2::service::port_factory::blackboard::PortFactory<ipc::Service, u64>;
pub(super) type EntryMut<T> = iceoryx2::port::writer::EntryHandleMut<ipc::Service, u64, T>;
type Entry<T> = iceoryx2::port::reader::EntryHandle<ipc::Service, u64, T>;

/// The name of the setpoint blackboard of `fleet`'s run `run_id` (one per run, so that a
/// new executor never needs the blackboard of a dead one).
pub(super) fn board_name(fleet: &str, run_id: u64) -> Result<ServiceName, TransportError> {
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

/// The node that holds `fleet`'s executor role (the one publisher of its role service),
/// if a process holds it.
fn role_holder(
    node: &Node<ipc::Service>,
    fleet: &str,
) -> Option<iceoryx2::identifiers::UniqueNodeId> {
    let name = service_name(fleet, "executor").ok()?;
    let factory = node
        .service_builder(&name)
        .publish_subscribe::<u64>()
        .max_publishers(1)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .open()
        .ok()?;
    let mut id = None;
    factory.dynamic_config().list_publishers(|p| {
        id = Some(p.node_id);
        CallbackProgression::Stop
    });
    id
}

/// The node of `board`'s writer, if it has one.
fn writer_of(board: &Board) -> Option<iceoryx2::identifiers::UniqueNodeId> {
    let mut id = None;
    board.dynamic_config().list_writers(|w| {
        id = Some(w.node_id);
        CallbackProgression::Stop
    });
    id
}

/// Reads one entry of the fleet's setpoint blackboard: the one of the running executor,
/// found when it appears, and another one's when that executor is gone.
pub(super) struct BoardEntry<T: Copy + ZeroCopySend + 'static> {
    entry: Option<Entry<T>>,
    reader: Option<iceoryx2::port::reader::Reader<ipc::Service, u64>>,
    board: Option<Board>,
    /// The blackboard read.
    name: Option<String>,
    key: u64,
    last_scan: Option<Instant>,
    /// Blackboards refused because their writer does not hold the executor role (each
    /// said once).
    refused: Vec<String>,
}

impl<T: Copy + ZeroCopySend + std::fmt::Debug + 'static> BoardEntry<T> {
    pub(super) fn new(key: u64) -> Self {
        BoardEntry {
            entry: None,
            reader: None,
            board: None,
            name: None,
            key,
            last_scan: None,
            refused: Vec::new(),
        }
    }

    /// The entry's value, looking for a blackboard when none is read.
    pub(super) fn get(&mut self, node: &Node<ipc::Service>, fleet: &str) -> Option<T> {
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
    pub(super) fn look_for_another(&mut self, node: &Node<ipc::Service>, fleet: &str) -> bool {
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
            // Only the executor role's holder drives robots: a board written by any other
            // process (a stray program, a test tool) is refused, and its writer named.
            let writer = writer_of(&board);
            if writer.is_none() || writer != role_holder(node, fleet) {
                if !self.refused.contains(&name) {
                    let who = writer.map(|w| holder(&w).to_string());
                    eprintln!(
                        "paracord: refusing the setpoint board {name}: its writer ({}) does not hold the executor role of fleet {fleet}",
                        who.as_deref().unwrap_or("unknown")
                    );
                    self.refused.push(name);
                }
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
