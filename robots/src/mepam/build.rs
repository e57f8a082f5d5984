//! Each MEPaM stage built on its own from a validated scenario: the lockstep
//! runner builds all four from these functions, each process only its own,
//! so both modes run the same true and model robots, start pose, estimator
//! prediction and desired lines.

use camera::mepam_scene::mepam_rod_edges;
use camera::{Backend, CameraError, CameraStage, MepamRenderConfig, MepamRenderingCamera};
use controller::mepam::{MepamController, MepamControllerConfig, MepamDesired};
use estimator::mepam::{MepamEstimate, MepamEstimateError, MepamEstimator, MepamEstimatorConfig};
use estimator::mepam_image::{MepamDetectorConfig, MepamRodDetector};
use estimator::{EstimatorStage, GreyImage};
use kinematics::mepam::{Mepam, Pose, ARMS};
use kinematics::stage::{LegEdges, MepamLines, MepamObservation, MepamTrueState};
use kinematics::{CameraModel, NoiseModel};
use plant::mepam::{MepamPlant, MepamPlantConfig};
use scenario::{MepamScenario, RendererName};

use crate::robot::BuildError;

fn stage_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> BuildError {
    BuildError::stage(what)
}

/// The render settings of a MEPaM scenario (its look and dome light are the
/// camera crate's MEPaM defaults).
pub fn render_config(s: &MepamScenario) -> MepamRenderConfig {
    let r = &s.camera.render;
    MepamRenderConfig {
        backend: match r.renderer {
            RendererName::Gpu => Backend::Gpu,
            RendererName::Cpu => Backend::Cpu,
        },
        samples_per_axis: r.samples_per_axis,
        noise_sigma_grey: r.noise_sigma_grey,
        seed: s.run.seed,
        ..MepamRenderConfig::default()
    }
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

/// MEPaM's camera: the rods' exact edges through a noise model, or a renderer.
pub enum CameraKind {
    Edges { robot: Box<Mepam>, camera: Box<CameraModel>, noise: NoiseModel },
    Rendered(Box<MepamRenderingCamera>),
}

impl CameraKind {
    /// A line naming what makes the measurements.
    pub fn describe(&self) -> String {
        match self {
            Self::Edges { noise, .. } => format!("exact rod edges, {} noise", noise.name()),
            Self::Rendered(camera) => camera.renderer().describe(),
        }
    }

    /// The rods' exact edges at the true pose (`Edges` only).
    pub fn observe(&self, true_pose: &Pose) -> Result<[Option<LegEdges>; ARMS], CameraError> {
        match self {
            Self::Edges { robot, camera, noise } => mepam_rod_edges(robot, true_pose, camera, *noise),
            Self::Rendered(_) => Err(CameraError::NeedsRenderer("rendered")),
        }
    }
}

impl CameraStage for CameraKind {
    type State = MepamTrueState;
    type Edges = MepamObservation;

    fn describe(&self) -> String {
        CameraKind::describe(self)
    }

    fn frame_size(&self) -> Option<(u32, u32)> {
        match self {
            Self::Edges { .. } => None,
            Self::Rendered(cam) => Some((cam.camera().intrinsics.width_px, cam.camera().intrinsics.height_px)),
        }
    }

    fn observe(&self, state: &MepamTrueState) -> Result<MepamObservation, CameraError> {
        let rods = CameraKind::observe(self, &state.true_pose)?;
        Ok(MepamObservation { state_stamp_ns: state.state.stamp_ns, rods })
    }

    fn capture(&mut self, state: &MepamTrueState, out: &mut [u8]) -> Result<(), CameraError> {
        match self {
            Self::Rendered(cam) => cam.capture(&state.true_pose, out),
            Self::Edges { .. } => Err(CameraError::NeedsRenderer("an edge camera")),
        }
    }

    fn capture_over_background(&mut self, state: &MepamTrueState, out: &mut [u8]) -> Result<(), CameraError> {
        match self {
            Self::Rendered(cam) => cam.capture_over_background(&state.true_pose, out),
            Self::Edges { .. } => Err(CameraError::NeedsRenderer("an edge camera")),
        }
    }

    fn background_grey(&self) -> u8 {
        match self {
            Self::Rendered(cam) => cam.background_grey(),
            Self::Edges { .. } => 0,
        }
    }

    fn last_timing(&self) -> Option<camera::FrameTiming> {
        match self {
            Self::Rendered(cam) => cam.last_timing(),
            Self::Edges { .. } => None,
        }
    }
}

/// The camera: sees the true robot from the true pose.
pub fn camera(s: &MepamScenario) -> Result<CameraKind, BuildError> {
    let true_camera = s.true_camera().map_err(|e| stage_err("camera.true_pose")(&e))?;
    Ok(match s.noise() {
        NoiseModel::Rendered => CameraKind::Rendered(Box::new(
            MepamRenderingCamera::new(s.true_robot(), true_camera, render_config(s))
                .map_err(|e| stage_err("camera")(&e))?,
        )),
        noise => CameraKind::Edges { robot: Box::new(s.true_robot()), camera: Box::new(true_camera), noise },
    })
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
        let result = self.estimator.update_from_image(image, &mut self.detector, None);
        self.lines(state_stamp_ns, result)
    }
}

/// The rod detector that reads rendered frames.
pub fn detector() -> MepamRodDetector {
    MepamRodDetector::new(MepamDetectorConfig::default())
}

/// The line-based controller with the model's lines at the target.
pub fn controller(s: &MepamScenario) -> Result<MepamController, BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    let desired =
        MepamDesired::from_model(&model, &camera_model, &s.target()).map_err(|e| stage_err("desired features")(&e))?;
    let config = MepamControllerConfig {
        lambda_per_s: s.controller.lambda_per_s,
        max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
        model,
        camera: camera_model,
    };
    MepamController::new(config, desired).map_err(|e| stage_err("controller")(&e))
}
