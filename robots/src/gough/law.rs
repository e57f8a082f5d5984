//! The Gough–Stewart platform's three laws on its observed legs' lines
//! (camera frame; the twist `τ_c = (v, ω)` is that of the point at the
//! camera centre, camera axes), plugged into the generic [`Servo`] engine.
//!
//! Every law evaluates the model at the encoders: the pose `FK(q)` (Newton
//! from the model's home), `l_i = q_i`, `B_i` and `J_inv`, whose rows in this
//! frame are the model's leg lines `(u_i, A_i × u_i)`, so `q̇ = J_inv τ_c`.
//!
//! - [`Law::Direction`] (Andreff 2007): `e_i = u_i − u_di` (the difference
//!   form), `u̇_i = (1/l_i)(I − u_i u_iᵀ)(v + ω × B_i)` at the measured `u_i`,
//!   stacked over the observed legs (3 rows each, rank 2), in the image's
//!   metric `W` ([`depth_weights`]: the leg's tilt within its
//!   interpretation plane, which only its width measures, weighed by 0.1):
//!   `τ = −λ (W L)⁺ W e`, with four legs or more. With three the features'
//!   six independent rows fix the six dof: `W` cannot move the equilibrium,
//!   only the path, and from home it reaches fewer targets (`gough_legs`
//!   with it: legs 1,2,3 reach 22 of 60, without it 54), so it is `I`.
//! - [`Law::Line`]: the features `(u_i, h_i)` with `h_i = A_i × u_i`; as
//!   `A_i` is fixed, `ḣ_i = [A_i]× u̇_i`: `L = (L_u; [A]× L_u)`, whose null
//!   space is the direction law's. The moments' depth part is weighed by
//!   [`controller::MOMENT_DEPTH_WEIGHT`] (as `line-joint` does on every
//!   robot), the directions' tilt as above: `τ = −λ (W L)⁺ W e`.
//! - [`Law::LineJoint`]: `L_q = L J_inv⁻¹` (36 × 6, an unobserved leg's rows
//!   zero) through [`Servo::line_joint_rate`].

use controller::{shrink_along, ControlError, MOMENT_DEPTH_WEIGHT};
use kinematics::{GeometryError, Line};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, SMatrix, Vector3, Vector6};

use super::model::{Gough, Pose, LEGS};
pub use crate::servo::Law;
use crate::servo::{Servo, ServoModel};

/// The controller's model: the robot and the legs its law servoes on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servoed {
    pub robot: Gough,
    pub observed: [bool; LEGS],
}

/// The controller.
pub type Controller = Servo<Servoed, LEGS, LEGS>;

/// One observed leg as the laws see it (camera frame).
#[derive(Debug, Clone, Copy)]
pub struct ObservedLeg {
    pub measured: Line,
    pub desired: Line,
    /// `∂u/∂τ_c` (3 × 6).
    pub l_u: SMatrix<f64, 3, 6>,
    /// `A_i`, camera frame.
    pub a_c: Vector3<f64>,
}

/// The interaction of one leg's direction: `(1/l)(I − u uᵀ)[I | −[B]×]`.
pub fn direction_interaction(u: &Vector3<f64>, b_c: &Vector3<f64>, l: f64) -> SMatrix<f64, 3, 6> {
    let p = (Matrix3::identity() - u * u.transpose()) / l;
    let mut m = SMatrix::<f64, 3, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&p);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-p * b_c.cross_matrix()));
    m
}

/// The direction and line laws' matrices and errors over the observed legs
/// (`with_moments`: the line law's), in the image's metric where `weigh`
/// ([`depth_weights`]).
pub fn stacked(legs: &[ObservedLeg], with_moments: bool, weigh: bool) -> (DMatrix<f64>, DVector<f64>) {
    let n = legs.len();
    let rows = if with_moments { 6 * n } else { 3 * n };
    let (mut l, mut e) = (DMatrix::zeros(rows, 6), DVector::zeros(rows));
    for (k, ObservedLeg { measured, desired, l_u, a_c }) in legs.iter().enumerate() {
        let (w_u, w_h) = if weigh { depth_weights(desired) } else { (Matrix3::identity(), Matrix3::identity()) };
        l.fixed_view_mut::<3, 6>(3 * k, 0).copy_from(&(w_u * l_u));
        e.fixed_rows_mut::<3>(3 * k).copy_from(&(w_u * (measured.u - desired.u)));
        if with_moments {
            l.fixed_view_mut::<3, 6>(3 * (n + k), 0).copy_from(&(w_h * a_c.cross_matrix() * l_u));
            e.fixed_rows_mut::<3>(3 * (n + k)).copy_from(&(w_h * (measured.h - desired.h)));
        }
    }
    (l, e)
}

