//! The two robots behind one set of stage processes: small enums that
//! dispatch each stage's work, and each decoded sample, to the five-bar's
//! or MEPaM's stage types. Which one a process runs follows from its
//! scenario's `robot` key; a sample of the other robot fails decoding (its
//! joint or leg count differs) and is counted as rejected.
//!
//! Knows the stage types and the wire types; nothing of the processes' loops.

use camera::CameraError;
use controller::mepam::MepamController;
use controller::Controller;
use estimator::mepam::MepamEstimator;
use estimator::mepam_image::MepamRodDetector;
use estimator::{Estimator, GreyImage};
use kinematics::stage::{
    EdgeObservation, JointCommand, LegLines, MepamJointCommand, MepamLines, MepamObservation, MepamTrueState,
    PlantState,
};
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use plant::mepam::MepamPlant;
use plant::Plant;
use scenario::AnyScenario;

use crate::build::{self, BuildError, CameraKind};
use crate::build_mepam::{self, MepamCameraKind};

/// Which robot a run drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Robot {
    Fivebar,
    Mepam,
}

impl Robot {
    pub fn of(s: &AnyScenario) -> Self {
        match s {
            AnyScenario::Fivebar(_) => Self::Fivebar,
            AnyScenario::Mepam(_) => Self::Mepam,
        }
    }
}

/// A decoded plant state (MEPaM's with the simulation's true pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotState {
    Fivebar(PlantState),
    Mepam(MepamTrueState),
}

impl RobotState {
    pub fn decode(robot: Robot, w: &StateSample) -> Result<Self, DecodeError> {
        Ok(match robot {
            Robot::Fivebar => Self::Fivebar(PlantState::try_from(w)?),
            Robot::Mepam => Self::Mepam(MepamTrueState::try_from(w)?),
        })
    }

    pub fn stamp_ns(&self) -> u64 {
        match self {
            Self::Fivebar(s) => s.stamp_ns,
            Self::Mepam(s) => s.state.stamp_ns,
        }
    }

    /// The largest applied joint speed (rad/s): zero when the plant holds.
    pub fn max_abs_qdot(&self) -> f64 {
        match self {
            Self::Fivebar(s) => s.qdot.amax(),
            Self::Mepam(s) => s.state.qdot.amax(),
        }
    }
}

/// Decoded camera output without an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotEdges {
    Fivebar(EdgeObservation),
    Mepam(MepamObservation),
}

impl RobotEdges {
    pub fn decode(robot: Robot, w: &EdgesSample) -> Result<Self, DecodeError> {
        Ok(match robot {
            Robot::Fivebar => Self::Fivebar(EdgeObservation::try_from(w)?),
            Robot::Mepam => Self::Mepam(MepamObservation::try_from(w)?),
        })
    }
}

/// Decoded estimator output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotLines {
    Fivebar(LegLines),
    Mepam(MepamLines),
}

impl RobotLines {
    pub fn decode(robot: Robot, w: &LinesSample) -> Result<Self, DecodeError> {
        Ok(match robot {
            Robot::Fivebar => Self::Fivebar(LegLines::try_from(w)?),
            Robot::Mepam => Self::Mepam(MepamLines::try_from(w)?),
        })
    }

    pub fn state_stamp_ns(&self) -> u64 {
        match self {
            Self::Fivebar(l) => l.state_stamp_ns,
            Self::Mepam(l) => l.state_stamp_ns,
        }
    }

    pub fn encode(&self, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
        match self {
            Self::Fivebar(l) => LinesSample::from_lines(l, sequence, start_ns, end_ns),
            Self::Mepam(l) => LinesSample::from_mepam(l, sequence, start_ns, end_ns),
        }
    }
}

/// Decoded joint velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotCommand {
    Fivebar(JointCommand),
    Mepam(MepamJointCommand),
}

impl RobotCommand {
    pub fn decode(robot: Robot, w: &CommandSample) -> Result<Self, DecodeError> {
        Ok(match robot {
            Robot::Fivebar => Self::Fivebar(JointCommand::try_from(w)?),
            Robot::Mepam => Self::Mepam(MepamJointCommand::try_from(w)?),
        })
    }

    pub fn zero(robot: Robot, state_stamp_ns: u64) -> Self {
        match robot {
            Robot::Fivebar => Self::Fivebar(JointCommand::zero(state_stamp_ns)),
            Robot::Mepam => Self::Mepam(MepamJointCommand::zero(state_stamp_ns)),
        }
    }

    pub fn state_stamp_ns(&self) -> u64 {
        match self {
            Self::Fivebar(c) => c.state_stamp_ns,
            Self::Mepam(c) => c.state_stamp_ns,
        }
    }

    pub fn encode(&self, sequence: u64, issued_ns: u64) -> CommandSample {
        match self {
            Self::Fivebar(c) => CommandSample::from_command(c, sequence, issued_ns),
            Self::Mepam(c) => CommandSample::from_mepam(c, sequence, issued_ns),
        }
    }
}

/// The plant process's robot.
pub enum AnyPlant {
    Fivebar(Box<Plant>),
    Mepam(Box<MepamPlant>),
}

