//! Deterministic lockstep mode: the stages chained in one process on
//! simulated time. Per tick: plant state → camera → estimator → controller →
//! plant step, one frame per control tick, zero latency. The stage types are
//! the very ones the process binaries wrap.

use controller::{ControlOutput, Controller};
use estimator::Estimator;
use kinematics::stage::{JointCommand, LegLines, PlantState};
use nalgebra::Vector2;
use plant::Plant;
use processes::build::{self, BuildError, CameraKind};
use scenario::Scenario;

use crate::summary::{Sample, Summary};

pub use processes::build::{law_of, render_config};

/// Why a run could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("{what}: {message}")]
    Stage { what: &'static str, message: String },
    #[error("the desired features could not be measured at the target: {0}")]
    TeachByShowing(String),
}

impl From<BuildError> for SetupError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Stage { what, message } => Self::Stage { what, message },
            BuildError::TeachByShowing { message } => Self::TeachByShowing(message),
        }
    }
}

/// The camera stage of a run (exact edges through a noise model, or a
/// rendered image that the estimator's detector reads) with its frame buffer,
/// allocated once.
pub struct CameraStage {
    kind: CameraKind,
    frame: Vec<u8>,
}

impl CameraStage {
    /// One frame at `state`, turned into leg lines by `estimator`.
    pub fn measure(&mut self, state: &PlantState, estimator: &mut Estimator) -> Result<LegLines, camera::CameraError> {
        self.kind.measure(state, estimator, &mut self.frame)
    }

    /// A line naming what makes the measurements.
    pub fn describe(&self) -> String {
        self.kind.describe()
    }
}

/// The four stages of one run, built from a validated scenario: the same
/// construction (`processes::build`) the process binaries use.
pub struct Stages {
    pub plant: Plant,
    pub camera: CameraStage,
    pub estimator: Estimator,
    pub controller: Controller,
}

impl Stages {
    pub fn build(s: &Scenario) -> Result<Self, SetupError> {
        Ok(Self {
            plant: build::plant(s)?,
            camera: CameraStage { kind: build::camera(s)?, frame: Vec::new() },
            estimator: build::estimator(s)?,
            controller: build::controller(s)?,
        })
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
