//! Deterministic lockstep mode: the stages chained in one process on
//! simulated time. Per tick: plant state → camera → estimator → controller →
//! plant step, one frame per control tick, zero latency. The stage types are
//! the very ones the process binaries wrap.

use camera::{Backend, EdgeCamera, RenderConfig, RenderingCamera};
use controller::{ControlOutput, Controller, ControllerConfig, Desired, Law};
use estimator::{Estimator, EstimatorConfig};
use kinematics::stage::{JointCommand, LegLines};
use kinematics::{Line, NoiseModel};
use nalgebra::Vector2;
use plant::{Plant, PlantConfig};
use scenario::{DesiredSource, LawName, RendererName, Scenario};

use crate::summary::{Sample, Summary};

/// Why a run could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("{what}: {message}")]
    Stage { what: &'static str, message: String },
    #[error("the desired features could not be measured at the target: {0}")]
    TeachByShowing(String),
}

fn stage_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> SetupError {
    move |e| SetupError::Stage { what, message: e.to_string() }
}

/// The scenario's control law as the controller's type.
pub fn law_of(s: &Scenario) -> Law {
    match s.controller.law {
        LawName::Direction => Law::Direction,
        LawName::Line => Law::Line,
    }
}

/// The camera stage of a run: exact edges through a noise model, or a
/// rendered image that the estimator's detector reads.
pub enum CameraStage {
    Edges(EdgeCamera),
    Rendered { camera: Box<RenderingCamera>, frame: Vec<u8> },
}

impl CameraStage {
    /// One frame at `state`, turned into leg lines by `estimator`.
    pub fn measure(
        &mut self,
        state: &kinematics::stage::PlantState,
        estimator: &mut Estimator,
    ) -> Result<LegLines, camera::CameraError> {
        match self {
            Self::Edges(cam) => Ok(estimator.update(&cam.observe(state)?)),
            Self::Rendered { camera, frame } => {
                camera.capture(state, frame)?;
                let k = camera.camera().intrinsics;
                let image = estimator::GreyImage::new(frame, k.width_px, k.height_px)
                    .ok_or(camera::RenderError::BufferSize { expected: camera.frame_len(), actual: frame.len() })?;
                Ok(estimator.update_from_image(&image, state.stamp_ns, None))
            }
        }
    }

