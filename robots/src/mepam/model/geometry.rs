//! Geometric parameters of MEPaM and the frames of its driving planes
//! (thesis 5.3.1, eqs. 5.23–5.25; `docs/mepam.md` "Layout").

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::ARMS;

/// Sign of `θ_ib − θ_ia` (the elbow of the 2R arm). The thesis runs and the
/// reference vectors use `Positive`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElbowBranch {
    /// `θ_ib − θ_ia ∈ (0, π)`.
    Positive,
    /// `θ_ib − θ_ia ∈ (−π, 0)`.
    Negative,
}

impl ElbowBranch {
    pub(crate) fn sign(self) -> f64 {
        match self {
            Self::Positive => 1.0,
            Self::Negative => -1.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Positive => "positive",
            Self::Negative => "negative",
        }
    }
}

/// One driving plane and its planetary-belt 2R arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmGeometry {
    /// Azimuth `α_i` of the plane's tangent point on the base circle (rad).
    pub azimuth_rad: f64,
    /// Radius `r_i` of the base circle the plane is tangent to (m).
    pub plane_radius_m: f64,
    /// Sun centre `(w_x, w_z)` in the plane's `(x_i, z_i)` coordinates (m).
    pub sun_m: Vector2<f64>,
    /// Carrier link length `d1` (m).
    pub link_a_m: f64,
    /// Lever arm length `d2` (m).
    pub link_b_m: f64,
}

impl ArmGeometry {
    /// Thesis 5.6: `r = 0.165`, `(w_x, w_z) = (0, 0.110)`, `d1 = d2 = 0.1375` m.
    pub fn thesis(azimuth_rad: f64) -> Self {
        Self { azimuth_rad, plane_radius_m: 0.165, sun_m: Vector2::new(0.0, 0.110), link_a_m: 0.1375, link_b_m: 0.1375 }
    }

    /// Origin `O_i = r (cos α_i, sin α_i, 0)` of frame `i` (base frame).
    pub fn origin_b(&self) -> Vector3<f64> {
        let (s, c) = self.azimuth_rad.sin_cos();
        self.plane_radius_m * Vector3::new(c, s, 0.0)
    }

    /// `x_i = (−sin α_i, cos α_i, 0)`: the in-plane horizontal axis.
    pub fn x_axis_b(&self) -> Vector3<f64> {
        let (s, c) = self.azimuth_rad.sin_cos();
        Vector3::new(-s, c, 0.0)
    }

    /// `y_i = −O_i / r`: the plane normal towards the centre, the direction
    /// of leg `i`.
    pub fn normal_b(&self) -> Vector3<f64> {
        let (s, c) = self.azimuth_rad.sin_cos();
        Vector3::new(-c, -s, 0.0)
    }

    /// The plane as `nᵀX = d` with `n = y_i`, `d = y_iᵀ O_i = −r_i`.
    pub fn plane_b(&self) -> (Vector3<f64>, f64) {
        (self.normal_b(), -self.plane_radius_m)
    }

