//! legservo's supervisor library: the lockstep runner, the thesis
//! experiments and what they write (summaries, trajectories, figures), for
//! the five-bar (`lockstep`, `experiment`, `summary`) and for MEPaM
//! (`mepam_lockstep`, `mepam_experiment`, `mepam_summary`, `mepam_frame`).
//!
//! It wires the stage crates (`plant`, `camera`, `estimator`, `controller`)
//! together from a `scenario`; it adds no mathematics of its own.

pub mod bench;
pub mod experiment;
pub mod figures;
pub mod frame;
pub mod lockstep;
pub mod mepam_experiment;
pub mod mepam_frame;
pub mod mepam_lockstep;
pub mod mepam_summary;
pub mod parallel;
pub mod realtime;
pub mod summary;

use std::path::{Path, PathBuf};

/// Writing an output failed.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: cannot encode JSON: {message}")]
    Json { path: PathBuf, message: String },
    #[error("{path}: cannot draw the figure: {message}")]
    Plot { path: PathBuf, message: String },
}

/// Anything that stops a run or an experiment.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] scenario::ScenarioError),
    #[error("cannot set up the run: {0}")]
    Setup(#[from] lockstep::SetupError),
    #[error("cannot write the results: {0}")]
    Output(#[from] OutputError),
    #[error(transparent)]
    Realtime(#[from] realtime::RealtimeError),
}

impl RunError {
    /// Process exit code: 2 for bad input (the scenario or its overrides), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_) => 2,
            Self::Setup(_) | Self::Output(_) => 1,
            Self::Realtime(e) => e.exit_code(),
        }
    }
}

/// Write `summary.json`, `trajectory.csv` and `error.png` of one run into `out`.
pub fn write_run(out: &Path, run: &lockstep::RunOutput) -> Result<(), OutputError> {
    std::fs::create_dir_all(out).map_err(|source| OutputError::Io { path: out.to_path_buf(), source })?;
    summary::write_json(&out.join("summary.json"), &run.summary)?;
    summary::write_trajectory(&out.join("trajectory.csv"), &run.trajectory)?;
    let title = format!("{} {} {}", run.summary.scenario, run.summary.controller, run.summary.noise);
    figures::write_run_figure(&out.join("error.png"), &title, &run.trajectory)
}

/// The default five-bar scene, built into the binary so experiments run from
/// any directory (the same text as `scenarios/fivebar.toml`).
pub const DEFAULT_FIVEBAR_SCENARIO: &str = include_str!("../scenarios/fivebar.toml");

/// The default MEPaM scene, built into the binary (`scenarios/mepam.toml`).
pub const DEFAULT_MEPAM_SCENARIO: &str = include_str!("../scenarios/mepam.toml");
