//! Scenarios: the graph as data. A scenario is a TOML file that names the
//! robot (model and true geometry), the camera (calibrated and true pose),
//! the measurement noise, the control law and the run.
//!
//! Parsing is strict: an unknown key, a missing key, a wrong type or an
//! out-of-range value is a [`ScenarioError`] that names the file, the key and
//! the value. This crate knows nothing of the stages' behaviour: it only turns
//! text into validated parameters.
//!
//! Two schemas: the five-bar's ([`Scenario`]) and MEPaM's ([`MepamScenario`]);
//! [`AnyScenario::load`] reads the `robot` key first and picks one.

mod any;
mod mepam;
mod mepam_validate;
mod model;
mod validate;

pub use any::*;
pub use mepam::*;
pub use model::*;

use std::path::{Path, PathBuf};

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: cannot read the scenario: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: key `{key}` = {value}: {reason}")]
    Invalid { path: PathBuf, key: String, value: String, reason: String },
}

impl Scenario {
    /// Read, parse and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and validate scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let mut s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        s.origin = origin.to_path_buf();
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod mepam_tests;
#[cfg(test)]
mod tests;
