//! Plücker coordinates of lines (thesis section 3.1, `docs/frames.md`).

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::{skew, GeometryError};

/// A line `(u, h)`: unit direction `u` and moment `h = P × u` for any point `P`
/// of the line. `h · u = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    pub u: Vector3<f64>,
    pub h: Vector3<f64>,
}

impl Line {
    /// The line through `point` along `direction` (normalised here).
    pub fn from_point_direction(point: &Vector3<f64>, direction: &Vector3<f64>) -> Result<Self, GeometryError> {
        let n = direction.norm();
        if !(n > 1e-300) || !n.is_finite() {
            return Err(GeometryError::ZeroDirection);
        }
        let u = direction / n;
        Ok(Self { u, h: point.cross(&u) })
    }

    /// The line from `a` towards `b` (direction `b − a`).
    pub fn through_points(a: &Vector3<f64>, b: &Vector3<f64>) -> Result<Self, GeometryError> {
        Self::from_point_direction(a, &(b - a))
    }

    /// Point of the line closest to the origin: `u × h`.
    pub fn closest_point_to_origin(&self) -> Vector3<f64> {
        self.u.cross(&self.h)
    }

    /// Distance of the line to the origin: `|h|`.
    pub fn distance_to_origin(&self) -> f64 {
        self.h.norm()
    }

    /// Binormalised form (thesis eq. 3.1): `(u, h̲, |h|)`. `None` for a line
    /// through the origin, whose interpretation plane is not defined.
    pub fn binormalised(&self) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        let m = self.h.norm();
        (m > 1e-300).then(|| (self.u, self.h / m, m))
    }

    /// The same line with the opposite direction `(−u, −h)`.
    pub fn reversed(&self) -> Self {
        Self { u: -self.u, h: -self.h }
    }

    /// Change of frame: with `to_from_from = (R, t)`,
    /// `u' = R u`, `h' = R h + t × (R u)`.
    pub fn transformed(&self, to_from_from: &Isometry3<f64>) -> Self {
        let r = to_from_from.rotation;
        let t = to_from_from.translation.vector;
        let u = r * self.u;
        Self { u, h: r * self.h + t.cross(&u) }
    }

    /// Distance of a point to the line.
    pub fn distance_to_point(&self, p: &Vector3<f64>) -> f64 {
        (p.cross(&self.u) - self.h).norm()
    }

    /// The 6-vector `(u, h)`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.u.x, self.u.y, self.u.z, self.h.x, self.h.y, self.h.z]
    }

    /// Intersection with the plane `nᵀX = d` (thesis eq. 5.18):
    /// `X = p0 + ((d − nᵀp0)/(nᵀu)) u`, `p0 = u × h`.
    pub fn intersect_plane(&self, n: &Vector3<f64>, d: f64) -> Result<Vector3<f64>, GeometryError> {
        let n_dot_u = n.dot(&self.u) / n.norm();
        if n_dot_u.abs() < 1e-9 || !n_dot_u.is_finite() {
            return Err(GeometryError::LineParallelToPlane { n_dot_u });
        }
        let p0 = self.closest_point_to_origin();
        Ok(p0 + ((d - n.dot(&p0)) / n.dot(&self.u)) * self.u)
    }
}

/// Least-squares point closest to several lines,
/// `argmin Σ |(I − u_i u_iᵀ)(X − u_i × h_i)|²`, i.e.
/// `X = S⁻¹ Σ u_i × h_i` with `S = Σ (I − u_i u_iᵀ)`.
/// For lines that really intersect this is their intersection point.
pub fn closest_point(lines: &[Line]) -> Result<Vector3<f64>, GeometryError> {
    Ok(closest_point_system(lines)?.0)
}

/// `closest_point` and the inverse of `S`, shared with the derivative.
fn closest_point_system(lines: &[Line]) -> Result<(Vector3<f64>, Matrix3<f64>), GeometryError> {
    if lines.len() < 2 {
        return Err(GeometryError::TooFewLines { count: lines.len() });
    }
    let mut s = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for l in lines {
        s += Matrix3::identity() - l.u * l.u.transpose();
        b += l.u.cross(&l.h);
    }
    let eig = s.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    let condition = lo / hi;
    if !(condition > 1e-10) {
        return Err(GeometryError::ParallelLines { condition });
    }
    let s_inv = s.try_inverse().ok_or(GeometryError::ParallelLines { condition })?;
    Ok((s_inv * b, s_inv))
}

