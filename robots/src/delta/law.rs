//! The Delta's two visual-servoing laws (thesis chapter 4 in 3-D, `docs/delta.md`,
//! "The two laws") on the newest forearm lines, with joint-speed saturation.
//! The matrices are the model's ([`super::model::laws`]); this module adds
//! the gains, the pseudo-inverses, the frames and the stage plumbing, as the
//! five-bar's `law.rs` does.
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
    LineFeatures, LineInteraction, LinePointJacobian, PINV_RELATIVE_EPS,
};
use super::model::{AssemblyMode, Delta, DeltaError, ARMS};
use crate::stage::{JointCommand, JointState, Lines};
use controller::{saturate, ControlError, ControlStep, ControllerStage};
use kinematics::{CameraModel, GeometryError, Line};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Moore–Penrose pseudo-inverse through the SVD, for the fixed sizes used
/// here (nalgebra's SVD needs concrete dimensions); singular values below
/// [`PINV_RELATIVE_EPS`] × the largest are dropped.
macro_rules! pinv_fn {
    ($name:ident, $r:literal, $c:literal) => {
        fn $name(m: &SMatrix<f64, $r, $c>) -> Result<SMatrix<f64, $c, $r>, ControlError> {
            if !m.iter().all(|v| v.is_finite()) {
                return Err(ControlError::PseudoInverse("non-finite matrix"));
            }
            let svd = m.svd(true, true);
            let max = svd.singular_values.max();
            if !(max > 0.0) {
                return Err(ControlError::PseudoInverse("zero matrix"));
            }
            svd.pseudo_inverse(max * PINV_RELATIVE_EPS).map_err(ControlError::PseudoInverse)
        }
    };
}
pinv_fn!(pinv_9x3, 9, 3);
pinv_fn!(pinv_18x3, 18, 3);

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

/// Which control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Law {
    /// Leg-direction-based (eq. 4.23).
    Direction,
    /// Line-based (eq. 4.36).
    Line,
    /// Line-based through the joints (module docs).
    LineJoint,
}

impl Law {
    /// The word used on the command line, in scenarios and in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Direction => "direction",
            Self::Line => "line",
            Self::LineJoint => "line-joint",
        }
    }

    /// Every law, in the order listed to users.
    pub const ALL: [Law; 3] = [Law::Line, Law::Direction, Law::LineJoint];

    /// The law of a [`Law::name`], `None` for any other word.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// Static parameters of the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Which law.
    pub law: Law,
    /// Gain `λ` (1/s) of `ė = −λ e`.
    pub lambda_per_s: f64,
    /// Saturation: the largest joint speed commanded (rad/s). The whole `θ̇`
    /// is scaled down, so its direction is kept.
    pub max_joint_speed_rad_s: f64,
    /// The controller's model of the robot (its `J⁺`, `M_iᵀ`, offsets).
    pub model: Delta,
    /// The calibrated camera (its pose maps camera-frame twists to the base).
    pub camera: CameraModel,
}

impl ControllerConfig {
    /// `λ` and the joint-speed limit finite and positive
    /// ([`controller::check_gains`]).
    pub fn validate(&self) -> Result<(), ControlError> {
        controller::check_gains(self.lambda_per_s, self.max_joint_speed_rad_s)
    }
}

/// Desired forearm lines (camera frame): `l_d`, and `u_d` for the direction
/// law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    /// The three forearms' lines at the target, camera frame, directed from
    /// the elbow `B_i` towards the attachment `C_i`.
    pub lines_c: [Line; ARMS],
    /// The model's joints at the target when it is a point (not taught by
    /// showing): `line-joint` steers its sub-goals towards them.
    pub joints: Option<Vector3<f64>>,
}

impl Desired {
    /// From the model at the target platform point `target_p_b` (base frame,
    /// m; the default): `θ_d = IK(p_d)` in the model's working modes, the
    /// forearm lines there, mapped by the camera's `c_from_b`. Errors when
    /// the model cannot reach the target.
    pub fn from_model(model: &Delta, camera: &CameraModel, target_p_b: &Vector3<f64>) -> Result<Self, GeometryError> {
        let theta = model.ik(target_p_b)?;
        Ok(Self { lines_c: model.forearm_lines_c(target_p_b, &theta, &camera.c_from_b)?, joints: Some(theta) })
    }

