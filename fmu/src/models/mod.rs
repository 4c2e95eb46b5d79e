//! The three models: plant, controller and reference, each with its variable table, and
//! the closed loop of the three in one FMU.

pub mod closed_loop;
pub mod controller;
pub mod plant;
pub mod plant_jacobian;
pub mod reference;

pub use closed_loop::ClosedLoopFmu;
pub use controller::ControllerFmu;
pub use plant::PlantFmu;
pub use reference::ReferenceFmu;

use scara_models::SignFunction;

/// `(sign_epsilon, sign_accel_epsilon)` of a sign function; the exact one keeps the
/// default scales, for a later switch to smooth.
pub(crate) fn sign_scales(sign: SignFunction) -> (f64, f64) {
    match sign {
        SignFunction::Smooth {
            epsilon,
            accel_epsilon,
        } => (epsilon, accel_epsilon),
        SignFunction::Exact => match SignFunction::default() {
            SignFunction::Smooth {
                epsilon,
                accel_epsilon,
            } => (epsilon, accel_epsilon),
            SignFunction::Exact => (1e-3, scara_models::friction::DEFAULT_ACCEL_EPSILON),
        },
    }
}