/// `(∂X/∂u_i, ∂X/∂h_i)` of one line for [`closest_point_with_jacobian`].
pub type PointJacobian = (Matrix3<f64>, Matrix3<f64>);

/// Derivatives of [`closest_point`] with respect to each line's `u` and `h`,
/// treating the formula `X = S⁻¹ Σ u_i × h_i` as a function of free 6-vectors:
/// `∂X/∂u_i = S⁻¹ (−[h_i]× + (u_iᵀX) I + u_i Xᵀ)`, `∂X/∂h_i = S⁻¹ [u_i]×`.
/// Returns `(X, [(∂X/∂u_i, ∂X/∂h_i)])`, one pair per line; fixed-size, so
/// it allocates nothing on the control path.
pub fn closest_point_with_jacobian<const N: usize>(
    lines: &[Line; N],
) -> Result<(Vector3<f64>, [PointJacobian; N]), GeometryError> {
    let (x, s_inv) = closest_point_system(lines)?;
    let d = std::array::from_fn(|i| {
        let l = &lines[i];
        let du = s_inv * (-skew(&l.h) + Matrix3::identity() * l.u.dot(&x) + l.u * x.transpose());
        let dh = s_inv * skew(&l.u);
        (du, dh)
    });
    Ok((x, d))
}

