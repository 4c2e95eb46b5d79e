//! The evaluation matrix (issue 8, item 1): identification on logs from experiment
//! classes that differ from one another and from `scara synth`'s defaults, written by a
//! second, independent implementation of the plant.
//!
//! - [`plant`]: the independent plant, its integrator and closed loop.
//! - [`trajectories`]: random Fourier excitations and point-to-point moves with dwells.

pub mod plant;
pub mod trajectories;

pub use plant::{EvaluationPlant, LuGre, PlantFriction};
