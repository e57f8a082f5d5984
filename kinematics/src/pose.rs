//! A rigid body's pose as six numbers `X = (x, y, z, φ1, φ2, φ3)`: its
//! position and its roll-pitch-yaw angles with `R = Rz(φ1) Ry(φ2) Rx(φ3)`
//! (thesis eqs. 5.21–5.22, MEPaM's platform).

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};

/// Pose of a body frame `E` in the base frame: position `(x, y, z)` and
/// roll-pitch-yaw angles `(φ1, φ2, φ3)` with `R = Rz(φ1) Ry(φ2) Rx(φ3)`
/// (eq. 5.22). Note the order: `φ1` is the rotation about `z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// `(x, y, z)` (m), the origin of `E` in the base frame.
    pub position_m: Vector3<f64>,
    /// `(φ1, φ2, φ3)` (rad): about `z`, then `y`, then `x`.
    pub rpy_rad: Vector3<f64>,
}

impl Pose {
    pub fn new(x: f64, y: f64, z: f64, phi1: f64, phi2: f64, phi3: f64) -> Self {
        Self { position_m: Vector3::new(x, y, z), rpy_rad: Vector3::new(phi1, phi2, phi3) }
    }

    /// From the pose vector `(x, y, z, φ1, φ2, φ3)`.
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    /// From the six pose numbers a stage value carries.
    pub fn from_array(v: [f64; 6]) -> Self {
        Self::new(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    /// The six pose numbers a stage value carries.
    pub fn to_array(&self) -> [f64; 6] {
        self.to_vector().into()
    }

    /// From its position and angles.
    pub fn from_parts(position_m: &[f64; 3], rpy_rad: &[f64; 3]) -> Self {
        Self { position_m: Vector3::from(*position_m), rpy_rad: Vector3::from(*rpy_rad) }
    }

    /// Angle (rad) of the rotation between two poses, `|∠(R_aᵀ R_b)|`, as
    /// `2 atan2(|v|, |w|)` of its quaternion `(w, v)`: exact down to
    /// round-off (the trace's `acos` loses everything below ~1e-8 rad).
    pub fn orientation_error_rad(&self, other: &Pose) -> f64 {
        let q = UnitQuaternion::from_rotation_matrix(&(self.rotation().inverse() * other.rotation()));
        2.0 * q.imag().norm().atan2(q.w.abs())
    }

    /// The pose vector `(x, y, z, φ1, φ2, φ3)`, the `X` of eqs. 5.19–5.34.
    pub fn to_vector(&self) -> Vector6<f64> {
        let (p, a) = (&self.position_m, &self.rpy_rad);
        Vector6::new(p.x, p.y, p.z, a.x, a.y, a.z)
    }

    pub fn is_finite(&self) -> bool {
        self.position_m.iter().chain(self.rpy_rad.iter()).all(|v| v.is_finite())
    }

    /// `R = Rz(φ1) Ry(φ2) Rx(φ3)` (eq. 5.22).
    pub fn rotation(&self) -> Rotation3<f64> {
        // nalgebra's (roll, pitch, yaw) is R = Rz(yaw) Ry(pitch) Rx(roll).
        Rotation3::from_euler_angles(self.rpy_rad.z, self.rpy_rad.y, self.rpy_rad.x)
    }

    /// `⁰_E T`: maps platform coordinates to base coordinates.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.position_m),
            UnitQuaternion::from_rotation_matrix(&self.rotation()),
        )
    }

    /// The pose of a rotation, angles on the canonical branch
    /// `φ2 ∈ [−π/2, π/2]`, `φ1, φ3 ∈ (−π, π]`.
    pub fn from_rotation(position_m: Vector3<f64>, rotation: &Rotation3<f64>) -> Self {
        let (roll, pitch, yaw) = rotation.euler_angles();
        Self { position_m, rpy_rad: Vector3::new(yaw, pitch, roll) }
    }

