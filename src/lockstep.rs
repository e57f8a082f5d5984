//! Deterministic lockstep mode: the stages chained in one process on
//! simulated time, for any robot. Per tick: plant state → camera →
//! estimator → controller → plant step, one frame per control tick, zero
//! latency. The stage types are the very ones the process binaries wrap,
//! built by the same functions.

use camera::{CameraError, CameraStage};
use controller::{ControlStep, ControllerStage};
use estimator::EstimatorStage;
use messages::FrameHeader;
use plant::PlantStage;
use robots::readout::FrameReadout;
use robots::{BuildError, Counts, Robot, RunOutput, RunRecord, Sample, MAX_COORDS};

use crate::record::RunRecorder;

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

/// The four stages of one run, built from a validated scenario: the same
/// construction the process binaries use, and the camera's frame buffer,
/// allocated once.
pub struct Stages<R: Robot> {
    pub plant: R::Plant,
    pub camera: R::Camera,
    pub estimator: R::Estimator,
    pub controller: R::Controller,
    /// The frame buffer and the next frame's windows.
    pub readout: FrameReadout<R::Estimator>,
}

impl<R: Robot> Stages<R> {
    pub fn build(s: &R::Scenario) -> Result<Self, SetupError> {
        Ok(Self {
            plant: R::plant(s)?,
            camera: R::camera(s)?,
            estimator: R::estimator(s)?,
            controller: R::controller(s)?,
            readout: FrameReadout::new(R::settings(s).readout),
        })
    }

    /// One frame of the plant's current state, turned into lines.
    pub fn measure(&mut self, state: &robots::State<R>) -> Result<robots::Lines<R>, CameraError> {
        self.readout.measure(&mut self.camera, state, R::state_stamp_ns(state), &mut self.estimator)
    }

    /// As [`Stages::measure`] (the same calls in the same order), with the
    /// state, the camera's output and the lines recorded as wire samples
    /// numbered `sequence`, logged at the state's stamp.
    fn measure_recorded(
        &mut self,
        state: &robots::State<R>,
        rec: &mut Option<&mut RunRecorder<R>>,
        sequence: u64,
    ) -> Result<robots::Lines<R>, CameraError> {
        let Some(rec) = rec.as_deref_mut() else { return self.measure(state) };
        let t = R::state_stamp_ns(state);
        rec.state(t, &R::encode_state(state, sequence));
        let lines = match self.camera.frame_size() {
            None => {
                let edges = self.camera.observe(state)?;
                rec.edges(t, &R::encode_edges(&edges, sequence, t, t));
                self.estimator.update(&edges)
            }
            Some((width, height)) => {
                // a recording keeps whole frames (its lines are a windowed run's all the same)
                let len = width as usize * height as usize;
                let frame = &mut self.readout.frame;
                frame.resize(len, 0);
                self.camera.capture(state, frame)?;
                let header = FrameHeader {
                    sequence,
                    state_stamp_ns: t,
                    render_start_ns: t,
                    render_end_ns: t,
                    width,
                    height,
                    shade_start_ns: 0,
                    pixels_held: len as u32,
                    ..FrameHeader::default()
                };
                rec.frame(t, &header, frame);
                let image = estimator::GreyImage::new(frame, width, height)
                    .ok_or(camera::RenderError::BufferSize { expected: len, actual: frame.len() })?;
                let lines = self.estimator.update_from_image(&image, t);
                rec.edge_points(self.estimator.edge_points(), self.estimator.fitted_edges());
                lines
            }
        };
        rec.lines(t, &R::encode_lines(&lines, sequence, t, t));
        Ok(lines)
    }
}

/// A tick's sample of the truth and the estimate, nothing commanded yet.
fn sample<R: Robot>(s: &R::Scenario, t_s: f64, state: &robots::State<R>, lines: Option<&robots::Lines<R>>) -> Sample {
    let truth = R::truth(s, state);
    Sample {
        t_s,
        q: R::joints(state).0,
        qdot_cmd: [0.0; MAX_COORDS],
        pose: truth.pose,
        estimate: lines.and_then(R::estimated_pose),
        error_m: truth.error_m,
        orientation_error_rad: truth.orientation_error_rad.unwrap_or(f64::NAN),
        feature_error: f64::NAN,
        saturated: false,
        valid: false,
    }
}

/// The sample a recorded or simulated tick gives, with the law's answer.
pub fn tick_sample<R: Robot>(
    s: &R::Scenario,
    t_s: f64,
    state: &robots::State<R>,
    command: Option<&robots::Command<R>>,
    lines: Option<&robots::Lines<R>>,
    step: Option<&ControlStep<robots::Command<R>>>,
    saturated: bool,
) -> Sample {
    Sample {
        qdot_cmd: command.map_or([0.0; MAX_COORDS], R::command_joints),
        feature_error: step.map_or(f64::NAN, |o| o.feature_error),
        saturated,
        valid: lines.is_some_and(R::lines_valid),
        ..sample::<R>(s, t_s, state, lines)
    }
}

