//! MEPaM in deterministic lockstep: the four stages chained in one process
//! on simulated time, as `lockstep` does for the five-bar. Per tick: plant
//! state → camera (exact rod edges through a noise model, or a rendered
//! frame and the rod detector) → estimator (rod lines, pose in the current
//! assembly mode) → line-based controller (`q̇ = J⁺ Mᵀ⁺ (−λ e)`) → plant
//! step; one frame per control tick, zero latency. Where the estimator or the
//! controller fails, zero velocity is commanded and the tick is counted.
//!
//! The camera is given the plant's true pose (the plant tracks its assembly
//! mode; the joints alone do not fix the platform). Wires stages; adds no
//! mathematics.

use camera::mepam_scene::mepam_rod_edges;
use camera::MepamRenderingCamera;
use controller::mepam::MepamController;
use estimator::mepam::{MepamEstimate, MepamEstimateError, MepamEstimator};
use estimator::mepam_image::MepamRodDetector;
use estimator::GreyImage;
use kinematics::mepam::{Mepam, Pose};
use kinematics::{CameraModel, NoiseModel};
use nalgebra::Vector6;
use plant::mepam::{MepamJointCommand, MepamPlant};
use processes::build_mepam::{self, MepamCameraKind};
use scenario::{orientation_error_rad, MepamScenario};

use crate::lockstep::SetupError;
use crate::mepam_summary::{MepamCounts, MepamSample, MepamSummary};

/// MEPaM's camera stage: exact rod edges through a noise model, or a
/// rendered frame that the rod detector reads.
pub enum MepamCameraStage {
    Edges { robot: Box<Mepam>, camera: Box<CameraModel>, noise: NoiseModel },
    Rendered { camera: Box<MepamRenderingCamera>, frame: Vec<u8>, detector: Box<MepamRodDetector> },
}

impl MepamCameraStage {
    /// One frame of the platform at its true pose, turned into an estimate by
    /// `estimator`. The outer error stops the run (the camera failed); the
    /// inner one is the estimator's (no estimate this tick).
    pub fn measure(
        &mut self,
        true_pose: &Pose,
        estimator: &mut MepamEstimator,
    ) -> Result<Result<MepamEstimate, MepamEstimateError>, camera::CameraError> {
        match self {
            Self::Edges { robot, camera, noise } => {
                Ok(estimator.update(&mepam_rod_edges(robot, true_pose, camera, *noise)?))
            }
            Self::Rendered { camera, frame, detector } => {
                camera.capture(true_pose, frame)?;
                let k = camera.camera().intrinsics;
                let image = GreyImage::new(frame, k.width_px, k.height_px)
                    .ok_or(camera::RenderError::BufferSize { expected: camera.frame_len(), actual: frame.len() })?;
                Ok(estimator.update_from_image(&image, detector, None))
            }
        }
    }

    /// A line naming what makes the measurements.
    pub fn describe(&self) -> String {
        match self {
            Self::Edges { noise, .. } => format!("exact rod edges, {} noise", noise.name()),
            Self::Rendered { camera, .. } => camera.renderer().describe(),
        }
    }
}

pub use processes::build_mepam::mepam_render_config;

/// The four stages of one MEPaM run, built from a validated scenario.
pub struct MepamStages {
    pub plant: MepamPlant,
    pub camera: MepamCameraStage,
    pub estimator: MepamEstimator,
    pub controller: MepamController,
}

impl MepamStages {
    /// The stages as the process binaries build them (`processes::build_mepam`).
    pub fn build(s: &MepamScenario) -> Result<Self, SetupError> {
        let camera = match build_mepam::mepam_camera(s)? {
            MepamCameraKind::Rendered(camera) => {
                let frame = vec![0u8; camera.frame_len()];
                MepamCameraStage::Rendered { camera, frame, detector: Box::new(build_mepam::mepam_detector()) }
            }
            MepamCameraKind::Edges { robot, camera, noise } => MepamCameraStage::Edges { robot, camera, noise },
        };
        Ok(Self {
            plant: build_mepam::mepam_plant(s)?,
            camera,
            estimator: build_mepam::mepam_estimator(s)?,
            controller: build_mepam::mepam_controller(s)?,
        })
    }
}

