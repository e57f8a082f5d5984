//! A scenario of either robot: the `robot` key is read first and decides
//! which schema parses the file.

use std::path::Path;

use crate::{MepamScenario, Scenario, ScenarioError};

/// The robots a scenario can name.
pub const KNOWN_ROBOTS: &str = "\"fivebar\", \"mepam\"";

/// A validated scenario of either robot.
#[derive(Debug, Clone)]
pub enum AnyScenario {
    Fivebar(Scenario),
    Mepam(MepamScenario),
}

impl AnyScenario {
    /// Read the file, dispatch on its `robot` key, parse and validate it.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Dispatch scenario text on its `robot` key; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let table: toml::Table = toml::from_str(text).map_err(|e: toml::de::Error| ScenarioError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let invalid = |value: String, reason: String| ScenarioError::Invalid {
            path: origin.to_path_buf(),
            key: "robot".into(),
            value,
            reason,
        };
        match table.get("robot") {
            None => Err(invalid("(missing)".into(), format!("every scenario names its robot: one of {KNOWN_ROBOTS}"))),
            Some(toml::Value::String(r)) if r == "fivebar" => Ok(Self::Fivebar(Scenario::parse(text, origin)?)),
            Some(toml::Value::String(r)) if r == "mepam" => Ok(Self::Mepam(MepamScenario::parse(text, origin)?)),
            Some(v) => Err(invalid(v.to_string(), format!("unknown robot (known: {KNOWN_ROBOTS})"))),
        }
    }

    /// The `robot` key.
    pub fn robot(&self) -> &str {
        match self {
            Self::Fivebar(s) => &s.robot,
            Self::Mepam(s) => &s.robot,
        }
    }

    /// The `name` key.
    pub fn name(&self) -> &str {
        match self {
            Self::Fivebar(s) => &s.name,
            Self::Mepam(s) => &s.name,
        }
    }
}
