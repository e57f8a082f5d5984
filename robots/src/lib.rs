//! The robots legservo drives, one module each, and the [`registry`] that
//! lists them.
//!
//! A robot is a type implementing [`Robot`]: its scenario schema, its four
//! stages (each implementing its stage crate's trait: `plant::PlantStage`,
//! `camera::CameraStage`, `estimator::EstimatorStage`,
//! `controller::ControllerStage`), how its stage values cross the wire, what
//! a tick shows of the truth, its `summary.json` and its experiments; and
//! [`Frames`], where its start is for `render` and `bench camera`.
//! Everything downstream (the lockstep runner, the stage processes, the
//! real-time supervisor, the outputs and the CLI) is written once, generic
//! over `R: Robot`; each binary resolves the robot once at start-up through
//! [`registry::with`] and is monomorphised from there (no `dyn` in a tick,
//! no allocation per tick).
//!
//! This crate knows the robots; it does not know processes, iceoryx2's
//! services or the supervisor (it uses only `messages`' sample layouts).

pub mod bench;
pub mod bench_coverage;
mod build;
pub mod delta;
pub mod experiments;
pub mod fivebar;
pub mod frame;
pub mod gough;
pub mod integrate;
pub mod leg_lines;
pub mod maps;
pub mod mepam;
pub mod mismatch;
pub mod output;
pub mod overlay;
pub mod readout;
pub mod registry;
mod render;
mod robot;
pub mod run;
pub mod runfile;
pub mod scenario_common;
pub mod servo;
pub mod settings;
pub mod stage;
pub mod summary;
pub mod tuning;

pub use frame::Frames;
pub use maps::MapSlice;
pub use mismatch::GeometryMismatch;
pub use output::{write_json, OutputError};
pub use registry::Kind;
pub use robot::{Build, BuildError, Command, Common, Edges, Experiment, Lines, RenderFailure, Robot, State, Truth};
pub use run::{Columns, Counts, RunFacts, RunOutput, RunRecord, Sample, MAX_COORDS};
pub use settings::{Settings, Supervision, DEFAULT_HANG_TIMEOUT_S};
pub use stage::{JointCommand, JointState, Monitor, Sizes, Vocabulary};
pub use summary::Summary;
