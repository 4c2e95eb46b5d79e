//! The one error type of the FMU crate. Every variant becomes `fmi2Error` at the boundary,
//! with its message sent, on one line, through the importer's logger.

use thiserror::Error;

/// Why an FMI call, a state snapshot or the packaging failed.
#[derive(Debug, Error)]
pub enum FmuError {
    /// A function called in a state where the FMI 2.0 state machine does not allow it.
    #[error("illegal call sequence: {function} is not allowed in state {state}")]
    IllegalCall {
        /// The FMI function.
        function: &'static str,
        /// The instance's state.
        state: &'static str,
    },
    /// A value reference that names no variable of the wanted type.
    #[error("{function}: unknown value reference {vr}{}", expected.map(|t| format!(" for type {t}")).unwrap_or_default())]
    UnknownReference {
        /// The FMI function.
        function: &'static str,
        /// The rejected value reference.
        vr: u32,
        /// The type the function handles, when the reference exists with another type.
        expected: Option<&'static str>,
    },
    /// A variable that cannot be set now (an output, or a fixed parameter after
    /// initialization).
    #[error("{function}: {name} cannot be set: {reason}")]
    NotSettable {
        /// The FMI function.
        function: &'static str,
        /// The variable.
        name: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A value that is not allowed for a variable (NaN, infinite, not an enumeration item).
    #[error("{function}: {name} = {value} rejected: {reason}")]
    BadValue {
        /// The FMI function.
        function: &'static str,
        /// The variable.
        name: &'static str,
        /// The rejected value, as text.
        value: String,
        /// Why.
        reason: &'static str,
    },
    /// A bad argument to a function (null pointer, step size, communication point...).
    #[error("{function}: {message}")]
    BadArgument {
        /// The FMI function.
        function: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The model rejected its parameters or failed during a step.
    #[error("{function}: {message}")]
    Model {
        /// The FMI function.
        function: &'static str,
        /// The model's message, naming the parameter or the failure.
        message: String,
    },
    /// A function this FMU does not provide (its capability flag is false).
    #[error("{function} is not supported by this FMU ({capability} is false)")]
    Unsupported {
        /// The FMI function.
        function: &'static str,
        /// The capability flag in modelDescription.xml that says so.
        capability: &'static str,
    },
    /// A serialized FMU state that cannot be restored here.
    #[error("fmi2DeSerializeFMUstate: {0}")]
    BadSnapshot(String),
    /// A start-value file that does not fit the model.
    #[error("{file}: {message}")]
    StartValues {
        /// The file.
        file: String,
        /// What is wrong, naming the variable.
        message: String,
    },
    /// An archive that cannot be imported (by [`crate::import`]), or a call on an imported
    /// instance that failed.
    #[error("{file}: {message}")]
    Import {
        /// The archive, folder or model concerned.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// A file or directory that cannot be read or written (packaging).
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
}

impl FmuError {
    /// The message on one line, for a logger.
    pub fn one_line(&self) -> String {
        self.to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    }

    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        FmuError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
