//! The three models: plant, controller and reference, each with its variable table.

pub mod controller;
pub mod plant;
pub mod reference;

pub use controller::ControllerFmu;
pub use plant::PlantFmu;
pub use reference::ReferenceFmu;