    /// From the lines estimated in an image taken at the target ("teach by
    /// showing"); `None` unless all three forearms are valid.
    pub fn from_lines(lines: &Lines<3>) -> Option<Self> {
        lines.all_valid().then(|| Self { lines_c: lines.legs.map(|f| f.line_c), joints: None })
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
        Ok(pinv_9x3(&self.n_t)? * (-lambda_per_s * self.error))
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
        Ok(pinv_18x3(&self.m_t)? * (-lambda_per_s * self.error))
    }
}

/// `L_θ = L · R_cb · J` at `(p, θ)` for the camera pose `c_from_b`
/// (module docs). Errors near a Type 1 singularity (no `L`) or a Type 2
/// singularity (no `J`).
pub fn joint_line_interaction(
    model: &Delta,
    p_b: &Vector3<f64>,
    theta: &Vector3<f64>,
    c_from_b: &nalgebra::Isometry3<f64>,
) -> Result<JointLineInteraction, DeltaError> {
    let l = model.line_interaction_c(p_b, theta, c_from_b)?;
    let j = model.forward_jacobian_at(p_b, theta)?;
    Ok(l * c_from_b.rotation.to_rotation_matrix().into_inner() * j)
}

/// The joint-space line law at one tick: `e = l − l_d`,
/// `θ̇ = −λ (W L_θ)⁺ W e` with the moment metric `W` of [`controller::metric`].
#[derive(Debug, Clone)]
pub struct JointLineLaw {
    /// `e = l − l_d` (18), unweighted.
    pub error: LineFeatures,
    /// `W e`.
    pub weighted_error: LineFeatures,
    /// `W L_θ` at the encoders' configuration (18×3).
    pub weighted_l_q: JointLineInteraction,
}

impl JointLineLaw {
    /// From the measured and desired lines (camera frame) and `L_θ`, with
    /// the default metric ([`controller::MOMENT_DEPTH_WEIGHT`]).
    pub fn new(measured_c: &[Line; ARMS], desired_c: &[Line; ARMS], l_q: JointLineInteraction) -> Self {
        Self::with_weight(measured_c, desired_c, l_q, controller::MOMENT_DEPTH_WEIGHT)
    }

    /// With a moment depth weight of choice (1: `W = I`).
    pub fn with_weight(
        measured_c: &[Line; ARMS],
        desired_c: &[Line; ARMS],
        l_q: JointLineInteraction,
        weight: f64,
    ) -> Self {
        let error = line_features(measured_c) - line_features(desired_c);
        let (mut weighted_error, mut weighted_l_q) = (error, l_q);
        controller::weight_moments(desired_c, weight, &mut weighted_error, &mut weighted_l_q);
        Self { error, weighted_error, weighted_l_q }
    }

    /// `θ̇ = −λ (W L_θ)⁺ W e` (rad/s, before saturation).
    pub fn joint_rate(&self, lambda_per_s: f64) -> Result<Vector3<f64>, ControlError> {
        Ok(pinv_18x3(&self.weighted_l_q)? * (-lambda_per_s * self.weighted_error))
    }
}

/// One control tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// The joint velocities `θ̇` (rad/s, saturated) and the stamp of the
    /// state the lines derive from.
    pub command: JointCommand<3>,
    /// Norm of the law's own feature error (`|u × u_d|` stacked, or
    /// `|l − l_d|`).
    pub feature_error: f64,
    /// Whether the command was scaled down by the saturation.
    pub saturated: bool,
}

/// The controller: a law, its desired features and the model.
#[derive(Debug, Clone)]
pub struct Controller {
    config: ControllerConfig,
    desired: Desired,
}

