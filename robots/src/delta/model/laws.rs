//! The algebra of the two visual-servoing laws on the Delta's forearms
//! (`docs/delta.md`, "The two laws"; the five-bar's `laws.rs` is the planar
//! case). Matrices only: no controller, no gains, no saturation.
//!
//! # Leg direction (thesis eqs. 4.14, 4.17–4.23 in 3-D)
//! `u_i = (C_i − B_i)/l_b` and `|C_i − B_i| = l_b` give
//! `u̇_i = (ṗ − ∂B_i/∂θ_i θ̇_i)/l_b` with `θ̇_i = u_iᵀ ṗ / d_i`,
//! `d_i = u_iᵀ ∂B_i/∂θ_i`, hence `u̇_i = M_iᵀ ṗ`,
//! `M_iᵀ = (1/l_b)(I − u_i u_iᵀ)(I − ∂B_i/∂θ_i u_iᵀ / d_i)` (the projector is
//! an identity on the result, kept as `docs/delta.md` writes it). The error is
//! `e_i = u_i × u_di` (eq. 4.17) with `u_di` constant, so
//! `ė_i = u̇_i × u_di = −u_di × u̇_i = −[u_di]× M_iᵀ ṗ`: stacked,
//! `ė = Nᵀ ṗ`, `Nᵀ = −U Mᵀ` (9×3), `U = diag([u_d1]×, [u_d2]×, [u_d3]×)`,
//! `Mᵀ = [M_1ᵀ; M_2ᵀ; M_3ᵀ]` — the five-bar's `DirectionLaw` exactly.
//! In the camera frame (`R = R_cb`): `u_c = R u`, and since the law's twist
//! `τ = Nᵀ⁺(−λ e)` is a camera-frame velocity `ṗ_c = R ṗ`, the matrix is
//! `M_c = R M_b Rᵀ` (the five-bar's choice; `R M_b` maps a *base*-frame
//! `ṗ` to `u̇_c`).
//!
//! **Hidden robot.** At `u_d = u`, `[u_i]×(I − u_i u_iᵀ) = [u_i]×` and
//! `Nᵀ ṗ = 0` iff every `u̇_i = 0`, i.e. iff `ṗ = ∂B_i/∂θ_i θ̇_i` for all
//! three arms: the three elbow velocities are parallel. They lie in the
//! arms' vertical planes, which meet only in the `z` axis, so `Nᵀ` loses
//! rank exactly where all three `∂B_i/∂θ_i` are vertical, `sin θ_i = 0`
//! (all upper arms horizontal) — the 3-D analogue of the five-bar's
//! `sin(q1 − q2) = 0`. [`HiddenRobotMeasure`] is the smallest singular value.
//!
//! # Line based (thesis eqs. 4.32–4.36)
//! Each forearm line `(u_i, h_i)` passes through `C_i = p + d_i`; shifted by
//! `−d_i` (every point `X → X − d_i`, so `h → (X − d_i) × u = h − d_i × u`)
//! it passes through `p`. `g(l)` is the least-squares point of the three
//! shifted lines (`kinematics::plucker::closest_point`), `l = (u_1, u_2, u_3,
//! h_1, h_2, h_3)` (MEPaM's ordering); in the camera frame `d_i` is rotated
//! into it (`R d_i`) and `g` is `p_c`. `P = −∂g/∂l`, `M_lᵀ = −P⁺`.

use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::{Delta, DeltaError, ARMS};
use kinematics::plucker::{closest_point, closest_point_with_jacobian};
use kinematics::{skew, Line};

/// Leg-direction features or errors, `(u_1, u_2, u_3)` or `(e_1, e_2, e_3)`.
pub type DirectionFeatures = SVector<f64, 9>;
/// `Nᵀ` (9×3, 1/m).
pub type DirectionLawMatrix = SMatrix<f64, 9, 3>;
/// Line features `l = (u_1, u_2, u_3, h_1, h_2, h_3)`.
pub type LineFeatures = SVector<f64, 18>;
/// `∂g/∂l` or `P` (3×18).
pub type LinePointJacobian = SMatrix<f64, 3, 18>;
/// `M_lᵀ`, or the exact interaction matrix `L` of `l̇ = L ṗ` (18×3).
pub type LineInteraction = SMatrix<f64, 18, 3>;

