//! Each Delta stage built on its own from a validated scenario, exactly as
//! the lockstep runner builds all four together: same true and model robots,
//! same start configuration, same estimator prediction, same desired
//! features. A process builds only its own stage (the camera process alone
//! sets up a renderer).

use camera::{CameraError, RenderConfig, Scene, Shading};
use kinematics::{CameraModel, NoiseModel};
use nalgebra::Vector3;

use super::estimate::{Estimator, EstimatorConfig};
use super::law::{Controller, Desired, Law};
use super::model::{AssemblyMode, Delta};
use super::scene::{delta_dome_shading, delta_scene, forearm_edges, DeltaLook};
use super::schema::{DeltaDesired, DeltaScenario};
use super::sim::{Assembled, Plant};
use crate::build::{actuators, builds, shown, stage_err, teach_err};
use crate::robot::BuildError;
use crate::stage::{Edges, JointState};

/// The scenario's control law as the controller's type.
pub fn law_of(s: &DeltaScenario) -> Law {
    s.controller.law.into()
}

/// The render settings of a scenario, under the Delta's dome light.
pub fn render_config(s: &DeltaScenario) -> RenderConfig {
    crate::render::render_config(&s.camera.render, s.run.seed, delta_dome_shading())
}

/// The plant at the scenario's start, holding the true robot.
pub fn plant(s: &DeltaScenario) -> Result<Plant, BuildError> {
    let true_robot = s.true_robot();
    let q0 = true_robot.ik(&s.start()).map_err(stage_err("plant start"))?;
    let assembled = Assembled { robot: true_robot, mode: s.assembly() };
    Plant::new(assembled, actuators!(s.plant), q0).map_err(stage_err("plant"))
}

/// What the camera sees of the Delta: its arms, base and platform, and the
/// exact edges of its three forearms.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub robot: Delta,
    pub assembly: AssemblyMode,
    pub look: DeltaLook,
}

impl Body {
    fn platform(&self, state: &JointState<3>) -> Result<Vector3<f64>, CameraError> {
        self.robot.fk(&state.q, self.assembly).map_err(|e| CameraError::Robot(e.into()))
    }
}

impl camera::Body for Body {
    type State = JointState<3>;
    type Edges = Edges<3>;

    fn scene(&self, state: &JointState<3>, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError> {
        let p = self.platform(state)?;
        delta_scene(&self.robot, &p, &state.q, camera, &self.look, shading).map_err(|e| CameraError::Robot(e.into()))
    }

    fn edges(&self, state: &JointState<3>, camera: &CameraModel, noise: NoiseModel) -> Result<Edges<3>, CameraError> {
        let p = self.platform(state)?;
        let forearms = forearm_edges(&self.robot, &p, &state.q, camera, noise)?;
        Ok(Edges { state_stamp_ns: state.stamp_ns, legs: forearms })
    }
}

/// The Delta's camera stage.
pub type CameraKind = camera::Camera<Body>;

/// The camera's body: the true robot in the scenario's assembly mode.
pub fn body(s: &DeltaScenario) -> Body {
    Body { robot: s.true_robot(), assembly: s.assembly(), look: DeltaLook::default() }
}

/// The camera: sees the true robot from the true pose, exact edges through
/// a noise model or rendered frames.
pub fn camera(s: &DeltaScenario) -> Result<CameraKind, BuildError> {
    crate::render::camera(body(s), s.true_camera(), s.noise(), render_config(s))
}

/// The estimator's parameters: the calibrated camera and the model.
pub fn estimator_config(s: &DeltaScenario) -> Result<EstimatorConfig, BuildError> {
    let mut config = EstimatorConfig::new(s.camera_model().map_err(stage_err("camera.pose"))?, s.model_robot());
    config.detector = crate::tuning::detector(config.detector, &s.estimator);
    Ok(config)
}

/// The estimator, its prediction the model's forearms with the platform at `at`.
pub fn estimator_at(s: &DeltaScenario, at: &Vector3<f64>) -> Result<Estimator, BuildError> {
    Estimator::new(estimator_config(s)?, *at).map_err(stage_err("estimator"))
}

/// The estimator, its prediction at the scenario's start.
pub fn estimator(s: &DeltaScenario) -> Result<Estimator, BuildError> {
    estimator_at(s, &s.start())
}

/// The controller with the scenario's desired features. Teaching by showing
/// (`desired = "image"`) builds a camera and measures once at the target.
pub fn controller(s: &DeltaScenario) -> Result<Controller, BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(stage_err("camera.pose"))?;
    let target = s.target();
    let desired = match s.controller.desired {
        DeltaDesired::Model => {
            Desired::from_model(&model, &camera_model, &target).map_err(stage_err("desired features"))?
        }
        DeltaDesired::Image => {
            let q_t = s.true_robot().ik(&target).map_err(teach_err)?;
            let mut teacher = estimator_at(s, &target)?;
            let lines = shown(&mut camera(s)?, q_t, &mut teacher).map_err(stage_err("camera at the target"))?;
            Desired::from_lines(&lines).ok_or_else(|| teach_err("a forearm is not visible at the target"))?
        }
    };
    crate::build::servo(&s.controller, model, camera_model, desired)
}

builds!(DeltaScenario { Plant => plant, CameraKind => camera, Estimator => estimator, Controller => controller });
