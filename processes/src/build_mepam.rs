//! Each MEPaM stage built on its own from a validated MEPaM scenario, the
//! MEPaM counterpart of [`crate::build`]: the lockstep runner
//! (`legservo::mepam_lockstep::MepamStages::build`) builds all four from
//! these functions, each process only its own, so both modes run the same
//! true and model robots, start pose, estimator prediction and desired lines.
//!
//! Also the overrides a supervisor passes on the command line (`--noise`,
//! `--target` with six numbers).
//!
//! Knows scenarios and stage types; nothing of iceoryx2.

use camera::mepam_scene::mepam_rod_edges;
use camera::{Backend, CameraError, MepamRenderConfig, MepamRenderingCamera};
use controller::mepam::{MepamController, MepamControllerConfig, MepamDesired};
use estimator::mepam::{MepamEstimator, MepamEstimatorConfig};
use estimator::mepam_image::{MepamDetectorConfig, MepamRodDetector};
use kinematics::mepam::{Mepam, Pose, ARMS};
use kinematics::stage::LegEdges;
use kinematics::{CameraModel, NoiseModel};
use plant::mepam::{MepamPlant, MepamPlantConfig};
use scenario::{MepamScenario, Noise, RendererName};

use crate::build::BuildError;

fn stage_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> BuildError {
    move |e| BuildError::Stage { what, message: e.to_string() }
}

/// What a supervisor may have changed in a MEPaM scenario after loading it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamOverrides {
    pub noise: Option<Noise>,
    /// `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub target: Option<[f64; 6]>,
}

impl MepamOverrides {
    /// The overrides that make a freshly loaded copy of `s`'s file equal `s`.
    pub fn of(s: &MepamScenario) -> Self {
        Self { noise: Some(s.measurement.noise), target: Some(s.target_vector()) }
    }

    /// Applies the overrides and validates again.
    pub fn apply(&self, s: &mut MepamScenario) -> Result<(), scenario::ScenarioError> {
        if let Some(n) = self.noise {
            s.measurement.noise = n;
        }
        if let Some(t) = self.target {
            s.set_target(t);
        }
        s.validate()
    }
}

/// The render settings of a MEPaM scenario (its look and dome light are the
/// camera crate's MEPaM defaults).
pub fn mepam_render_config(s: &MepamScenario) -> MepamRenderConfig {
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
pub fn mepam_plant(s: &MepamScenario) -> Result<MepamPlant, BuildError> {
    let config = MepamPlantConfig {
        robot: s.true_robot(),
        max_joint_speed_rad_s: s.plant.max_joint_speed_rad_s,
        actuator_lag_s: s.plant.actuator_lag_s,
        substeps: s.plant.substeps,
    };
    MepamPlant::new(config, &s.start()).map_err(|e| stage_err("plant")(&e))
}

/// MEPaM's camera: the rods' exact edges through a noise model, or a renderer.
pub enum MepamCameraKind {
    Edges { robot: Box<Mepam>, camera: Box<CameraModel>, noise: NoiseModel },
    Rendered(Box<MepamRenderingCamera>),
}

impl MepamCameraKind {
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

/// The camera: sees the true robot from the true pose.
pub fn mepam_camera(s: &MepamScenario) -> Result<MepamCameraKind, BuildError> {
    let true_camera = s.true_camera().map_err(|e| stage_err("camera.true_pose")(&e))?;
    Ok(match s.noise() {
        NoiseModel::Rendered => MepamCameraKind::Rendered(Box::new(
            MepamRenderingCamera::new(s.true_robot(), true_camera, mepam_render_config(s))
                .map_err(|e| stage_err("camera")(&e))?,
        )),
        noise => MepamCameraKind::Edges { robot: Box::new(s.true_robot()), camera: Box::new(true_camera), noise },
    })
}

/// The estimator, its prediction at the model's start pose.
pub fn mepam_estimator(s: &MepamScenario) -> Result<MepamEstimator, BuildError> {
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    MepamEstimator::new(MepamEstimatorConfig::new(camera_model, s.model_robot()), &s.start())
        .map_err(|e| stage_err("estimator")(&e))
}

/// The rod detector that reads rendered frames.
pub fn mepam_detector() -> MepamRodDetector {
    MepamRodDetector::new(MepamDetectorConfig::default())
}

/// The line-based controller with the model's lines at the target.
pub fn mepam_controller(s: &MepamScenario) -> Result<MepamController, BuildError> {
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
