//! The Delta's scenario schema (`robot = "delta"`): its geometry and modes;
//! its `[plant]`, `[controller]` and `[run]` are `scenario`'s tables of a
//! point start and target, the rest every robot's ([`ScenarioFile`]). Field
//! names carry their units. Checked in [`super::validate`].
//!
//! Knows nothing of the stages: it turns text into validated parameters.

use nalgebra::Vector3;
use serde::Deserialize;

pub use scenario::{
    Assembly, ControllerSection, DesiredSource as DeltaDesired, LawName as DeltaLawName, PlantSection, RunSection,
};

use crate::scenario_common::{ModelKeys, ScenarioFile};

use super::model::{AssemblyMode, Delta, DeltaGeometry, ElbowMode, ARMS};

/// A whole Delta scenario file.
pub type DeltaScenario = ScenarioFile<
    DeltaModelSection,
    PlantSection<[f64; 3], DeltaGeometrySection>,
    ControllerSection,
    RunSection<[f64; 3]>,
>;

/// Delta geometry (as the model module describes it).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeltaGeometrySection {
    /// `r_b`: the actuated joints' distance from the base centre.
    pub base_radius_m: f64,
    /// `r_p`: the forearm attachments' distance from the platform point.
    pub platform_radius_m: f64,
    /// `l_a`, `l_b`: upper arm and forearm lengths.
    pub upper_arm_m: f64,
    pub forearm_m: f64,
    /// The observed forearms' radius.
    pub forearm_radius_m: f64,
    /// `φ_i`: the arms' azimuths about the base z axis.
    pub arm_angles_deg: [f64; ARMS],
}

/// The model: geometry and modes.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeltaModelSection {
    /// As in [`DeltaGeometrySection`] (the keys are listed here, not
    /// flattened: a flattened table would accept unknown keys).
    pub base_radius_m: f64,
    pub platform_radius_m: f64,
    pub upper_arm_m: f64,
    pub forearm_m: f64,
    pub forearm_radius_m: f64,
    pub arm_angles_deg: [f64; ARMS],
    /// Inverse-kinematics root per arm: `"out"` (the elbow away from the
    /// axis, the usual one) or `"in"`.
    pub working_mode: [Elbow; ARMS],
    /// Which forward-kinematics solution: `"below"` (the platform under the
    /// elbows, the usual one) or `"above"`.
    pub assembly_mode: Assembly,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    Out,
    In,
}

impl DeltaGeometrySection {
    pub fn geometry(&self) -> DeltaGeometry {
        DeltaGeometry {
            base_radius_m: self.base_radius_m,
            platform_radius_m: self.platform_radius_m,
            upper_arm_m: self.upper_arm_m,
            forearm_m: self.forearm_m,
            forearm_radius_m: self.forearm_radius_m,
            arm_angles_rad: self.arm_angles_deg.map(f64::to_radians),
        }
    }
}

impl DeltaModelSection {
    /// The geometry keys of `[model]`.
    pub fn geometry_section(&self) -> DeltaGeometrySection {
        DeltaGeometrySection {
            base_radius_m: self.base_radius_m,
            platform_radius_m: self.platform_radius_m,
            upper_arm_m: self.upper_arm_m,
            forearm_m: self.forearm_m,
            forearm_radius_m: self.forearm_radius_m,
            arm_angles_deg: self.arm_angles_deg,
        }
    }
}

impl ModelKeys for DeltaModelSection {
    type Geometry = DeltaGeometrySection;

    fn geometry_keys(&self) -> DeltaGeometrySection {
        self.geometry_section()
    }
}

impl DeltaScenario {
    /// The model robot (controller and estimator).
    pub fn model_robot(&self) -> Delta {
        Delta {
            geometry: self.model.geometry_section().geometry(),
            working: self.model.working_mode.map(|e| match e {
                Elbow::Out => ElbowMode::Out,
                Elbow::In => ElbowMode::In,
            }),
        }
    }

    /// The true robot (plant and camera): the model unless `plant.true_geometry` is set.
    pub fn true_robot(&self) -> Delta {
        let mut r = self.model_robot();
        if let Some(g) = &self.plant.true_geometry {
            r.geometry = g.geometry();
        }
        r
    }

    pub fn assembly(&self) -> AssemblyMode {
        self.model.assembly_mode
    }

    pub fn start(&self) -> Vector3<f64> {
        Vector3::from(self.plant.start_m)
    }

    pub fn target(&self) -> Vector3<f64> {
        Vector3::from(self.run.target_m)
    }
}
