//! Pure geometry and robot models of legservo: Plücker lines, the pinhole
//! camera, cylindrical legs and their image edges, the measurement noise models
//! that work on exact edges, and the five-bar mechanism (thesis chapters 3–4).
//!
//! Conventions are those of `docs/frames.md`: `c_from_b` maps base
//! coordinates to camera coordinates, a line is `(u, h)` with `h = P × u`,
//! pixel `(i, j)` has its centre at `(u, v) = (i, j)`.
//!
//! This crate deliberately knows nothing of processes, iceoryx2, wgpu, files or
//! scenarios: every function is a deterministic computation on its arguments.

pub mod camera;
pub mod cylinder;
pub mod error;
pub mod fivebar;
pub mod measurement;
pub mod plucker;
pub mod stage;

pub use camera::{CameraModel, Intrinsics};
pub use cylinder::{axis_from_edges, edges_of_cylinder};
pub use error::GeometryError;
pub use fivebar::{AssemblyMode, FiveBar, FiveBarGeometry, RootSign, WorkingMode};
pub use measurement::NoiseModel;
pub use plucker::Line;

/// Re-exported so downstream crates use the same nalgebra as this one.
pub use nalgebra;

/// Skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
