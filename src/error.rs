//! What stops a run or an experiment, and its exit code.

use robots::OutputError;

use crate::{lockstep, realtime};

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
    #[error(transparent)]
    Record(#[from] recording::RecordError),
    #[error(transparent)]
    Replay(#[from] crate::replay::ReplayError),
    /// SIGINT or SIGTERM ended the run; its outputs are written.
    #[error("interrupted: the run stopped early (its summary and trajectory are written)")]
    Interrupted,
    /// A run of a shard that had failed, as the shard stored it.
    #[error("{0}")]
    Stored(String),
}

impl RunError {
    /// Process exit code: 2 for bad input (the scenario or its overrides),
    /// 130 when interrupted, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_) => 2,
            Self::Setup(_) | Self::Output(_) | Self::Record(_) | Self::Stored(_) => 1,
            Self::Replay(e) => e.exit_code(),
            Self::Realtime(e) => e.exit_code(),
            // the shell's code for a process ended by SIGINT
            Self::Interrupted => 130,
        }
    }
}

impl From<robots::BuildError> for RunError {
    fn from(e: robots::BuildError) -> Self {
        Self::Setup(e.into())
    }
}
