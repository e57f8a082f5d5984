//! The servo engine every joint-encoder robot's controller runs, in the
//! spirit of ViSP's `vpServo`: a law's configuration ([`ServoConfig`]), its
//! desired lines ([`Desired`]) and the controller ([`Servo`]) that checks
//! the legs, asks the robot's [`ServoModel`] for the law's joint rate and
//! turns it into a saturated [`JointCommand`] with the law's feature error.
//! `line-joint`'s sub-goals and rate `q̇ = −λ (W L_q)⁺ W e`
//! ([`Servo::line_joint_rate`]) are written here once; a robot plugs in its
//! model (its joints and lines at a point) and its laws' formulas (their
//! features and interaction matrices).
//!
//! Every law evaluates the controller's geometric *model* at the measured
//! joint positions (encoders); the image features alone decide where the
//! robot ends. The controller knows the model robot and the calibrated
//! camera pose; it knows nothing of images, of the plant's true geometry or
//! of transport.

use controller::{ControlError, ControlStep, ControllerStage, JointLineLaw, Pinv};
use kinematics::{CameraModel, GeometryError, Line};
use nalgebra::{Isometry3, SMatrix, SVector};

use crate::stage::{JointCommand, JointState, Lines};

/// Which visual-servoing law (thesis chapter 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Law {
    /// Leg-direction-based (thesis 4.1.2, eq. 4.23).
    Direction,
    /// Line-based on Plücker coordinates (thesis 4.1.3, eq. 4.36).
    Line,
    /// The line features and error servoed through the joints,
    /// `q̇ = −λ (W L_q)⁺ W e` ([`Servo::line_joint_rate`]).
    LineJoint,
}

impl From<scenario::LawName> for Law {
    fn from(law: scenario::LawName) -> Self {
        match law {
            scenario::LawName::Direction => Law::Direction,
            scenario::LawName::Line => Law::Line,
            scenario::LawName::LineJoint => Law::LineJoint,
        }
    }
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

/// Static parameters of a controller: its law `Law`, gain and saturation,
/// and the model `M` of the robot it knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoConfig<Law, M> {
    /// Which law.
    pub law: Law,
    /// Gain `λ` (1/s) of `ė = −λ e`.
    pub lambda_per_s: f64,
    /// Saturation: the largest joint speed commanded (rad/s). The whole `q̇`
    /// is scaled down, so its direction is kept.
    pub max_joint_speed_rad_s: f64,
    /// The controller's model of the robot.
    pub model: M,
    /// The calibrated camera (its pose maps camera-frame twists to the base).
    pub camera: CameraModel,
}

impl<Law, M> ServoConfig<Law, M> {
    /// `λ` and the joint-speed limit finite and positive
    /// ([`controller::check_gains`]).
    pub fn validate(&self) -> Result<(), ControlError> {
        controller::check_gains(self.lambda_per_s, self.max_joint_speed_rad_s)
    }
}

/// A robot's model as the servo engine uses it: `L` observed legs, `J`
/// joints, and its laws.
pub trait ServoModel<const L: usize, const J: usize>: Sized {
    /// Where the robot is: its end effector or platform point.
    type Point;

    /// The model's joints at `target` (inverse kinematics, in its working
    /// modes).
    fn joints_at(&self, target: &Self::Point) -> Result<SVector<f64, J>, GeometryError>;

    /// The model's point at the joints `q` (forward kinematics, in its
    /// assembly mode).
    fn point_at(&self, q: &SVector<f64, J>) -> Result<Self::Point, GeometryError>;

    /// The model's observed legs' lines (camera frame) at `point` and `q`
    /// for the camera pose `c_from_b`.
    fn lines_at(
        &self,
        point: &Self::Point,
        q: &SVector<f64, J>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; L], GeometryError>;

    /// The legs the law servoes on (all of them unless the robot lets its
    /// scenario choose): a leg not among them may be unmeasured.
    fn observed(&self) -> [bool; L] {
        [true; L]
    }

    /// The configured law's joint rate (rad/s, before saturation) at the
    /// encoders' `q` for the measured lines, and the norm of the feature
    /// error it reports.
    fn joint_rate(
        servo: &Servo<Self, L, J>,
        q: &SVector<f64, J>,
        measured: &[Line; L],
    ) -> Result<(SVector<f64, J>, f64), ControlError>;
}

/// Desired leg lines (camera frame): `l_d`, and `u_d` for the direction law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired<const L: usize, const J: usize> {
    /// The legs' lines at the target, camera frame.
    pub lines_c: [Line; L],
    /// The model's joints at the target, when the target is a point (not
    /// taught by showing): `line-joint` steers its sub-goals towards them.
    pub joints: Option<SVector<f64, J>>,
}

