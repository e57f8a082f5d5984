//! The metric in which the joint-space line law (`line-joint`) measures the
//! line features' error, shared by every robot.
//!
//! A line's moment `h = p × u` has the length of its distance from the
//! camera centre, along the normal `n = h/|h|` of its interpretation plane
//! (the plane through the camera centre and the line). An image fixes `n`
//! and `u` from the leg's edges, but that distance only through the leg's
//! apparent width: a tenth of a pixel on a 10-pixel-wide leg is 1 % of the
//! depth. A law that asks the joints to cancel every component of `e`
//! equally then moves the robot to compensate a depth error it cannot
//! correct. [`weight_moments`] shrinks each moment's error along the
//! desired `n_d` by [`MOMENT_DEPTH_WEIGHT`]: the law minimises
//! `|W (l − l_d)|²` with `W` constant, so its equilibria are still the
//! stationary points of a cost of the features and `l = l_d` is a zero of
//! it. With a weight of 1 it is the unweighted `q̇ = −λ L_q⁺ e`.

use kinematics::Line;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The weight of a moment's error along its desired interpretation-plane
/// normal (its depth part); the other components keep weight 1.
pub const MOMENT_DEPTH_WEIGHT: f64 = 0.1;

/// `I − (1 − w) d dᵀ`: a vector's part along the unit vector `d` weighed
/// by `w`, the rest by 1.
pub fn shrink_along(d: &Vector3<f64>, w: f64) -> Matrix3<f64> {
    Matrix3::identity() - (1.0 - w) * d * d.transpose()
}

/// Applies `W` in place to the error `e` (`F` rows) and the interaction
/// matrix `l_q` (`F × D`) of the features `(u_1 … u_N, h_1 … h_N)`, `F = 6N`:
/// each moment block `i` (rows `3N + 3i …`) is multiplied by
/// `I − (1 − w) n_di n_diᵀ`, `n_di = h_di/|h_di|`. A desired line through
/// the camera centre (`h_d = 0`, no depth to weigh) is left as it is.
pub fn weight_moments<const N: usize, const F: usize, const D: usize>(
    desired: &[Line; N],
    weight: f64,
    e: &mut SVector<f64, F>,
    l_q: &mut SMatrix<f64, F, D>,
) {
    assert_eq!(F, 6 * N, "line features are (u, h) per line");
    for (i, line) in desired.iter().enumerate() {
        let norm = line.h.norm();
        if !(norm > 0.0) || !norm.is_finite() {
            continue;
        }
        let w = shrink_along(&(line.h / norm), weight);
        let row = 3 * N + 3 * i;
        let eb = w * e.fixed_rows::<3>(row);
        e.fixed_rows_mut::<3>(row).copy_from(&eb);
        let lb = w * l_q.fixed_rows::<3>(row);
        l_q.fixed_rows_mut::<3>(row).copy_from(&lb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector6};

    #[test]
    fn only_the_depth_part_of_each_moment_is_shrunk() {
        let line = Line::from_point_direction(&Vector3::new(0.1, 0.2, 1.0), &Vector3::new(1.0, 0.5, 0.0)).unwrap();
        let n = line.h.normalize();
        let mut e = Vector6::new(0.3, -0.2, 0.1, 0.0, 0.0, 0.0);
        let along = 0.5 * n;
        let across = 0.2 * n.cross(&line.u).normalize();
        e.fixed_rows_mut::<3>(3).copy_from(&(along + across));
        let mut l = SMatrix::<f64, 6, 1>::from_column_slice(e.as_slice());
        weight_moments(&[line], 0.1, &mut e, &mut l);
        assert_eq!(e.fixed_rows::<3>(0), Vector6::new(0.3, -0.2, 0.1, 0.0, 0.0, 0.0).fixed_rows::<3>(0));
        let h = e.fixed_rows::<3>(3).into_owned();
        assert!((h - (0.1 * along + across)).norm() < 1e-15);
        assert_eq!(l.column(0), e.column(0), "the matrix rows get the same W");
        // weight 1 changes nothing
        let (mut e1, mut l1) = (e, l);
        weight_moments(&[line], 1.0, &mut e1, &mut l1);
        assert!((e1 - e).norm() < 1e-15 && (l1 - l).norm() < 1e-15);
    }
}
