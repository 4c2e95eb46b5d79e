//! Identification of the SCARA arm's friction parameters and nominal masses from
//! experiment logs (MODEL.md section 5), with an honest statement of how well each is
//! known; plus synthetic experiments and excitation design for learning the workflow.
//!
//! With the CAD geometry and inertias known (`I1, I2, m3, c1, c2, l1, l2, l3`), the torque
//! is linear in `m1, m2, m4`; `m2` and `m4` are fixed by `b` and `δ`, `m1` only weakly by
//! `a` (sensitivity `c1²`), which the report shows as a large standard error. Without the
//! CAD inertias only the base parameters `a, b, δ` would be identifiable. `d` and `c`
//! enter only through `|d + c|` and `|d − c|`: the fit reports them with `c ≥ d` and says
//! whether it swapped them.
//!
//! ```no_run
//! use scara_identify::{identify, ExperimentLog, FitSettings, LogOptions};
//! use scara_models::RobotParams;
//! let log = ExperimentLog::read("run1.csv".as_ref(), &LogOptions::default())?;
//! let fitted = identify(&[log], None, &RobotParams::default(), &FitSettings::default(), &|_, _| {})?;
//! let m4 = fitted.report.parameter("m4").unwrap();
//! println!("m4 = {:.3} ± {:.3} {}", m4.value, m4.std_error, m4.unit);
//! # Ok::<(), scara_identify::IdentifyError>(())
//! ```
#![forbid(unsafe_code)]

pub mod checks;
mod coarse;
pub mod dataset;
pub mod error;
pub mod evaluation;
pub mod excite;
pub mod filter;
pub mod fit;
pub mod linear;
mod lm;
pub mod log;
pub mod offset;
pub mod output;
pub mod params;
pub mod refine;
mod regressor;
pub mod report;
pub mod search;
pub mod shooting;
pub mod stats;
mod sweep;
pub mod synth;

pub use checks::{CheckSettings, Checks};
pub use dataset::{Dataset, RegimeShares, RestDwell, TorqueComparison};
pub use error::IdentifyError;
pub use excite::{design, Excitation, ExciteSettings};
pub use fit::{fit, fit_with_progress, identify, FitSettings, Identification, Progress};
pub use log::{ColumnMap, CurrentScaling, ExperimentLog, LogOptions};
pub use offset::TorqueOffset;
pub use output::{fitted_params, fitted_toml, undetermined};
pub use params::{Estimate, Parameter, ParameterSpec, PARAMETERS, PARAM_NAMES, PARAM_UNITS};
pub use refine::{refine, RefineSettings, Refinement};
pub use regressor::NonlinearParams;
pub use report::{FitReport, FitStatus, ParameterEstimate};
pub use search::{default_starts, OuterSearch, SearchRun};
pub use shooting::{refine_by_shooting, ShootingRefinement, ShootingSettings};
pub use synth::{demo_truth, standard_excitation, synthesize, SynthSettings};
