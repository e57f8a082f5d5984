//! The line features every robot's line-based laws servo on, and the
//! joint-space line law (`line-joint`) written once for any number of legs
//! and joints: `e = l − l_d` (thesis eq. 4.34) and `q̇ = −λ (W L_q)⁺ W e`,
//! with the robot's interaction matrix through its joints `L_q` and the
//! moment metric `W` of [`crate::metric`].

use kinematics::Line;
use nalgebra::{SMatrix, SVector};

use crate::pinv::Pinv;
use crate::{weight_moments, ControlError, MOMENT_DEPTH_WEIGHT};

/// Line features `l = (u_1 … u_L, h_1 … h_L)` (`F = 6 L`), the thesis's
/// ordering (eq. 4.34).
pub fn line_features<const L: usize, const F: usize>(lines: &[Line; L]) -> SVector<f64, F> {
    assert_eq!(F, 6 * L, "line features are (u, h) per line");
    let mut l = SVector::<f64, F>::zeros();
    for (i, line) in lines.iter().enumerate() {
        l.fixed_rows_mut::<3>(3 * i).copy_from(&line.u);
        l.fixed_rows_mut::<3>(3 * (L + i)).copy_from(&line.h);
    }
    l
}

/// Whether every Plücker coordinate of `line` is finite.
pub fn line_is_finite(line: &Line) -> bool {
    line.u.iter().chain(line.h.iter()).all(|v| v.is_finite())
}

/// The joint-space line law at one tick: `F` line features, `J` joints.
/// Its equilibria away from singularities are the stationary points of
/// `|W e|²` over the robot's own motions (`L_qᵀ Wᵀ W e = 0`).
#[derive(Debug, Clone)]
pub struct JointLineLaw<const F: usize, const J: usize> {
    /// `e = l − l_d`, unweighted.
    pub error: SVector<f64, F>,
    /// `W e`.
    pub weighted_error: SVector<f64, F>,
    /// `W L_q` (per radian).
    pub weighted_l_q: SMatrix<f64, F, J>,
}

impl<const F: usize, const J: usize> JointLineLaw<F, J> {
    /// From the measured and desired lines (camera frame) and `L_q`, with
    /// the default metric ([`MOMENT_DEPTH_WEIGHT`]).
    pub fn new<const L: usize>(measured: &[Line; L], desired: &[Line; L], l_q: SMatrix<f64, F, J>) -> Self {
        Self::with_weight(measured, desired, l_q, MOMENT_DEPTH_WEIGHT)
    }

    /// With a moment depth weight of choice (1: `W = I`).
    pub fn with_weight<const L: usize>(
        measured: &[Line; L],
        desired: &[Line; L],
        l_q: SMatrix<f64, F, J>,
        weight: f64,
    ) -> Self {
        let error = line_features::<L, F>(measured) - line_features::<L, F>(desired);
        Self::of_error(error, desired, l_q, weight)
    }

    /// From the error `e = l − l_d` itself.
    pub fn of_error<const L: usize>(
        error: SVector<f64, F>,
        desired: &[Line; L],
        l_q: SMatrix<f64, F, J>,
        weight: f64,
    ) -> Self {
        let (mut weighted_error, mut weighted_l_q) = (error, l_q);
        weight_moments(desired, weight, &mut weighted_error, &mut weighted_l_q);
        Self { error, weighted_error, weighted_l_q }
    }

    /// `q̇ = −λ (W L_q)⁺ W e` (rad/s, before saturation).
    pub fn joint_rate(&self, lambda_per_s: f64) -> Result<SVector<f64, J>, ControlError>
    where
        SMatrix<f64, F, J>: Pinv<Output = SMatrix<f64, J, F>>,
    {
        Ok(self.weighted_l_q.pinv()? * (-lambda_per_s * self.weighted_error))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    fn line(p: [f64; 3], u: [f64; 3]) -> Line {
        Line::from_point_direction(&Vector3::from(p), &Vector3::from(u)).unwrap()
    }

    #[test]
    fn features_stack_the_directions_then_the_moments() {
        let (a, b) = (line([0.1, 0.0, 1.0], [0.0, 1.0, 0.0]), line([0.0, 0.2, 0.9], [1.0, 0.0, 1.0]));
        let l: SVector<f64, 12> = line_features(&[a, b]);
        let expect = [a.u, b.u, a.h, b.h].iter().flat_map(|v| v.iter().copied()).collect::<Vec<_>>();
        assert_eq!(l.as_slice(), &expect[..]);
        assert!(line_is_finite(&a) && !line_is_finite(&Line { u: a.u, h: Vector3::new(0.0, f64::NAN, 0.0) }));
    }

    #[test]
    fn the_joint_rate_cancels_an_error_the_joints_can_make() {
        // one line (h_d along x, its depth), two "joints" moving its
        // direction's x and its moment's y: e = L_q δ is cancelled by
        // q̇ = −λ δ, whatever the depth weight
        let desired = line([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]);
        let mut l_q = SMatrix::<f64, 6, 2>::zeros();
        l_q[(0, 0)] = 1.0;
        l_q[(4, 1)] = 1.0;
        let delta = Vector2::new(0.02, -0.01);
        let e = l_q * delta;
        let law = JointLineLaw::of_error(e, &[desired], l_q, MOMENT_DEPTH_WEIGHT);
        let qdot = law.joint_rate(5.0).unwrap();
        assert!((qdot + 5.0 * delta).norm() < 1e-15, "{qdot}");
        // the measured lines give the same error and rate as e itself
        let measured = Line { u: desired.u + e.fixed_rows::<3>(0), h: desired.h + e.fixed_rows::<3>(3) };
        let from_lines = JointLineLaw::new(&[measured], &[desired], l_q);
        assert_eq!(from_lines.error, e);
        assert_eq!(from_lines.joint_rate(5.0).unwrap(), qdot);
        // an error along the desired moment's depth is shrunk by the weight
        let mut depth = SVector::<f64, 6>::zeros();
        depth[3] = 0.1;
        let law = JointLineLaw::of_error(depth, &[desired], l_q, 0.1);
        assert!((law.weighted_error[3] - 0.01).abs() < 1e-17, "{}", law.weighted_error);
        assert_eq!(law.error, depth);
    }
}
