//! The five-bar's two visual-servoing laws (thesis chapter 4) on the newest
//! leg lines, with joint-speed saturation.
//!
//! - [`Law::Direction`]: leg-direction-based (thesis 4.1.2, eq. 4.23), the
//!   older approach, whose hidden robot has its own singularities.
//! - [`Law::Line`]: line-based on Plücker coordinates (thesis 4.1.3, eq. 4.36).
//! - [`Law::LineJoint`]: the same line features and error, servoed through the
//!   joints: `q̇ = −λ L_q⁺ e` with `L_q = L · R_cb · S · J` the lines' exact
//!   interaction matrix taken through the robot's two joints
//!   ([`joint_line_interaction`]). Eq. 4.36 computes a 3-D twist and drops its
//!   out-of-plane part, so with 12 features and 2 dof it can stop where
//!   `e ≠ 0` (its twist has no in-plane part); this law stops only where no
//!   joint motion reduces `|e|`.
//!
//! All evaluate `J⁺` of the controller's geometric *model* at the measured
//! joint positions (encoders); the image features alone decide where the
//! robot ends. The controller knows the model robot and the calibrated camera
//! pose; it knows nothing of images, of the plant's true geometry or of
//! transport.

pub use super::laws::{
    direction_features, intersection_point, joint_line_interaction, line_features, line_interaction_c, line_jacobian_p,
    DirectionLaw, JointLineLaw, LineLaw,
};

use crate::fivebar::model::FiveBar;
use crate::stage::{JointCommand, JointState, Lines};
use controller::{saturate, ControlError, ControlStep, ControllerStage};
use kinematics::{CameraModel, GeometryError, Line};
use nalgebra::{Vector2, Vector3};

/// Which control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Law {
    Direction,
    Line,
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

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// Static parameters of the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    pub law: Law,
    /// Gain `λ` (1/s) of `ė = −λ e`.
    pub lambda_per_s: f64,
    /// Saturation: the largest joint speed commanded (rad/s). The whole `q̇`
    /// is scaled down, so its direction is kept.
    pub max_joint_speed_rad_s: f64,
    /// The controller's model of the robot.
    pub model: FiveBar,
    /// The calibrated camera (its pose maps base-frame twists).
    pub camera: CameraModel,
}

impl ControllerConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        controller::check_gains(self.lambda_per_s, self.max_joint_speed_rad_s)
    }
}

/// Desired leg lines (camera frame): `l_d`, and `u_d` for the direction law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    pub lines_c: [Line; 2],
    /// The model's joints at the target, when the target is a pose (not
    /// taught by showing): `line-joint` steers its sub-goals towards them.
    pub joints: Option<Vector2<f64>>,
}

impl Desired {
    /// From the model at the target end-effector position (the default).
    pub fn from_model(model: &FiveBar, camera: &CameraModel, target: &Vector2<f64>) -> Result<Self, GeometryError> {
        let q = model.ik(target)?;
        let lines_b = model.distal_lines_b(&q, target)?;
        Ok(Self { lines_c: lines_b.map(|l| l.transformed(&camera.c_from_b)), joints: Some(q) })
    }

    /// From the lines estimated in an image taken at the target ("teach by
    /// showing").
    pub fn from_lines(lines: &Lines<2>) -> Option<Self> {
        lines.all_valid().then(|| Self { lines_c: [lines.legs[0].line_c, lines.legs[1].line_c], joints: None })
    }
}

/// One control tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    pub command: JointCommand<2>,
    /// Norm of the law's own feature error (`|u × u_d|` stacked, or `|l − l_d|`).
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
    pub fn new(config: ControllerConfig, desired: Desired) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self { config, desired })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    pub fn desired(&self) -> &Desired {
        &self.desired
    }

    /// `line-joint`'s sub-goal ([`controller::sub_goal_joints`]): the
    /// model's lines a saturation distance along the joint-space segment to
    /// the target's joints. `None` (servo on the target's own lines) within
    /// that distance, for a taught target, or where the model cannot
    /// assemble the sub-goal.
    fn sub_goal(&self, q: &Vector2<f64>) -> Option<[Line; 2]> {
        let (lambda, max) = (self.config.lambda_per_s, self.config.max_joint_speed_rad_s);
        let q_goal = controller::sub_goal_joints(q, &self.desired.joints?, lambda, max)?;
        let model = &self.config.model;
        let c_goal = model.fk(&q_goal).ok()?;
        let lines_b = model.distal_lines_b(&q_goal, &c_goal).ok()?;
        Some(lines_b.map(|l| l.transformed(&self.config.camera.c_from_b)))
    }

    /// The law's joint velocities for the newest lines and joint positions.
    /// On error the caller must command zero velocity.
    pub fn step(&self, state: &JointState<2>, lines: &Lines<2>) -> Result<ControlOutput, ControlError> {
        for (i, leg) in lines.legs.iter().enumerate() {
            if !leg.valid {
                return Err(ControlError::LegInvalid { leg: i + 1 });
            }
        }
        let measured = [lines.legs[0].line_c, lines.legs[1].line_c];
        let model = &self.config.model;
        let c_model = model.fk(&state.q)?;
        let j_inv = model.inverse_jacobian(&state.q, &c_model)?;
        let r_cb = self.config.camera.c_from_b.rotation;
        let lambda = self.config.lambda_per_s;
        let twist_to_joints = |tau_c: Vector3<f64>| j_inv * (r_cb.inverse() * tau_c).xy();
        let (qdot, feature_error): (Vector2<f64>, f64) = match self.config.law {
            Law::Direction => {
                let m_b = model.direction_interaction_b(&state.q, &c_model)?;
                let law = DirectionLaw::new(&measured, &self.desired.lines_c, &m_b, &r_cb);
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::Line => {
                let law = LineLaw::new(&measured, &self.desired.lines_c)?;
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::LineJoint => {
                let l_q = joint_line_interaction(model, &state.q, &c_model, &self.config.camera.c_from_b)?;
                let goal = self.sub_goal(&state.q).unwrap_or(self.desired.lines_c);
                let law = JointLineLaw::new(&measured, &goal, l_q);
                let to_target = line_features(&measured) - line_features(&self.desired.lines_c);
                (law.joint_rate(lambda)?, to_target.norm())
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
    type State = JointState<2>;
    type Lines = Lines<2>;
    type Command = JointCommand<2>;

    fn law(&self) -> &'static str {
        self.config.law.name()
    }

    fn step(&self, state: &JointState<2>, lines: &Lines<2>) -> Option<ControlStep<JointCommand<2>>> {
        Controller::step(self, state, lines).ok().map(|o| ControlStep {
            command: o.command,
            feature_error: o.feature_error,
            saturated: o.saturated,
        })
    }
}

#[cfg(test)]
mod tests;