impl AnyPlant {
    pub fn build(s: &AnyScenario) -> Result<Self, BuildError> {
        Ok(match s {
            AnyScenario::Fivebar(s) => Self::Fivebar(Box::new(build::plant(s)?)),
            AnyScenario::Mepam(s) => Self::Mepam(Box::new(build_mepam::mepam_plant(s)?)),
        })
    }

    pub fn robot(&self) -> Robot {
        match self {
            Self::Fivebar(_) => Robot::Fivebar,
            Self::Mepam(_) => Robot::Mepam,
        }
    }

    pub fn stamp_ns(&self) -> u64 {
        match self {
            Self::Fivebar(p) => p.state().stamp_ns,
            Self::Mepam(p) => p.state().stamp_ns,
        }
    }

    /// Advances by `dt_s` holding `command`; a command of the other robot holds still.
    pub fn step(&mut self, command: &RobotCommand, dt_s: f64, stamp_ns: u64) -> Result<(), String> {
        match (self, command) {
            (Self::Fivebar(p), RobotCommand::Fivebar(c)) => p.step(c, dt_s, stamp_ns).map_err(|e| e.to_string()),
            (Self::Fivebar(p), _) => p.step(&JointCommand::zero(stamp_ns), dt_s, stamp_ns).map_err(|e| e.to_string()),
            (Self::Mepam(p), RobotCommand::Mepam(c)) => p.step(c, dt_s, stamp_ns).map_err(|e| e.to_string()),
            (Self::Mepam(p), _) => {
                p.step(&MepamJointCommand::zero(stamp_ns), dt_s, stamp_ns).map_err(|e| e.to_string())
            }
        }
    }

    /// The state to publish (MEPaM's with its true pose).
    pub fn sample(&self, sequence: u64) -> StateSample {
        match self {
            Self::Fivebar(p) => StateSample::from_state(&p.state(), sequence),
            Self::Mepam(p) => {
                StateSample::from_mepam(&MepamTrueState { state: p.state(), true_pose: *p.pose() }, sequence)
            }
        }
    }
}

/// The camera process's camera.
pub enum AnyCamera {
    Fivebar(CameraKind),
    Mepam(MepamCameraKind),
}

impl AnyCamera {
    pub fn build(s: &AnyScenario) -> Result<Self, BuildError> {
        Ok(match s {
            AnyScenario::Fivebar(s) => Self::Fivebar(build::camera(s)?),
            AnyScenario::Mepam(s) => Self::Mepam(build_mepam::mepam_camera(s)?),
        })
    }

    pub fn describe(&self) -> String {
        match self {
            Self::Fivebar(c) => c.describe(),
            Self::Mepam(c) => c.describe(),
        }
    }

    /// The frame size in bytes when this camera renders, else `None` (exact edges).
    pub fn frame_len(&self) -> Option<usize> {
        match self {
            Self::Fivebar(CameraKind::Rendered(c)) => Some(c.frame_len()),
            Self::Mepam(MepamCameraKind::Rendered(c)) => Some(c.frame_len()),
            _ => None,
        }
    }

    /// Exact edges of `state` (edge cameras), stamped with its stamp.
    pub fn observe(
        &self,
        state: &RobotState,
        sequence: u64,
        start_ns: u64,
        end_ns: impl FnOnce() -> u64,
    ) -> Result<EdgesSample, CameraError> {
        match (self, state) {
            (Self::Fivebar(CameraKind::Edges(cam)), RobotState::Fivebar(st)) => {
                let obs = cam.observe(st)?;
                Ok(EdgesSample::from_observation(&obs, sequence, start_ns, end_ns()))
            }
            (Self::Mepam(cam), RobotState::Mepam(st)) => {
                let rods = cam.observe(&st.true_pose)?;
                let obs = MepamObservation { state_stamp_ns: st.state.stamp_ns, rods };
                Ok(EdgesSample::from_mepam(&obs, sequence, start_ns, end_ns()))
            }
            _ => Err(CameraError::NeedsRenderer("an edge camera of this robot")),
        }
    }

    /// Renders `state` into `out` (rendering cameras).
    pub fn capture(&mut self, state: &RobotState, out: &mut [u8]) -> Result<(), CameraError> {
        match (self, state) {
            (Self::Fivebar(CameraKind::Rendered(cam)), RobotState::Fivebar(st)) => cam.capture(st, out),
            (Self::Mepam(MepamCameraKind::Rendered(cam)), RobotState::Mepam(st)) => cam.capture(&st.true_pose, out),
            _ => Err(CameraError::NeedsRenderer("a rendering camera of this robot")),
        }
    }

    /// Where the last frame's render time went (rendering cameras whose
    /// renderer splits it), else `None`.
    pub fn last_timing(&self) -> Option<camera::FrameTiming> {
        match self {
            Self::Fivebar(CameraKind::Rendered(c)) => c.last_timing(),
            Self::Mepam(MepamCameraKind::Rendered(c)) => c.last_timing(),
            _ => None,
        }
    }