/// A finished MEPaM run: its summary and its trajectory (one sample per
/// tick, plus the final state).
pub struct MepamRunOutput {
    pub summary: MepamSummary,
    pub trajectory: Vec<MepamSample>,
}

/// The measurement, the command and the monitoring values of one tick.
struct Tick {
    estimate: Option<MepamEstimate>,
    qdot: Vector6<f64>,
    feature_error: f64,
    saturated: bool,
}

impl MepamStages {
    /// Camera, estimator and controller at the plant's current state.
    fn tick(&mut self) -> Result<Tick, camera::CameraError> {
        let estimate = self.camera.measure(self.plant.pose(), &mut self.estimator)?.ok();
        let output = estimate.as_ref().and_then(|e| self.controller.step(&e.fk.pose, &e.lines_c).ok());
        Ok(match output {
            Some(o) => Tick { estimate, qdot: o.qdot_rad_s, feature_error: o.feature_error, saturated: o.saturated },
            None => Tick { estimate, qdot: Vector6::zeros(), feature_error: f64::NAN, saturated: false },
        })
    }

    fn sample(&self, t_s: f64, tick: &Tick, target: &Pose) -> MepamSample {
        let pose = self.plant.pose();
        MepamSample {
            t_s,
            q: self.plant.state().q,
            qdot_cmd: tick.qdot,
            pose: pose.to_vector(),
            estimate: tick.estimate.as_ref().map(|e| e.fk.pose.to_vector()),
            error_m: (pose.position_m - target.position_m).norm(),
            orientation_error_rad: orientation_error_rad(target, pose),
            feature_error: tick.feature_error,
            saturated: tick.saturated,
            valid: tick.estimate.is_some() && tick.feature_error.is_finite(),
        }
    }
}

/// Run a MEPaM scenario in lockstep.
pub fn run_mepam(s: &MepamScenario) -> Result<MepamRunOutput, SetupError> {
    let mut st = MepamStages::build(s)?;
    let period_s = s.controller.period_s;
    let period_ns = (period_s * 1e9).round() as u64;
    let ticks = s.ticks();
    let target = s.target();
    let mut trajectory = Vec::with_capacity(ticks as usize + 1);
    let mut stop_reason: Option<String> = None;
    let mut counts = MepamCounts::default();
    let mut last_feature_error = f64::NAN;
    for k in 0..ticks {
        let tick = match st.tick() {
            Ok(t) => t,
            Err(e) => {
                stop_reason = Some(format!("camera at t = {:.3} s: {e}", k as f64 * period_s));
                break;
            }
        };
        let state = st.plant.state();
        counts.invalid += u64::from(!tick.feature_error.is_finite());
        counts.saturated += u64::from(tick.saturated);
        if tick.feature_error.is_finite() {
            last_feature_error = tick.feature_error;
        }
        trajectory.push(st.sample(k as f64 * period_s, &tick, &target));
        counts.ticks = k + 1;
        let command = MepamJointCommand { state_stamp_ns: state.stamp_ns, qdot: tick.qdot };
        if let Err(e) = st.plant.step(&command, period_s, (k + 1) * period_ns) {
            stop_reason = Some(format!("plant at t = {:.3} s: {e}", (k + 1) as f64 * period_s));
            break;
        }
    }
    // the final state, after the last command: measured, nothing commanded
    let t_end = counts.ticks as f64 * period_s;
    let mut last =
        st.tick().unwrap_or(Tick { estimate: None, qdot: Vector6::zeros(), feature_error: f64::NAN, saturated: false });
    if !last.feature_error.is_finite() {
        last.feature_error = last_feature_error;
    }
    last.qdot = Vector6::zeros();
    last.saturated = false;
    trajectory.push(st.sample(t_end, &last, &target));
    let summary = MepamSummary::new(s, "lockstep", &trajectory, counts, stop_reason);
    Ok(MepamRunOutput { summary, trajectory })
}
