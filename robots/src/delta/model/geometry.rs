//! Geometric parameters of the Delta and its fixed points (`docs/delta.md`,
//! "Geometry").

use std::f64::consts::TAU;

use nalgebra::{Rotation3, Vector3};

use super::{DeltaError, ARMS};

/// Smallest separation (rad, modulo 2π) accepted between two arm azimuths.
pub const MIN_ARM_SEPARATION_RAD: f64 = 1e-6;

/// Geometry of the Delta (m, rad). All arms share the lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaGeometry {
    /// `r_b`: distance of the actuated joints `A_i` from the base centre (m).
    pub base_radius_m: f64,
    /// `r_p`: distance of the forearm attachments `C_i` from the platform
    /// point `p` (m).
    pub platform_radius_m: f64,
    /// `l_a`: upper arm length `|A_i B_i|` (m).
    pub upper_arm_m: f64,
    /// `l_b`: forearm length `|B_i C_i|` (m).
    pub forearm_m: f64,
    /// `R`: radius of the forearm cylinder that is drawn and observed (m).
    pub forearm_radius_m: f64,
    /// `φ_i`: azimuth of arm `i` about `z` (rad).
    pub arm_angles_rad: [f64; ARMS],
}

impl DeltaGeometry {
    /// The default mid-size pick-and-place Delta: `r_b = 0.20`, `r_p = 0.05`,
    /// `l_a = 0.30`, `l_b = 0.70`, `R = 0.008` (m), `φ = 0°, 120°, 240°`.
    pub fn default_delta() -> Self {
        Self {
            base_radius_m: 0.20,
            platform_radius_m: 0.05,
            upper_arm_m: 0.30,
            forearm_m: 0.70,
            forearm_radius_m: 0.008,
            arm_angles_rad: [0.0, 120f64.to_radians(), 240f64.to_radians()],
        }
    }

    /// Checks every parameter: lengths finite and `> 0`, azimuths finite and
    /// pairwise at least [`MIN_ARM_SEPARATION_RAD`] apart modulo 2π. The
    /// error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), DeltaError> {
        let lengths = [
            ("base_radius_m", self.base_radius_m),
            ("platform_radius_m", self.platform_radius_m),
            ("upper_arm_m", self.upper_arm_m),
            ("forearm_m", self.forearm_m),
            ("forearm_radius_m", self.forearm_radius_m),
        ];
        for (field, value) in lengths {
            if !(value > 0.0) || !value.is_finite() {
                return Err(DeltaError::InvalidGeometry { field, value, reason: "must be finite and > 0" });
            }
        }
        const ANGLE_FIELDS: [&str; ARMS] = ["arm_angles_rad[0]", "arm_angles_rad[1]", "arm_angles_rad[2]"];
        for (i, &a) in self.arm_angles_rad.iter().enumerate() {
            if !a.is_finite() {
                return Err(DeltaError::InvalidGeometry { field: ANGLE_FIELDS[i], value: a, reason: "must be finite" });
            }
            for &b in &self.arm_angles_rad[..i] {
                let d = (a - b).rem_euclid(TAU);
                if d.min(TAU - d) < MIN_ARM_SEPARATION_RAD {
                    return Err(DeltaError::InvalidGeometry {
                        field: ANGLE_FIELDS[i],
                        value: a,
                        reason: "must differ from the other arm angles (mod 2π)",
                    });
                }
            }
        }
        Ok(())
    }

    /// `Rz(φ_i)` of arm `i` (0-based; the caller checks the index).
    pub(crate) fn arm_rotation(&self, arm: usize) -> Rotation3<f64> {
        rz(self.arm_angles_rad[arm])
    }

    /// Actuated joint points `A_i = Rz(φ_i) [r_b, 0, 0]` (base frame, m).
    pub fn joint_points_b(&self) -> [Vector3<f64>; ARMS] {
        std::array::from_fn(|i| self.arm_rotation(i) * Vector3::new(self.base_radius_m, 0.0, 0.0))
    }

    /// Platform offsets `d_i = Rz(φ_i) [r_p, 0, 0]` (base frame, m):
    /// `C_i = p + d_i`.
    pub fn platform_offsets_b(&self) -> [Vector3<f64>; ARMS] {
        std::array::from_fn(|i| self.arm_rotation(i) * Vector3::new(self.platform_radius_m, 0.0, 0.0))
    }

    /// Radial unit vectors `Rz(φ_i) [1, 0, 0]` of the arms (base frame).
    pub fn radial_axes_b(&self) -> [Vector3<f64>; ARMS] {
        std::array::from_fn(|i| self.arm_rotation(i) * Vector3::x())
    }

    /// Joint axes `w_i = Rz(φ_i) [0, 1, 0]` (base frame): `θ_i` is the
    /// right-handed turn of upper arm `i` about `w_i` (`Ry(θ) x̂ =
    /// (cos θ, 0, −sin θ)`), so `∂B_i/∂θ_i = w_i × (B_i − A_i)`.
    pub fn joint_axes_b(&self) -> [Vector3<f64>; ARMS] {
        std::array::from_fn(|i| self.arm_rotation(i) * Vector3::y())
    }
}

impl Default for DeltaGeometry {
    fn default() -> Self {
        Self::default_delta()
    }
}

/// `Rz(φ)`: the rotation by `φ` (rad) about the base `z` axis.
pub fn rz(phi_rad: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), phi_rad)
}