    /// A line naming what makes the measurements.
    pub fn describe(&self) -> String {
        match self {
            Self::Edges(cam) => format!("exact edges, {} noise", cam.noise().name()),
            Self::Rendered { camera, .. } => camera.renderer().describe(),
        }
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

/// The four stages of one run, built from a validated scenario.
pub struct Stages {
    pub plant: Plant,
    pub camera: CameraStage,
    pub estimator: Estimator,
    pub controller: Controller,
}

impl Stages {
    pub fn build(s: &Scenario) -> Result<Self, SetupError> {
        let noise: NoiseModel = s.noise();
        let true_robot = s.true_robot();
        let model = s.model_robot();
        let true_camera = s.true_camera().map_err(|e| stage_err("camera.true_pose")(&e))?;
        let camera_model = s.camera_model().map_err(|e| stage_err("camera.pose")(&e))?;

        let q0 = true_robot.ik(&s.start()).map_err(|e| stage_err("plant start")(&e))?;
        let plant_cfg = PlantConfig {
            robot: true_robot,
            max_joint_speed_rad_s: s.plant.max_joint_speed_rad_s,
            actuator_lag_s: s.plant.actuator_lag_s,
            substeps: s.plant.substeps,
        };
        let plant = Plant::new(plant_cfg, q0).map_err(|e| stage_err("plant")(&e))?;
        let mut camera = match noise {
            NoiseModel::Rendered => {
                let cam = RenderingCamera::new(true_robot, true_camera, render_config(s))
                    .map_err(|e| stage_err("camera")(&e))?;
                let frame = vec![0u8; cam.frame_len()];
                CameraStage::Rendered { camera: Box::new(cam), frame }
            }
            _ => CameraStage::Edges(
                EdgeCamera::new(true_robot, true_camera, noise).map_err(|e| stage_err("camera")(&e))?,
            ),
        };

        let model_lines_c = |c: &Vector2<f64>| -> Result<[Line; 2], SetupError> {
            let q = model.ik(c).map_err(|e| stage_err("model")(&e))?;
            let lines = model.distal_lines_b(&q, c).map_err(|e| stage_err("model")(&e))?;
            Ok(lines.map(|l| l.transformed(&camera_model.c_from_b)))
        };
        let est_cfg = EstimatorConfig {
            camera: camera_model,
            leg_radius_m: model.geometry.leg_radius_m,
            leg_length_m: model.geometry.distal_m,
            detector: estimator::DetectorConfig::default(),
        };
        let estimator = Estimator::new(est_cfg, model_lines_c(&s.start())?);

        let target = s.target();
        let desired = match s.controller.desired {
            DesiredSource::Model => {
                Desired::from_model(&model, &camera_model, &target).map_err(|e| stage_err("desired features")(&e))?
            }
            DesiredSource::Image => {
                let q_t = true_robot.ik(&target).map_err(|e| SetupError::TeachByShowing(e.to_string()))?;
                let state = kinematics::stage::PlantState { stamp_ns: 0, q: q_t, qdot: Vector2::zeros() };
                let mut teacher = Estimator::new(est_cfg, model_lines_c(&target)?);
                let lines =
                    camera.measure(&state, &mut teacher).map_err(|e| SetupError::TeachByShowing(e.to_string()))?;
                Desired::from_lines(&lines)
                    .ok_or_else(|| SetupError::TeachByShowing("a leg is not visible at the target".into()))?
            }
        };
        let ctl_cfg = ControllerConfig {
            law: law_of(s),
            lambda_per_s: s.controller.lambda_per_s,
            max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
            model,
            camera: camera_model,
        };
        let controller = Controller::new(ctl_cfg, desired).map_err(|e| stage_err("controller")(&e))?;
        Ok(Self { plant, camera, estimator, controller })
    }
}

/// A finished run: its summary and its trajectory (one sample per tick, plus
/// the final state).
pub struct RunOutput {
    pub summary: Summary,
    pub trajectory: Vec<Sample>,
}

/// Run a scenario in lockstep.
pub fn run(s: &Scenario) -> Result<RunOutput, SetupError> {
    let mut st = Stages::build(s)?;
    let period_s = s.controller.period_s;
    let period_ns = (period_s * 1e9).round() as u64;
    let ticks = s.ticks();
    let target = s.target();
    let mut trajectory = Vec::with_capacity(ticks as usize + 1);
    let mut stop_reason: Option<String> = None;
    let mut counters = Counters::default();
    let mut last_feature_error = f64::NAN;
    let mut last_lines: Option<LegLines> = None;
    let mut executed = 0;

    for k in 0..ticks {
        let state = st.plant.state();
        let (lines, output) = match st.camera.measure(&state, &mut st.estimator) {
            Ok(lines) => {
                let out = st.controller.step(&state, &lines);
                (Some(lines), out)
            }
            Err(e) => {
                stop_reason = Some(format!("camera at t = {:.3} s: {e}", k as f64 * period_s));
                break;
            }
        };
        let (command, feature_error, saturated) = match output {
            Ok(ControlOutput { command, feature_error, saturated }) => (command, feature_error, saturated),
            Err(_) => {
                counters.invalid += 1;
                (JointCommand::zero(state.stamp_ns), f64::NAN, false)
            }
        };
        counters.saturated += u64::from(saturated);
        if feature_error.is_finite() {
            last_feature_error = feature_error;
        }
        let c = st.plant.end_effector();
        let est = lines.as_ref().and_then(|l| l.end_effector_b);
        trajectory.push(Sample {
            t_s: k as f64 * period_s,
            q: state.q,
            qdot_cmd: command.qdot,
            position: c,
            estimate: est.map(|p| p.xy()),
            error_m: (c - target).norm(),
            feature_error,
            saturated,
            valid: lines.as_ref().is_some_and(|l| l.all_valid()),
        });
        last_lines = lines;
        executed = k + 1;
        if let Err(e) = st.plant.step(&command, period_s, (k + 1) * period_ns) {
            stop_reason = Some(format!("plant at t = {:.3} s: {e}", (k + 1) as f64 * period_s));
            break;
        }
    }
    // the final state, after the last command
    let state = st.plant.state();
    let c = st.plant.end_effector();
    let final_lines = st.camera.measure(&state, &mut st.estimator).ok();
    let final_feature = final_lines
        .as_ref()
        .and_then(|l| st.controller.step(&state, l).ok())
        .map_or(last_feature_error, |o| o.feature_error);
    let estimate = final_lines.or(last_lines).and_then(|l| l.end_effector_b).map(|p| p.xy());
    trajectory.push(Sample {
        t_s: executed as f64 * period_s,
        q: state.q,
        qdot_cmd: Vector2::zeros(),
        position: c,
        estimate,
        error_m: (c - target).norm(),
        feature_error: final_feature,
        saturated: false,
        valid: estimate.is_some(),
    });
    let summary =
        Summary::new(s, "lockstep", &st, &trajectory, executed, counters.saturated, counters.invalid, stop_reason);
    Ok(RunOutput { summary, trajectory })
}

#[derive(Default)]
struct Counters {
    saturated: u64,
    invalid: u64,
}
