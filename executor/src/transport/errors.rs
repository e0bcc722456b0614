//! What goes wrong in the IPC layer.

use std::fmt;

/// A failure of the IPC layer, with what was being done.
#[derive(Debug, Clone, PartialEq)]
pub struct TransportError(pub String);

impl fmt::Display for TransportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TransportError {}

pub(super) fn err<E: fmt::Debug>(what: &str) -> impl FnOnce(E) -> TransportError + '_ {
    move |e| TransportError(format!("{what}: {e:?}"))
}
