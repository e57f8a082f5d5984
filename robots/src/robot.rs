//! The [`Robot`] trait: everything the generic loop, processes, supervisor
//! and outputs need of one robot.

use std::path::Path;

use camera::CameraStage;
use controller::ControllerStage;
use estimator::EstimatorStage;
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use plant::PlantStage;
use scenario::{CameraSection, Noise, ScenarioError};

use crate::output::OutputError;
use crate::run::{Columns, RunAll, RunRecord, Sample, MAX_COORDS};
use crate::scenario_common::Sections;
pub use crate::settings::Common;
use crate::settings::{Settings, Supervision};
use crate::stage::{Monitor, Vocabulary};
use crate::summary::{Shape, Summary};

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

/// How a stage is built from its robot's validated scenario: each stage on
/// its own exactly as lockstep builds all four (a process builds only its
/// own; the camera process alone sets up a renderer).
pub trait Build<S>: Sized {
    fn build(s: &S) -> Result<Self, BuildError>;
}

/// The stage value types of robot `R` (see [`crate::stage`]).
pub type State<R> = <<R as Robot>::Sizes as Vocabulary>::State;
pub type Edges<R> = <<R as Robot>::Sizes as Vocabulary>::Edges;
pub type Lines<R> = <<R as Robot>::Sizes as Vocabulary>::Lines;
pub type Command<R> = <<R as Robot>::Sizes as Vocabulary>::Command;