impl Controller {
    /// A controller; errors when the configuration does not validate.
    pub fn new(config: ControllerConfig, desired: Desired) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self { config, desired })
    }

    /// Its configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Its desired lines.
    pub fn desired(&self) -> &Desired {
        &self.desired
    }

    /// `line-joint`'s sub-goal ([`controller::sub_goal_joints`]): the
    /// model's forearm lines a saturation distance along the joint-space
    /// segment to the target's joints. `None` (servo on the target's own
    /// lines) within that distance, for a taught target, or where the model
    /// cannot assemble the sub-goal (below the elbows, as the law's model).
    fn sub_goal(&self, q: &Vector3<f64>) -> Option<[Line; ARMS]> {
        let (lambda, max) = (self.config.lambda_per_s, self.config.max_joint_speed_rad_s);
        let q_goal = controller::sub_goal_joints(q, &self.desired.joints?, lambda, max)?;
        let model = &self.config.model;
        let p_goal = model.fk(&q_goal, AssemblyMode::Below).ok()?;
        model.forearm_lines_c(&p_goal, &q_goal, &self.config.camera.c_from_b).ok()
    }

    /// The law's joint velocities `θ̇ = J⁺ R⁻¹ τ_c` (module docs) for the
    /// newest forearm lines and joint positions. Errors when a forearm is
    /// not valid ([`ControlError::LegInvalid`], 1-based), when the model has
    /// no answer at the encoders' configuration (no forward kinematics, a
    /// Type 1 singularity: [`ControlError::Model`]) or when the command is
    /// not finite. On error the caller must command zero velocity.
    pub fn step(&self, state: &JointState<3>, lines: &Lines<3>) -> Result<ControlOutput, ControlError> {
        for (i, forearm) in lines.legs.iter().enumerate() {
            if !forearm.valid {
                return Err(ControlError::LegInvalid { leg: i + 1 });
            }
        }
        let measured = lines.legs.map(|f| f.line_c);
        let model = &self.config.model;
        let p_model = model.fk(&state.q, AssemblyMode::Below).map_err(control_error)?;
        let j_inv = model.inverse_jacobian_at(&p_model, &state.q).map_err(control_error)?;
        let r_cb = self.config.camera.c_from_b.rotation;
        let lambda = self.config.lambda_per_s;
        let twist_to_joints = |tau_c: Vector3<f64>| j_inv * (r_cb.inverse() * tau_c);
        let (qdot, feature_error) = match self.config.law {
            Law::Direction => {
                let m_c = model.direction_interaction_c(&p_model, &state.q, &r_cb).map_err(control_error)?;
                let law = DirectionLaw::new(&measured, &self.desired.lines_c, &m_c);
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::Line => {
                let law = LineLaw::new(&measured, &self.desired.lines_c, &model.platform_offsets_c(&r_cb))?;
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::LineJoint => {
                let c_from_b = &self.config.camera.c_from_b;
                let l_q = joint_line_interaction(model, &p_model, &state.q, c_from_b).map_err(control_error)?;
                let goal = self.sub_goal(&state.q).unwrap_or(self.desired.lines_c);
                let law = JointLineLaw::new(&measured, &goal, l_q);
                (law.joint_rate(lambda)?, (line_features(&measured) - line_features(&self.desired.lines_c)).norm())
            }
        };
        let (qdot, saturated) = saturate(qdot, self.config.max_joint_speed_rad_s);
        if !qdot.iter().all(|v| v.is_finite()) {
            return Err(ControlError::PseudoInverse("non-finite joint velocity"));
        }
        Ok(ControlOutput {
            command: JointCommand { state_stamp_ns: lines.state_stamp_ns, qdot },
            feature_error,
            saturated,
        })
    }
}

impl ControllerStage for Controller {
    type State = JointState<3>;
    type Lines = Lines<3>;
    type Command = JointCommand<3>;

    fn law(&self) -> &'static str {
        self.config.law.name()
    }

    fn step(&self, state: &JointState<3>, lines: &Lines<3>) -> Option<ControlStep<JointCommand<3>>> {
        Controller::step(self, state, lines).ok().map(|o| ControlStep {
            command: o.command,
            feature_error: o.feature_error,
            saturated: o.saturated,
        })
    }
}

#[cfg(test)]
mod tests;