    /// From an isometry (canonical branch, see [`Pose::from_rotation`]).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self::from_rotation(iso.translation.vector, &iso.rotation.to_rotation_matrix())
    }

    /// The pose of a rotation with the angles closest to `reference`'s: of the
    /// two Euler branches `(φ1, φ2, φ3)` and `(φ1 + π, π − φ2, φ3 + π)`, each
    /// angle shifted by the multiple of 2π nearest the reference, the one
    /// nearest the reference. Keeps angle trajectories continuous.
    pub fn from_rotation_near(position_m: Vector3<f64>, rotation: &Rotation3<f64>, reference: &Pose) -> Self {
        let canonical = Self::from_rotation(position_m, rotation).rpy_rad;
        let other = Vector3::new(canonical.x + PI, PI - canonical.y, canonical.z + PI);
        let near = |a: Vector3<f64>| {
            Vector3::from_fn(|k, _| {
                let r = reference.rpy_rad[k];
                let v = a[k];
                if r.is_finite() {
                    v + TAU * ((r - v) / TAU).round()
                } else {
                    v
                }
            })
        };
        let (a, b) = (near(canonical), near(other));
        let rpy_rad = if (a - reference.rpy_rad).norm() <= (b - reference.rpy_rad).norm() { a } else { b };
        Self { position_m, rpy_rad }
    }

    /// The rotation matrix of eq. 5.22 written out, as the thesis prints it
    /// (used by the tests to pin the convention).
    pub fn rotation_matrix_eq_5_22(&self) -> Matrix3<f64> {
        let (s1, c1) = self.rpy_rad.x.sin_cos();
        let (s2, c2) = self.rpy_rad.y.sin_cos();
        let (s3, c3) = self.rpy_rad.z.sin_cos();
        Matrix3::new(
            c1 * c2,
            c1 * s2 * s3 - s1 * c3,
            c1 * s2 * c3 + s1 * s3,
            s1 * c2,
            s1 * s2 * s3 + c1 * c3,
            s1 * s2 * c3 - c1 * s3,
            -s2,
            c2 * s3,
            c2 * c3,
        )
    }

    /// Angular velocity axes of the angle rates: `∂R/∂φ_k = [ω_k]× R` with
    /// `ω_1 = z`, `ω_2 = Rz(φ1) y`, `ω_3 = Rz(φ1) Ry(φ2) x` (base frame).
    pub fn rate_axes_b(&self) -> [Vector3<f64>; 3] {
        let (s1, c1) = self.rpy_rad.x.sin_cos();
        let (s2, c2) = self.rpy_rad.y.sin_cos();
        [Vector3::z(), Vector3::new(-s1, c1, 0.0), Vector3::new(c1 * c2, s1 * c2, -s2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_rz_ry_rx_of_eq_5_22_and_round_trips() {
        let p = Pose::new(0.01, -0.02, 0.2, -0.7, 0.3, 1.1);
        assert!((p.rotation().into_inner() - p.rotation_matrix_eq_5_22()).norm() < 1e-15);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), -0.7);
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3);
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), 1.1);
        assert!(((rz * ry * rx).into_inner() - p.rotation().into_inner()).norm() < 1e-15);
        let back = Pose::from_isometry(&p.to_isometry());
        assert!((back.to_vector() - p.to_vector()).norm() < 1e-14);
        assert_eq!(Pose::from_vector(&p.to_vector()), p);
    }

    #[test]
    fn angles_near_a_reference_follow_its_branch_and_turns() {
        let p = Pose::new(0.01, -0.02, 0.2, -0.7, 0.3, 1.1);
        // the other Euler branch, one roll turn off
        let other = Pose::new(0.0, 0.0, 0.0, -0.7 + PI, PI - 0.3, 1.1 + PI - TAU);
        assert!((other.rotation().into_inner() - p.rotation().into_inner()).norm() < 1e-15);
        let near = Pose::from_rotation_near(p.position_m, &other.rotation(), &p);
        assert!((near.rpy_rad - p.rpy_rad).norm() < 1e-14, "{}", near.rpy_rad);
        // across ±π: φ1 = 3.1 seen from a reference at −3.0 is 3.1 − 2π
        let q = Pose::new(0.0, 0.0, 0.0, 3.1, 0.1, -3.1);
        let reference = Pose::new(0.0, 0.0, 0.0, -3.0, 0.1, -3.1);
        let near = Pose::from_rotation_near(Vector3::zeros(), &q.rotation(), &reference);
        assert!((near.rpy_rad - Vector3::new(3.1 - TAU, 0.1, -3.1)).norm() < 1e-14);
    }

    #[test]
    fn rate_axes_give_the_rotation_derivative() {
        let p = Pose::new(0.0, 0.0, 0.0, 0.4, -0.6, 1.3);
        let axes = p.rate_axes_b();
        let eps = 1e-7;
        for (k, w) in axes.iter().enumerate() {
            let mut a = p;
            let mut b = p;
            a.rpy_rad[k] += eps;
            b.rpy_rad[k] -= eps;
            let fd = (a.rotation().into_inner() - b.rotation().into_inner()) / (2.0 * eps);
            let analytic = crate::skew(w) * p.rotation().into_inner();
            assert!((fd - analytic).norm() < 1e-8, "axis {k}");
        }
    }
}
