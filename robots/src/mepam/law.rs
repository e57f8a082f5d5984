//! The line-based visual-servoing law of MEPaM (thesis 5.3.3–5.3.4), on the
//! Plücker lines of its three rods, with joint-speed saturation that keeps
//! the direction of `q̇`.
//!
//! Features `l = (u_1, u_2, u_3, h_1, h_2, h_3)` (18, camera frame, the
//! five-bar's ordering of eq. 4.34 extended to three legs), error
//! `e = l − l_d`, command
//!
//! `q̇ = J⁺ Mᵀ⁺ (−λ e)` (eq. 4.36 with the MEPaM matrices),
//!
//! where `Mᵀ` is the interaction matrix of the lines with respect to the rate
//! `Ẋ` of the pose vector `X = (x, y, z, φ1, φ2, φ3)` (`l̇ = Mᵀ Ẋ`) and `J⁺` is
//! the model's inverse Jacobian (eq. 5.34) at the pose estimate.
//!
//! # The interaction matrix used
//! The thesis writes `Mᵀ = −P⁺ A` (eq. 5.27), from differentiating the arm
//! points' constraints `A τ + P l̇ = 0` (eq. 5.26): `−P⁺ A τ` is only the
//! smallest line motion compatible with a pose motion, not the motion of the
//! lines. Here the exact one is used. Rod `i` is the line through the vertex
//! `B_i` along the plane normal `y_i`, which never turns, so in the base frame
//! `u̇_i = 0` and `ḣ_i = ∂h_i/∂X Ẋ` with `∂h_i/∂X = −[y_i]× ∂B_i/∂X`
//! ([`Mepam::leg_moment_jacobian`]). With `c_from_b = (R, t)`,
//! `h_c = R h_b + t × R u_b` gives `ḣ_c = R ḣ_b`, hence
//!
//! `Mᵀ = [0₉ₓ₆; R ∂h_1/∂X; R ∂h_2/∂X; R ∂h_3/∂X]` (18 × 6).
//!
//! Its rank is 6 away from the 3-PPPS parallel singularities (its moment rows
//! are the in-plane rows of `A` of eq. 5.33, rotated), so near the target
//! `ė = −λ Mᵀ Mᵀ⁺ e` and `d|e|²/dt = −2λ |Mᵀ Mᵀ⁺ e|² ≤ 0`: the feature error
//! never grows (tested by finite differences and in closed loop).
//!
//! # Through the joints
//! The `line-joint` law ([`MepamLaw::LineJoint`]) servoes the same error
//! through the joints: `q̇ = −λ (W L_q)⁺ W e` with `L_q = Mᵀ J` (18 × 6),
//! `J = (J⁺)⁻¹` at the pose estimate (MEPaM's controller has no forward
//! kinematics from the encoders; the pose comes from the lines) and `W` the
//! moment metric of [`controller::metric`]. MEPaM has all six pose rates, so
//! `S = I₆`, and with `W = I`, where `Mᵀ` has full column rank,
//! `(Mᵀ J)⁺ = J⁻¹ Mᵀ⁺`: the two laws then command the same `q̇` (tested). The
//! metric is what sets them apart: it discounts each rod's distance from the
//! camera, which the image sees only through the rod's width.
//!
//! # The leg-direction law cannot control MEPaM
//! The rods' directions do not change when the platform moves: the direction
//! features' interaction matrix is zero (rank 0), the direction error
//! `u_i × u_di` is zero at every pose, and a direction-based law (eq. 4.23)
//! commands nothing (tested).
//!
//! Knows the controller's model robot and the calibrated camera pose; knows
//! nothing of images, of the plant's true geometry or of transport.

use crate::mepam::model::{Mepam, Pose, ARMS};
use kinematics::{CameraModel, GeometryError, Line};
use nalgebra::{SMatrix, SVector, Vector6};

use controller::{line_is_finite, pinv, ControlError, JointLineLaw};

/// Number of line features: three rods × `(u, h)`.
pub const MEPAM_FEATURES: usize = 6 * ARMS;

/// The stacked line features `l` (18).
pub type MepamFeatures = SVector<f64, MEPAM_FEATURES>;