/// The image's metric on one leg's features, from its desired line: an
/// image fixes the leg's interpretation plane (normal `n = h/|h|`) well, and
/// only through the leg's apparent width its distance (`h` along `n`) and
/// its tilt within the plane (`u` along `n × u`). Those two parts of the
/// error are weighed by [`MOMENT_DEPTH_WEIGHT`], the rest by 1: `(W_u, W_h)`.
pub fn depth_weights(desired: &Line) -> (Matrix3<f64>, Matrix3<f64>) {
    let norm = desired.h.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return (Matrix3::identity(), Matrix3::identity());
    }
    let n = desired.h / norm;
    let tilt = n.cross(&desired.u).normalize();
    (shrink_along(&tilt, MOMENT_DEPTH_WEIGHT), shrink_along(&n, MOMENT_DEPTH_WEIGHT))
}

impl Servoed {
    /// The model's pose at the encoders, its `J_inv` in the camera frame
    /// (rows: its leg lines) and the observed legs as the laws see them.
    fn at(
        &self,
        q: &Vector6<f64>,
        measured: &[Line; LEGS],
        desired: &[Line; LEGS],
        c_from_b: &Isometry3<f64>,
    ) -> Result<(SMatrix<f64, 6, 6>, Vec<ObservedLeg>), GeometryError> {
        let pose = self.robot.fk(q)?;
        let lines = self.robot.leg_lines(&pose, c_from_b)?;
        let j_inv = SMatrix::<f64, 6, 6>::from_fn(|i, k| if k < 3 { lines[i].u[k] } else { lines[i].h[k - 3] });
        let a_c = self.robot.base_joints_in(c_from_b);
        let legs = (0..LEGS)
            .filter(|&i| self.observed[i])
            .map(|i| {
                let b_c = a_c[i] + q[i] * lines[i].u;
                ObservedLeg {
                    measured: measured[i],
                    desired: desired[i],
                    l_u: direction_interaction(&measured[i].u, &b_c, q[i]),
                    a_c: a_c[i],
                }
            })
            .collect();
        Ok((j_inv, legs))
    }
}

fn pinv_dyn(m: DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
    m.pseudo_inverse(1e-12).map_err(|_| ControlError::PseudoInverse("the Gough law's interaction matrix"))
}

impl ServoModel<LEGS, LEGS> for Servoed {
    type Point = Pose;

    fn joints_at(&self, target: &Pose) -> Result<Vector6<f64>, GeometryError> {
        self.robot.joints_in_stroke(target)
    }

    fn point_at(&self, q: &Vector6<f64>) -> Result<Pose, GeometryError> {
        self.robot.fk(q)
    }

    fn lines_at(
        &self,
        pose: &Pose,
        _q: &Vector6<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; LEGS], GeometryError> {
        self.robot.leg_lines(pose, c_from_b)
    }

    fn observed(&self) -> [bool; LEGS] {
        self.observed
    }

    fn joint_rate(
        servo: &Controller,
        q: &Vector6<f64>,
        measured: &[Line; LEGS],
    ) -> Result<(Vector6<f64>, f64), ControlError> {
        let (config, desired) = (servo.config(), &servo.desired().lines_c);
        let c_from_b = &config.camera.c_from_b;
        let (j_inv, legs) = config.model.at(q, measured, desired, c_from_b).map_err(ControlError::Model)?;
        let lambda = config.lambda_per_s;
        let tau = |with_moments: bool| -> Result<(Vector6<f64>, f64), ControlError> {
            // with three legs (six independent rows for six dof) the metric
            // cannot move the equilibrium, only the path (module docs)
            let (l, e) = stacked(&legs, with_moments, legs.len() > 3);
            let tau = pinv_dyn(l)? * (-lambda * &e);
            Ok((Vector6::from_column_slice(tau.as_slice()), e.norm()))
        };
        match config.law {
            Law::Direction | Law::Line => {
                let (t, error) = tau(config.law == Law::Line)?;
                Ok((j_inv * t, error))
            }
            Law::LineJoint => {
                let twist_of_q =
                    j_inv.try_inverse().ok_or(ControlError::PseudoInverse("J_inv (a Type 2 singularity)"))?;
                let mut l_q = SMatrix::<f64, 36, 6>::zeros();
                let observed = (0..LEGS).filter(|&i| config.model.observed[i]);
                for (i, ObservedLeg { l_u, a_c, .. }) in observed.zip(&legs) {
                    l_q.fixed_view_mut::<3, 6>(3 * i, 0).copy_from(&(l_u * twist_of_q));
                    l_q.fixed_view_mut::<3, 6>(3 * (LEGS + i), 0).copy_from(&(a_c.cross_matrix() * l_u * twist_of_q));
                }
                servo.line_joint_rate(q, measured, l_q)
            }
        }
    }
}

#[cfg(test)]
#[path = "tests_law.rs"]
mod tests;
