//! The one error type of the identification crate.
//!
//! `Err` is for bad input and bad settings only. A fit that runs but does not converge is
//! a [`crate::report::FitStatus`] in its report, never an error.

use scara_models::ModelError;
use thiserror::Error;

/// What can go wrong before or around a fit: unreadable or malformed logs, settings that
/// cannot work, files that cannot be written.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IdentifyError {
    /// A log with a bad header, row or cell. The message is one line and names the place.
    #[error("{file}, line {line}{}: {message}", column.as_ref().map(|c| format!(", column {c}")).unwrap_or_default())]
    Data {
        /// The file's path.
        file: String,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// The column's name as written in the file, where one is at fault.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A file that cannot be read or written.
    #[error("{file}: {message}")]
    Io {
        /// The file's path.
        file: String,
        /// The system's message.
        message: String,
    },
    /// A setting that cannot work (cut-off above Nyquist, negative tolerance, ...).
    #[error("{name}: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: String,
        /// Why it is rejected.
        reason: String,
    },
    /// An error of the model crate (bad robot file, bad simulation settings).
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl IdentifyError {
    pub(crate) fn setting(name: &str, reason: impl Into<String>) -> Self {
        IdentifyError::InvalidSetting {
            name: name.to_owned(),
            reason: reason.into(),
        }
    }

    pub(crate) fn data(
        file: &str,
        line: usize,
        column: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        IdentifyError::Data {
            file: file.to_owned(),
            line,
            column: column.map(str::to_owned),
            message: message.into(),
        }
    }

    pub(crate) fn io(file: &std::path::Path, e: impl std::fmt::Display) -> Self {
        IdentifyError::Io {
            file: file.display().to_string(),
            message: e.to_string(),
        }
    }
}
