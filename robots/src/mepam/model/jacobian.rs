//! First-order kinematics (thesis 5.3.5, eqs. 5.29–5.34) and the singularity
//! measures (5.4–5.5, eqs. 5.36, 5.42).
//!
//! The constraints are `f = (ⁱB_ix(X) − ⁱA_ix(q), ⁱB_iz(X) − ⁱA_iz(q))`,
//! `i = 1, 2, 3`, rows ordered `(x_1, z_1, x_2, z_2, x_3, z_3)` like
//! `q = (θ_1a, θ_1b, θ_2a, θ_2b, θ_3a, θ_3b)`. Differentiating,
//! `A ẋ + B q̇ = 0` (eq. 5.33) with `A = ∂f/∂X`, `B = ∂f/∂q`, and
//! `q̇ = J⁺ ẋ`, `J⁺ = −B⁻¹ A` (eq. 5.34). Here `ẋ` is the time derivative of
//! the pose *vector* `X = (x, y, z, φ1, φ2, φ3)` (angle rates, not the
//! angular velocity), so `J⁺ = ∂ik/∂X`.

use nalgebra::{Matrix2, Matrix3x6, Matrix6, Vector3, Vector6};

use super::{ensure_finite, Mepam, Pose, ARMS};
use kinematics::{skew, GeometryError};

/// Smallest `|sin(θ_ia − θ_ib)|` for which [`Mepam::inverse_jacobian`] is
/// computed; below it the arm is stretched or folded (eq. 5.36).
pub const SERIAL_SINGULARITY_TOL: f64 = 1e-9;

/// The singularity measures at a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularities {
    /// `sin(θ_ia − θ_ib)` per arm (eq. 5.36 without `(d1 d2)³`): zero when
    /// arm `i` is stretched or folded (serial singularity). Negative in the
    /// default elbow branch `θ_ib − θ_ia ∈ (0, π)`.
    pub serial: [f64; ARMS],
    /// [`Mepam::parallel_singularity`]: zero at a parallel singularity of the
    /// 3-PPPS hidden robot, which is the real robot's (thesis 5.5).
    pub parallel: f64,
}

impl Mepam {
    /// `∂B_i/∂X = [I | ω_1 × r_i, ω_2 × r_i, ω_3 × r_i]` with `r_i = R ᴱB_i`
    /// and the rate axes `ω_k` of [`Pose::rate_axes_b`] (from eq. 5.21).
    fn vertex_jacobians(&self, pose: &Pose) -> [Matrix3x6<f64>; ARMS] {
        let r = pose.rotation();
        let axes = pose.rate_axes_b();
        std::array::from_fn(|i| {
            let ri = r * self.geometry.vertices_e_m[i];
            let mut m = Matrix3x6::zeros();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(&nalgebra::Matrix3::identity());
            for (k, w) in axes.iter().enumerate() {
                m.set_column(3 + k, &w.cross(&ri));
            }
            m
        })
    }

    /// `A = ∂f/∂X` (eq. 5.33): rows `x_iᵀ ∂B_i/∂X` and `zᵀ ∂B_i/∂X`.
    pub fn a_matrix(&self, pose: &Pose) -> Matrix6<f64> {
        let jac = self.vertex_jacobians(pose);
        let mut a = Matrix6::zeros();
        for (i, arm) in self.geometry.arms.iter().enumerate() {
            a.set_row(2 * i, &(arm.x_axis_b().transpose() * jac[i]));
            a.set_row(2 * i + 1, &(Vector3::z().transpose() * jac[i]));
        }
        a
    }

    /// `B = ∂f/∂q = −diag(J_1, J_2, J_3)` (eq. 5.33) with the arm Jacobians
    /// `J_i = [[−d1 sin θ_ia, −d2 sin θ_ib], [d1 cos θ_ia, d2 cos θ_ib]]`
    /// (derivative of eqs. 5.4–5.5, thesis 5.4).
    pub fn b_matrix(&self, q: &Vector6<f64>) -> Matrix6<f64> {
        let mut b = Matrix6::zeros();
        for (i, arm) in self.geometry.arms.iter().enumerate() {
            b.fixed_view_mut::<2, 2>(2 * i, 2 * i)
                .copy_from(&(-arm_jacobian(arm.link_a_m, arm.link_b_m, q[2 * i], q[2 * i + 1])));
        }
        b
    }

    /// `J⁺ = −B⁻¹ A` (eq. 5.34) at `pose`, with `q = ik(pose)`: `q̇ = J⁺ ẋ`
    /// for `ẋ` the rate of `(x, y, z, φ1, φ2, φ3)`.
    pub fn inverse_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, GeometryError> {
        let q = self.ik(pose)?;
        self.inverse_jacobian_at(pose, &q)
    }

