//! The two laws' algebra, separate from the stage plumbing so each equation
//! can be checked on its own.

use crate::fivebar::model::{to_3d, FiveBar};
use kinematics::plucker::closest_point_with_jacobian;
use kinematics::{skew, GeometryError, Line};
use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};

use controller::{pinv, ControlError};

/// Leg-direction features `s = (u1, u2)` (6).
pub fn direction_features(lines: &[Line; 2]) -> SVector<f64, 6> {
    SVector::<f64, 6>::from_iterator(lines[0].u.iter().chain(lines[1].u.iter()).copied())
}

/// Line features `l = (u1, u2, h1, h2)` (12), the thesis's ordering.
pub fn line_features(lines: &[Line; 2]) -> SVector<f64, 12> {
    controller::line_features(lines)
}

fn lines_from_features(l: &SVector<f64, 12>) -> [Line; 2] {
    let v = |k: usize| Vector3::new(l[k], l[k + 1], l[k + 2]);
    [Line { u: v(0), h: v(6) }, Line { u: v(3), h: v(9) }]
}

/// `g(l)`: the end-effector position from the lines (their least-squares
/// intersection, `docs/frames.md`), camera frame.
pub fn intersection_point(l: &SVector<f64, 12>) -> Result<Vector3<f64>, GeometryError> {
    kinematics::plucker::closest_point(&lines_from_features(l))
}

/// `P = ∂f/∂l` (eq. 4.32) with `f(x, l) = x − g(l)`, i.e. `P = −∂g/∂l` (3×12).
pub fn line_jacobian_p(l: &SVector<f64, 12>) -> Result<(Vector3<f64>, SMatrix<f64, 3, 12>), GeometryError> {
    let lines = lines_from_features(l);
    let (x, [(du1, dh1), (du2, dh2)]) = closest_point_with_jacobian(&lines)?;
    let mut p = SMatrix::<f64, 3, 12>::zeros();
    for (k, block) in [du1, du2, dh1, dh2].iter().enumerate() {
        p.fixed_view_mut::<3, 3>(0, 3 * k).copy_from(&(-block));
    }
    Ok((x, p))
}

/// Thesis 4.1.3: `e = l − l_d` (eq. 4.34), `M_lᵀ = −P⁺` (eq. 4.33),
/// `τ = M_lᵀ⁺ (−λ e)` (the part of eq. 4.36 before `J⁺`).
#[derive(Debug, Clone)]
pub struct LineLaw {
    pub error: SVector<f64, 12>,
    pub p: SMatrix<f64, 3, 12>,
    /// `M_lᵀ = −P⁺` (12×3).
    pub m_t: SMatrix<f64, 12, 3>,
}

impl LineLaw {
    pub fn new(measured: &[Line; 2], desired: &[Line; 2]) -> Result<Self, ControlError> {
        let l = line_features(measured);
        let (_, p) = line_jacobian_p(&l)?;
        let m_t = -pinv(&p)?;
        Ok(Self { error: l - line_features(desired), p, m_t })
    }

    /// Camera-frame twist `τ = M_lᵀ⁺ (−λ e)`.
    pub fn twist(&self, lambda: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv(&self.m_t)? * (-lambda * self.error))
    }
}

/// Thesis 4.1.2: `e_i = u_i × u_di` (eq. 4.17),
/// `Nᵀ = −U M_uᵀ` (eq. 4.21), `τ = Nᵀ⁺ (−λ e)` (eq. 4.22), all in the camera
/// frame: `M_uiᵀ` (eq. 4.14, base frame) becomes `R M_uiᵀ Rᵀ`.
#[derive(Debug, Clone)]
pub struct DirectionLaw {
    pub error: SVector<f64, 6>,
    /// `Nᵀ` (6×3).
    pub n_t: SMatrix<f64, 6, 3>,
}

