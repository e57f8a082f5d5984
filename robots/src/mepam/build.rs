//! Each MEPaM stage built on its own from a validated scenario: the lockstep
//! runner builds all four from these functions, each process only its own,
//! so both modes run the same true and model robots, start pose, estimator
//! prediction and desired lines.

use crate::mepam::detect::{MepamDetectorConfig, MepamRodDetector};
use crate::mepam::estimate::{MepamEstimate, MepamEstimateError, MepamEstimator, MepamEstimatorConfig};
use crate::mepam::law::{MepamController, MepamControllerConfig, MepamDesired, MepamLaw};
use crate::mepam::model::Pose;
use crate::mepam::model::{Mepam, ARMS};
use crate::mepam::scene::{mepam_dome_shading, mepam_rod_edges, mepam_scene, MepamLook};
use crate::mepam::schema::MepamLawName;
use crate::mepam::schema::MepamScenario;
use crate::mepam::sim::MepamPlant;
use crate::stage::{Edges, JointState, Lines};
use camera::{CameraError, RenderConfig, Scene, Shading};
use estimator::{EstimatorStage, GreyImage};
use kinematics::stage::LegEstimate;
use kinematics::{CameraModel, NoiseModel};

use crate::build::{actuators, builds, stage_err};
use crate::robot::BuildError;

/// The render settings of a MEPaM scenario, under its dome light.
pub fn render_config(s: &MepamScenario) -> RenderConfig {
    crate::render::render_config(&s.camera.render, s.run.seed, mepam_dome_shading())
}

/// The plant at the scenario's start pose, holding the true robot.
pub fn plant(s: &MepamScenario) -> Result<MepamPlant, BuildError> {
    MepamPlant::at_pose(s.true_robot(), actuators!(s.plant), &s.start()).map_err(stage_err("plant"))
}

/// What the camera sees of MEPaM: its rods, arm links and platform edges,
/// and the exact edges of its three rods, at the true pose the plant tracks.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    pub robot: Mepam,
    pub look: MepamLook,
}

impl camera::Body for Body {
    type State = JointState<6>;
    type Edges = Edges<ARMS>;

    fn scene(&self, state: &JointState<6>, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError> {
        mepam_scene(&self.robot, &true_pose(state)?, camera, &self.look, shading).map_err(CameraError::Robot)
    }

    fn edges(
        &self,
        state: &JointState<6>,
        camera: &CameraModel,
        noise: NoiseModel,
    ) -> Result<Edges<ARMS>, CameraError> {
        let legs = mepam_rod_edges(&self.robot, &true_pose(state)?, camera, noise)?;
        Ok(Edges { state_stamp_ns: state.stamp_ns, legs })
    }
}

/// The platform pose the plant tracks, which the camera draws.
fn true_pose(state: &JointState<6>) -> Result<Pose, CameraError> {
    state
        .true_pose
        .map(Pose::from_array)
        .ok_or(CameraError::Robot(kinematics::GeometryError::NotFinite { what: "the state's true pose" }))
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
    crate::render::camera(body(s), s.true_camera(), s.noise(), render_config(s))
}

/// The estimator, its prediction at the model's start pose.
pub fn estimator(s: &MepamScenario) -> Result<MepamEstimator, BuildError> {
    let camera_model = s.camera_model().map_err(stage_err("camera.pose"))?;
    MepamEstimator::new(MepamEstimatorConfig::new(camera_model, s.model_robot()), &s.start())
        .map_err(stage_err("estimator"))
}

/// MEPaM's estimator stage: the rods' lines and the pose they give, with
/// the rod detector that reads rendered frames.
#[derive(Debug, Clone)]
pub struct Estimator {
    pub estimator: MepamEstimator,
    pub detector: MepamRodDetector,
    /// The last frame's detection, while a recording keeps it.
    pub trace: estimator::KeptTrace<ARMS>,
}

impl Estimator {
    /// An estimate as the lines topic carries it: the rods' lines and pose,
    /// or the prediction without a pose when the estimate failed.
    fn lines(&self, state_stamp_ns: u64, result: Result<MepamEstimate, MepamEstimateError>) -> Lines<ARMS> {
        let (lines_c, pose, residual_px) = match result {
            Ok(e) => (e.lines_c, Some(e.fk.pose), e.residual_px),
            Err(_) => (*self.estimator.prediction(), None, f64::NAN),
        };
        let valid = pose.is_some();
        Lines {
            state_stamp_ns,
            legs: lines_c.map(|line_c| LegEstimate { line_c, valid, residual_px, points: 0 }),
            point_b: pose.map(|p| p.position_m),
            pose: pose.map(|p| p.to_array()),
        }
    }
}

impl EstimatorStage for Estimator {
    type Edges = Edges<ARMS>;
    type Lines = Lines<ARMS>;

    fn update(&mut self, edges: &Edges<ARMS>) -> Lines<ARMS> {
        let result = self.estimator.update(&edges.legs);
        self.lines(edges.state_stamp_ns, result)
    }

    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> Lines<ARMS> {
        let result = self.estimator.update_from_image(image, &mut self.detector, self.trace.get_mut());
        self.lines(state_stamp_ns, result)
    }

    fn next_windows(&self, out: &mut kinematics::Windows) {
        self.detector.edge_detector().next_windows(out);
    }

    fn missed_reads(&self) -> u32 {
        self.detector.edge_detector().missed_reads()
    }

    fn resume(&mut self, lines: &Lines<ARMS>) {
        let pose = lines.pose.map(Pose::from_array);
        self.estimator.resume(&lines.legs.map(|l| l.line_c), pose.as_ref());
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
    let camera_model = s.camera_model().map_err(stage_err("camera.pose"))?;
    let desired =
        MepamDesired::from_model(&model, &camera_model, &s.target()).map_err(stage_err("desired features"))?;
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
    MepamController::new(config, desired).map_err(stage_err("controller"))
}

/// MEPaM's estimator stage with its rod detector.
fn estimator_stage(s: &MepamScenario) -> Result<Estimator, BuildError> {
    Ok(Estimator { estimator: estimator(s)?, detector: detector(s), trace: Default::default() })
}

builds!(MepamScenario {
    MepamPlant => plant,
    CameraKind => camera,
    Estimator => estimator_stage,
    MepamController => controller,
});
