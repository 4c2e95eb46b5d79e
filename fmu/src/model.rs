//! What a model must provide to become an FMU: its table, its defaults, and what a
//! communication step does. Nothing here knows of C or pointers.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::FmuModelError;
use crate::variables::Table;

/// A co-simulation model behind the FMI boundary.
///
/// The value of every variable lives in `Self` and is reached through [`FmuModel::table`];
/// `Self` is also what an FMU state snapshot serializes, so it holds parameters, inputs and
/// internal states, and nothing that cannot be restored in another process.
pub trait FmuModel: Clone + Serialize + DeserializeOwned + 'static {
    /// `modelIdentifier`: the name of the shared library and the FMU file.
    const MODEL_IDENTIFIER: &'static str;
    /// One-line description of the model (`modelDescription.xml` `description`).
    const DESCRIPTION: &'static str;
    /// Preferred communication step (s), the `DefaultExperiment` `stepSize`.
    const DEFAULT_STEP: f64 = 1e-3;
    /// `true` when outputs depend on the current inputs without a step in between (the
    /// controller); `false` when they depend on states and time only.
    const DIRECT_FEEDTHROUGH: bool;

    /// `canHandleVariableCommunicationStepSize`: whether any positive communication step
    /// may follow any other (the plant, controller and reference), or only the model's
    /// own constraint allows some (the closed loop: whole control periods).
    const VARIABLE_COMMUNICATION_STEP: bool = true;

    /// The variable table.
    fn table() -> Table<Self>;

    /// The model with every variable at its default start value.
    fn with_defaults() -> Self;

    /// Check the parameters before the first step, beyond each variable's own range (which
    /// the instance checks from the table): the relations between them, through the model
    /// crate's `validate`. The error names the parameter.
    fn validate(&self) -> Result<(), FmuModelError>;

    /// Check what a restored state holds besides parameters, inputs, outputs and locals
    /// (which the instance checks from the table): internal states in range, values
    /// derived from the parameters equal to what the parameters give. `time` is the
    /// instance's time in that state.
    fn check_state(&self, _time: f64) -> Result<(), FmuModelError> {
        Ok(())
    }

    /// Put the internal states where the start parameters say, at `start_time` (s).
    /// Called whenever a start value changes before initialization ends, so that outputs
    /// read in initialization mode are consistent.
    fn start(&mut self, start_time: f64);

    /// Refresh cached outputs after inputs or states changed (before any get). The
    /// instance then checks that every output is finite.
    fn update_outputs(&mut self) {}

    /// Refuse a communication step of `h` seconds before it is taken, when it would take
    /// more work than one call may (the plant's cap on RK4 steps). Nothing changes.
    fn check_step(&self, _h: f64) -> Result<(), FmuModelError> {
        Ok(())
    }

    /// Advance from `t` over `h` seconds (`h > 0`, finite, checked by the caller). On an
    /// error (a result that is not finite) the model keeps its state from before the step.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuModelError>;
}
