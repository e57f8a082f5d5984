//! Each MEPaM stage built on its own from a validated scenario: the lockstep
//! runner builds all four from these functions, each process only its own,
//! so both modes run the same true and model robots, start pose, estimator
//! prediction and desired lines.

use crate::mepam::detect::{MepamDetectorConfig, MepamRodDetector};
use crate::mepam::estimate::{MepamEstimate, MepamEstimateError, MepamEstimator, MepamEstimatorConfig};
use crate::mepam::law::{MepamController, MepamControllerConfig, MepamDesired, MepamLaw};
use crate::mepam::model::Mepam;
use crate::mepam::scene::{mepam_dome_shading, mepam_rod_edges, mepam_scene, MepamLook};
use crate::mepam::schema::MepamLawName;
use crate::mepam::schema::MepamScenario;
use crate::mepam::sim::{MepamPlant, MepamPlantConfig};
use crate::mepam::stage::{MepamLines, MepamObservation, MepamTrueState};
use camera::{CameraError, RenderConfig, Scene, Shading};
use estimator::{EstimatorStage, GreyImage};
use kinematics::{CameraModel, NoiseModel};

use crate::robot::BuildError;

fn stage_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> BuildError {
    BuildError::stage(what)
}

/// The render settings of a MEPaM scenario, under its dome light.
pub fn render_config(s: &MepamScenario) -> RenderConfig {
    crate::render::render_config(&s.camera.render, s.run.seed, mepam_dome_shading())
}

/// The plant at the scenario's start pose, holding the true robot.
pub fn plant(s: &MepamScenario) -> Result<MepamPlant, BuildError> {
    let config = MepamPlantConfig {
        robot: s.true_robot(),
        max_joint_speed_rad_s: s.plant.max_joint_speed_rad_s,
        actuator_lag_s: s.plant.actuator_lag_s,
        substeps: s.plant.substeps,
    };
    MepamPlant::new(config, &s.start()).map_err(|e| stage_err("plant")(&e))
}

/// What the camera sees of MEPaM: its rods, arm links and platform edges,
/// and the exact edges of its three rods, at the true pose the plant tracks.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub robot: Mepam,
    pub look: MepamLook,
}

impl camera::Body for Body {
    type State = MepamTrueState;
    type Edges = MepamObservation;

    fn scene(&self, state: &MepamTrueState, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError> {
        mepam_scene(&self.robot, &state.true_pose, camera, &self.look, shading).map_err(CameraError::Robot)
    }

    fn edges(
        &self,
        state: &MepamTrueState,
        camera: &CameraModel,
        noise: NoiseModel,
    ) -> Result<MepamObservation, CameraError> {
        let rods = mepam_rod_edges(&self.robot, &state.true_pose, camera, noise)?;
        Ok(MepamObservation { state_stamp_ns: state.state.stamp_ns, rods })
    }
}

/// MEPaM's camera stage.
pub type CameraKind = camera::Camera<Body>;

/// What the camera sees: the true robot.
pub fn body(s: &MepamScenario) -> Body {
    Body { robot: s.true_robot(), look: MepamLook::default() }
}

/// The camera: sees the true robot from the true pose, the rods' exact
/// edges through a noise model or rendered frames.
pub fn camera(s: &MepamScenario) -> Result<CameraKind, BuildError> {
    let true_camera = s.true_camera().map_err(|e| stage_err("camera.true_pose")(&e))?;
    let body = body(s);
    match s.noise() {
        NoiseModel::Rendered => camera::Camera::rendered(body, true_camera, render_config(s)),
        noise => camera::Camera::edges(body, true_camera, noise),
    }
    .map_err(|e| stage_err("camera")(&e))
}

/// The estimator, its prediction at the model's start pose.
pub fn estimator(s: &MepamScenario) -> Result<MepamEstimator, BuildError> {
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    MepamEstimator::new(MepamEstimatorConfig::new(camera_model, s.model_robot()), &s.start())
        .map_err(|e| stage_err("estimator")(&e))
}

/// MEPaM's estimator stage: the rods' lines and the pose they give, with
/// the rod detector that reads rendered frames.
pub struct Estimator {
    pub estimator: MepamEstimator,
    pub detector: MepamRodDetector,
    /// The last frame's detection, while a recording keeps it.
    pub trace: estimator::KeptTrace<{ crate::mepam::model::ARMS }>,
}

impl Estimator {
    /// An estimate as the lines topic carries it: the rods' lines and pose,
    /// or the prediction without a pose when the estimate failed.
    fn lines(&self, state_stamp_ns: u64, result: Result<MepamEstimate, MepamEstimateError>) -> MepamLines {
        match result {
            Ok(e) => {
                MepamLines { state_stamp_ns, lines_c: e.lines_c, pose: Some(e.fk.pose), residual_px: e.residual_px }
            }
            Err(_) => {
                MepamLines { state_stamp_ns, lines_c: *self.estimator.prediction(), pose: None, residual_px: f64::NAN }
            }
        }
    }
}

impl EstimatorStage for Estimator {
    type Edges = MepamObservation;
    type Lines = MepamLines;

    fn update(&mut self, edges: &MepamObservation) -> MepamLines {
        let result = self.estimator.update(&edges.rods);
        self.lines(edges.state_stamp_ns, result)
    }

    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> MepamLines {
        let result = self.estimator.update_from_image(image, &mut self.detector, self.trace.get_mut());
        self.lines(state_stamp_ns, result)
    }

    fn resume(&mut self, lines: &MepamLines) {
        self.estimator.resume(&lines.lines_c, lines.pose.as_ref());
    }

    estimator::kept_trace_methods!(trace);
}

/// The rod detector that reads rendered frames (the scenario's
/// `[estimator.detector]` over its defaults).
pub fn detector(s: &MepamScenario) -> MepamRodDetector {
    let base = MepamDetectorConfig::default();
    MepamRodDetector::new(MepamDetectorConfig {
        detector: crate::tuning::detector(base.detector, &s.estimator),
        ..base
    })
}

/// The line-based controller with the model's lines at the target.
pub fn controller(s: &MepamScenario) -> Result<MepamController, BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    let desired =
        MepamDesired::from_model(&model, &camera_model, &s.target()).map_err(|e| stage_err("desired features")(&e))?;
    let law = match s.controller.law {
        MepamLawName::Line => MepamLaw::Line,
        MepamLawName::LineJoint => MepamLaw::LineJoint,
    };
    let config = MepamControllerConfig {
        law,
        lambda_per_s: s.controller.lambda_per_s,
        max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
        model,
        camera: camera_model,
    };
    MepamController::new(config, desired).map_err(|e| stage_err("controller")(&e))
}