/// The interaction matrix `Mᵀ` (18 × 6): `l̇ = Mᵀ Ẋ`.
pub type MepamInteraction = SMatrix<f64, MEPAM_FEATURES, 6>;

/// Line features `l = (u_1, u_2, u_3, h_1, h_2, h_3)` (18), camera frame.
pub fn mepam_line_features(lines_c: &[Line; ARMS]) -> MepamFeatures {
    controller::line_features(lines_c)
}

/// The exact interaction matrix of the rods' lines in the camera frame
/// (module docs): zero direction rows, moment rows `R_cb ∂h_i/∂X`.
pub fn mepam_interaction_matrix(model: &Mepam, camera: &CameraModel, pose: &Pose) -> MepamInteraction {
    let r_cb = camera.c_from_b.rotation.to_rotation_matrix().into_inner();
    let mut m = MepamInteraction::zeros();
    for (i, dh_dx) in model.leg_moment_jacobian(pose).iter().enumerate() {
        m.fixed_view_mut::<3, 6>(3 * (ARMS + i), 0).copy_from(&(r_cb * dh_dx));
    }
    m
}

/// The law's algebra at one tick: `e = l − l_d`, `Mᵀ`, and the pose rate.
#[derive(Debug, Clone)]
pub struct MepamLineLaw {
    /// `e = l − l_d` (18).
    pub error: MepamFeatures,
    /// `Mᵀ` at the pose estimate (18 × 6).
    pub m_t: MepamInteraction,
}

impl MepamLineLaw {
    pub fn new(measured_c: &[Line; ARMS], desired_c: &[Line; ARMS], m_t: MepamInteraction) -> Self {
        Self { error: mepam_line_features(measured_c) - mepam_line_features(desired_c), m_t }
    }

    /// Commanded pose rate `Ẋ = Mᵀ⁺ (−λ e)` (m/s and rad/s of the angles).
    pub fn pose_rate(&self, lambda_per_s: f64) -> Result<Vector6<f64>, ControlError> {
        Ok(pinv(&self.m_t)? * (-lambda_per_s * self.error))
    }
}

/// Which line-based law (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MepamLaw {
    /// `q̇ = J⁺ Mᵀ⁺ (−λ e)` (eq. 4.36).
    Line,
    /// `q̇ = −λ (Mᵀ J)⁺ e`.
    LineJoint,
}

impl MepamLaw {
    /// The word used on the command line, in scenarios and in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Line => "line",
            Self::LineJoint => "line-joint",
        }
    }
}

/// The `line-joint` joint rates `q̇ = −λ (W Mᵀ J)⁺ W e` for the law's error
/// and `Mᵀ`, `J = (J⁺)⁻¹` and the moment depth weight of `W` (1: `W = I`).
pub fn line_joint_rate(
    law: &MepamLineLaw,
    j: &nalgebra::Matrix6<f64>,
    desired_c: &[Line; ARMS],
    weight: f64,
    lambda_per_s: f64,
) -> Result<Vector6<f64>, ControlError> {
    JointLineLaw::of_error(law.error, desired_c, law.m_t * j, weight).joint_rate(lambda_per_s)
}

/// Static parameters of the MEPaM controller (its camera's pose maps the
/// moments' rates).
pub type MepamControllerConfig = crate::servo::ServoConfig<MepamLaw, Mepam>;

/// Desired rod lines `l_d` (camera frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamDesired {
    pub lines_c: [Line; ARMS],
}

impl MepamDesired {
    /// From the model at the target pose (the default): the rods through the
    /// target's vertices, mapped to the camera frame. Errors when the target
    /// is not reachable by the model.
    pub fn from_model(model: &Mepam, camera: &CameraModel, target: &Pose) -> Result<Self, GeometryError> {
        let ik = model.ik_full(target)?;
        let lines_b = model.leg_lines_b(&ik.arm_points_m);
        Ok(Self { lines_c: lines_b.map(|l| l.transformed(&camera.c_from_b)) })
    }

    /// From lines estimated in an image taken at the target ("teach by
    /// showing"); `None` unless every value is finite.
    pub fn from_lines(lines_c: [Line; ARMS]) -> Option<Self> {
        lines_c.iter().all(line_is_finite).then_some(Self { lines_c })
    }
}