impl DirectionLaw {
    pub fn new(
        measured: &[Line; 2],
        desired: &[Line; 2],
        m_u_b: &[Matrix3<f64>; 2],
        r_cb: &UnitQuaternion<f64>,
    ) -> Self {
        let r = r_cb.to_rotation_matrix().into_inner();
        let mut error = SVector::<f64, 6>::zeros();
        let mut n_t = SMatrix::<f64, 6, 3>::zeros();
        for i in 0..2 {
            let (u, ud) = (measured[i].u, desired[i].u);
            error.fixed_rows_mut::<3>(3 * i).copy_from(&u.cross(&ud));
            let m_c = r * m_u_b[i] * r.transpose();
            n_t.fixed_view_mut::<3, 3>(3 * i, 0).copy_from(&(-skew(&ud) * m_c));
        }
        Self { error, n_t }
    }

    /// Camera-frame twist `τ = Nᵀ⁺ (−λ e)`.
    pub fn twist(&self, lambda: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv(&self.n_t)? * (-lambda * self.error))
    }
}

/// The exact interaction matrix of the distal lines in the camera frame:
/// `l̇_c = L τ_c` for a camera-frame end-effector velocity `τ_c = R τ_b` whose
/// base-frame `τ_b` lies in the robot's plane (12×3, rows ordered like
/// [`line_features`]). With `u̇_i = M_uiᵀ τ_b` (eq. 4.14) and `h_i = C × u_i`,
/// `ḣ_i = τ_b × u_i + C × u̇_i = (−[u_i]× + [C]× M_uiᵀ) τ_b`; the camera pose
/// `(R, t)` gives `u_c = R u`, `h_c = R h + t × R u`, hence
/// `u̇_c = R M_uiᵀ Rᵀ τ_c` and `ḣ_c = (R ∂ḣ_i/∂τ + [t]× R M_uiᵀ) Rᵀ τ_c`.
/// Unlike the thesis's `M_lᵀ = −P⁺`, which is only the smallest line motion
/// that moves `g(l)` by `τ`, this is how the lines do move.
pub fn line_interaction_c(
    model: &FiveBar,
    q: &Vector2<f64>,
    c: &Vector2<f64>,
    c_from_b: &Isometry3<f64>,
) -> Result<SMatrix<f64, 12, 3>, GeometryError> {
    let m = model.direction_interaction_b(q, c)?;
    let lines = model.distal_lines_b(q, c)?;
    let c3 = to_3d(c);
    let r = c_from_b.rotation.to_rotation_matrix().into_inner();
    let t_x = skew(&c_from_b.translation.vector);
    let mut l = SMatrix::<f64, 12, 3>::zeros();
    for i in 0..2 {
        let dh_b = -skew(&lines[i].u) + skew(&c3) * m[i];
        l.fixed_view_mut::<3, 3>(3 * i, 0).copy_from(&(r * m[i] * r.transpose()));
        l.fixed_view_mut::<3, 3>(3 * (2 + i), 0).copy_from(&((r * dh_b + t_x * r * m[i]) * r.transpose()));
    }
    Ok(l)
}

/// The line features' interaction matrix through the joints,
/// `L_q = L · R_cb · S · J` (12×2): `l̇_c = L_q q̇`. `S = [I₂; 0]` keeps the
/// in-plane twist, the only one the five-bar has, and `J = (J⁺)⁻¹ = ∂C/∂q` is
/// the model's at `(q, C)`. Errors at a Type 1 or Type 2 singularity.
pub fn joint_line_interaction(
    model: &FiveBar,
    q: &Vector2<f64>,
    c: &Vector2<f64>,
    c_from_b: &Isometry3<f64>,
) -> Result<SMatrix<f64, 12, 2>, GeometryError> {
    let j_inv = model.inverse_jacobian(q, c)?;
    let det = j_inv.determinant();
    let j = j_inv.try_inverse().filter(|j| j.iter().all(|v| v.is_finite()));
    let j = j.ok_or(GeometryError::Singular { what: "J⁺ (Type 2: J = (J⁺)⁻¹ undefined)", value: det })?;
    let r = c_from_b.rotation.to_rotation_matrix().into_inner();
    let rs: SMatrix<f64, 3, 2> = r.fixed_columns::<2>(0).into_owned();
    Ok(line_interaction_c(model, q, c, c_from_b)? * rs * j)
}
