//! The per-instance validation log. The debug-utils messenger appends every
//! message (severity, message-ID name, text) here; owners read and count it.
//! There is no global state: each `Instance` has its own log, so tests that
//! run as threads in one process see only their own messages.

use std::sync::Mutex;

pub use crate::types::Severity;

/// One message from the validation layer or the loader.
#[derive(Clone, Debug)]
pub struct Message {
    /// Error, warning or info.
    pub severity: Severity,
    /// `pMessageIdName`, e.g. `SYNC-HAZARD-READ-AFTER-WRITE`.
    pub id_name: String,
    /// `pMessage`: the message text.
    pub text: String,
}

/// Message IDs we deliberately ignore, each with its reason. Empty today:
/// validation 1.3.239 gives no false positives on what cobble records.
const SUPPRESSED: &[(&str, &str)] = &[];

/// Thread-safe log of validation messages for one instance.
#[derive(Default, Debug)]
pub struct ValidationLog {
    messages: Mutex<Vec<Message>>,
}

impl ValidationLog {
    pub(crate) fn push(&self, message: Message) {
        if SUPPRESSED.iter().any(|(id, _)| *id == message.id_name) {
            return;
        }
        if let Ok(mut m) = self.messages.lock() {
            m.push(message);
        }
    }

    /// A copy of every message so far.
    pub fn messages(&self) -> Vec<Message> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Number of (errors, warnings) so far.
    pub fn counts(&self) -> (usize, usize) {
        let m = self.messages();
        let e = m.iter().filter(|m| m.severity == Severity::Error).count();
        let w = m.iter().filter(|m| m.severity == Severity::Warning).count();
        (e, w)
    }

    /// Human-readable dump of every message, one per line.
    pub fn report(&self) -> String {
        self.messages()
            .iter()
            .map(|m| format!("[{:?}] {}: {}", m.severity, m.id_name, m.text))
            .collect::<Vec<_>>()
            .join("\n")
    }
}
