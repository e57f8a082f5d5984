//! Each five-bar stage built on its own from a validated scenario, exactly
//! as the lockstep runner builds all four together: same true and model
//! robots, same start configuration, same estimator prediction, same desired
//! features. A process builds only its own stage (the camera process alone
//! sets up a renderer).

use super::estimate::{Estimator, EstimatorConfig};
use super::law::{Controller, Desired, Law};
use super::scene::{fivebar_scene, FivebarLook};
use super::sim::Plant;
use crate::fivebar::model::FiveBar;
use crate::fivebar::schema::{DesiredSource, Scenario};
use crate::stage::{Edges, JointState};
use camera::{CameraError, RenderConfig, Scene, Shading};
use kinematics::stage::LegEdges;
use kinematics::{edges_of_cylinder, CameraModel, Line, NoiseModel};
use nalgebra::Vector2;

use crate::build::{actuators, builds, shown, stage_err, teach_err};
use crate::robot::BuildError;

/// The scenario's control law as the controller's type.
pub fn law_of(s: &Scenario) -> Law {
    s.controller.law.into()
}

/// The render settings of a scenario, under the five-bar's side light.
pub fn render_config(s: &Scenario) -> RenderConfig {
    crate::render::render_config(&s.camera.render, s.run.seed, Shading::default())
}

/// The plant at the scenario's start, holding the true robot.
pub fn plant(s: &Scenario) -> Result<Plant, BuildError> {
    let true_robot = s.true_robot();
    let q0 = true_robot.ik(&s.start()).map_err(stage_err("plant start"))?;
    Plant::new(true_robot, actuators!(s.plant), q0).map_err(stage_err("plant"))
}

/// What the camera sees of the five-bar: its four links and two base
/// joints, and the exact edges of its two distal legs.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub robot: FiveBar,
    pub look: FivebarLook,
}

impl camera::Body for Body {
    type State = JointState<2>;
    type Edges = Edges<2>;

    fn scene(&self, state: &JointState<2>, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError> {
        let c = self.robot.fk(&state.q).map_err(CameraError::Robot)?;
        Ok(fivebar_scene(&self.robot, &state.q, &c, camera, &self.look, shading))
    }

    fn edges(&self, state: &JointState<2>, camera: &CameraModel, noise: NoiseModel) -> Result<Edges<2>, CameraError> {
        let c = self.robot.fk(&state.q).map_err(CameraError::Robot)?;
        let lines_b = self.robot.distal_lines_b(&state.q, &c).map_err(CameraError::Robot)?;
        let mut legs = [None; 2];
        for (i, line_b) in lines_b.iter().enumerate() {
            let leg_error = |source| CameraError::Leg { leg: i + 1, source };
            let line_c = line_b.transformed(&camera.c_from_b);
            let [n1, n2] = edges_of_cylinder(&line_c, self.robot.geometry.leg_radius_m).map_err(leg_error)?;
            let measure = |n| kinematics::measurement::measure_edge(n, &camera.intrinsics, noise);
            legs[i] = match (measure(&n1).map_err(leg_error)?, measure(&n2).map_err(leg_error)?) {
                (Some(a), Some(b)) => Some(LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 }),
                _ => None,
            };
        }
        Ok(Edges { state_stamp_ns: state.stamp_ns, legs })
    }
}

/// What the camera sees: the true robot.
pub fn body(s: &Scenario) -> Body {
    Body { robot: s.true_robot(), look: FivebarLook::default() }
}

/// The five-bar's camera stage.
pub type CameraKind = camera::Camera<Body>;

/// The camera: sees the true robot from the true pose, exact edges through
/// a noise model or rendered frames.
pub fn camera(s: &Scenario) -> Result<CameraKind, BuildError> {
    crate::render::camera(body(s), s.true_camera(), s.noise(), render_config(s))
}

/// The model's leg lines (camera frame) with the end effector at `c`.
fn model_lines_c(s: &Scenario, c: &Vector2<f64>) -> Result<[Line; 2], BuildError> {
    let model = s.model_robot();
    let camera_model = s.camera_model().map_err(stage_err("camera.pose"))?;
    let q = model.ik(c).map_err(stage_err("model"))?;
    let lines = model.distal_lines_b(&q, c).map_err(stage_err("model"))?;
    Ok(lines.map(|l| l.transformed(&camera_model.c_from_b)))
}

fn estimator_config(s: &Scenario) -> Result<EstimatorConfig, BuildError> {
    let model = s.model_robot();
    Ok(EstimatorConfig {
        camera: s.camera_model().map_err(stage_err("camera.pose"))?,
        leg_radius_m: model.geometry.leg_radius_m,
        leg_length_m: model.geometry.distal_m,
        detector: crate::tuning::detector(estimator::DetectorConfig::default(), &s.estimator),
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
    let camera_model = s.camera_model().map_err(stage_err("camera.pose"))?;
    let target = s.target();
    let desired = match s.controller.desired {
        DesiredSource::Model => {
            Desired::from_model(&model, &camera_model, &target).map_err(stage_err("desired features"))?
        }
        DesiredSource::Image => {
            let q_t = s.true_robot().ik(&target).map_err(teach_err)?;
            let mut teacher = Estimator::new(estimator_config(s)?, model_lines_c(s, &target)?);
            let lines = shown(&mut camera(s)?, q_t, &mut teacher).map_err(teach_err)?;
            Desired::from_lines(&lines).ok_or_else(|| teach_err("a leg is not visible at the target"))?
        }
    };
    crate::build::servo(&s.controller, model, camera_model, desired)
}

builds!(Scenario { Plant => plant, CameraKind => camera, Estimator => estimator, Controller => controller });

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
        let state = JointState::new(5, Vector2::new(std::f64::consts::PI, 0.0), Vector2::zeros());
        let err = crate::run::measure(&mut cam, &state, 5, &mut est, &mut Vec::new()).unwrap_err();
        assert!(matches!(err, CameraError::Robot(_)), "{err:?}");
        assert!(err.to_string().contains("cannot be assembled"), "{err}");
        assert!(!err.to_string().contains("desired features"), "{err}");
    }
}
