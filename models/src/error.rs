//! The one error type of the model crate.

use thiserror::Error;

use crate::ranges::{short, with_unit, Unit};

/// What can go wrong when building or running a model: bad parameters, bad files, bad
/// settings. A simulation that runs is never an error, whatever it shows.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter has a value the model cannot use.
    #[error("{name} = {}: {reason}", short(*value))]
    InvalidParameter {
        /// The parameter's name as in `MODEL.md`.
        name: String,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// A parameter or signal outside its range ([`crate::ranges`]).
    #[error("{name} = {} is outside its range [{}, {}]{}", with_unit(*value, *unit), short(*min), short(*max), unit.suffix())]
    OutOfRange {
        /// The parameter's name.
        name: String,
        /// The rejected value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Unit of the value and the bounds.
        unit: Unit,
    },
    /// A parameter error found in a file.
    #[error("{file}: {source}")]
    InFile {
        /// The file's path.
        file: String,
        /// The error inside it.
        source: Box<ModelError>,
    },
    /// A TOML file that does not parse into the expected shape.
    #[error("{file}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Toml {
        /// The file's path.
        file: String,
        /// The parser's message, on one line.
        message: String,
        /// The line of the offending key or value, where known.
        line: Option<usize>,
    },
    /// A file that cannot be read.
    #[error("{file}: {message}")]
    Io {
        /// The file's path.
        file: String,
        /// The system's message.
        message: String,
    },
    /// A data file with a bad row or column.
    #[error("{file}, line {line}{}: {message}", column.as_ref().map(|c| format!(", column {c}")).unwrap_or_default())]
    Data {
        /// The file's path.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The column's name, where one is at fault.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A run whose state, torque or reference stopped being finite: the inputs were
    /// finite but beyond what the model can integrate.
    #[error("the simulation left the finite range at t = {} s: {what} is {}", short(*time), short(*value))]
    NotFinite {
        /// Simulated time of the first non-finite value (s).
        time: f64,
        /// Which quantity (`q1`, `tau2`, `qd1`, ...).
        what: String,
        /// Its value (NaN or ±inf).
        value: f64,
    },
    /// A setting (step sizes, durations, windows) that cannot work.
    #[error("{name}: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: String,
        /// Why it is rejected.
        reason: String,
    },
}

impl ModelError {
    /// Attach the file in which this error was found.
    pub fn in_file(self, file: &str) -> Self {
        ModelError::InFile {
            file: file.to_owned(),
            source: Box::new(self),
        }
    }

    pub(crate) fn setting(name: &str, reason: impl Into<String>) -> Self {
        ModelError::InvalidSetting {
            name: name.to_owned(),
            reason: reason.into(),
        }
    }
}

/// A message on one line: runs of whitespace, line breaks included, become one space (the
/// messages of parsers and the system span lines; every error here is one line).
pub fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(short(1e-300), "1e-300");
        assert_eq!(short(-1.5e200), "-1.5e200");
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(1234.5), "1234.5");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::NAN), "NaN");
        let e = ModelError::InvalidParameter {
            name: "substep".into(),
            value: 1e-300,
            reason: "too small".into(),
        };
        assert_eq!(e.to_string(), "substep = 1e-300: too small");
    }
}