    /// Rotation whose columns are `(x_i, y_i, z)` (maps frame `i` to base).
    pub fn rotation_b_from_plane(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.x_axis_b(), self.normal_b(), Vector3::z()])
    }

    /// `b_from_i`: maps frame-`i` coordinates to base coordinates. Its inverse
    /// is the thesis's `ⁱ₀T` (for frame 1: `[[0,1,0,0],[−1,0,0,r],[0,0,1,0]]`).
    pub fn b_from_plane(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.rotation_b_from_plane());
        Isometry3::from_parts(Translation3::from(self.origin_b()), UnitQuaternion::from_rotation_matrix(&rot))
    }

    /// Frame-`i` coordinates `(x_i, y_i, z_i)` of a base-frame point:
    /// `Rᵢᵀ (P − O_i)`. `y_i` is the slide of a point on leg `i`.
    pub fn to_plane(&self, p_b: &Vector3<f64>) -> Vector3<f64> {
        self.rotation_b_from_plane().transpose() * (p_b - self.origin_b())
    }

    /// Base-frame point of frame-`i` coordinates `(x_i, y_i, z_i)`.
    pub fn from_plane(&self, p_i: &Vector3<f64>) -> Vector3<f64> {
        self.origin_b() + self.rotation_b_from_plane() * p_i
    }

    /// Base-frame point of in-plane coordinates `(x_i, z_i)` at slide `l`.
    pub fn point_b(&self, in_plane: &Vector2<f64>, slide_m: f64) -> Vector3<f64> {
        self.from_plane(&Vector3::new(in_plane.x, slide_m, in_plane.y))
    }

    /// Shortest and longest reach of the arm from its sun centre:
    /// `|d1 − d2|` and `d1 + d2`.
    pub fn reach_bounds_m(&self) -> (f64, f64) {
        ((self.link_a_m - self.link_b_m).abs(), self.link_a_m + self.link_b_m)
    }
}

/// Geometry of the whole robot. Per-arm and per-vertex values, so that a
/// plant can carry a calibration error on one arm only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamGeometry {
    /// The three driving planes and arms.
    pub arms: [ArmGeometry; ARMS],
    /// Platform vertices `ᴱB_i` in the platform frame `E` (m); vertex `i`
    /// rides on leg `i`.
    pub vertices_e_m: [Vector3<f64>; ARMS],
    /// Radius of the leg rods (m); not given by the thesis.
    pub rod_radius_m: f64,
    /// Length of the rods from the arm point `A_i` along `y_i` (m): the slides
    /// the platform can use are `0 ≤ l_i ≤ rod_length_m`.
    pub rod_length_m: f64,
}

impl MepamGeometry {
    /// Thesis 5.3.4/5.6 values: `r = 0.165`, azimuths 0°, 120°, 240°, sun
    /// `(0, 0.110)`, `d1 = d2 = 0.1375`; the platform vertices exactly as the
    /// thesis prints them (`ᴱB_1 = (0.0433013, 0, 0)`,
    /// `ᴱB_2,3 = (−0.02165065, ±0.037500025816891, 0)`: circumradius
    /// 0.0433013 m, so the side is `d3 = 0.0433013·√3 = 0.07500005` m, the
    /// printed rounding of 0.075 that the reference vectors also use). Rod
    /// radius 0.006 m, rod length 0.28 m (slides up to 0.26 m with margin).
    pub fn thesis() -> Self {
        let az = |deg: f64| deg.to_radians();
        let rho = 0.0433013_f64;
        let half_side = rho * 3f64.sqrt() / 2.0;
        Self {
            arms: [ArmGeometry::thesis(az(0.0)), ArmGeometry::thesis(az(120.0)), ArmGeometry::thesis(az(240.0))],
            vertices_e_m: [
                Vector3::new(rho, 0.0, 0.0),
                Vector3::new(-rho / 2.0, half_side, 0.0),
                Vector3::new(-rho / 2.0, -half_side, 0.0),
            ],
            rod_radius_m: 0.006,
            rod_length_m: 0.28,
        }
    }

    /// Platform side lengths `(|B1B2|, |B2B3|, |B3B1|)` (m), the `d3` of
    /// eq. 5.9 for each pair.
    pub fn sides_m(&self) -> [f64; ARMS] {
        let v = &self.vertices_e_m;
        [(v[0] - v[1]).norm(), (v[1] - v[2]).norm(), (v[2] - v[0]).norm()]
    }

    /// RMS distance of the platform vertices to their centroid (m): the
    /// platform's size, used to make measures dimensionless.
    pub fn platform_radius_m(&self) -> f64 {
        let v = &self.vertices_e_m;
        let c = (v[0] + v[1] + v[2]) / 3.0;
        (v.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / 3.0).sqrt()
    }
}

impl Default for MepamGeometry {
    fn default() -> Self {
        Self::thesis()
    }
}