impl<const L: usize, const J: usize> Desired<L, J> {
    /// From the model at the target point (the default): its joints there
    /// and its lines, mapped by the camera's `c_from_b`. Errors when the
    /// model cannot reach the target.
    pub fn from_model<M: ServoModel<L, J>>(
        model: &M,
        camera: &CameraModel,
        target: &M::Point,
    ) -> Result<Self, GeometryError> {
        let q = model.joints_at(target)?;
        Ok(Self { lines_c: model.lines_at(target, &q, &camera.c_from_b)?, joints: Some(q) })
    }

    /// From the lines estimated in an image taken at the target ("teach by
    /// showing"); `None` unless every leg is valid.
    pub fn from_lines(lines: &Lines<L>) -> Option<Self> {
        lines.all_valid().then(|| Self { lines_c: lines.legs.map(|l| l.line_c), joints: None })
    }
}

/// The controller: a law, its desired lines and the model `M`.
#[derive(Debug, Clone)]
pub struct Servo<M, const L: usize, const J: usize> {
    config: ServoConfig<Law, M>,
    desired: Desired<L, J>,
}

impl<M: ServoModel<L, J>, const L: usize, const J: usize> Servo<M, L, J> {
    /// A controller; errors when the configuration does not validate.
    pub fn new(config: ServoConfig<Law, M>, desired: Desired<L, J>) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self { config, desired })
    }

    /// Its configuration.
    pub fn config(&self) -> &ServoConfig<Law, M> {
        &self.config
    }

    /// Its desired lines.
    pub fn desired(&self) -> &Desired<L, J> {
        &self.desired
    }

    /// `line-joint`'s sub-goal ([`controller::sub_goal_joints`]): the
    /// model's lines a saturation distance along the joint-space segment to
    /// the target's joints. `None` (servo on the target's own lines) within
    /// that distance, for a taught target, or where the model cannot
    /// assemble the sub-goal.
    fn sub_goal(&self, q: &SVector<f64, J>) -> Option<[Line; L]> {
        let (lambda, max) = (self.config.lambda_per_s, self.config.max_joint_speed_rad_s);
        let q_goal = controller::sub_goal_joints(q, &self.desired.joints?, lambda, max)?;
        let model = &self.config.model;
        let point = model.point_at(&q_goal).ok()?;
        model.lines_at(&point, &q_goal, &self.config.camera.c_from_b).ok()
    }

    /// `line-joint` at the encoders' `q` with the lines' interaction matrix
    /// through the joints `l_q` (`F × J`, the robot's): `q̇ = −λ (W L_q)⁺ W e`
    /// on the sub-goal's lines ([`JointLineLaw`]), and the norm of the error
    /// to the target's own lines.
    pub fn line_joint_rate<const F: usize>(
        &self,
        q: &SVector<f64, J>,
        measured: &[Line; L],
        l_q: SMatrix<f64, F, J>,
    ) -> Result<(SVector<f64, J>, f64), ControlError>
    where
        SMatrix<f64, F, J>: Pinv<Output = SMatrix<f64, J, F>>,
    {
        let goal = self.sub_goal(q).unwrap_or(self.desired.lines_c);
        let law = JointLineLaw::new(measured, &goal, l_q);
        let to_target =
            controller::line_features::<L, F>(measured) - controller::line_features::<L, F>(&self.desired.lines_c);
        Ok((law.joint_rate(self.config.lambda_per_s)?, to_target.norm()))
    }

    /// The law's joint velocities for the newest lines and joint positions.
    /// Errors when an observed leg ([`ServoModel::observed`]) is not valid
    /// ([`ControlError::LegInvalid`], 1-based), when the law has no answer at the encoders' configuration
    /// or when the command is not finite. On error the caller must command
    /// zero velocity.
    pub fn step(&self, state: &JointState<J>, lines: &Lines<L>) -> Result<ControlStep<JointCommand<J>>, ControlError> {
        let observed = self.config.model.observed();
        for (i, leg) in lines.legs.iter().enumerate() {
            if observed[i] && !leg.valid {
                return Err(ControlError::LegInvalid { leg: i + 1 });
            }
        }
        let measured = lines.legs.map(|l| l.line_c);
        let (qdot, feature_error) = M::joint_rate(self, &state.q, &measured)?;
        let (qdot, saturated) = controller::saturate_finite(qdot, self.config.max_joint_speed_rad_s)?;
        Ok(ControlStep {
            command: JointCommand { state_stamp_ns: lines.state_stamp_ns, qdot },
            feature_error,
            saturated,
        })
    }
}

impl<M: ServoModel<L, J> + Send + Sync, const L: usize, const J: usize> ControllerStage for Servo<M, L, J> {
    type State = JointState<J>;
    type Lines = Lines<L>;
    type Command = JointCommand<J>;

    fn law(&self) -> &'static str {
        self.config.law.name()
    }

    fn step(&self, state: &JointState<J>, lines: &Lines<L>) -> Option<ControlStep<JointCommand<J>>> {
        Servo::step(self, state, lines).ok()
    }
}

#[cfg(test)]
#[path = "servo_tests.rs"]
mod tests;
