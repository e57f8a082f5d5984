//! Pure geometry and robot models of legservo: Plücker lines, the pinhole
//! camera, cylindrical legs and their image edges, the measurement noise models
//! that work on exact edges: what every robot shares (each robot's model lives
//! in the `robots` crate).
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
pub mod measurement;
pub mod plucker;
pub mod poly;
pub mod pose;
pub mod stage;
pub mod windows;

pub use camera::{CameraModel, Intrinsics};
pub use cylinder::{axis_from_edges, edges_of_cylinder};
pub use error::GeometryError;
pub use measurement::NoiseModel;
pub use plucker::Line;
pub use windows::{RowSpans, Windows};

/// Re-exported so downstream crates use the same nalgebra as this one.
pub use nalgebra;

/// Skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Wrap an angle to `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn skew_is_the_cross_product() {
        let (v, w) = (nalgebra::Vector3::new(0.3, -1.2, 2.0), nalgebra::Vector3::new(-0.7, 0.4, 1.1));
        assert!((skew(&v) * w - v.cross(&w)).norm() < 1e-15);
        assert!((skew(&v) + skew(&v).transpose()).norm() == 0.0);
    }
}
