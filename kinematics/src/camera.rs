//! Pinhole camera (thesis eq. 3.23, 3.5) with the pixel-centre convention of
//! `docs/frames.md`: pixel column `i`, row `j` has its centre at `(u, v) = (i, j)`;
//! the image spans `[-0.5, W − 0.5] × [-0.5, H − 0.5]`.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::GeometryError;

/// Intrinsic parameters, in pixels, and the image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub skew: f64,
    pub u0: f64,
    pub v0: f64,
    pub width_px: u32,
    pub height_px: u32,
}

impl Intrinsics {
    /// Principal point at the image centre `((W−1)/2, (H−1)/2)`, no skew.
    pub fn centred(width_px: u32, height_px: u32, fx: f64, fy: f64) -> Self {
        Self {
            fx,
            fy,
            skew: 0.0,
            u0: (f64::from(width_px) - 1.0) / 2.0,
            v0: (f64::from(height_px) - 1.0) / 2.0,
            width_px,
            height_px,
        }
    }

    /// `K = [[fx, s, u0], [0, fy, v0], [0, 0, 1]]`.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, self.skew, self.u0, 0.0, self.fy, self.v0, 0.0, 0.0, 1.0)
    }

    /// `K⁻¹`, written out (K is upper triangular).
    pub fn k_inv(&self) -> Matrix3<f64> {
        let (fx, fy, s, u0, v0) = (self.fx, self.fy, self.skew, self.u0, self.v0);
        Matrix3::new(1.0 / fx, -s / (fx * fy), (s * v0 - fy * u0) / (fx * fy), 0.0, 1.0 / fy, -v0 / fy, 0.0, 0.0, 1.0)
    }

    /// Pixel coordinates of a point in the camera frame.
    pub fn project(&self, p_c: &Vector3<f64>) -> Result<Vector2<f64>, GeometryError> {
        if !(p_c.z > 1e-12) {
            return Err(GeometryError::BehindCamera { depth_m: p_c.z });
        }
        let x = p_c.x / p_c.z;
        let y = p_c.y / p_c.z;
        Ok(Vector2::new(self.fx * x + self.skew * y + self.u0, self.fy * y + self.v0))
    }

    /// Unit ray direction (camera frame) through pixel coordinates `(u, v)`.
    pub fn ray(&self, pixel: &Vector2<f64>) -> Vector3<f64> {
        (self.k_inv() * Vector3::new(pixel.x, pixel.y, 1.0)).normalize()
    }

    /// Image line in pixels `ℓ_p ∝ K⁻ᵀ h̲` from an interpretation-plane normal
    /// (eq. 3.5). Normalised so that `(ℓ_p0, ℓ_p1)` is a unit vector: then
    /// `ℓ_pᵀ (u, v, 1)` is the signed distance in pixels. The sign is kept:
    /// the side where `h̲ᵀ X < 0` is the side where `ℓ_pᵀ (u, v, 1) < 0`.
    pub fn image_line_from_normal(&self, n_c: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        normalise_image_line(&(self.k_inv().transpose() * n_c))
    }

    /// Interpretation-plane unit normal `h̲ ∝ Kᵀ ℓ_p` from an image line.
    pub fn normal_from_image_line(&self, line_px: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        let n = self.k().transpose() * line_px;
        let norm = n.norm();
        if !(norm > 1e-300) || !norm.is_finite() {
            return Err(GeometryError::DegenerateImageLine);
        }
        Ok(n / norm)
    }

    /// Whether pixel coordinates fall inside the image area.
    pub fn contains(&self, pixel: &Vector2<f64>) -> bool {
        pixel.x >= -0.5
            && pixel.y >= -0.5
            && pixel.x <= f64::from(self.width_px) - 0.5
            && pixel.y <= f64::from(self.height_px) - 0.5
    }
}

/// Scale an image line so its normal `(a, b)` is a unit vector (sign kept).
pub fn normalise_image_line(l: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
    let n = l.x.hypot(l.y);
    if !(n > 1e-300) || !n.is_finite() {
        return Err(GeometryError::DegenerateImageLine);
    }
    Ok(l / n)
}

/// A calibrated camera: intrinsics and the pose `c_from_b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub intrinsics: Intrinsics,
    pub c_from_b: Isometry3<f64>,
}

