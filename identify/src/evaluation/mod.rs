//! The evaluation matrix (issue 8, item 1): identification on logs from experiment
//! classes that differ from one another and from `scara synth`'s defaults, written by a
//! second, independent implementation of the plant, each class with several true robots;
//! per class the parameter errors, the coverage of the 95 % intervals, the flags, the
//! residual against the noise floor, the fit's time and status, and whether the issue's
//! targets hold.
//!
//! - [`plant`]: the independent plant, its integrator and closed loop.
//! - [`trajectories`]: random Fourier excitations and point-to-point moves with dwells.
//! - [`classes`]: the classes, the true robots, and the logs they write.
//! - [`metrics`]: what is measured, defined; the targets.
//! - [`run`]: the matrix, in parallel, reproducible from its seed.
//! - [`render`]: Markdown and CSV.
//!
//! `cargo run --release -p scara-identify --example evaluation_matrix -- --robots 10 --out DIR`
//! runs it all.
//!
//! ```no_run
//! use scara_identify::evaluation::{render, run_matrix, MatrixSettings};
//! let result = run_matrix(&MatrixSettings { robots: 3, ..MatrixSettings::default() }, &|_| {})?;
//! println!("{}", render::markdown(&result, ""));
//! # Ok::<(), scara_identify::IdentifyError>(())
//! ```

pub mod classes;
pub mod metrics;
pub mod plant;
pub mod render;
pub mod run;
pub mod trajectories;

pub use classes::{
    draw_truth, generate, generate_with_noise, standard_classes, true_values, ClassSpec,
    ControllerSpec, Experiment, LoggingSpec, Mismatch, TrajectorySpec,
};
pub use metrics::{
    flag_of, noise_floor, quantile, summarise, ClassSummary, FitOutcome, LogOutcome,
};
pub use plant::{EvaluationPlant, LuGre, PlantFriction};
pub use run::{run_matrix, ClassRun, MatrixResult, MatrixSettings, Method};
