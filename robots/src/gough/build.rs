//! Each Gough–Stewart stage built on its own from a validated scenario,
//! exactly as lockstep builds all four: the plant (the generic one, which
//! tracks the true pose by Newton from the previous one and refuses a leg
//! outside its stroke), the camera's body, the estimator and the servo.

use std::fmt;

use camera::{CameraError, RenderConfig, Scene, Shading};
use kinematics::{CameraModel, GeometryError, NoiseModel};
use nalgebra::Vector6;

use super::estimate::{Estimator, EstimatorConfig, FIT_WINDOW};
use super::law::{Controller, Servoed};
use super::model::{Gough, Pose, LEGS};
use super::scene::{dome_shading, leg_edges, scene, GoughLook};
use super::schema::GoughScenario;
use crate::build::{builds, stage_err};
use crate::integrate::{self, Assembly, Refusal, Tracked};
use crate::robot::BuildError;
use crate::servo::{Desired, Servo, ServoConfig};
use crate::stage::{Edges, JointState};

/// The simulated platform.
pub type Plant = integrate::Plant<Gough, LEGS>;

impl Tracked for Pose {
    fn to_state(&self) -> Option<[f64; 6]> {
        Some(self.to_array())
    }
    fn from_state(true_pose: Option<[f64; 6]>) -> Option<Self> {
        true_pose.map(Pose::from_array)
    }
}

impl Assembly<LEGS> for Gough {
    type Pose = Pose;

    /// The pose with legs `q`, by Newton from the previous one; refused
    /// where a leg leaves its stroke.
    fn assemble(&self, q: &Vector6<f64>, previous: &Pose) -> Result<Pose, GeometryError> {
        self.check_stroke(q)?;
        self.fk_from(q, previous)
    }

    fn refused_command(qdot: &[f64; LEGS], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "command contains a non-finite leg speed: q̇ = {qdot:?} m/s")
    }

    fn refused_joints(q: &[f64; LEGS], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the step would take a leg out of its stroke or the platform out of its assembly mode; stopped at q = {q:?} m")
    }
}

/// The plant at the scenario's start pose.
pub fn plant(s: &GoughScenario) -> Result<Plant, BuildError> {
    let actuators = plant::Actuators {
        max_joint_speed_rad_s: s.plant.max_joint_speed_m_s,
        actuator_lag_s: s.plant.actuator_lag_s,
        substeps: s.plant.substeps,
    };
    let start = s.start();
    Plant::start(s.true_robot(), actuators, |robot| {
        let q = robot.joints_in_stroke(&start).map_err(|source| Refusal::Start { source })?;
        Ok((q, start))
    })
    .map_err(stage_err("plant"))
}

/// What the camera sees: the true robot at the pose the plant tracks.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub robot: Gough,
    pub look: GoughLook,
}

fn true_pose(state: &JointState<LEGS>) -> Result<Pose, CameraError> {
    state
        .true_pose
        .map(Pose::from_array)
        .ok_or(CameraError::Robot(GeometryError::NotFinite { what: "the state's true pose" }))
}

impl camera::Body for Body {
    type State = JointState<LEGS>;
    type Edges = Edges<LEGS>;

    fn scene(&self, state: &JointState<LEGS>, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError> {
        scene(&self.robot, &true_pose(state)?, camera, &self.look, shading).map_err(CameraError::Robot)
    }

    fn edges(
        &self,
        state: &JointState<LEGS>,
        camera: &CameraModel,
        noise: NoiseModel,
    ) -> Result<Edges<LEGS>, CameraError> {
        Ok(Edges { state_stamp_ns: state.stamp_ns, legs: leg_edges(&self.robot, &true_pose(state)?, camera, noise)? })
    }
}

/// The camera stage.
pub type CameraKind = camera::Camera<Body>;

pub fn body(s: &GoughScenario) -> Body {
    Body { robot: s.true_robot(), look: GoughLook::default() }
}

pub fn render_config(s: &GoughScenario) -> RenderConfig {
    crate::render::render_config(&s.camera.render, s.run.seed, dome_shading())
}

pub fn camera(s: &GoughScenario) -> Result<CameraKind, BuildError> {
    crate::render::camera(body(s), s.true_camera(), s.noise(), render_config(s))
}

/// The estimator, its prediction the model's legs at the start.
pub fn estimator(s: &GoughScenario) -> Result<Estimator, BuildError> {
    let camera = s.camera_model().map_err(stage_err("camera.pose"))?;
    let detector = crate::tuning::detector(estimator::DetectorConfig::default(), &s.estimator);
    let config = EstimatorConfig { camera, model: s.model_robot(), detector, window: FIT_WINDOW };
    Estimator::new(config, &s.start()).map_err(stage_err("estimator"))
}

/// The servo on the observed legs, towards the model's lines at the target.
pub fn controller(s: &GoughScenario) -> Result<Controller, BuildError> {
    let model = Servoed { robot: s.model_robot(), observed: s.observed() };
    let camera = s.camera_model().map_err(stage_err("camera.pose"))?;
    let mut desired = Desired::from_model(&model, &camera, &s.target()).map_err(stage_err("desired features"))?;
    if s.controller.sub_goals == Some(false) {
        desired.joints = None;
    }
    let c = &s.controller;
    let config = ServoConfig {
        law: c.law.into(),
        lambda_per_s: c.lambda_per_s,
        max_joint_speed_rad_s: c.max_joint_speed_m_s,
        model,
        camera,
    };
    Servo::new(config, desired).map_err(stage_err("controller"))
}

builds!(GoughScenario { Plant => plant, CameraKind => camera, Estimator => estimator, Controller => controller });