/// Runs a scenario in lockstep.
pub fn run<R: Robot>(s: &R::Scenario) -> Result<RunOutput<robots::Summary>, SetupError> {
    run_recorded::<R>(s, None)
}

/// Runs a scenario in lockstep, recording every sample into `rec` if given
/// (the run's results do not depend on it).
pub fn run_recorded<R: Robot>(
    s: &R::Scenario,
    rec: Option<&mut RunRecorder<R>>,
) -> Result<RunOutput<robots::Summary>, SetupError> {
    run_with::<R>(s, rec, None)
}

/// [`run`] with every pixel outside a windowed frame's windows set to
/// `grey` before it is drawn (a test mode: the estimator must never read
/// one, so the run is the same as [`run`]'s).
pub fn run_poisoned<R: Robot>(s: &R::Scenario, grey: u8) -> Result<RunOutput<robots::Summary>, SetupError> {
    run_with::<R>(s, None, Some(grey))
}

fn run_with<R: Robot>(
    s: &R::Scenario,
    mut rec: Option<&mut RunRecorder<R>>,
    poison: Option<u8>,
) -> Result<RunOutput<robots::Summary>, SetupError> {
    let mut st = Stages::<R>::build(s)?;
    if let Some(grey) = poison {
        st.readout.poison_outside_windows(grey);
    }
    if rec.is_some() {
        st.estimator.keep_edge_points(true);
    }
    let settings = R::settings(s);
    let (period_s, period_ns, ticks) = (settings.period_s, settings.period_ns(), settings.ticks());
    let mut trajectory = Vec::with_capacity(ticks as usize + 1);
    let mut stop_reason: Option<String> = None;
    let mut counts = Counts::default();
    let mut last_feature_error = f64::NAN;
    let mut last_lines: Option<robots::Lines<R>> = None;

    for k in 0..ticks {
        let state = st.plant.state();
        let lines = match st.measure_recorded(&state, &mut rec, k) {
            Ok(lines) => lines,
            Err(e) => {
                stop_reason = Some(format!("camera at t = {:.3} s: {e}", k as f64 * period_s));
                break;
            }
        };
        let output = st.controller.step(&state, &lines);
        let command = output.as_ref().map_or_else(|| R::zero_command(R::state_stamp_ns(&state)), |o| o.command);
        let saturated = output.as_ref().is_some_and(|o| o.saturated);
        counts.invalid += u64::from(output.is_none());
        counts.saturated += u64::from(saturated);
        if let Some(o) = &output {
            if o.feature_error.is_finite() {
                last_feature_error = o.feature_error;
            }
        }
        let tick =
            tick_sample::<R>(s, k as f64 * period_s, &state, Some(&command), Some(&lines), output.as_ref(), saturated);
        if let Some(rec) = rec.as_deref_mut() {
            let t = R::state_stamp_ns(&state);
            rec.command(t, &R::encode_command(&command, k, t));
            rec.tick(t, &tick);
        }
        trajectory.push(tick);
        last_lines = Some(lines);
        counts.ticks = k + 1;
        if let Err(e) = st.plant.step(&command, period_s, (k + 1) * period_ns) {
            stop_reason = Some(format!("plant at t = {:.3} s: {e}", (k + 1) as f64 * period_s));
            break;
        }
    }
    // the final state, after the last command: measured, nothing commanded
    let state = st.plant.state();
    let final_lines = st.measure_recorded(&state, &mut rec, counts.ticks).ok();
    let final_feature = final_lines
        .as_ref()
        .and_then(|l| st.controller.step(&state, l))
        .map(|o| o.feature_error)
        .filter(|f| f.is_finite())
        .unwrap_or(last_feature_error);
    let lines = final_lines.or(last_lines);
    let t_end = counts.ticks as f64 * period_s;
    let last = sample::<R>(s, t_end, &state, lines.as_ref());
    let last = Sample { feature_error: final_feature, valid: last.estimate.is_some(), ..last };
    if let Some(rec) = rec {
        rec.tick(R::state_stamp_ns(&state), &last);
    }
    trajectory.push(last);
    let record = RunRecord {
        mode: "lockstep",
        law: st.controller.law(),
        trajectory: &trajectory,
        counts,
        feature_error_final: final_feature,
        stop_reason: stop_reason.as_deref(),
    };
    let summary = R::summary(s, &record);
    let facts = robots::run::RunFacts::of(&record);
    let readout = st.camera.frame_size().map(|_| st.readout.counts);
    Ok(RunOutput { summary, trajectory, facts, readout })
}
