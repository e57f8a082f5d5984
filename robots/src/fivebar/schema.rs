//! The five-bar's scenario schema (`robot = "fivebar"`, thesis chapter 4):
//! its geometry and modes; its `[plant]`, `[controller]` and `[run]` are
//! `scenario`'s tables of a point start and target, the rest every robot's
//! ([`ScenarioFile`]). Field names carry their units.
//!
//! Knows nothing of the stages: it turns text into validated parameters
//! ([`super::validate`]).

use nalgebra::Vector2;
use serde::Deserialize;

use scenario::Sign;
pub use scenario::{Assembly, ControllerSection, DesiredSource, LawName, PlantSection, RunSection};

use crate::scenario_common::{ModelKeys, ScenarioFile};

use super::model::{AssemblyMode, FiveBar, FiveBarGeometry, RootSign, WorkingMode};

/// A whole five-bar scenario file.
pub type Scenario =
    ScenarioFile<RobotSection, PlantSection<[f64; 2], GeometrySection>, ControllerSection, RunSection<[f64; 2]>>;

/// Five-bar geometry and modes.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// Actuated joint positions `A1`, `A2` in the base plane.
    pub base_m: [[f64; 2]; 2],
    pub proximal_m: [f64; 2],
    pub distal_m: [f64; 2],
    pub leg_radius_m: f64,
    /// IK root per leg, `"+"` or `"-"` (thesis: `["+", "-"]`).
    pub working_mode: [Sign; 2],
    /// Side of `B1 → B2` the end effector is on: `"below"` or `"above"`.
    pub assembly_mode: Assembly,
}

/// Geometry of the plant when it differs from the model (calibration error).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometrySection {
    pub base_m: [[f64; 2]; 2],
    pub proximal_m: [f64; 2],
    pub distal_m: [f64; 2],
    pub leg_radius_m: f64,
}

impl RobotSection {
    pub fn geometry(&self) -> FiveBarGeometry {
        self.geometry_keys().geometry()
    }

    pub fn working_mode(&self) -> WorkingMode {
        WorkingMode(self.working_mode.map(|s| match s {
            Sign::Plus => RootSign::Plus,
            Sign::Minus => RootSign::Minus,
        }))
    }

    pub fn assembly_mode(&self) -> AssemblyMode {
        self.assembly_mode
    }
}

impl ModelKeys for RobotSection {
    type Geometry = GeometrySection;

    fn geometry_keys(&self) -> GeometrySection {
        let Self { base_m, proximal_m, distal_m, leg_radius_m, .. } = *self;
        GeometrySection { base_m, proximal_m, distal_m, leg_radius_m }
    }
}

impl GeometrySection {
    pub fn geometry(&self) -> FiveBarGeometry {
        FiveBarGeometry {
            base_m: self.base_m.map(|p| Vector2::new(p[0], p[1])),
            proximal_m: self.proximal_m,
            distal_m: self.distal_m,
            leg_radius_m: self.leg_radius_m,
        }
    }
}

impl Scenario {
    /// The model robot (controller and estimator).
    pub fn model_robot(&self) -> FiveBar {
        FiveBar {
            geometry: self.model.geometry(),
            working_mode: self.model.working_mode(),
            assembly_mode: self.model.assembly_mode(),
        }
    }

    /// The true robot (plant and camera): the model unless `plant.true_geometry` is set.
    pub fn true_robot(&self) -> FiveBar {
        let mut r = self.model_robot();
        if let Some(g) = &self.plant.true_geometry {
            r.geometry = g.geometry();
        }
        r
    }

    pub fn start(&self) -> Vector2<f64> {
        Vector2::from(self.plant.start_m)
    }

    pub fn target(&self) -> Vector2<f64> {
        Vector2::from(self.run.target_m)
    }
}

#[cfg(test)]
mod tests;
