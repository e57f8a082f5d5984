//! First-order kinematics and the singularity measures (`docs/delta.md`,
//! "Kinematics").
//!
//! Differentiating `|C_i − B_i|² = l_b²` with `Ċ_i = ṗ` and
//! `Ḃ_i = ∂B_i/∂θ_i θ̇_i` gives `u_iᵀ (ṗ − ∂B_i/∂θ_i θ̇_i) = 0`, i.e.
//! `A ṗ = D θ̇` with `A = [u_1 u_2 u_3]ᵀ` (rows `u_iᵀ`) and
//! `D = diag(d_i)`, `d_i = u_iᵀ ∂B_i/∂θ_i` (m). Hence
//! `θ̇ = J⁺ ṗ`, `J⁺ = D⁻¹ A` (row `i` = `u_iᵀ / d_i`), and where `A` is
//! invertible `ṗ = J θ̇`, `J = A⁻¹ D = (J⁺)⁻¹`.
//! - Type 1 (serial): `d_i = 0`, the forearm perpendicular to its elbow's
//!   velocity (the upper arm and forearm of arm `i`, seen along the joint
//!   axis, stretched or folded): `J⁺` is not defined.
//! - Type 2 (parallel): `det A = det[u_1 u_2 u_3] = 0`, the forearms
//!   coplanar: `J` is not defined. With the sphere centres `S_i` of
//!   [`super::fk`], `u_i = (p − S_i)/l_b` and
//!   `det A = (p − S_0)ᵀ ((S_1 − S_0) × (S_2 − S_0)) / l_b³`, so this
//!   happens either where `p` is in the centres' plane (the two assembly
//!   modes merge, `ρ = l_b`) or where the centres are collinear or
//!   coincide (e.g. two forearms parallel; the forward kinematics is then a
//!   circle).

use nalgebra::{Matrix3, Vector3};

use super::{Delta, DeltaError, ARMS};

/// [`Delta::inverse_jacobian_at`] errors when `|d_i| ≤ TYPE1_TOL · l_a`
/// (`|d_i| ≤ l_a`, so this is relative: `|cos|` of the angle between `u_i`
/// and the elbow's velocity below 1e-9).
pub const TYPE1_TOL: f64 = 1e-9;

/// [`Delta::forward_jacobian_at`] errors when `|det[u_1 u_2 u_3]| ≤ TYPE2_TOL`
/// (the determinant of three unit vectors is at most 1 in magnitude).
pub const TYPE2_TOL: f64 = 1e-9;

/// The singularity measures at a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularities {
    /// `d_i = u_iᵀ ∂B_i/∂θ_i` per arm (m): zero at a Type 1 singularity of
    /// arm `i`. Divide by `l_a` for a cosine in `[−1, 1]`.
    pub type1_m: [f64; ARMS],
    /// `det[u_1 u_2 u_3]` (in `[−1, 1]`): zero at a Type 2 singularity.
    pub type2: f64,
}

impl Singularities {
    /// The smallest `|d_i| / l_a` (in `[0, 1]`) given the upper arm length.
    pub fn type1_min_normalised(&self, upper_arm_m: f64) -> f64 {
        self.type1_m.iter().fold(f64::INFINITY, |m, d| m.min(d.abs() / upper_arm_m))
    }
}

impl Delta {
    /// `A` (rows `u_iᵀ`) and `d_i = u_iᵀ ∂B_i/∂θ_i` at `(p, θ)`.
    fn first_order_terms(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
    ) -> Result<(Matrix3<f64>, Vector3<f64>), DeltaError> {
        let u = self.forearm_directions_b(p_b, theta)?;
        let db = self.elbow_derivatives_b(theta)?;
        let a = Matrix3::from_rows(&[u[0].transpose(), u[1].transpose(), u[2].transpose()]);
        Ok((a, Vector3::from_fn(|i, _| u[i].dot(&db[i]))))
    }

    /// `Err(Type1Singular)` for the first arm with `|d_i| ≤ TYPE1_TOL · l_a`.
    pub(super) fn check_type1(&self, d: &Vector3<f64>) -> Result<(), DeltaError> {
        let tol_m = TYPE1_TOL * self.geometry.upper_arm_m;
        match d.iter().position(|v| !(v.abs() > tol_m)) {
            Some(i) => Err(DeltaError::Type1Singular { arm: i + 1, value_m: d[i], tol_m }),
            None => Ok(()),
        }
    }

    /// `J⁺` (θ̇ = J⁺ ṗ, rad/m) at `p` with `θ = ik(p)`.
    pub fn inverse_jacobian(&self, p_b: &Vector3<f64>) -> Result<Matrix3<f64>, DeltaError> {
        let theta = self.ik(p_b)?;
        self.inverse_jacobian_at(p_b, &theta)
    }

    /// `J⁺ = D⁻¹ A` at a given `(p, θ)` (e.g. `θ` from the encoders): row
    /// `i` is `u_iᵀ / (u_iᵀ ∂B_i/∂θ_i)`. Errors near a Type 1 singularity
    /// ([`TYPE1_TOL`]).
    pub fn inverse_jacobian_at(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<Matrix3<f64>, DeltaError> {
        let (a, d) = self.first_order_terms(p_b, theta)?;
        self.check_type1(&d)?;
        let mut j = a;
        for i in 0..ARMS {
            j.set_row(i, &(a.row(i) / d[i]));
        }
        Ok(j)
    }

    /// `J = A⁻¹ D = (J⁺)⁻¹` (ṗ = J θ̇, m/rad) at `(p, θ)`. Errors near a
    /// Type 2 singularity ([`TYPE2_TOL`]); valid also at a Type 1
    /// singularity (a column of `J` is then zero).
    pub fn forward_jacobian_at(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<Matrix3<f64>, DeltaError> {
        let (a, d) = self.first_order_terms(p_b, theta)?;
        let det = a.determinant();
        let err = DeltaError::Type2Singular { det, tol: TYPE2_TOL };
        if !(det.abs() > TYPE2_TOL) {
            return Err(err);
        }
        let a_inv = a.try_inverse().ok_or(err)?;
        Ok(a_inv * Matrix3::from_diagonal(&d))
    }

    /// Both singularity measures at `(p, θ)`.
    pub fn singularities(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<Singularities, DeltaError> {
        let (a, d) = self.first_order_terms(p_b, theta)?;
        Ok(Singularities { type1_m: [d[0], d[1], d[2]], type2: a.determinant() })
    }
}
