//! What a model must provide to become an FMU: its table, its defaults, and what a
//! communication step does. Nothing here knows of C or pointers.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::variables::Variable;

/// A co-simulation model behind the FMI boundary.
///
/// The value of every variable lives in `Self` and is reached through [`FmuModel::variables`];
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

    /// The variable table; the value reference of a row is its index.
    fn variables() -> &'static [Variable<Self>];

    /// The model with every variable at its default start value.
    fn with_defaults() -> Self;

    /// Check the parameters before the first step; the message names the parameter.
    fn validate(&self) -> Result<(), String>;

    /// Put the internal states where the start parameters say, at `start_time` (s).
    /// Called whenever a start value changes before initialization ends, so that outputs
    /// read in initialization mode are consistent.
    fn start(&mut self, start_time: f64);

    /// Refresh cached outputs after inputs or states changed (before any get).
    fn update_outputs(&mut self) {}

    /// Advance from `t` over `h` seconds (`h > 0`, finite, checked by the caller).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;
}
