//! MEPaM, the 6-dof parallel robot of thesis chapter 5: three arms of two
//! actuated joints each, three rods of fixed direction to the platform; the
//! line-based law on the rods' Plücker lines.
//!
//! - [`build`]: each stage from a validated scenario.
//! - [`summary`]: its `summary.json` (the five-bar's fields with the
//!   orientation error and tolerance).
//! - [`experiment`]: `thesis-mepam` (thesis 5.6).
//! - [`frame`]: `supervisor render`.

pub mod build;
pub mod experiment;
pub mod frame;
mod robot;
pub mod summary;

pub use build::{CameraKind, Estimator};
pub use robot::Mepam;
pub use summary::Summary;