/// Singular values below this (relative to the largest) are dropped by the
/// pseudo-inverses, as in the five-bar's and MEPaM's laws.
pub const PINV_RELATIVE_EPS: f64 = 1e-12;

/// The leg-direction law's hidden-robot singularity measure: the singular
/// values of `Nᵀ` at `u_d = u` (the configuration's own directions). They do
/// not depend on the frame (`Nᵀ_c = diag(R, R, R) Nᵀ_b Rᵀ`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HiddenRobotMeasure {
    /// Smallest singular value of `Nᵀ` (1/m): zero at a hidden-robot
    /// singularity (rank loss).
    pub sigma_min_per_m: f64,
    /// Largest singular value of `Nᵀ` (1/m).
    pub sigma_max_per_m: f64,
    /// `l_b σ_min`, dimensionless: what a singularity map draws. Far from
    /// Type 1 singularities `l_b Nᵀ` has singular values of order 1.
    pub normalised: f64,
}

impl HiddenRobotMeasure {
    /// The measure of a given `Nᵀ` (any `u_d`) and forearm length.
    pub fn of(n_t: &DirectionLawMatrix, forearm_m: f64) -> Self {
        let sv = n_t.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        Self { sigma_min_per_m: lo, sigma_max_per_m: hi, normalised: forearm_m * lo }
    }
}

impl Delta {
    /// `M_iᵀ` of the three forearms in the base frame (`u̇_i = M_iᵀ ṗ`, 1/m),
    /// module docs. Errors near a Type 1 singularity (`d_i → 0`).
    pub fn direction_interaction_b(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
    ) -> Result<[Matrix3<f64>; ARMS], DeltaError> {
        let u = self.forearm_directions_b(p_b, theta)?;
        let db = self.elbow_derivatives_b(theta)?;
        let d = Vector3::from_fn(|i, _| u[i].dot(&db[i]));
        self.check_type1(&d)?;
        let i3 = Matrix3::identity();
        let lb = self.geometry.forearm_m;
        Ok(std::array::from_fn(|i| (i3 - u[i] * u[i].transpose()) * (i3 - db[i] * u[i].transpose() / d[i]) / lb))
    }

    /// `M_iᵀ` in the camera frame, `R M_i Rᵀ` (maps `ṗ_c` to `u̇_c`).
    pub fn direction_interaction_c(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
        r_cb: &UnitQuaternion<f64>,
    ) -> Result<[Matrix3<f64>; ARMS], DeltaError> {
        Ok(direction_matrices_in(&self.direction_interaction_b(p_b, theta)?, r_cb))
    }

    /// The hidden-robot measure at `(p, θ)`: singular values of `Nᵀ` with
    /// `u_d = u` (module docs). Errors near a Type 1 singularity.
    pub fn hidden_robot_measure(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
    ) -> Result<HiddenRobotMeasure, DeltaError> {
        let m = self.direction_interaction_b(p_b, theta)?;
        let u = self.forearm_directions_b(p_b, theta)?;
        Ok(HiddenRobotMeasure::of(&direction_law_matrix(&m, &u), self.geometry.forearm_m))
    }

    /// The platform offsets `d_i = Rz(φ_i)[r_p, 0, 0]` (`C_i = p + d_i`)
    /// expressed in the camera frame, `R_cb d_i`: the `offsets` argument of
    /// [`platform_point_from_lines`] for camera-frame lines.
    pub fn platform_offsets_c(&self, r_cb: &UnitQuaternion<f64>) -> [Vector3<f64>; ARMS] {
        self.geometry.platform_offsets_b().map(|d| r_cb * d)
    }

