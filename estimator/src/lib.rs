//! The estimator stage, for every robot: the trait a robot's estimator
//! implements ([`EstimatorStage`]: leg lines, and the pose they give, from
//! exact edges or from a frame), the image-space edge detector every
//! robot's estimator uses ([`detector`]: a moving-edges tracker after ViSP's
//! `vpMeLine`, sub-pixel edge locators, a robust line fit) with the
//! other parts' silhouettes it leaves out ([`silhouette`]), and one leg's
//! edges and line ([`leg`]). Each robot's
//! estimator (which legs, their prediction, the pose from the lines) lives
//! in its `robots` module.
//!
//! This crate knows the *calibrated* camera's image only: nothing of
//! robots, control laws or transport.

pub mod detector;
mod image;
pub mod leg;
pub mod silhouette;
pub mod stage;
pub mod trace;

pub use detector::{DetectorConfig, EdgeDetector, EdgeFit, EdgeLocator, GreyImage, Polarity};
pub use leg::{leg_line, LegSearch};
pub use stage::EstimatorStage;
pub use trace::{DetectionTrace, FittedEdge, KeptTrace};

/// Edge points of one edge: (point, kept by the robust fit).
pub type EdgePoints = Vec<(nalgebra::Vector2<f64>, bool)>;
