//! The Delta's two visual-servoing laws (thesis chapter 4 in 3-D, `docs/delta.md`,
//! "The two laws") on the newest forearm lines, with joint-speed saturation.
//! The matrices are the model's ([`super::model::laws`]); this module adds
//! the laws' formulas and frames, and plugs them into the generic [`Servo`]
//! engine (gains, saturation, `line-joint`'s sub-goals, the stage).
//!
//! - [`Law::Direction`]: leg-direction-based (thesis 4.1.2, eq. 4.23):
//!   `e_i = u_i × u_di` (eq. 4.17), `Nᵀ = −U Mᵀ` (eq. 4.21, 9×3, `U` the
//!   stacked `[u_di]×`), `τ = Nᵀ⁺ (−λ e)` (eq. 4.22). Its hidden robot is
//!   singular where all three upper arms are horizontal (`θ_i = 0`, one point
//!   on the `z` axis inside the working box): there `Nᵀ` loses rank.
//! - [`Law::Line`]: line-based on Plücker coordinates (thesis 4.1.3, eq.
//!   4.36): `l = (u_1, u_2, u_3, h_1, h_2, h_3)` (18), `e = l − l_d`
//!   (eq. 4.34), `g(l)` the platform point of the three lines each shifted by
//!   its platform offset, `P = −∂g/∂l` (eq. 4.32), `M_lᵀ = −P⁺` (eq. 4.33),
//!   `τ = M_lᵀ⁺ (−λ e)`.
//! - [`Law::LineJoint`]: the same features and error servoed through the
//!   joints, `θ̇ = −λ L_θ⁺ e` with `L_θ = L · R_cb · J` (18×3), `L` the exact
//!   interaction matrix of the forearm lines ([`Delta::line_interaction_c`])
//!   and `J = ∂p/∂θ` the model's ([`Delta::forward_jacobian_at`]); the Delta
//!   has every translation, so `S = I₃`. The error is measured in the moment
//!   metric `W` of [`controller::metric`]: `θ̇ = −λ (W L_θ)⁺ W e`. Were `L` the
//!   thesis's `M_lᵀ = −P⁺` and `W = I`, this would be eq. 4.36 exactly
//!   (`(M J)⁺ = J⁻¹ M⁺` for `M` of full column rank and `J` invertible); with
//!   the exact `L` its equilibria are where no joint motion reduces `|W e|`.
//!
//! # Frames
//! The features are camera-frame lines, so both twists `τ_c` are camera-frame
//! platform velocities `ṗ_c = R ṗ_b` (`R = R_cb`, the rotation of the
//! calibrated `c_from_b`): the direction law uses `M_c = R M_b Rᵀ`, the line
//! law the offsets `R d_i`. Then `τ_b = R⁻¹ τ_c` and
//!
//! `θ̇ = J⁺ τ_b`,
//!
//! with `J⁺` of the controller's geometric *model* at the measured joints
//! (encoders) and the platform point they give, `p = FK(θ)` in the
//! [`AssemblyMode::Below`] mode (the default). The image features alone decide
//! where the robot ends. The controller knows the model robot and the
//! calibrated camera pose; it knows nothing of images, of the plant's true
//! geometry or of transport.

use super::model::laws::{
    direction_error, direction_law_matrix, line_features, line_law_matrices, DirectionFeatures, DirectionLawMatrix,
    LineFeatures, LineInteraction, LinePointJacobian,
};
use super::model::{AssemblyMode, Delta, DeltaError, ARMS};
pub use crate::servo::Law;
use crate::servo::{Servo, ServoModel};
use crate::stage::JointCommand;
use controller::{pinv, ControlError, ControlStep};
use kinematics::{GeometryError, Line};
use nalgebra::{Isometry3, Matrix3, SMatrix, Vector3};

/// `L_θ = L · R_cb · J` (18×3, per radian): `l̇_c = L_θ θ̇` at `(p, θ)`.
pub type JointLineInteraction = SMatrix<f64, 18, 3>;

/// A model error as the controller's: a failed pseudo-inverse stays one, the
/// rest become [`ControlError::Model`] (through `From<DeltaError> for
/// GeometryError`).
fn control_error(e: DeltaError) -> ControlError {
    match e {
        DeltaError::PseudoInverse(what) => ControlError::PseudoInverse(what),
        e => ControlError::Model(e.into()),
    }
}

/// Static parameters of the controller (its model: `J⁺`, `M_iᵀ`, offsets).
pub type ControllerConfig = crate::servo::ServoConfig<Law, Delta>;

/// Desired forearm lines (camera frame, each directed from the elbow `B_i`
/// towards the attachment `C_i`): `l_d`, and `u_d` for the direction law.
pub type Desired = crate::servo::Desired<ARMS, 3>;

/// One control tick's result: the joint velocities `θ̇` (rad/s, saturated)
/// with the stamp of the state the lines derive from, the norm of the law's
/// own feature error (`|u × u_d|` stacked, or `|l − l_d|`) and whether the
/// saturation scaled them down.
pub type ControlOutput = ControlStep<JointCommand<3>>;

/// The controller: a law, its desired features and the model.
pub type Controller = Servo<Delta, ARMS, 3>;

impl ServoModel<ARMS, 3> for Delta {
    type Point = Vector3<f64>;

    /// `θ = IK(p)` in the model's working modes.
    fn joints_at(&self, target_p_b: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        Ok(self.ik(target_p_b)?)
    }

    /// `p = FK(θ)` below the elbows, as the law's model.
    fn point_at(&self, q: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
        Ok(self.fk(q, AssemblyMode::Below)?)
    }