    /// The exact interaction matrix of the forearm lines in the base frame,
    /// `l̇ = L ṗ` (18×3, rows ordered like [`line_features`]):
    /// `u̇_i = M_iᵀ ṗ` and, from `h_i = C_i × u_i` with `Ċ_i = ṗ`,
    /// `ḣ_i = ṗ × u_i + C_i × u̇_i = (−[u_i]× + [C_i]× M_iᵀ) ṗ`.
    pub fn line_interaction_b(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<LineInteraction, DeltaError> {
        self.line_interaction_c(p_b, theta, &Isometry3::identity())
    }

    /// The exact line interaction matrix in the camera frame: with
    /// `c_from_b = (R, t)`, `u_c = R u`, `h_c = R h + t × R u` and
    /// `ṗ_c = R ṗ`, so `u̇_c = R M_iᵀ Rᵀ ṗ_c` and
    /// `ḣ_c = (R ∂ḣ_i/∂ṗ + [t]× R M_iᵀ) Rᵀ ṗ_c`.
    pub fn line_interaction_c(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<LineInteraction, DeltaError> {
        let m = self.direction_interaction_b(p_b, theta)?;
        let u = self.forearm_directions_b(p_b, theta)?;
        let c = self.attachments_b(p_b)?;
        let r = c_from_b.rotation.to_rotation_matrix().into_inner();
        let t_x = skew(&c_from_b.translation.vector);
        let mut l = LineInteraction::zeros();
        for i in 0..ARMS {
            let dh_b = -skew(&u[i]) + skew(&c[i]) * m[i];
            let du_c = r * m[i] * r.transpose();
            let dh_c = (r * dh_b + t_x * r * m[i]) * r.transpose();
            l.fixed_view_mut::<3, 3>(3 * i, 0).copy_from(&du_c);
            l.fixed_view_mut::<3, 3>(3 * (ARMS + i), 0).copy_from(&dh_c);
        }
        Ok(l)
    }
}

/// `R M_i Rᵀ` for each matrix: base-frame `M_iᵀ` into the camera frame.
pub fn direction_matrices_in(m_b: &[Matrix3<f64>; ARMS], r_cb: &UnitQuaternion<f64>) -> [Matrix3<f64>; ARMS] {
    let r = r_cb.to_rotation_matrix().into_inner();
    m_b.map(|m| r * m * r.transpose())
}

/// Leg-direction features `s = (u_1, u_2, u_3)` of three lines (in their
/// frame).
pub fn direction_features(lines: &[Line; ARMS]) -> DirectionFeatures {
    DirectionFeatures::from_iterator(lines.iter().flat_map(|l| l.u.iter().copied()))
}

/// The direction error `e_i = u_i × u_di` (eq. 4.17), stacked (9).
pub fn direction_error(u: &[Vector3<f64>; ARMS], u_d: &[Vector3<f64>; ARMS]) -> DirectionFeatures {
    let mut e = DirectionFeatures::zeros();
    for i in 0..ARMS {
        e.fixed_rows_mut::<3>(3 * i).copy_from(&u[i].cross(&u_d[i]));
    }
    e
}

/// `Nᵀ = −U Mᵀ` (eq. 4.21, 9×3): block `i` is `−[u_di]× M_iᵀ`, so that
/// `ė = Nᵀ ṗ` for `e` of [`direction_error`] (module docs). `m` and `u_d`
/// in the same frame as `ṗ`.
pub fn direction_law_matrix(m: &[Matrix3<f64>; ARMS], u_d: &[Vector3<f64>; ARMS]) -> DirectionLawMatrix {
    let mut n_t = DirectionLawMatrix::zeros();
    for i in 0..ARMS {
        n_t.fixed_view_mut::<3, 3>(3 * i, 0).copy_from(&(-skew(&u_d[i]) * m[i]));
    }
    n_t
}

/// Line features `l = (u_1, u_2, u_3, h_1, h_2, h_3)` (18, MEPaM's ordering).
pub fn line_features(lines: &[Line; ARMS]) -> LineFeatures {
    let mut l = LineFeatures::zeros();
    for (i, line) in lines.iter().enumerate() {
        l.fixed_rows_mut::<3>(3 * i).copy_from(&line.u);
        l.fixed_rows_mut::<3>(3 * (ARMS + i)).copy_from(&line.h);
    }
    l
}

/// The lines of a feature vector (inverse of [`line_features`]; `u` taken
/// as given, not normalised).
pub fn lines_from_features(l: &LineFeatures) -> [Line; ARMS] {
    let v = |k: usize| Vector3::new(l[k], l[k + 1], l[k + 2]);
    std::array::from_fn(|i| Line { u: v(3 * i), h: v(3 * (ARMS + i)) })
}

/// A line translated by `s` (every point `X → X + s`): `(u, h + s × u)`.
pub fn shifted_line(line: &Line, s: &Vector3<f64>) -> Line {
    Line { u: line.u, h: line.h + s.cross(&line.u) }
}

/// The three lines each shifted by `−d_i`.
fn lines_through_platform_point(l: &LineFeatures, offsets: &[Vector3<f64>; ARMS]) -> [Line; ARMS] {
    let lines = lines_from_features(l);
    std::array::from_fn(|i| shifted_line(&lines[i], &(-offsets[i])))
}

/// `g(l)`: the platform point as the least-squares point of the three lines
/// each shifted by `−d_i`; `offsets` are the `d_i` in the lines' frame
/// (`geometry.platform_offsets_b()` for base-frame lines,
/// [`Delta::platform_offsets_c`] for camera-frame ones).
pub fn platform_point_from_lines(l: &LineFeatures, offsets: &[Vector3<f64>; ARMS]) -> Result<Vector3<f64>, DeltaError> {
    Ok(closest_point(&lines_through_platform_point(l, offsets))?)
}

/// `g(l)` and `∂g/∂l` (3×18), `l` as free 18 numbers (like
/// `closest_point_with_jacobian`). With `h'_i = h_i − d_i × u_i`,
/// `∂h'_i/∂u_i = −[d_i]×`, so by the chain rule
/// `∂g/∂u_i = ∂X/∂u'_i − ∂X/∂h'_i [d_i]×` and `∂g/∂h_i = ∂X/∂h'_i`.
pub fn platform_point_jacobian(
    l: &LineFeatures,
    offsets: &[Vector3<f64>; ARMS],
) -> Result<(Vector3<f64>, LinePointJacobian), DeltaError> {
    let (x, jac) = closest_point_with_jacobian(&lines_through_platform_point(l, offsets))?;
    let mut dg = LinePointJacobian::zeros();
    for (i, (du, dh)) in jac.iter().enumerate() {
        dg.fixed_view_mut::<3, 3>(0, 3 * i).copy_from(&(du - dh * skew(&offsets[i])));
        dg.fixed_view_mut::<3, 3>(0, 3 * (ARMS + i)).copy_from(dh);
    }
    Ok((x, dg))
}

/// The line-based law's matrices at the features `l` (eqs. 4.32–4.33).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineLawMatrices {
    /// `g(l)` (m, the lines' frame).
    pub point: Vector3<f64>,
    /// `P = −∂g/∂l` (3×18).
    pub p: LinePointJacobian,
    /// `M_lᵀ = −P⁺ = (∂g/∂l)⁺` (18×3).
    pub m_t: LineInteraction,
}

/// [`LineLawMatrices`] of the features `l` with offsets `d_i` in their
/// frame.
pub fn line_law_matrices(l: &LineFeatures, offsets: &[Vector3<f64>; ARMS]) -> Result<LineLawMatrices, DeltaError> {
    let (point, dg) = platform_point_jacobian(l, offsets)?;
    let p = -dg;
    Ok(LineLawMatrices { point, p, m_t: -pinv_3x18(&p)? })
}

/// Moore–Penrose pseudo-inverse of a 3×18 matrix through its SVD, singular
/// values below [`PINV_RELATIVE_EPS`] × the largest dropped.
pub fn pinv_3x18(m: &LinePointJacobian) -> Result<LineInteraction, DeltaError> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(DeltaError::PseudoInverse("non-finite matrix"));
    }
    let svd = m.svd(true, true);
    let max = svd.singular_values.max();
    if !(max > 0.0) {
        return Err(DeltaError::PseudoInverse("zero matrix"));
    }
    svd.pseudo_inverse(max * PINV_RELATIVE_EPS).map_err(DeltaError::PseudoInverse)
}
