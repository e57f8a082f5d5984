//! The plant stage, for every robot: the trait a robot's simulated plant
//! implements ([`PlantStage`]: publish the state, integrate a command) and
//! the actuators every plant shares ([`Actuators`]: speed limit, lag,
//! substeps). The
//! plant of every robot (`robots::integrate::Plant`) integrates its joints
//! through these; each robot's `robots` module says only whether its joints
//! can be assembled and how it keeps its assembly mode.
//!
//! This crate deliberately knows nothing of cameras, estimators, control
//! laws or transport.

pub mod actuators;
pub mod stage;

pub use actuators::Actuators;
pub use stage::PlantStage;
