//! The Gough–Stewart platform (6-UPS hexapod): six prismatic legs between
//! base joints on a ring and platform joints; the leg-direction law
//! (Andreff 2007), the line-based law and `line-joint` on the observed legs'
//! lines, the observed legs a scenario's choice (three to six).
//!
//! - [`model`]: geometry, IK, Newton FK, `J_inv`, the Type 2 measure.
//! - [`schema`]: its scenario and what is checked of it.
//! - [`build`]: the plant (tracks its pose), the camera's body, the
//!   estimator and the servo, each from a validated scenario; [`scene`]:
//!   what the camera draws and the legs' exact edges.
//! - [`estimate`]: leg edges → lines → the pose (Gauss–Newton).
//! - [`law`]: the three laws.
//! - [`experiment`]: `gough`; [`map`]: the convergence map's slices.

pub mod build;
pub mod estimate;
pub mod experiment;
pub mod law;
pub mod map;
pub mod model;
mod robot;
pub mod scene;
pub mod schema;

pub use robot::Gough;
pub use schema::GoughScenario;