    /// The frame's background grey level (rendering cameras), else `None`.
    pub fn background_grey(&self) -> Option<u8> {
        match self {
            Self::Fivebar(CameraKind::Rendered(c)) => Some(c.background_grey()),
            Self::Mepam(MepamCameraKind::Rendered(c)) => Some(c.background_grey()),
            _ => None,
        }
    }

    /// [`AnyCamera::capture`] into a buffer that holds
    /// [`AnyCamera::background_grey`] at every pixel already (the renderer
    /// writes only what the legs may cover).
    pub fn capture_over_background(&mut self, state: &RobotState, out: &mut [u8]) -> Result<(), CameraError> {
        match (self, state) {
            (Self::Fivebar(CameraKind::Rendered(cam)), RobotState::Fivebar(st)) => cam.capture_over_background(st, out),
            (Self::Mepam(MepamCameraKind::Rendered(cam)), RobotState::Mepam(st)) => {
                cam.capture_over_background(&st.true_pose, out)
            }
            _ => Err(CameraError::NeedsRenderer("a rendering camera of this robot")),
        }
    }
}

/// The estimator process's estimator (MEPaM's with its rod detector).
pub enum AnyEstimator {
    Fivebar(Box<Estimator>),
    Mepam { estimator: Box<MepamEstimator>, detector: Box<MepamRodDetector> },
}

impl AnyEstimator {
    pub fn build(s: &AnyScenario) -> Result<Self, BuildError> {
        Ok(match s {
            AnyScenario::Fivebar(s) => Self::Fivebar(Box::new(build::estimator(s)?)),
            AnyScenario::Mepam(s) => Self::Mepam {
                estimator: Box::new(build_mepam::mepam_estimator(s)?),
                detector: Box::new(build_mepam::mepam_detector()),
            },
        })
    }

    /// Lines from exact edges.
    pub fn update(&mut self, edges: &RobotEdges) -> Option<RobotLines> {
        match (self, edges) {
            (Self::Fivebar(e), RobotEdges::Fivebar(obs)) => Some(RobotLines::Fivebar(e.update(obs))),
            (Self::Mepam { estimator, .. }, RobotEdges::Mepam(obs)) => {
                let result = estimator.update(&obs.rods);
                Some(RobotLines::Mepam(mepam_lines(estimator, obs.state_stamp_ns, result)))
            }
            _ => None,
        }
    }

    /// Lines from a frame of the state stamped `state_stamp_ns`.
    pub fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> RobotLines {
        match self {
            Self::Fivebar(e) => RobotLines::Fivebar(e.update_from_image(image, state_stamp_ns, None)),
            Self::Mepam { estimator, detector } => {
                let result = estimator.update_from_image(image, detector, None);
                RobotLines::Mepam(mepam_lines(estimator, state_stamp_ns, result))
            }
        }
    }
}

/// An estimate as the lines topic carries it: the rods' lines and pose, or
/// the prediction without a pose when the estimate failed.
fn mepam_lines(
    estimator: &MepamEstimator,
    state_stamp_ns: u64,
    result: Result<estimator::mepam::MepamEstimate, estimator::mepam::MepamEstimateError>,
) -> MepamLines {
    match result {
        Ok(e) => MepamLines { state_stamp_ns, lines_c: e.lines_c, pose: Some(e.fk.pose), residual_px: e.residual_px },
        Err(_) => MepamLines { state_stamp_ns, lines_c: *estimator.prediction(), pose: None, residual_px: f64::NAN },
    }
}

/// The controller process's law.
pub enum AnyController {
    Fivebar(Box<Controller>),
    Mepam(Box<MepamController>),
}

impl AnyController {
    pub fn build(s: &AnyScenario) -> Result<Self, BuildError> {
        Ok(match s {
            AnyScenario::Fivebar(s) => Self::Fivebar(Box::new(build::controller(s)?)),
            AnyScenario::Mepam(s) => Self::Mepam(Box::new(build_mepam::mepam_controller(s)?)),
        })
    }

    pub fn describe(&self) -> &'static str {
        match self {
            Self::Fivebar(c) => c.config().law.name(),
            Self::Mepam(_) => "line",
        }
    }

    /// The law on the newest lines and state, or `None` when it has no
    /// answer (a leg not seen, no MEPaM pose): the caller commands zero.
    pub fn step(&self, state: &RobotState, lines: &RobotLines) -> Option<RobotCommand> {
        match (self, state, lines) {
            (Self::Fivebar(c), RobotState::Fivebar(st), RobotLines::Fivebar(l)) => {
                c.step(st, l).ok().map(|o| RobotCommand::Fivebar(o.command))
            }
            // MEPaM's law reads the estimated pose and the lines, not the encoders.
            (Self::Mepam(c), RobotState::Mepam(_), RobotLines::Mepam(l)) => {
                let pose = l.pose?;
                let out = c.step(&pose, &l.lines_c).ok()?;
                Some(RobotCommand::Mepam(MepamJointCommand { state_stamp_ns: l.state_stamp_ns, qdot: out.qdot_rad_s }))
            }
            _ => None,
        }
    }
}