/// Thesis eq. 4.24–4.25: the intersection of two coplanar lines by the
/// projective formula with a chosen unit axis `N`:
/// `C = (−(h1·N) u2 + (h2·N) u1 + (h1·u2) N) / ((u1 × u2)·N)`.
/// Equal to [`closest_point`] for lines that really intersect; kept as an
/// option, not the default.
pub fn intersection_projective(l1: &Line, l2: &Line, axis: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
    let w = l1.u.cross(&l2.u).dot(axis);
    if w.abs() < 1e-12 {
        return Err(GeometryError::ParallelLines { condition: w.abs() });
    }
    Ok((-(l1.h.dot(axis)) * l2.u + l2.h.dot(axis) * l1.u + l1.h.dot(&l2.u) * axis) / w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn some_pose() -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.9), UnitQuaternion::from_euler_angles(0.3, -0.7, 1.9))
    }

    #[test]
    fn moment_is_independent_of_the_point_taken() {
        let p = Vector3::new(0.2, -0.1, 1.3);
        let d = Vector3::new(0.3, 0.5, -0.2);
        let a = Line::from_point_direction(&p, &d).unwrap();
        let b = Line::from_point_direction(&(p + 2.7 * d), &d).unwrap();
        assert!((a.h - b.h).norm() < 1e-15);
        assert!(a.h.dot(&a.u).abs() < 1e-15);
    }

    #[test]
    fn change_of_frame_matches_transforming_two_points() {
        let a = Vector3::new(0.2, -0.1, 1.3);
        let b = Vector3::new(-0.4, 0.3, 0.8);
        let pose = some_pose();
        let line_c = Line::through_points(&a, &b).unwrap().transformed(&pose);
        let direct =
            Line::through_points(&pose.transform_point(&a.into()).coords, &pose.transform_point(&b.into()).coords)
                .unwrap();
        assert!((line_c.u - direct.u).norm() < 1e-12);
        assert!((line_c.h - direct.h).norm() < 1e-12);
        let back = line_c.transformed(&pose.inverse());
        let orig = Line::through_points(&a, &b).unwrap();
        assert!((back.u - orig.u).norm() < 1e-12 && (back.h - orig.h).norm() < 1e-12);
    }

    #[test]
    fn closest_point_to_origin_lies_on_line_at_distance_h() {
        let l = Line::from_point_direction(&Vector3::new(0.3, 0.4, 1.0), &Vector3::new(1.0, 2.0, -0.5)).unwrap();
        let p = l.closest_point_to_origin();
        assert!(l.distance_to_point(&p) < 1e-14);
        assert!((p.norm() - l.distance_to_origin()).abs() < 1e-14);
        assert!(p.dot(&l.u).abs() < 1e-14);
    }

    #[test]
    fn closest_point_of_intersecting_lines_is_their_intersection() {
        let c = Vector3::new(0.05, 0.1, 1.0);
        let l1 = Line::through_points(&Vector3::new(-0.3, 0.3, 1.0), &c).unwrap();
        let l2 = Line::through_points(&Vector3::new(0.4, 0.25, 1.2), &c).unwrap();
        let x = closest_point(&[l1, l2]).unwrap();
        assert!((x - c).norm() < 1e-12);
        let axis = l1.u.cross(&l2.u).normalize();
        let y = intersection_projective(&l1, &l2, &axis).unwrap();
        assert!((y - c).norm() < 1e-12);
        // the thesis's choice N = z also works when (u1 × u2)·z ≠ 0
        let z = intersection_projective(&l1, &l2, &Vector3::z()).unwrap();
        assert!((z - c).norm() < 1e-12);
    }

    #[test]
    fn closest_point_of_skew_lines_is_midpoint_of_common_perpendicular() {
        let l1 = Line::from_point_direction(&Vector3::new(0.0, 0.0, 0.0), &Vector3::x()).unwrap();
        let l2 = Line::from_point_direction(&Vector3::new(0.0, 0.0, 0.2), &Vector3::y()).unwrap();
        let x = closest_point(&[l1, l2]).unwrap();
        assert!((x - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-14);
    }

    #[test]
    fn parallel_lines_have_no_closest_point() {
        let l1 = Line::from_point_direction(&Vector3::zeros(), &Vector3::x()).unwrap();
        let l2 = Line::from_point_direction(&Vector3::y(), &Vector3::x()).unwrap();
        assert!(matches!(closest_point(&[l1, l2]), Err(GeometryError::ParallelLines { .. })));
        assert!(matches!(closest_point(&[l1]), Err(GeometryError::TooFewLines { count: 1 })));
    }

    #[test]
    fn closest_point_jacobian_matches_finite_differences() {
        let l1 = Line::from_point_direction(&Vector3::new(0.1, 0.2, 1.0), &Vector3::new(0.8, -0.6, 0.1)).unwrap();
        let l2 = Line::from_point_direction(&Vector3::new(-0.1, 0.3, 1.1), &Vector3::new(-0.7, -0.7, 0.05)).unwrap();
        let (_, jac) = closest_point_with_jacobian(&[l1, l2]).unwrap();
        let eps = 1e-6;
        for (i, (du, dh)) in jac.iter().enumerate() {
            for k in 0..3 {
                for (is_u, analytic) in [(true, du), (false, dh)] {
                    let mut plus = [l1, l2];
                    let mut minus = [l1, l2];
                    let (p, m) =
                        if is_u { (&mut plus[i].u, &mut minus[i].u) } else { (&mut plus[i].h, &mut minus[i].h) };
                    p[k] += eps;
                    m[k] -= eps;
                    let fd = (closest_point(&plus).unwrap() - closest_point(&minus).unwrap()) / (2.0 * eps);
                    let col = analytic.column(k);
                    assert!(
                        (fd - col).norm() < 1e-7,
                        "line {i} {} col {k}: fd {fd} analytic {col}",
                        if is_u { "u" } else { "h" }
                    );
                }
            }
        }
    }

    #[test]
    fn line_meets_plane_at_the_expected_point() {
        let l = Line::from_point_direction(&Vector3::new(0.1, 0.2, 0.3), &Vector3::new(0.0, 1.0, 0.5)).unwrap();
        let n = Vector3::new(0.0, 1.0, 0.0);
        let x = l.intersect_plane(&n, 0.7).unwrap();
        assert!((x.y - 0.7).abs() < 1e-14);
        assert!(l.distance_to_point(&x) < 1e-14);
        let flat = Line::from_point_direction(&Vector3::zeros(), &Vector3::x()).unwrap();
        assert!(matches!(flat.intersect_plane(&n, 0.1), Err(GeometryError::LineParallelToPlane { .. })));
    }
}
