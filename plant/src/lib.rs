//! The plant stage, for every robot: the trait a robot's simulated plant
//! implements ([`PlantStage`]: publish the state, integrate a command) and
//! the actuators every plant shares ([`Actuators`]: speed limit, lag,
//! substeps). Each
//! robot's plant (its joints, their integration, how it keeps its assembly
//! mode) lives in its `robots` module.
//!
//! This crate deliberately knows nothing of cameras, estimators, control
//! laws or transport.

pub mod actuators;
pub mod stage;

pub use actuators::Actuators;
pub use stage::PlantStage;
