//! The [`Robot`] trait: everything the generic loop, processes, supervisor
//! and outputs need of one robot.

use std::path::Path;

use camera::CameraStage;
use controller::ControllerStage;
use estimator::EstimatorStage;
use kinematics::{Intrinsics, NoiseModel};
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use plant::PlantStage;
use scenario::{Noise, ScenarioError, SupervisionSection};

use crate::output::OutputError;
use crate::run::{Columns, RunAll, RunRecord, MAX_COORDS};

/// Why a stage could not be built from a validated scenario.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{what}: {message}")]
    Stage { what: &'static str, message: String },
    #[error("the desired features could not be measured at the target: {message}")]
    TeachByShowing { message: String },
}

impl BuildError {
    /// A stage error naming what was being built.
    pub fn stage(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> Self {
        move |e| Self::Stage { what, message: e.to_string() }
    }
}

/// The settings every robot's scenario has, whatever its schema.
#[derive(Debug, Clone, Copy)]
pub struct Settings<'a> {
    /// The scenario's `name` (output folders, titles).
    pub name: &'a str,
    /// The file it came from, for messages.
    pub origin: &'a Path,
    pub noise: NoiseModel,
    /// The control law's name.
    pub law: &'static str,
    /// The control period (s), also the lockstep tick.
    pub period_s: f64,
    pub duration_s: f64,
    /// The controller's joint-speed limit (rad/s): a command at it is saturated.
    pub max_joint_speed_rad_s: f64,
    /// The camera's image (rendered frames are this size).
    pub intrinsics: Intrinsics,
    /// The calibrated camera's pose, base → camera (`None` where the
    /// scenario's axes make none; validation refuses such a file).
    pub c_from_b: Option<nalgebra::Isometry3<f64>>,
    /// The real-time loop's age bounds.
    pub supervision: Supervision,
    /// The camera's frame rate in real time (frames/s; `None`: as fast as it renders).
    pub frame_rate_hz: Option<f64>,
}

/// How old the real-time loop's inputs may be before it holds the robot
/// still: the scenario's `[supervision]`, each key left out from the
/// robot's [`Robot::SUPERVISION`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervision {
    /// The controller's newest lines (s since they were finished).
    pub max_lines_age_s: f64,
    /// The controller's newest plant state (s since its stamp).
    pub max_state_age_s: f64,
    /// The plant's newest command (s since it was issued).
    pub command_timeout_s: f64,
    /// A stage silent (no output, no heartbeat) this long has hung (s).
    pub hang_timeout_s: f64,
    /// Restarts of failed stages allowed in one run.
    pub restarts: u32,
}

/// `supervision.hang_timeout_ms`'s default (s): well above the longest
/// frame of a rendered scene on a loaded llvmpipe machine.
pub const DEFAULT_HANG_TIMEOUT_S: f64 = 1.0;

impl Supervision {
    /// `section`'s bounds, the missing ones from `defaults`.
    pub fn resolve(section: &Option<SupervisionSection>, defaults: Self) -> Self {
        let s = section.unwrap_or_default();
        let ms = |v: Option<f64>, default_s: f64| v.map_or(default_s, |v| v * 1e-3);
        Self {
            max_lines_age_s: ms(s.max_lines_age_ms, defaults.max_lines_age_s),
            max_state_age_s: ms(s.max_state_age_ms, defaults.max_state_age_s),
            command_timeout_s: ms(s.command_timeout_ms, defaults.command_timeout_s),
            hang_timeout_s: ms(s.hang_timeout_ms, defaults.hang_timeout_s),
            restarts: s.restarts.unwrap_or(defaults.restarts),
        }
    }

    pub fn max_lines_age_ns(&self) -> u64 {
        (self.max_lines_age_s * 1e9).round() as u64
    }

    pub fn max_state_age_ns(&self) -> u64 {
        (self.max_state_age_s * 1e9).round() as u64
    }

    pub fn command_timeout_ns(&self) -> u64 {
        (self.command_timeout_s * 1e9).round() as u64
    }

    pub fn hang_timeout_ns(&self) -> u64 {
        (self.hang_timeout_s * 1e9).round() as u64
    }
}

impl Settings<'_> {
    /// Lockstep ticks in the run (`duration / period`, rounded).
    pub fn ticks(&self) -> u64 {
        (self.duration_s / self.period_s).round() as u64
    }

    /// The period in nanoseconds.
    pub fn period_ns(&self) -> u64 {
        (self.period_s * 1e9).round() as u64
    }
}

/// What one plant state shows of the truth, for the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// The true pose in the robot's coordinates ([`Robot::POSE`]; the rest 0).
    pub pose: [f64; MAX_COORDS],
    /// Position error from the target (m).
    pub error_m: f64,
    /// Orientation error from the target (rad), for a robot that has one.
    pub orientation_error_rad: Option<f64>,
}

