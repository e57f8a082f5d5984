//! The Delta robot (Clavel's 3-dof translational parallel robot) as
//! implemented here: the pure kinematic model, no I/O.
//!
//! # Layout
//! - Base frame `b`: origin at the base centre, `z` up; the platform hangs
//!   below (`z < 0`).
//! - Arm `i = 0, 1, 2` (arms 1, 2, 3 in messages and `docs/delta.md`) at azimuth `φ_i` about `z`
//!   (0°, 120°, 240° by default); `Rz(φ)` is the rotation about `z`.
//! - Actuated joint `A_i = Rz(φ_i) [r_b, 0, 0]`, axis horizontal and
//!   perpendicular to the arm's radial direction.
//! - Upper arm of length `l_a` at angle `θ_i` *below* the horizontal: elbow
//!   `B_i = Rz(φ_i) [r_b + l_a cos θ_i, 0, −l_a sin θ_i]`.
//! - The platform only translates; its point `p`. Forearm `i` attaches at
//!   `C_i = p + Rz(φ_i) [r_p, 0, 0]` and `|C_i − B_i| = l_b`.
//! - Observed leg `i`: the forearm as one cylinder of radius `R` from `B_i`
//!   to `C_i` (a real forearm is a parallelogram of two rods; one is enough
//!   to observe), its line directed from `B_i` towards `C_i`:
//!   `u_i = (C_i − B_i)/l_b`, `h_i = B_i × u_i`.
//! - Joints `θ = (θ_0, θ_1, θ_2)` ([`Vector3`], rad, wrapped to `(−π, π]`).
//!
//! # What is here
//! - [`geometry`]: parameters, their validation, `Rz`, the fixed points.
//! - [`ik`]: per-arm inverse kinematics (both roots), elbows, attachments,
//!   forearm directions and lines, segments for a renderer.
//! - [`fk`]: forward kinematics in closed form (three spheres), both
//!   assembly modes, the solution nearest a previous point.
//! - [`jacobian`]: `J⁺`, `J`, the Type 1 / Type 2 singularity measures.
//! - [`laws`]: the matrices of the leg-direction law (`M_iᵀ`, `Nᵀ`, its
//!   hidden robot's singularity measure) and of the line-based law (`g(l)`,
//!   `∂g/∂l`, `M_lᵀ`, the exact line interaction matrix).
//!
//! Errors are [`DeltaError`]s; arms are 0-based in the API and 1-based in
//! error messages (as `docs/delta.md` numbers them).

pub mod error;
pub mod fk;
pub mod geometry;
pub mod ik;
pub mod jacobian;
pub mod laws;

pub use error::DeltaError;
pub use geometry::{rz, DeltaGeometry};
pub use ik::{IkSolution, Segment};
pub use jacobian::Singularities;
pub use kinematics::wrap_angle;

use nalgebra::Vector3;

/// Number of arms (and forearms, and actuated joints).
pub const ARMS: usize = 3;

/// Working mode of one arm: which of the two inverse-kinematics roots it
/// uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ElbowMode {
    /// The root with the larger `cos θ_i`: the elbow farther from the `z`
    /// axis (the default working mode).
    #[default]
    Out,
    /// The root with the smaller `cos θ_i`.
    In,
}

impl ElbowMode {
    /// The word used in scenarios and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Out => "out",
            Self::In => "in",
        }
    }
}

/// Assembly mode: which of the two forward-kinematics solutions, `Below`
/// the one with the smaller `z` (the platform below the elbows' plane; the
/// default), `Above` the one with the larger.
pub use scenario::Assembly as AssemblyMode;

/// The Delta model: its geometry and the working mode of each arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delta {
    /// Geometric parameters.
    pub geometry: DeltaGeometry,
    /// Working mode (IK root) of arm `i`, fixed for a run.
    pub working: [ElbowMode; ARMS],
}

impl Delta {
    /// A robot of the given geometry, all elbows out; the geometry is
    /// validated.
    pub fn new(geometry: DeltaGeometry) -> Result<Self, DeltaError> {
        geometry.validate()?;
        Ok(Self { geometry, working: [ElbowMode::Out; ARMS] })
    }

    /// The default robot ([`DeltaGeometry::default_delta`]), elbows out.
    pub fn default_delta() -> Self {
        Self { geometry: DeltaGeometry::default_delta(), working: [ElbowMode::Out; ARMS] }
    }
}

impl Default for Delta {
    fn default() -> Self {
        Self::default_delta()
    }
}

/// The default start position `p0 = (0, 0, −0.60)` m.
pub fn start_position_m() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -0.60)
}

/// The working box the default camera covers: `|x|, |y| ≤ 0.20`,
/// `−0.85 ≤ z ≤ −0.45` (m), as `(min corner, max corner)`.
pub fn working_box_m() -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(-0.20, -0.20, -0.85), Vector3::new(0.20, 0.20, -0.45))
}

/// `Err(NotFinite)` unless every value is finite.
pub(crate) fn ensure_finite<'a>(
    values: impl IntoIterator<Item = &'a f64>,
    what: &'static str,
) -> Result<(), DeltaError> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DeltaError::NotFinite { what })
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_laws;
#[cfg(test)]
mod tests_scan;