/// A robot legservo can drive.
///
/// The items without a default are what only the robot can say: its name
/// and sizes, its scenario, its four stages, the truth of a state. The
/// rest has a generic default: the stage values' stamps and wire codecs
/// (its [`Robot::Sizes`]), `summary.json` and what `run` prints, the
/// overrides of the common sections; and the optional capabilities
/// (experiments, convergence maps, mismatch studies), which a robot
/// overrides where it offers them. `render` and `bench camera` are generic
/// over [`crate::frame::Frames`], where a robot says where its start is.
///
/// Every item is resolved at compile time; a binary picks the robot once
/// ([`crate::registry::Kind`]) and everything after is monomorphised.
pub trait Robot: Sized + Send + Sync + 'static {
    // --- who it is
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
    /// The default scene's text, built into the binary
    /// (`scenarios/<NAME>.toml`).
    const DEFAULT_SCENARIO: &'static str;

    /// Its stage values' sizes: `crate::stage::Sizes<JOINTS, LEGS>`.
    type Sizes: Vocabulary;
    /// Its scenario: a `serde` schema with the common sections
    /// (`crate::scenario_common::ScenarioFile` over its own tables).
    type Scenario: Sections + Clone + std::fmt::Debug + Send + Sync + serde::Serialize + serde::de::DeserializeOwned;
    type Plant: PlantStage<State = State<Self>, Command = Command<Self>> + Build<Self::Scenario>;
    type Camera: CameraStage<State = State<Self>, Edges = Edges<Self>> + Build<Self::Scenario>;
    type Estimator: EstimatorStage<Edges = Edges<Self>, Lines = Lines<Self>> + Build<Self::Scenario> + Clone;
    type Controller: ControllerStage<State = State<Self>, Lines = Lines<Self>, Command = Command<Self>>
        + Build<Self::Scenario>;

    // --- its scenario
    /// Sets the control law by name; `Err` says why not (unknown or unfit).
    fn set_law(s: &mut Self::Scenario, law: &str) -> Result<(), String>;
    /// Sets the target from `--target`'s numbers (in [`Robot::POSE`] order).
    fn set_target(s: &mut Self::Scenario, values: &[f64]) -> Result<(), String>;
    /// The true pose of a plant state and its errors from the scenario's target.
    fn truth(s: &Self::Scenario, state: &State<Self>) -> Truth;

    // --- defaults a robot may override
    /// Whether the pose has an orientation (an orientation error is reported).
    const HAS_ORIENTATION: bool = false;
    /// Whether its states carry the simulation's true pose (a robot whose
    /// joints do not fix it).
    const TRUE_POSE: bool = false;
    /// What its lines carry for monitoring.
    const MONITOR: Monitor = Monitor::Point;
    /// The real-time loop's default age bounds: a few frame periods of the
    /// robot's default scene, which normal runs never reach.
    const SUPERVISION: Supervision = Supervision::DEFAULT;
    /// The unit of its joints' positions: `rad` (revolute), `m` (prismatic).
    const JOINT_UNIT: &'static str = "rad";
    /// The trajectory's columns.
    const COLUMNS: Columns = Columns {
        joints: Self::JOINTS,
        joint_unit: Self::JOINT_UNIT,
        pose: Self::POSE,
        orientation: Self::HAS_ORIENTATION,
    };

    /// What every robot's scenario says (its `SUPERVISION` the defaults of
    /// `[supervision]`).
    fn settings(s: &Self::Scenario) -> Settings<'_> {
        s.settings(Self::SUPERVISION)
    }

    /// The common sections, for the generic overrides.
    fn common(s: &mut Self::Scenario) -> Common<'_> {
        s.common()
    }

    /// Checks every value (called after parsing and again after overrides).
    fn validate(s: &Self::Scenario) -> Result<(), ScenarioError> {
        s.validate()
    }

    /// Where the default scene lives in the repository.
    fn default_scenario_path() -> String {
        format!("scenarios/{}.toml", Self::NAME)
    }

    /// Parses and validates scenario text; `origin` names it in errors.
    fn parse(text: &str, origin: &Path) -> Result<Self::Scenario, ScenarioError> {
        let mut s: Self::Scenario = scenario::from_toml(text, origin)?;
        *Self::common(&mut s).origin = origin.to_path_buf();
        Self::validate(&s)?;
        Ok(s)
    }

    /// The scenario as TOML that [`Robot::parse`] reads back equal.
    fn to_toml(s: &Self::Scenario) -> Result<String, String> {
        toml::to_string(s).map_err(|e| e.to_string())
    }

    fn set_noise(s: &mut Self::Scenario, noise: Noise) {
        Self::common(s).measurement.noise = noise;
    }

    /// Sets the run's duration (s).
    fn set_duration(s: &mut Self::Scenario, seconds: f64) {
        *Self::common(s).duration_s = seconds;
    }

    /// The scenario's camera table (the calibrated camera, its true pose,
    /// how frames are rendered): the studies vary it.
    fn camera_mut(s: &mut Self::Scenario) -> &mut CameraSection {
        Self::common(s).camera
    }

    // --- the stages, each built on its own exactly as lockstep builds all four
    fn plant(s: &Self::Scenario) -> Result<Self::Plant, BuildError> {
        Self::Plant::build(s)
    }
    fn camera(s: &Self::Scenario) -> Result<Self::Camera, BuildError> {
        Self::Camera::build(s)
    }
    fn estimator(s: &Self::Scenario) -> Result<Self::Estimator, BuildError> {
        Self::Estimator::build(s)
    }
    fn controller(s: &Self::Scenario) -> Result<Self::Controller, BuildError> {
        Self::Controller::build(s)
    }

    // --- the stage values, through the vocabulary
    fn state_stamp_ns(state: &State<Self>) -> u64 {
        Self::Sizes::state_stamp_ns(state)
    }
    /// Joint positions and applied velocities (the first `JOINTS.len()`).
    fn joints(state: &State<Self>) -> ([f64; MAX_COORDS], [f64; MAX_COORDS]) {
        (padded(Self::Sizes::q(state)), padded(Self::Sizes::qdot(state)))
    }
    fn lines_stamp_ns(lines: &Lines<Self>) -> u64 {
        Self::Sizes::lines_stamp_ns(lines)
    }
    /// Whether every observed leg was measured.
    fn lines_valid(lines: &Lines<Self>) -> bool {
        Self::Sizes::lines_valid(lines)
    }
    /// The pose the lines give (for monitoring), in [`Robot::POSE`] order:
    /// their pose, or the first coordinates of their point.
    fn estimated_pose(lines: &Lines<Self>) -> Option<[f64; MAX_COORDS]> {
        if let Some(p) = Self::Sizes::pose(lines) {
            return Some(p);
        }
        let p = Self::Sizes::point_b(lines)?;
        Some(std::array::from_fn(|i| if i < Self::POSE.len().min(3) { p[i] } else { 0.0 }))
    }
    fn command_stamp_ns(command: &Command<Self>) -> u64 {
        Self::Sizes::command_stamp_ns(command)
    }
    fn command_joints(command: &Command<Self>) -> [f64; MAX_COORDS] {
        padded(Self::Sizes::command_qdot(command))
    }
    /// Zero joint velocity, for the state stamped `state_stamp_ns`.
    fn zero_command(state_stamp_ns: u64) -> Command<Self> {
        Self::Sizes::zero_command(state_stamp_ns)
    }

    // --- the wire: each sample carries [`Robot::ID`], checked on decoding
    fn encode_state(state: &State<Self>, sequence: u64) -> StateSample {
        Self::Sizes::encode_state(state, sequence, Self::ID)
    }
    fn decode_state(w: &StateSample) -> Result<State<Self>, DecodeError> {
        Self::Sizes::decode_state(w, Self::ID, Self::TRUE_POSE)
    }
    fn encode_edges(edges: &Edges<Self>, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
        Self::Sizes::encode_edges(edges, sequence, start_ns, end_ns, Self::ID)
    }
    fn decode_edges(w: &EdgesSample) -> Result<Edges<Self>, DecodeError> {
        Self::Sizes::decode_edges(w, Self::ID)
    }
    fn encode_lines(lines: &Lines<Self>, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
        Self::Sizes::encode_lines(lines, sequence, start_ns, end_ns, Self::ID)
    }
    fn decode_lines(w: &LinesSample) -> Result<Lines<Self>, DecodeError> {
        Self::Sizes::decode_lines(w, Self::ID, Self::MONITOR)
    }
    fn encode_command(command: &Command<Self>, sequence: u64, issued_ns: u64) -> CommandSample {
        Self::Sizes::encode_command(command, sequence, issued_ns, Self::ID)
    }
    fn decode_command(w: &CommandSample) -> Result<Command<Self>, DecodeError> {
        Self::Sizes::decode_command(w, Self::ID)
    }

    // --- what a run reports
    /// The robot's own numbers about a run's final sample, written into
    /// `summary.json` after `final_q_<unit>` (name, value).
    fn summary_fields(s: &Self::Scenario, last: &Sample) -> Vec<(&'static str, f64)> {
        let _ = (s, last);
        Vec::new()
    }
    fn summary(s: &Self::Scenario, record: &RunRecord<'_>) -> Summary {
        let shape = Shape {
            robot: Self::NAME,
            pose: Self::POSE.len(),
            joints: Self::JOINTS.len(),
            joint_unit: Self::JOINT_UNIT,
            orientation: Self::HAS_ORIENTATION,
        };
        Summary::new(shape, &Self::settings(s), record, |last| Self::summary_fields(s, last))
    }
    /// The lines `supervisor run` prints about the result (`ticks`: what its ticks are called).
    fn report(summary: &Summary, ticks: &str) -> String {
        summary.report(Self::POSE, ticks)
    }
    fn stop_reason(summary: &Summary) -> Option<&str> {
        summary.stop_reason.as_deref()
    }
    /// The final position error (m).
    fn final_error_m(summary: &Summary) -> f64 {
        summary.final_error_m
    }
    /// Whether the run ended within its tolerances.
    fn converged(summary: &Summary) -> bool {
        summary.converged
    }
    /// One line of an experiment's progress about a finished run.
    fn progress(summary: &Summary) -> String {
        summary.progress()
    }

    // --- optional capabilities
    /// The experiments it offers (`supervisor experiment NAME`).
    fn experiments() -> &'static [Experiment] {
        &[]
    }
    /// Runs experiment `name` (one of [`Robot::experiments`]) on `base`,
    /// every run through `run_all` (the lockstep runner, in parallel),
    /// writing its files into `out`; returns the table it prints.
    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        name: &str,
        base: &Self::Scenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, Self::Scenario, Summary, E>,
    ) -> Result<String, E> {
        let _ = (base, noise, out, run_all);
        Err(ScenarioError::Invalid {
            path: "experiment".into(),
            key: "experiment".into(),
            value: name.to_string(),
            reason: format!("the {} offers no experiments", Self::TITLE),
        }
        .into())
    }
    /// The robot as the camera draws it at `state`: its cylinders in the
    /// true camera's frame (a recording's 3-D view); `None` where the true
    /// robot cannot be placed or the robot offers no such view.
    fn cylinders(s: &Self::Scenario, state: &State<Self>) -> Option<Vec<camera::Cylinder>> {
        let _ = (s, state);
        None
    }
    /// The scenario with a true robot (`plant.true_geometry`) that differs
    /// from its model by `m` alone; `None` where the robot offers no such
    /// study.
    fn mismatched(s: &Self::Scenario, m: crate::GeometryMismatch) -> Option<Self::Scenario> {
        let _ = (s, m);
        None
    }
    /// The scenario's start in the robot's pose coordinates ([`Robot::POSE`]
    /// order, zeros after).
    fn start_pose(s: &Self::Scenario) -> [f64; MAX_COORDS] {
        Self::settings(s).start
    }
    /// The slices of target space a convergence map covers from the
    /// scenario's start, and the grid each gets by default (none: the robot
    /// offers no maps).
    fn map_slices(s: &Self::Scenario) -> (Vec<crate::MapSlice>, usize) {
        let _ = s;
        (Vec::new(), 0)
    }
    /// The model's aspect at a target ([`crate::maps::aspect_id`] of its
    /// singularity measures in the scenario's modes), `None` where the model
    /// cannot reach it.
    fn aspect(s: &Self::Scenario, target: &[f64; MAX_COORDS]) -> Option<u32> {
        let _ = (s, target);
        None
    }
}

/// The first entries of `v`, zeros after.
fn padded(v: &[f64]) -> [f64; MAX_COORDS] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// Why `supervisor render` failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderFailure {
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    Output(#[from] OutputError),
}
