//! MEPaM, the 6-dof parallel robot of thesis chapter 5, as implemented here:
//! the layout below is the reference (where the thesis's equations 5.1–5.34
//! are garbled, it was rebuilt from their geometry and checked against
//! independently computed vectors, `testdata/`).
//!
//! # Layout
//! - Base frame `b`: `z` up, origin at the centre of the device.
//! - Frame `i` of driving plane `i` (eqs. 5.23–5.25): origin
//!   `O_i = r (cos α_i, sin α_i, 0)`, `x_i = (−sin α_i, cos α_i, 0)` (tangent,
//!   in the plane), `y_i = −O_i / r` (plane normal, towards the centre),
//!   `z_i = z`. See [`ArmGeometry::b_from_plane`].
//! - Arm `i`: a planetary-belt 2R arm in plane `i`, sun centre `(w_x, w_z)`,
//!   links `d1`, `d2`, *absolute* link angles `θ_ia`, `θ_ib` (eqs. 5.4–5.5):
//!   `A_i = (w_x + d1 cos θ_ia + d2 cos θ_ib, w_z + d1 sin θ_ia + d2 sin θ_ib)`
//!   in the plane's `(x_i, z_i)` coordinates ("arm point").
//! - Leg `i`: the rod through `A_i` along `y_i`, directed from the arm towards
//!   the centre. Vertex `B_i` of the platform lies on it at slide `l_i`
//!   (its `y_i` coordinate, eq. 5.6).
//! - Joints `q = (θ_1a, θ_1b, θ_2a, θ_2b, θ_3a, θ_3b)` ([`Vector6`]).
//! - Pose `X = (x, y, z, φ1, φ2, φ3)`, `R = Rz(φ1) Ry(φ2) Rx(φ3)` (eq. 5.22),
//!   see [`Pose`].
//!
//! # What is here
//! - [`geometry`]: parameters (per arm, so a calibration error can be set on
//!   one arm), frames, thesis defaults.
//! - [`pose`] (`kinematics::pose`): the pose type and its rotation.
//! - [`ik`]: arm forward/inverse kinematics, the robot's inverse kinematics,
//!   leg lines, arm points from observed lines (eq. 5.18), segments for a
//!   renderer.
//! - [`fk`]: the forward problem from the three arm points (the 3-PPPS
//!   problem of thesis 5.3.1): all real assembly modes by elimination, the
//!   Newton fast path, the solution closest to a previous pose.
//! - [`jacobian`]: first-order kinematics (eqs. 5.29–5.34), singularity
//!   measures (eqs. 5.36, 5.42), the leg moments' derivative.

pub mod fk;
pub mod geometry;
pub mod ik;
pub mod jacobian;

pub use fk::FkSolution;
pub use geometry::{ArmGeometry, ElbowBranch, MepamGeometry};
pub use ik::{IkSolution, Segment};
pub use jacobian::Singularities;
pub use kinematics::pose::{self, Pose};

use nalgebra::Vector2;

use kinematics::GeometryError;

/// Number of arms (and legs, and platform vertices).
pub const ARMS: usize = 3;

/// The three arm points `A_i` in their planes' `(x_i, z_i)` coordinates (m).
pub type ArmPoints = [Vector2<f64>; ARMS];

/// The MEPaM model: its geometry and the elbow branch each arm is operated in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mepam {
    pub geometry: MepamGeometry,
    /// Elbow branch of arm `i` (sign of `θ_ib − θ_ia`), fixed for a run.
    pub elbows: [ElbowBranch; ARMS],
}

impl Mepam {
    /// The thesis robot (section 5.6 parameters), elbows `θ_ib − θ_ia > 0`.
    pub fn thesis() -> Self {
        Self::new(MepamGeometry::thesis())
    }

    /// A robot of the given geometry, elbows `θ_ib − θ_ia > 0`.
    pub fn new(geometry: MepamGeometry) -> Self {
        Self { geometry, elbows: [ElbowBranch::Positive; ARMS] }
    }

    /// Arm `arm` (0-based) or an error naming the bad index.
    pub fn arm(&self, arm: usize) -> Result<&ArmGeometry, GeometryError> {
        self.geometry.arms.get(arm).ok_or(GeometryError::Invalid { what: "arm index (0, 1 or 2)", value: arm as f64 })
    }
}

impl Default for Mepam {
    fn default() -> Self {
        Self::thesis()
    }
}

/// `Err(NotFinite)` unless every value is finite.
pub(crate) fn ensure_finite<'a>(
    values: impl IntoIterator<Item = &'a f64>,
    what: &'static str,
) -> Result<(), GeometryError> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::NotFinite { what })
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_fk;
