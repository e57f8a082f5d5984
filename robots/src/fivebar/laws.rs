//! The two laws' algebra, separate from the stage plumbing so each equation
//! can be checked on its own.

use kinematics::plucker::closest_point_with_jacobian;
use kinematics::{skew, GeometryError, Line};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use controller::ControlError;

/// Singular values below this (relative to the largest) are dropped by the
/// pseudo-inverses.
const PINV_RELATIVE_EPS: f64 = 1e-12;

/// Moore–Penrose pseudo-inverse through the SVD, for the fixed sizes used
/// here (nalgebra's SVD needs concrete dimensions).
macro_rules! pinv_fn {
    ($name:ident, $r:literal, $c:literal) => {
        fn $name(m: &SMatrix<f64, $r, $c>) -> Result<SMatrix<f64, $c, $r>, ControlError> {
            if !m.iter().all(|v| v.is_finite()) {
                return Err(ControlError::PseudoInverse("non-finite matrix"));
            }
            let svd = m.svd(true, true);
            let max = svd.singular_values.max();
            if !(max > 0.0) {
                return Err(ControlError::PseudoInverse("zero matrix"));
            }
            svd.pseudo_inverse(max * PINV_RELATIVE_EPS).map_err(ControlError::PseudoInverse)
        }
    };
}
pinv_fn!(pinv_3x12, 3, 12);
pinv_fn!(pinv_12x3, 12, 3);
pinv_fn!(pinv_6x3, 6, 3);

/// Leg-direction features `s = (u1, u2)` (6).
pub fn direction_features(lines: &[Line; 2]) -> SVector<f64, 6> {
    SVector::<f64, 6>::from_iterator(lines[0].u.iter().chain(lines[1].u.iter()).copied())
}

/// Line features `l = (u1, u2, h1, h2)` (12), the thesis's ordering.
pub fn line_features(lines: &[Line; 2]) -> SVector<f64, 12> {
    let [a, b] = lines;
    SVector::<f64, 12>::from_iterator(a.u.iter().chain(b.u.iter()).chain(a.h.iter()).chain(b.h.iter()).copied())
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
        let m_t = -pinv_3x12(&p)?;
        Ok(Self { error: l - line_features(desired), p, m_t })
    }

    /// Camera-frame twist `τ = M_lᵀ⁺ (−λ e)`.
    pub fn twist(&self, lambda: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv_12x3(&self.m_t)? * (-lambda * self.error))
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
        Ok(pinv_6x3(&self.n_t)? * (-lambda * self.error))
    }
}
