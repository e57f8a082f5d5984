//! Each five-bar stage built on its own from a validated scenario, exactly
//! as the lockstep runner builds all four together: same true and model
//! robots, same start configuration, same estimator prediction, same desired
//! features. A process builds only its own stage (the camera process alone
//! sets up a renderer).

use camera::{Backend, CameraError, CameraStage, EdgeCamera, RenderConfig, RenderingCamera};
use controller::{Controller, ControllerConfig, Desired, Law};
use estimator::{Estimator, EstimatorConfig};
use kinematics::stage::{EdgeObservation, PlantState};
use kinematics::{Line, NoiseModel};
use nalgebra::Vector2;
use plant::{Plant, PlantConfig};
use scenario::{DesiredSource, LawName, RendererName, Scenario};

use crate::robot::BuildError;

fn stage_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> BuildError {
    BuildError::stage(what)
}

/// The scenario's control law as the controller's type.
pub fn law_of(s: &Scenario) -> Law {
    match s.controller.law {
        LawName::Direction => Law::Direction,
        LawName::Line => Law::Line,
    }
}

/// The render settings of a scenario.
pub fn render_config(s: &Scenario) -> RenderConfig {
    RenderConfig {
        backend: match s.camera.render.renderer {
            RendererName::Gpu => Backend::Gpu,
            RendererName::Cpu => Backend::Cpu,
        },
        samples_per_axis: s.camera.render.samples_per_axis,
        noise_sigma_grey: s.camera.render.noise_sigma_grey,
        seed: s.run.seed,
        ..RenderConfig::default()
    }
}

/// The plant at the scenario's start, holding the true robot.
pub fn plant(s: &Scenario) -> Result<Plant, BuildError> {
    let true_robot = s.true_robot();
    let q0 = true_robot.ik(&s.start()).map_err(|e| stage_err("plant start")(&e))?;
    let config = PlantConfig {
        robot: true_robot,
        max_joint_speed_rad_s: s.plant.max_joint_speed_rad_s,
        actuator_lag_s: s.plant.actuator_lag_s,
        substeps: s.plant.substeps,
    };
    Plant::new(config, q0).map_err(|e| stage_err("plant")(&e))
}

/// The camera of a scenario: exact edges through a noise model, or a renderer.
pub enum CameraKind {
    Edges(EdgeCamera),
    Rendered(Box<RenderingCamera>),
}

impl CameraKind {
    /// A line naming what makes the measurements.
    pub fn describe(&self) -> String {
        match self {
            Self::Edges(cam) => format!("exact edges, {} noise", cam.noise().name()),
            Self::Rendered(cam) => cam.renderer().describe(),
        }
    }
}

impl CameraStage for CameraKind {
    type State = PlantState;
    type Edges = EdgeObservation;

    fn describe(&self) -> String {
        CameraKind::describe(self)
    }

    fn frame_size(&self) -> Option<(u32, u32)> {
        match self {
            Self::Edges(_) => None,
            Self::Rendered(cam) => Some((cam.camera().intrinsics.width_px, cam.camera().intrinsics.height_px)),
        }
    }

    fn observe(&self, state: &PlantState) -> Result<EdgeObservation, CameraError> {
        match self {
            Self::Edges(cam) => cam.observe(state),
            Self::Rendered(_) => Err(CameraError::NeedsRenderer("rendered")),
        }
    }

    fn capture(&mut self, state: &PlantState, out: &mut [u8]) -> Result<(), CameraError> {
        match self {
            Self::Rendered(cam) => cam.capture(state, out),
            Self::Edges(_) => Err(CameraError::NeedsRenderer("an edge camera")),
        }
    }

    fn capture_over_background(&mut self, state: &PlantState, out: &mut [u8]) -> Result<(), CameraError> {
        match self {
            Self::Rendered(cam) => cam.capture_over_background(state, out),
            Self::Edges(_) => Err(CameraError::NeedsRenderer("an edge camera")),
        }
    }

    fn background_grey(&self) -> u8 {
        match self {
            Self::Rendered(cam) => cam.background_grey(),
            Self::Edges(_) => 0,
        }
    }