/// One control tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamControlOutput {
    /// Joint velocities `q̇ = (θ̇_1a, θ̇_1b, …, θ̇_3b)` (rad/s), saturated.
    pub qdot_rad_s: Vector6<f64>,
    /// The commanded pose rate before saturation (`Mᵀ⁺ (−λ e)`, or `J q̇` for `line-joint`).
    pub pose_rate: Vector6<f64>,
    /// `|l − l_d|`.
    pub feature_error: f64,
    /// Whether `q̇` was scaled down by the saturation.
    pub saturated: bool,
}

/// The MEPaM line-based controller: its configuration and desired lines.
#[derive(Debug, Clone)]
pub struct MepamController {
    config: MepamControllerConfig,
    desired: MepamDesired,
}

impl MepamController {
    pub fn new(config: MepamControllerConfig, desired: MepamDesired) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self { config, desired })
    }

    pub fn config(&self) -> &MepamControllerConfig {
        &self.config
    }

    pub fn desired(&self) -> &MepamDesired {
        &self.desired
    }

    /// `q̇ = J⁺ Mᵀ⁺ (−λ e)` for the newest rod lines (camera frame, oriented
    /// like the desired ones, as the estimator does), with `Mᵀ` and `J⁺`
    /// evaluated at `pose_estimate` (the estimator's pose). On error the
    /// caller must command zero velocity.
    pub fn step(
        &self,
        pose_estimate: &Pose,
        measured_lines_c: &[Line; ARMS],
    ) -> Result<MepamControlOutput, ControlError> {
        for (i, line) in measured_lines_c.iter().enumerate() {
            if !line_is_finite(line) {
                return Err(ControlError::LegInvalid { leg: i + 1 });
            }
        }
        if !pose_estimate.is_finite() {
            return Err(ControlError::Model(GeometryError::NotFinite { what: "pose estimate" }));
        }
        let model = &self.config.model;
        let m_t = mepam_interaction_matrix(model, &self.config.camera, pose_estimate);
        let law = MepamLineLaw::new(measured_lines_c, &self.desired.lines_c, m_t);
        let j_inv = model.inverse_jacobian(pose_estimate)?;
        let (qdot, pose_rate) = match self.config.law {
            MepamLaw::Line => {
                let pose_rate = law.pose_rate(self.config.lambda_per_s)?;
                (j_inv * pose_rate, pose_rate)
            }
            MepamLaw::LineJoint => {
                let j = j_inv.try_inverse().filter(|j| j.iter().all(|v| v.is_finite()));
                let j = j.ok_or(ControlError::PseudoInverse("J⁺ not invertible (parallel singularity)"))?;
                let weight = controller::MOMENT_DEPTH_WEIGHT;
                let qdot = line_joint_rate(&law, &j, &self.desired.lines_c, weight, self.config.lambda_per_s)?;
                (qdot, j * qdot)
            }
        };
        let (qdot, saturated) = controller::saturate_finite(qdot, self.config.max_joint_speed_rad_s)?;
        Ok(MepamControlOutput { qdot_rad_s: qdot, pose_rate, feature_error: law.error.norm(), saturated })
    }
}

/// As a stage, MEPaM's law reads the estimated pose and the rods' lines,
/// not the encoders: no pose, no command.
impl controller::ControllerStage for MepamController {
    type State = crate::stage::JointState<6>;
    type Lines = crate::stage::Lines<ARMS>;
    type Command = crate::stage::JointCommand<6>;

    fn law(&self) -> &'static str {
        self.config.law.name()
    }

    fn step(&self, _state: &Self::State, lines: &Self::Lines) -> Option<controller::ControlStep<Self::Command>> {
        let pose = Pose::from_array(lines.pose?);
        let out = MepamController::step(self, &pose, &lines.legs.map(|l| l.line_c)).ok()?;
        Some(controller::ControlStep {
            command: crate::stage::JointCommand { state_stamp_ns: lines.state_stamp_ns, qdot: out.qdot_rad_s },
            feature_error: out.feature_error,
            saturated: out.saturated,
        })
    }
}

#[cfg(test)]
mod tests;