impl CameraModel {
    /// Camera with centre `position_b`, optical axis `z_axis_b` and image x
    /// axis `x_axis_b` (both in the base frame); image y is `z × x`.
    /// `x_axis_b` is orthogonalised against `z_axis_b`.
    pub fn from_axes(
        intrinsics: Intrinsics,
        position_b: &Vector3<f64>,
        x_axis_b: &Vector3<f64>,
        z_axis_b: &Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        let z = z_axis_b.try_normalize(1e-12).ok_or(GeometryError::ZeroDirection)?;
        let x_raw = x_axis_b - z * z.dot(x_axis_b);
        let x = x_raw.try_normalize(1e-9).ok_or(GeometryError::ZeroDirection)?;
        let y = z.cross(&x);
        // b_from_c has the camera axes as columns; c_from_b is its inverse.
        let b_rot_c = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        let b_from_c =
            Isometry3::from_parts(Translation3::from(*position_b), UnitQuaternion::from_rotation_matrix(&b_rot_c));
        Ok(Self { intrinsics, c_from_b: b_from_c.inverse() })
    }

    /// Pixel coordinates of a base-frame point.
    pub fn project_b(&self, p_b: &Vector3<f64>) -> Result<Vector2<f64>, GeometryError> {
        let p_c = self.c_from_b.transform_point(&Point3::from(*p_b)).coords;
        self.intrinsics.project(&p_c)
    }

    /// The base frame seen from the camera.
    pub fn b_from_c(&self) -> Isometry3<f64> {
        self.c_from_b.inverse()
    }

    /// Camera centre in the base frame.
    pub fn centre_b(&self) -> Vector3<f64> {
        self.b_from_c().translation.vector
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intr() -> Intrinsics {
        Intrinsics { fx: 1000.0, fy: 980.0, skew: 1.5, u0: 639.5, v0: 511.5, width_px: 1280, height_px: 1024 }
    }

    #[test]
    fn k_inverse_is_the_inverse_of_k() {
        let k = intr();
        assert!((k.k() * k.k_inv() - Matrix3::identity()).norm() < 1e-15);
    }

    #[test]
    fn principal_point_is_the_image_centre_in_pixel_centre_convention() {
        let k = Intrinsics::centred(1280, 1024, 1000.0, 1000.0);
        assert_eq!((k.u0, k.v0), (639.5, 511.5));
        let p = k.project(&Vector3::new(0.0, 0.0, 1.0)).unwrap();
        assert_eq!((p.x, p.y), (639.5, 511.5));
        assert!(k.contains(&Vector2::new(-0.5, -0.5)) && !k.contains(&Vector2::new(1279.6, 0.0)));
    }

    #[test]
    fn image_line_and_interpretation_plane_round_trip() {
        let k = intr();
        // plane through the camera centre and two points
        let a = Vector3::new(0.1, -0.2, 1.0);
        let b = Vector3::new(-0.3, 0.25, 1.4);
        let n = a.cross(&b).normalize();
        let l = k.image_line_from_normal(&n).unwrap();
        for p in [a, b] {
            let px = k.project(&p).unwrap();
            assert!(l.dot(&Vector3::new(px.x, px.y, 1.0)).abs() < 1e-9);
        }
        let back = k.normal_from_image_line(&l).unwrap();
        assert!((back - n).norm() < 1e-12);
        // sign: a point with nᵀX < 0 is on the negative side of the image line
        let inside = (a + b) * 0.5 - n * 0.05;
        let px = k.project(&inside).unwrap();
        assert!(n.dot(&inside) < 0.0 && l.dot(&Vector3::new(px.x, px.y, 1.0)) < 0.0);
    }

    #[test]
    fn ray_through_projection_points_at_the_point() {
        let k = intr();
        let p = Vector3::new(0.2, -0.1, 1.3);
        let r = k.ray(&k.project(&p).unwrap());
        assert!((r - p.normalize()).norm() < 1e-12);
    }

    #[test]
    fn camera_from_axes_maps_as_the_default_scene_says() {
        // a camera 1 m in front of the base point (0, 0.15), x along base x,
        // y along base −y, optical axis towards the plane.
        let cam = CameraModel::from_axes(
            Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
            &Vector3::new(0.0, 0.15, 1.0),
            &Vector3::x(),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap();
        let p = cam.c_from_b.transform_point(&Point3::new(0.0, 0.15, 0.0));
        assert!((p.coords - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
        let q = cam.c_from_b.transform_point(&Point3::new(0.1, 0.25, 0.0));
        assert!((q.coords - Vector3::new(0.1, -0.1, 1.0)).norm() < 1e-15);
        assert!((cam.centre_b() - Vector3::new(0.0, 0.15, 1.0)).norm() < 1e-15);
        assert!(matches!(cam.project_b(&Vector3::new(0.0, 0.0, 2.0)), Err(GeometryError::BehindCamera { .. })));
    }
}
