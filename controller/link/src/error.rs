use std::path::PathBuf;
use thiserror::Error;

use crate::lcm::LcmError;

/// Errors of the transport layer (sessions, keys, publishers, log files).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LinkError {
    /// A robot or run id cannot be used inside a key expression.
    #[error("invalid id {id:?}: {reason}")]
    InvalidId {
        /// The id.
        id: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A zenoh call failed.
    #[error("zenoh: {what}: {source}")]
    Zenoh {
        /// What was being done.
        what: String,
        /// Zenoh's error.
        source: zenoh::Error,
    },
    /// A zenoh configuration could not be built or read.
    #[error("zenoh config {path:?}: {source}")]
    Config {
        /// The file, if one was given.
        path: Option<PathBuf>,
        /// Zenoh's error.
        source: zenoh::Error,
    },
    /// A message could not be encoded or decoded.
    #[error(transparent)]
    Lcm(#[from] LcmError),
    /// A file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An LCM log file is malformed.
    #[error("LCM log malformed at byte {offset}: {reason}")]
    EventLog {
        /// Where the bad event starts.
        offset: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A round-trip measurement got no answer.
    #[error("no reply within {timeout_ms} ms ({got} of {wanted} replies)")]
    NoReply {
        /// The per-message timeout, ms.
        timeout_ms: u64,
        /// Replies received.
        got: usize,
        /// Replies wanted.
        wanted: usize,
    },
}

impl LinkError {
    pub(crate) fn zenoh(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> Self {
        let what = what.into();
        move |source| LinkError::Zenoh { what, source }
    }
}
