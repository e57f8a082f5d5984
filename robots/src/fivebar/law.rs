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
//! The controller is the generic [`Servo`] engine with the five-bar's model:
//! `J⁺` of the controller's geometric *model* at the measured joint
//! positions (encoders).

pub use super::laws::{
    direction_features, intersection_point, joint_line_interaction, line_features, line_interaction_c, line_jacobian_p,
    DirectionLaw, LineLaw,
};
pub use crate::servo::Law;

use crate::fivebar::model::FiveBar;
use crate::servo::{Servo, ServoModel};
use crate::stage::JointCommand;
use controller::{ControlError, ControlStep};
use kinematics::{GeometryError, Line};
use nalgebra::{Isometry3, Vector2, Vector3};

/// Static parameters of the controller.
pub type ControllerConfig = crate::servo::ServoConfig<Law, FiveBar>;

/// Desired leg lines (camera frame): `l_d`, and `u_d` for the direction law.
pub type Desired = crate::servo::Desired<2, 2>;

/// One control tick's result: the command, the norm of the law's own
/// feature error (`|u × u_d|` stacked, or `|l − l_d|`) and whether the
/// saturation scaled it down.
pub type ControlOutput = ControlStep<JointCommand<2>>;

/// The controller: a law, its desired features and the model.
pub type Controller = Servo<FiveBar, 2, 2>;

impl ServoModel<2, 2> for FiveBar {
    type Point = Vector2<f64>;

    fn joints_at(&self, target: &Vector2<f64>) -> Result<Vector2<f64>, GeometryError> {
        self.ik(target)
    }

    fn point_at(&self, q: &Vector2<f64>) -> Result<Vector2<f64>, GeometryError> {
        self.fk(q)
    }

    fn lines_at(
        &self,
        c: &Vector2<f64>,
        q: &Vector2<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; 2], GeometryError> {
        Ok(self.distal_lines_b(q, c)?.map(|l| l.transformed(c_from_b)))
    }

    /// `q̇ = J⁺ τ_b` with the in-plane part of the camera-frame twist of
    /// the direction or the line law, or `line-joint` through
    /// [`joint_line_interaction`].
    fn joint_rate(
        servo: &Controller,
        q: &Vector2<f64>,
        measured: &[Line; 2],
    ) -> Result<(Vector2<f64>, f64), ControlError> {
        let (config, desired) = (servo.config(), &servo.desired().lines_c);
        let model = &config.model;
        let c_model = model.fk(q)?;
        let j_inv = model.inverse_jacobian(q, &c_model)?;
        let r_cb = config.camera.c_from_b.rotation;
        let lambda = config.lambda_per_s;
        let twist_to_joints = |tau_c: Vector3<f64>| j_inv * (r_cb.inverse() * tau_c).xy();
        Ok(match config.law {
            Law::Direction => {
                let m_b = model.direction_interaction_b(q, &c_model)?;
                let law = DirectionLaw::new(measured, desired, &m_b, &r_cb);
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::Line => {
                let law = LineLaw::new(measured, desired)?;
                (twist_to_joints(law.twist(lambda)?), law.error.norm())
            }
            Law::LineJoint => {
                let l_q = joint_line_interaction(model, q, &c_model, &config.camera.c_from_b)?;
                servo.line_joint_rate(q, measured, l_q)?
            }
        })
    }
}

#[cfg(test)]
pub(crate) mod tests;