    fn lines_at(
        &self,
        p_b: &Vector3<f64>,
        q: &Vector3<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; ARMS], GeometryError> {
        Ok(self.forearm_lines_c(p_b, q, c_from_b)?)
    }

    /// `θ̇ = J⁺ R⁻¹ τ_c` (module docs) with the direction or the line law's
    /// twist, or `line-joint` through [`joint_line_interaction`]. Errors when
    /// the model has no answer at the encoders' configuration (no forward
    /// kinematics, a Type 1 singularity: [`ControlError::Model`]).
    fn joint_rate(
        servo: &Controller,
        q: &Vector3<f64>,
        measured: &[Line; ARMS],
    ) -> Result<(Vector3<f64>, f64), ControlError> {
        let (config, desired) = (servo.config(), &servo.desired().lines_c);
        let model = &config.model;
        let p_model = model.fk(q, AssemblyMode::Below).map_err(control_error)?;
        let j_inv = model.inverse_jacobian_at(&p_model, q).map_err(control_error)?;
        let r_cb = config.camera.c_from_b.rotation;
        let lambda = config.lambda_per_s;
        let twist_to_joints = |tau_c: Vector3<f64>| j_inv * (r_cb.inverse() * tau_c);
        Ok(match config.law {
            Law::Direction => {
                let m_c = model.direction_interaction_c(&p_model, q, &r_cb).map_err(control_error)?;
                let law = DirectionLaw::new(measured, desired, &m_c);
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::Line => {
                let law = LineLaw::new(measured, desired, &model.platform_offsets_c(&r_cb))?;
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::LineJoint => {
                let l_q = joint_line_interaction(model, &p_model, q, &config.camera.c_from_b).map_err(control_error)?;
                servo.line_joint_rate(q, measured, l_q)?
            }
        })
    }
}

/// The direction law's algebra at one tick (thesis 4.1.2), camera frame:
/// `e_i = u_i × u_di` (eq. 4.17), `Nᵀ = −U M_cᵀ` (eq. 4.21),
/// `τ_c = Nᵀ⁺ (−λ e)` (eq. 4.22).
#[derive(Debug, Clone)]
pub struct DirectionLaw {
    /// `e = (u_1 × u_d1, u_2 × u_d2, u_3 × u_d3)` (9).
    pub error: DirectionFeatures,
    /// `Nᵀ` (9×3, 1/m): `ė = Nᵀ ṗ_c`.
    pub n_t: DirectionLawMatrix,
}

impl DirectionLaw {
    /// From the measured and desired lines (camera frame; only their `u` are
    /// used) and the camera-frame `M_iᵀ = R M_iᵀ_b Rᵀ`
    /// ([`Delta::direction_interaction_c`]).
    pub fn new(measured_c: &[Line; ARMS], desired_c: &[Line; ARMS], m_c: &[Matrix3<f64>; ARMS]) -> Self {
        let u = measured_c.map(|l| l.u);
        let u_d = desired_c.map(|l| l.u);
        Self { error: direction_error(&u, &u_d), n_t: direction_law_matrix(m_c, &u_d) }
    }

    /// Camera-frame twist `τ_c = Nᵀ⁺ (−λ e)` (m/s).
    pub fn twist(&self, lambda_per_s: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv(&self.n_t)? * (-lambda_per_s * self.error))
    }
}

/// The line law's algebra at one tick (thesis 4.1.3), camera frame:
/// `e = l − l_d` (eq. 4.34), `P = −∂g/∂l` (eq. 4.32), `M_lᵀ = −P⁺`
/// (eq. 4.33), `τ_c = M_lᵀ⁺ (−λ e)`.
#[derive(Debug, Clone)]
pub struct LineLaw {
    /// `e = l − l_d` (18).
    pub error: LineFeatures,
    /// `P = −∂g/∂l` at the measured lines (3×18).
    pub p: LinePointJacobian,
    /// `M_lᵀ = −P⁺` (18×3).
    pub m_t: LineInteraction,
}

impl LineLaw {
    /// From the measured and desired lines (camera frame) and the platform
    /// offsets `R d_i` in the camera frame ([`Delta::platform_offsets_c`]).
    /// Errors where `g` is not defined (the shifted lines parallel).
    pub fn new(
        measured_c: &[Line; ARMS],
        desired_c: &[Line; ARMS],
        offsets_c: &[Vector3<f64>; ARMS],
    ) -> Result<Self, ControlError> {
        let l = line_features(measured_c);
        let m = line_law_matrices(&l, offsets_c).map_err(control_error)?;
        Ok(Self { error: l - line_features(desired_c), p: m.p, m_t: m.m_t })
    }

    /// Camera-frame twist `τ_c = M_lᵀ⁺ (−λ e)` (m/s).
    pub fn twist(&self, lambda_per_s: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv(&self.m_t)? * (-lambda_per_s * self.error))
    }
}

/// `L_θ = L · R_cb · J` at `(p, θ)` for the camera pose `c_from_b`
/// (module docs). Errors near a Type 1 singularity (no `L`) or a Type 2
/// singularity (no `J`).
pub fn joint_line_interaction(
    model: &Delta,
    p_b: &Vector3<f64>,
    theta: &Vector3<f64>,
    c_from_b: &Isometry3<f64>,
) -> Result<JointLineInteraction, DeltaError> {
    let l = model.line_interaction_c(p_b, theta, c_from_b)?;
    let j = model.forward_jacobian_at(p_b, theta)?;
    Ok(l * c_from_b.rotation.to_rotation_matrix().into_inner() * j)
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod tests_reach;