/// The cylinders `body` draws at `state`, seen from `camera` (the shared
/// body of every robot's [`Robot::cylinders`]).
pub fn body_cylinders<B: camera::Body>(
    body: &B,
    state: &B::State,
    camera: Result<kinematics::CameraModel, kinematics::GeometryError>,
) -> Option<Vec<camera::Cylinder>> {
    let scene = body.scene(state, &camera.ok()?, camera::Shading::default()).ok()?;
    Some(scene.cylinders().to_vec())
}

/// An experiment a robot offers (`supervisor experiment NAME`).
#[derive(Debug, Clone, Copy)]
pub struct Experiment {
    pub name: &'static str,
    /// One line for `--help` and the start of the run.
    pub about: &'static str,
}

/// A robot legservo can drive: its scenario, stages, wire, truth and outputs.
///
/// Every item is resolved at compile time; a binary picks the robot once
/// ([`crate::registry::with`]) and everything after is monomorphised.
pub trait Robot: Sized + Send + Sync + 'static {
    /// The scenario's `robot` key.
    const NAME: &'static str;
    /// As prose ("five-bar").
    const TITLE: &'static str;
    /// The id every sample of this robot carries on the wire.
    const ID: u32;
    /// The control laws, by the name a scenario and `--controller` use.
    const LAWS: &'static [&'static str];
    /// The joints' names in `trajectory.csv` (`q<name>_rad`).
    const JOINTS: &'static [&'static str];
    /// The pose coordinates: name and unit (`x`, `m`), as `trajectory.csv`
    /// and `--target` write them.
    const POSE: &'static [(&'static str, &'static str)];
    /// Whether the pose has an orientation (an orientation error is reported).
    const HAS_ORIENTATION: bool;
    /// The default scene's text, built into the binary.
    const DEFAULT_SCENARIO: &'static str;
    /// Where that scene lives in the repository.
    const DEFAULT_SCENARIO_PATH: &'static str;
    /// The real-time loop's default age bounds: a few frame periods of the
    /// robot's default scene, which normal runs never reach.
    const SUPERVISION: Supervision;
    /// The trajectory's columns.
    const COLUMNS: Columns = Columns { joints: Self::JOINTS, pose: Self::POSE, orientation: Self::HAS_ORIENTATION };

    type Scenario: Clone + std::fmt::Debug + Send + Sync;
    type State: Copy + std::fmt::Debug + Send + 'static;
    type Edges: Copy + Send + 'static;
    type Lines: Copy + std::fmt::Debug + Send + 'static;
    type Command: Copy + std::fmt::Debug + Send + 'static;
    type Plant: PlantStage<State = Self::State, Command = Self::Command>;
    type Camera: CameraStage<State = Self::State, Edges = Self::Edges>;
    type Estimator: EstimatorStage<Edges = Self::Edges, Lines = Self::Lines>;
    type Controller: ControllerStage<State = Self::State, Lines = Self::Lines, Command = Self::Command>;
    /// `summary.json` (field order fixed: equal runs give equal bytes).
    type Summary: serde::Serialize + Clone + std::fmt::Debug + Send + Sync;

    // --- the scenario
    /// Parses and validates scenario text; `origin` names it in errors.
    fn parse(text: &str, origin: &Path) -> Result<Self::Scenario, ScenarioError>;
    /// The scenario as TOML that [`Robot::parse`] reads back equal.
    fn to_toml(s: &Self::Scenario) -> Result<String, String>;
    fn settings(s: &Self::Scenario) -> Settings<'_>;
    fn validate(s: &Self::Scenario) -> Result<(), ScenarioError>;
    fn set_noise(s: &mut Self::Scenario, noise: Noise);
    /// Sets the control law by name; `Err` says why not (unknown or unfit).
    fn set_law(s: &mut Self::Scenario, law: &str) -> Result<(), String>;
    /// Sets the target from `--target`'s numbers (in [`Robot::POSE`] order).
    fn set_target(s: &mut Self::Scenario, values: &[f64]) -> Result<(), String>;
    /// Sets the run's duration (s).
    fn set_duration(s: &mut Self::Scenario, seconds: f64);

    // --- the stages, each built on its own exactly as lockstep builds all four
    fn plant(s: &Self::Scenario) -> Result<Self::Plant, BuildError>;
    fn camera(s: &Self::Scenario) -> Result<Self::Camera, BuildError>;
    fn estimator(s: &Self::Scenario) -> Result<Self::Estimator, BuildError>;
    fn controller(s: &Self::Scenario) -> Result<Self::Controller, BuildError>;

    // --- the stage values
    fn state_stamp_ns(state: &Self::State) -> u64;
    /// Joint positions and applied velocities (the first `JOINTS.len()`).
    fn joints(state: &Self::State) -> ([f64; MAX_COORDS], [f64; MAX_COORDS]);
    fn lines_stamp_ns(lines: &Self::Lines) -> u64;
    /// Whether every observed leg was measured.
    fn lines_valid(lines: &Self::Lines) -> bool;
    /// The pose the lines give (for monitoring), in [`Robot::POSE`] order.
    fn estimated_pose(lines: &Self::Lines) -> Option<[f64; MAX_COORDS]>;
    fn command_stamp_ns(command: &Self::Command) -> u64;
    fn command_joints(command: &Self::Command) -> [f64; MAX_COORDS];
    /// Zero joint velocity, for the state stamped `state_stamp_ns`.
    fn zero_command(state_stamp_ns: u64) -> Self::Command;
    /// The true pose of a plant state and its errors from the scenario's target.
    fn truth(s: &Self::Scenario, state: &Self::State) -> Truth;

    // --- the wire: each sample carries [`Robot::ID`], checked on decoding
    fn encode_state(state: &Self::State, sequence: u64) -> StateSample;
    fn decode_state(w: &StateSample) -> Result<Self::State, DecodeError>;
    fn encode_edges(edges: &Self::Edges, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample;
    fn decode_edges(w: &EdgesSample) -> Result<Self::Edges, DecodeError>;
    fn encode_lines(lines: &Self::Lines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample;
    fn decode_lines(w: &LinesSample) -> Result<Self::Lines, DecodeError>;
    fn encode_command(command: &Self::Command, sequence: u64, issued_ns: u64) -> CommandSample;
    fn decode_command(w: &CommandSample) -> Result<Self::Command, DecodeError>;

    // --- what a run reports
    fn summary(s: &Self::Scenario, record: &RunRecord<'_>) -> Self::Summary;
    /// The lines `supervisor run` prints about the result (`ticks`: what its ticks are called).
    fn report(summary: &Self::Summary, ticks: &str) -> String;
    fn stop_reason(summary: &Self::Summary) -> Option<&str>;
    /// The final position error (m).
    fn final_error_m(summary: &Self::Summary) -> f64;
    /// Whether the run ended within its tolerances.
    fn converged(summary: &Self::Summary) -> bool;
    /// One line of an experiment's progress about a finished run.
    fn progress(summary: &Self::Summary) -> String;

    // --- experiments
    fn experiments() -> &'static [Experiment];
    /// Runs experiment `name` on `base`, every run through `run_all` (the
    /// lockstep runner, in parallel), writing its files into `out`; returns
    /// the table it prints.
    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        name: &str,
        base: &Self::Scenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, Self::Scenario, Self::Summary, E>,
    ) -> Result<String, E>;

    /// The scenario's camera table (the calibrated camera, its true pose,
    /// how frames are rendered): the studies vary it.
    fn camera_mut(s: &mut Self::Scenario) -> &mut scenario::CameraSection;
    /// The robot as the camera draws it at `state`: its cylinders in the
    /// true camera's frame (a recording's 3-D view); `None` where the true
    /// robot cannot be placed.
    fn cylinders(s: &Self::Scenario, state: &Self::State) -> Option<Vec<camera::Cylinder>>;
    /// The scenario with a true robot (`plant.true_geometry`) that differs
    /// from its model by `m` alone.
    fn mismatched(s: &Self::Scenario, m: crate::GeometryMismatch) -> Self::Scenario;

    // --- convergence maps (`supervisor experiment convergence-map`)
    /// The scenario's start in the robot's pose coordinates ([`Robot::POSE`]
    /// order, zeros after).
    fn start_pose(s: &Self::Scenario) -> [f64; MAX_COORDS];
    /// The slices of target space a convergence map covers from the
    /// scenario's start, and the grid each gets by default.
    fn map_slices(s: &Self::Scenario) -> (Vec<crate::MapSlice>, usize);
    /// The model's aspect at a target ([`crate::maps::aspect_id`] of its
    /// singularity measures in the scenario's modes), `None` where the model
    /// cannot reach it.
    fn aspect(s: &Self::Scenario, target: &[f64; MAX_COORDS]) -> Option<u32>;

    // --- `supervisor bench camera`
    /// What rendering and detection cost on this robot's default scene and
    /// how accurate they are: writes `out/camera-bench.json`, returns the
    /// table; `None` when the robot offers no such benchmark.
    fn camera_bench(frames: usize, out: &Path, progress: &mut dyn FnMut(&str)) -> Option<Result<String, OutputError>> {
        let _ = (frames, out, progress);
        None
    }

    // --- `supervisor render`
    /// Renders one frame at the scenario's start (`at_target`: at its
    /// target), runs the estimator on it, writes it (grey, or with what the
    /// estimator saw) to `out`; returns the lines to print.
    fn render(s: &Self::Scenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure>;
}

/// Why `supervisor render` failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderFailure {
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    Output(#[from] OutputError),
}
