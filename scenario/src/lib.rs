//! Scenarios: the graph as data. A scenario is a TOML file that names the
//! robot (model and true geometry), the camera (calibrated and true pose),
//! the measurement noise, the control law and the run.
//!
//! Parsing is strict: an unknown key, a missing key, a wrong type or an
//! out-of-range value is a [`ScenarioError`] that names the file, the key and
//! the value. This crate knows nothing of the stages' behaviour: it only turns
//! text into validated parameters.
//!
//! The five-bar's schema ([`Scenario`]) and the sections every robot shares
//! (camera, measurement, the checks of `validate`); each robot's schema lives
//! in its `robots` module, and
//! `robots::registry` reads the `robot` key first and picks one. Every
//! section serialises back to TOML (the effective scenario of a run).

mod error;
mod model;
pub mod validate;

pub use error::ScenarioError;
pub use model::*;

use std::path::Path;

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
mod tests;
