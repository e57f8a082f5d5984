//! The planar five-bar of thesis chapter 4: two actuated proximal links,
//! two observed distal legs meeting at the end effector; the leg-direction
//! law (eq. 4.23) and the line-based law (eq. 4.36).
//!
//! - [`model`]: geometry, IK/FK in both assembly modes, `J⁺`, singularity
//!   measures, the legs' lines.
//! - [`schema`]: its scenario (read and checked in `validate`).
//! - [`build`]: each stage from a validated scenario (the lockstep runner
//!   and every stage process build them the same way).
//! - [`experiment`]: `thesis-fivebar` (E1, E2, E3) and [`figures`], its
//!   singularity map.
//! - [`frame`]: what `supervisor render` and `bench camera` need of it.

pub mod build;
pub mod estimate;
pub mod experiment;
pub mod figures;
pub mod frame;
pub mod law;
mod laws;
pub mod map;
pub mod model;
mod robot;
pub mod scene;
pub mod schema;
pub mod sim;
mod validate;

pub use build::CameraKind;
pub use model::{AssemblyMode, FiveBar, FiveBarGeometry, RootSign, WorkingMode};
pub use robot::Fivebar;
pub use schema::Scenario;