    fn last_timing(&self) -> Option<camera::FrameTiming> {
        match self {
            Self::Rendered(cam) => cam.last_timing(),
            Self::Edges(_) => None,
        }
    }
}

/// The camera: sees the true robot from the true pose.
pub fn camera(s: &Scenario) -> Result<CameraKind, BuildError> {
    let true_camera = s.true_camera().map_err(|e| stage_err("camera.true_pose")(&e))?;
    Ok(match s.noise() {
        NoiseModel::Rendered => CameraKind::Rendered(Box::new(
            RenderingCamera::new(s.true_robot(), true_camera, render_config(s)).map_err(|e| stage_err("camera")(&e))?,
        )),
        noise => {
            CameraKind::Edges(EdgeCamera::new(s.true_robot(), true_camera, noise).map_err(|e| stage_err("camera")(&e))?)
        }
    })
}

/// The model's leg lines (camera frame) with the end effector at `c`.
fn model_lines_c(s: &Scenario, c: &Vector2<f64>) -> Result<[Line; 2], BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    let q = model.ik(c).map_err(|e| stage_err("model")(&e))?;
    let lines = model.distal_lines_b(&q, c).map_err(|e| stage_err("model")(&e))?;
    Ok(lines.map(|l| l.transformed(&camera_model.c_from_b)))
}

fn estimator_config(s: &Scenario) -> Result<EstimatorConfig, BuildError> {
    let model = s.model_robot();
    Ok(EstimatorConfig {
        camera: s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?,
        leg_radius_m: model.geometry.leg_radius_m,
        leg_length_m: model.geometry.distal_m,
        detector: estimator::DetectorConfig::default(),
    })
}

/// The estimator, its prediction at the model's start configuration.
pub fn estimator(s: &Scenario) -> Result<Estimator, BuildError> {
    Ok(Estimator::new(estimator_config(s)?, model_lines_c(s, &s.start())?))
}

/// The controller with the scenario's desired features. Teaching by showing
/// (`desired = "image"`) builds a camera and measures once at the target.
pub fn controller(s: &Scenario) -> Result<Controller, BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;
    let target = s.target();
    let desired = match s.controller.desired {
        DesiredSource::Model => {
            Desired::from_model(&model, &camera_model, &target).map_err(|e| stage_err("desired features")(&e))?
        }
        DesiredSource::Image => {
            let teach = |e: &dyn std::fmt::Display| BuildError::TeachByShowing { message: e.to_string() };
            let q_t = s.true_robot().ik(&target).map_err(|e| teach(&e))?;
            let state = PlantState { stamp_ns: 0, q: q_t, qdot: Vector2::zeros() };
            let mut teacher = Estimator::new(estimator_config(s)?, model_lines_c(s, &target)?);
            let lines = crate::run::measure(&mut camera(s)?, &state, 0, &mut teacher, &mut Vec::new())
                .map_err(|e| teach(&e))?;
            Desired::from_lines(&lines).ok_or_else(|| teach(&"a leg is not visible at the target"))?
        }
    };
    let config = ControllerConfig {
        law: law_of(s),
        lambda_per_s: s.controller.lambda_per_s,
        max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
        model,
        camera: camera_model,
    };
    Controller::new(config, desired).map_err(|e| stage_err("controller")(&e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn default_scene() -> Scenario {
        Scenario::parse(include_str!("../../../scenarios/fivebar.toml"), Path::new("fivebar.toml")).unwrap()
    }

    #[test]
    fn a_camera_failure_in_mid_run_is_the_camera_s_not_teaching_by_showing() {
        let s = default_scene();
        let mut cam = camera(&s).unwrap();
        let mut est = estimator(&s).unwrap();
        // joints the robot cannot be assembled at: the camera cannot draw them
        let state = PlantState { stamp_ns: 5, q: Vector2::new(std::f64::consts::PI, 0.0), qdot: Vector2::zeros() };
        let err = crate::run::measure(&mut cam, &state, 5, &mut est, &mut Vec::new()).unwrap_err();
        assert!(matches!(err, CameraError::Robot(_)), "{err:?}");
        assert!(err.to_string().contains("cannot be assembled"), "{err}");
        assert!(!err.to_string().contains("desired features"), "{err}");
    }
}
