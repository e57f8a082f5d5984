//! MEPaM, the 6-dof parallel robot of thesis chapter 5: three arms of two
//! actuated joints each, three rods of fixed direction to the platform; the
//! line-based law on the rods' Plücker lines.
//!
//! - [`model`]: geometry, IK, FK in every assembly mode, `J⁺`, the poses.
//! - [`sim`]: the plant (tracks its assembly mode); [`scene`]: what the
//!   camera draws and the rods' exact edges; [`estimate`] and [`detect`]:
//!   rod edges → lines → pose, and the rods found in a frame; [`law`]: the
//!   line-based law.
//! - [`schema`], [`validate`]: its scenario.
//! - [`build`]: each stage from a validated scenario.
//! - [`experiment`]: `thesis-mepam` (thesis 5.6).
//! - [`frame`]: what `supervisor render` and `bench camera` need of it.

pub mod build;
pub mod detect;
pub mod estimate;
pub mod experiment;
pub mod frame;
pub mod law;
pub mod map;
pub mod model;
mod robot;
pub mod scene;
pub mod schema;
pub mod sim;
pub mod validate;

pub use build::{CameraKind, Estimator};
pub use robot::Mepam;
