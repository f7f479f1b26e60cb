//! Error types: [`CallError`] for a failing fmi2 call (native or imported), [`ImportError`] for
//! loading an FMU, [`PackageError`] for writing one.

#[cfg(feature = "import")]
use std::path::PathBuf;

use crate::ffi::Status;
#[cfg(feature = "import")]
use crate::md_read::ParseError;
use crate::state::Call;

/// One message an FMU sent through the logger callback.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// The status it was logged with.
    pub status: Status,
    /// The category (e.g. `logStatusError`).
    pub category: String,
    /// The formatted text.
    pub message: String,
}

impl std::fmt::Display for LogMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}] {}", self.status, self.message)
    }
}

/// An fmi2 call returned `fmi2Discard`, `fmi2Error` or worse (or was refused before the call,
/// e.g. for slices of different lengths). The messages the FMU logged are attached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{call} returned {status}{}", join(.messages))]
#[non_exhaustive]
pub struct CallError {
    /// The failing call.
    pub call: Call,
    /// What it returned.
    pub status: Status,
    /// The messages logged since the previous error.
    pub messages: Vec<LogMessage>,
}

fn join(messages: &[LogMessage]) -> String {
    messages
        .iter()
        .map(|m| format!(": {}", m.message))
        .collect()
}

impl CallError {
    /// An error for `call` without log messages.
    pub fn new(call: Call, status: Status, messages: Vec<LogMessage>) -> CallError {
        CallError {
            call,
            status,
            messages,
        }
    }

    /// Whether any logged message contains `text`.
    pub fn mentions(&self, text: &str) -> bool {
        self.messages.iter().any(|m| m.message.contains(text))
    }
}

/// Loading an FMU failed.
#[cfg(feature = "import")]
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// Reading the archive or a file in it failed.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The archive is not a valid zip file.
    #[error("cannot unzip {path}")]
    Unzip {
        /// The archive.
        path: PathBuf,
        /// The cause.
        #[source]
        source: zip::result::ZipError,
    },
    /// `modelDescription.xml` does not parse.
    #[error("invalid modelDescription.xml")]
    ModelDescription(#[source] ParseError),
    /// The FMU is not a co-simulation FMU of FMI 2.0.
    #[error("not an FMI 2.0 co-simulation FMU: {0}")]
    Unsupported(String),
    /// `binaries/linux64/<modelIdentifier>.so` is missing.
    #[error("the FMU has no binary {0}")]
    MissingBinary(PathBuf),
    /// The shared library does not load.
    #[error("cannot load {path}")]
    Library {
        /// The binary.
        path: PathBuf,
        /// The cause.
        #[source]
        source: libloading::Error,
    },
    /// A required fmi2 function is not exported.
    #[error("the binary does not export {name}")]
    Symbol {
        /// The function name.
        name: &'static str,
        /// The cause.
        #[source]
        source: libloading::Error,
    },
    /// No variable has this name.
    #[error("no variable named \"{0}\"")]
    UnknownVariable(String),
}

/// Writing an `.fmu` failed.
#[cfg(feature = "import")]
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PackageError {
    /// Reading an input or writing the archive failed.
    #[error("I/O error on {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The zip writer failed.
    #[error("cannot write the archive {path}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The cause.
        #[source]
        source: zip::result::ZipError,
    },
    /// A resource name would escape `resources/` or is empty.
    #[error("invalid resource name \"{0}\"")]
    ResourceName(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn call_error_displays_status_and_messages() {
        let e = CallError::new(
            Call::DoStep,
            Status::Error,
            vec![LogMessage {
                status: Status::Error,
                category: "logStatusError".into(),
                message: "boom".into(),
            }],
        );
        assert_eq!(e.to_string(), "fmi2DoStep returned fmi2Error: boom");
        assert!(e.mentions("boom") && !e.mentions("bang"));
    }
}
