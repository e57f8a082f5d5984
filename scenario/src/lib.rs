//! Scenarios: the graph as data. A scenario is a TOML file that names the
//! robot (model and true geometry), the camera (calibrated and true pose),
//! the measurement noise, the control law and the run.
//!
//! Parsing is strict: an unknown key, a missing key, a wrong type or an
//! out-of-range value is a [`ScenarioError`] that names the file, the key and
//! the value. This crate knows nothing of the stages' behaviour: it only turns
//! text into validated parameters.
//!
//! Here: the sections every robot shares ([`CameraSection`],
//! [`MeasurementSection`], [`Sign`]), those of a robot whose start and
//! target are points ([`PlantSection`], [`ControllerSection`],
//! [`RunSection`]), the checks every schema uses
//! ([`validate::Checker`]) and strict parsing ([`from_toml`]). Each robot's
//! schema lives in its `robots` module, and `robots::registry` reads the
//! `robot` key first and picks one. Every section serialises back to TOML
//! (the effective scenario of a run).

mod error;
mod estimator;
mod model;
mod sections;
pub mod validate;

pub use error::ScenarioError;
pub use estimator::{DetectorSection, EstimatorSection, Locator};
pub use model::*;
pub use sections::*;

use std::path::Path;

/// Parse scenario text into a schema type; a TOML error (unknown key,
/// missing key, wrong type) names `origin`.
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, origin: &Path) -> Result<T, ScenarioError> {
    toml::from_str(text)
        .map_err(|e| ScenarioError::Parse { path: origin.to_path_buf(), message: e.to_string().trim_end().to_string() })
}

#[cfg(test)]
mod tests;