    /// `J⁺ = −B⁻¹ A` at a given `(pose, q)` (e.g. `q` from the encoders).
    /// `B` is block diagonal, so `B⁻¹` is inverted per arm; error at a serial
    /// singularity (eq. 5.36).
    pub fn inverse_jacobian_at(&self, pose: &Pose, q: &Vector6<f64>) -> Result<Matrix6<f64>, GeometryError> {
        if !pose.is_finite() {
            return Err(GeometryError::NotFinite { what: "pose" });
        }
        ensure_finite(q.iter(), "joint angles q")?;
        let a = self.a_matrix(pose);
        let mut j = Matrix6::zeros();
        for (i, arm) in self.geometry.arms.iter().enumerate() {
            let (ta, tb) = (q[2 * i], q[2 * i + 1]);
            let s = (ta - tb).sin();
            if !(s.abs() > SERIAL_SINGULARITY_TOL) {
                const WHAT: [&str; ARMS] = [
                    "sin(θ_1a − θ_1b) (arm 1 stretched or folded)",
                    "sin(θ_2a − θ_2b) (arm 2 stretched or folded)",
                    "sin(θ_3a − θ_3b) (arm 3 stretched or folded)",
                ];
                return Err(GeometryError::Singular { what: WHAT[i], value: s });
            }
            let ji = arm_jacobian(arm.link_a_m, arm.link_b_m, ta, tb);
            let inv = ji.try_inverse().ok_or(GeometryError::Singular { what: "arm Jacobian", value: s })?;
            // −B⁻¹ A = J_i⁻¹ A_i on arm i's rows
            let rows = inv * a.fixed_rows::<2>(2 * i);
            j.fixed_rows_mut::<2>(2 * i).copy_from(&rows);
        }
        Ok(j)
    }

    /// `sin(θ_ia − θ_ib)` per arm (eq. 5.36).
    pub fn serial_singularity(q: &Vector6<f64>) -> [f64; ARMS] {
        std::array::from_fn(|i| (q[2 * i] - q[2 * i + 1]).sin())
    }

    /// Parallel singularity measure of the 3-PPPS hidden robot (eq. 5.42):
    /// `det A_t / ρ³`, where `A_t` is the Jacobian of the six in-plane
    /// coordinates of the `B_i` with respect to the platform twist
    /// `(v, ω)` (base frame): rows `(x_iᵀ, (r_i × x_i)ᵀ)` and
    /// `(zᵀ, (r_i × z)ᵀ)`, `r_i = R ᴱB_i`; `ρ` is the platform radius
    /// ([`super::MepamGeometry::platform_radius_m`]), so the measure is
    /// dimensionless. It vanishes exactly where the thesis's quaternion
    /// `det(A)` (eq. 5.45) does (the twist and `(ċ, Q̇)` are related by a
    /// matrix of full rank), is free of the Euler angles' gimbal lock, and
    /// depends on the orientation only, not on the position (eq. 5.47).
    pub fn parallel_singularity(&self, pose: &Pose) -> f64 {
        let r = pose.rotation();
        let mut a = Matrix6::zeros();
        for (i, arm) in self.geometry.arms.iter().enumerate() {
            let ri = r * self.geometry.vertices_e_m[i];
            for (row, axis) in [(2 * i, arm.x_axis_b()), (2 * i + 1, Vector3::z())] {
                let w = ri.cross(&axis);
                a.set_row(row, &Vector6::new(axis.x, axis.y, axis.z, w.x, w.y, w.z).transpose());
            }
        }
        a.determinant() / self.geometry.platform_radius_m().powi(3)
    }

    /// Both singularity measures at `(pose, q)`.
    pub fn singularities(&self, pose: &Pose, q: &Vector6<f64>) -> Singularities {
        Singularities { serial: Self::serial_singularity(q), parallel: self.parallel_singularity(pose) }
    }

    /// `∂h_i/∂X` of the leg lines (base frame; `u_i = y_i` is constant): leg
    /// `i` passes through `B_i`, so `h_i = B_i × y_i` and
    /// `∂h_i/∂X = −[y_i]× ∂B_i/∂X`. Stacked with zero `∂u_i/∂X`, this is the
    /// interaction matrix of the leg lines, `ℓ̇ = L ẋ`.
    pub fn leg_moment_jacobian(&self, pose: &Pose) -> [Matrix3x6<f64>; ARMS] {
        let jac = self.vertex_jacobians(pose);
        std::array::from_fn(|i| -skew(&self.geometry.arms[i].normal_b()) * jac[i])
    }
}

/// `J_i = ∂A_i/∂(θ_ia, θ_ib)` of eqs. 5.4–5.5.
fn arm_jacobian(d1: f64, d2: f64, ta: f64, tb: f64) -> Matrix2<f64> {
    Matrix2::new(-d1 * ta.sin(), -d2 * tb.sin(), d1 * ta.cos(), d2 * tb.cos())
}
