//! Model of a two-joint SCARA arm with nonlinear friction and parameter uncertainty, and the
//! three controllers of "A Novel Practical Robust Control Inheriting PID for SCARA Robot":
//! PID, model-based PD and the robust controller NRC.
//!
//! The equations are those of the project's `MODEL.md`, with the paper's misprints
//! corrected. Nothing here knows of FMI, files beyond TOML and CSV, or the command line.
//!
//! ```
//! use nalgebra::Vector2;
//! use scara_models::{simulate, state, ControlLaw, ControlLawKind, NominalModel, Plant,
//!                    Sinusoid, StepSettings};
//!
//! let plant = Plant::default(); // Table 1, full friction, the paper's Δm(t)
//! let mut nrc = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
//! let x0 = state(Vector2::new(0.1, 0.1), Vector2::repeat(std::f64::consts::FRAC_PI_6));
//! let run = simulate(&plant, &mut nrc, &Sinusoid::default(), StepSettings::default(), x0, 2.0)?;
//! assert_eq!(run.samples.len(), 2001);
//! # Ok::<(), scara_models::ModelError>(())
//! ```
#![forbid(unsafe_code)]

pub mod certificate;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod friction;
pub mod metrics;
pub mod params;
pub mod plant;
pub mod ranges;
pub mod reference;
pub mod sim;
#[cfg(test)]
mod test_support;

pub use certificate::{Certificate, LyapunovConstants};
pub use control::{
    ControlInput, ControlLaw, ControlLawKind, Controller, ModelBasedPd, NominalModel, Pid,
    RobustController,
};
pub use dynamics::InertiaConstants;
pub use error::{one_line, ModelError};
pub use friction::{FrictionModel, GaussianForm, SignFunction, SignFunctionKind};
pub use metrics::{TrackingMetrics, Window};
pub use params::{FittedParams, FrictionParams, RobotParams};
pub use plant::{state, MassUncertainty, Plant, State};
pub use ranges::short;
pub use ranges::{Range, Unit};
pub use reference::{
    FourierSeries, Reference, ReferenceKind, ReferenceSample, ReferenceSignal, Sinusoid, Step,
    TabulatedTrajectory,
};
pub use sim::{simulate, StepSettings, Trajectory};
