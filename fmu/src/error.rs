//! The errors of the FMU crate: [`FmuError`], why an FMI call, a state snapshot or the
//! packaging failed (every variant becomes `fmi2Error` at the boundary, its message sent on
//! one line through the importer's logger), and [`FmuModelError`], what a model's own checks
//! refuse, which the instance reports inside [`FmuError::Model`] or [`FmuError::Failed`]
//! with the FMI function.

use scara_models::ranges::short;
use thiserror::Error;

use crate::variables::VariableType;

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
        expected: Option<VariableType>,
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
    /// The model refused a value, its parameters or a step; nothing changed.
    #[error("{function}: {error}")]
    Model {
        /// The FMI function.
        function: &'static str,
        /// What the model refused, naming the variable.
        #[source]
        error: FmuModelError,
    },
    /// A step or an output that is not finite: the instance is now in the Error state.
    #[error("{function}: {error}; the instance is now in the Error state")]
    Failed {
        /// The FMI function.
        function: &'static str,
        /// What failed.
        #[source]
        error: FmuModelError,
    },
    /// A function this FMU does not provide (its capability flag is false).
    #[error("{function} is not supported by this FMU ({capability} is false)")]
    Unsupported {
        /// The FMI function.
        function: &'static str,
        /// The capability flag in modelDescription.xml that says so.
        capability: &'static str,
    },
    /// A serialized FMU state that cannot be restored here: not one of this model and
    /// model description, or not readable as one.
    #[error("fmi2DeSerializeFMUstate: {0}")]
    BadSnapshot(String),
    /// A serialized FMU state of this model whose contents its checks refuse.
    #[error("fmi2DeSerializeFMUstate: the state is refused: {0}")]
    RefusedSnapshot(#[source] FmuModelError),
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

/// What a model, or the instance on its behalf, refuses: a value out of its range,
/// parameters that do not fit together, a step too long or not finite, a restored state
/// that the model could not have reached. Each message names the variable.
#[derive(Debug, Error)]
pub enum FmuModelError {
    /// A value outside its range, or parameters that do not fit together: the model
    /// crate's check, naming the parameter.
    #[error(transparent)]
    Invalid(#[from] scara_models::ModelError),
    /// An enumeration value that is no item of its type.
    #[error("{name} = {value}: not an item of its enumeration {type_name}")]
    NotAnItem {
        /// The variable.
        name: &'static str,
        /// The value.
        value: i32,
        /// The enumeration type.
        type_name: &'static str,
    },
    /// A value that is not finite.
    #[error("{name} = {} is not finite", short(*value))]
    NotFinite {
        /// The variable.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// A communication step that would take more RK4 steps than one call may.
    #[error(
        "communicationStepSize {} s would take {} RK4 steps of internal_step {} s; one step \
         may take at most {max} (a communication step of up to {} s)",
        short(*step),
        if rk4_steps.is_finite() { short(*rk4_steps) } else { format!("more than {}", short(f64::MAX)) },
        short(*internal_step),
        short(*max as f64 * internal_step)
    )]
    TooManySteps {
        /// The communication step (s).
        step: f64,
        /// The RK4 steps it would take.
        rk4_steps: f64,
        /// The RK4 step (s).
        internal_step: f64,
        /// The most RK4 steps one call may take.
        max: u64,
    },
    /// A communication step of the closed loop that is not a whole number of control
    /// periods; it is not taken.
    #[error(
        "communicationStepSize {} s is not a whole number of control periods (control_period \
         = {} s); the controller samples every control period and a step must end on a \
         sampling instant",
        short(*step),
        short(*period)
    )]
    NotWholePeriods {
        /// The communication step (s).
        step: f64,
        /// The control period (s).
        period: f64,
    },
    /// A plant step whose result is not finite; it is not taken.
    #[error(
        "the plant state is no longer finite at t = {} s (tau = [{}, {}] N.m); the step is \
         not taken",
        short(*time),
        short(tau[0]),
        short(tau[1])
    )]
    Diverged {
        /// Where the step would have ended (s).
        time: f64,
        /// The torques held over it (N·m).
        tau: [f64; 2],
    },
    /// A restored state whose values derived from the parameters are not what the
    /// parameters give.
    #[error("{0}")]
    Inconsistent(&'static str),
    /// A restored reference whose own time is not the instance's.
    #[error("the reference's time {} s is not the instance's time {} s", short(*own), short(*instance))]
    TimeMismatch {
        /// The reference's time (s).
        own: f64,
        /// The instance's time (s).
        instance: f64,
    },
    /// A restored state whose time is before its start time.
    #[error("time {} s is before startTime {} s", short(*time), short(*start))]
    BeforeStart {
        /// The time (s).
        time: f64,
        /// The start time (s).
        start: f64,
    },
    /// A restored state whose stop time is before its start time or its time.
    #[error(
        "stopTime {} s is before startTime {} s or the time {} s",
        short(*stop),
        short(*start),
        short(*time)
    )]
    AfterStop {
        /// The stop time (s).
        stop: f64,
        /// The start time (s).
        start: f64,
        /// The time (s).
        time: f64,
    },
}

impl FmuError {
    /// The message on one line, for a logger.
    pub fn one_line(&self) -> String {
        scara_models::one_line(&self.to_string())
    }

    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        FmuError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
