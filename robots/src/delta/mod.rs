//! The Delta (Clavel's 3-dof translational parallel robot): three actuated
//! upper arms, three forearms (the observed legs) to a platform that only
//! translates; the leg-direction law and the line-based law on the
//! forearms' lines, as the five-bar's carried to three legs in space.
//!
//! - [`model`]: geometry, IK (a working mode per arm), FK (both assembly
//!   modes), `J⁺`, Type 1 / Type 2 measures, the laws' matrices.
//! - [`schema`]: its scenario (read and checked in `validate`).
//! - [`sim`]: the plant; [`scene`]: what the camera draws and the
//!   forearms' exact edges; [`estimate`]: forearm edges → lines → platform
//!   point; [`law`]: both laws.
//! - [`build`]: each stage from a validated scenario.
//! - [`experiment`]: `delta` and [`figures`], its singularity map.
//! - [`frame`]: what `supervisor render` and `bench camera` need of it.

pub mod build;
pub mod estimate;
pub mod experiment;
pub mod figures;
pub mod frame;
pub mod law;
pub mod map;
pub mod model;
mod robot;
pub mod scene;
pub mod schema;
pub mod sim;
mod validate;

pub use build::CameraKind;
pub use robot::Delta;
pub use schema::DeltaScenario;
