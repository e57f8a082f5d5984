//! The MEPaM scenario schema (`robot = "mepam"`, thesis chapter 5; the
//! geometry as in [`super::model`]): its `[model]`, `[plant]`,
//! `[controller]` and `[run]` tables, the rest every robot's
//! ([`ScenarioFile`]). Field names carry their units. MEPaM has the line-based
//! laws only (its rods never turn, so the leg-direction law sees nothing):
//! `controller.law` is `"line"` (the default) or `"line-joint"`, and the
//! desired lines come from the model.
//!
//! Knows nothing of the stages: it turns text into validated parameters.

use std::f64::consts::PI;

use crate::mepam::model::{ArmGeometry, ElbowBranch, Mepam, MepamGeometry, Pose, ARMS};
use nalgebra::{Vector2, Vector3};
use serde::Deserialize;

use scenario::validate::Checker;
use scenario::{ScenarioError, Sign};

use crate::scenario_common::{
    ControlCommon, ControllerKeys, ModelKeys, PlantCommon, PlantKeys, RunCommon, RunKeys, ScenarioFile,
};

/// A whole MEPaM scenario file.
pub type MepamScenario = ScenarioFile<MepamModelSection, MepamPlantSection, MepamControllerSection, MepamRunSection>;

/// MEPaM geometry (thesis 5.6, `docs/mepam.md` "Layout") and elbow branches.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MepamModelSection {
    /// Radius `r` of the circle the three driving planes are tangent to.
    pub plane_radius_m: f64,
    /// Azimuths `α_i` of the planes' tangent points.
    pub azimuths_deg: [f64; ARMS],
    /// Sun centre `(w_x, w_z)` of each arm in its plane's `(x_i, z_i)`.
    pub sun_m: [f64; 2],
    /// Carrier link `d1` and lever `d2` of each 2R arm.
    pub link_a_m: f64,
    pub link_b_m: f64,
    /// Platform vertices `ᴱB_i` in the platform frame.
    pub platform_vertices_m: [[f64; 3]; ARMS],
    /// Radius and length of the rods (the observed legs).
    pub rod_radius_m: f64,
    pub rod_length_m: f64,
    /// Sign of `θ_ib − θ_ia` per arm, `"+"` or `"-"` (thesis: all `"+"`).
    pub elbows: [Sign; ARMS],
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MepamPlantSection {
    /// Initial platform position `(x, y, z)` (the plant starts at its IK).
    pub start_position_m: [f64; 3],
    /// Initial angles `(φ1, φ2, φ3)`, `R = Rz(φ1) Ry(φ2) Rx(φ3)` (eq. 5.22).
    pub start_rpy_rad: [f64; 3],
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per control period.
    pub substeps: u32,
    /// The true robot's geometry and elbows, if they differ from the model
    /// (calibration error): a table with `[model]`'s keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_geometry: Option<MepamModelSection>,
}

/// Which line-based law.
#[derive(Debug, Clone, Copy, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
pub enum MepamLawName {
    /// Eq. 4.36 with the MEPaM matrices.
    #[default]
    #[serde(rename = "line")]
    Line,
    /// The line features servoed through the joints.
    #[serde(rename = "line-joint")]
    LineJoint,
}

/// The line-based law (thesis eq. 4.36 with the MEPaM matrices).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MepamControllerSection {
    /// `"line"` (the default) or `"line-joint"`.
    #[serde(default)]
    pub law: MepamLawName,
    pub lambda_per_s: f64,
    pub period_s: f64,
    /// Saturation, keeps the direction of `q̇`.
    pub max_joint_speed_rad_s: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MepamRunSection {
    /// Target platform position and angles.
    pub target_position_m: [f64; 3],
    pub target_rpy_rad: [f64; 3],
    pub duration_s: f64,
    /// Final position error under which the run counts as converged (with `tolerance_rad`).
    pub tolerance_m: f64,
    /// Final orientation error (angle of `R_dᵀ R`) under which it counts as converged.
    pub tolerance_rad: f64,
    /// Seed of every random choice (image noise).
    pub seed: u64,
}

impl MepamModelSection {
    pub fn geometry(&self) -> MepamGeometry {
        let arm = |deg: f64| ArmGeometry {
            azimuth_rad: deg.to_radians(),
            plane_radius_m: self.plane_radius_m,
            sun_m: Vector2::from(self.sun_m),
            link_a_m: self.link_a_m,
            link_b_m: self.link_b_m,
        };
        MepamGeometry {
            arms: self.azimuths_deg.map(arm),
            vertices_e_m: self.platform_vertices_m.map(Vector3::from),
            rod_radius_m: self.rod_radius_m,
            rod_length_m: self.rod_length_m,
        }
    }

    pub fn elbows(&self) -> [ElbowBranch; ARMS] {
        self.elbows.map(|s| match s {
            Sign::Plus => ElbowBranch::Positive,
            Sign::Minus => ElbowBranch::Negative,
        })
    }
}

impl MepamScenario {
    /// The model robot (controller and estimator).
    pub fn model_robot(&self) -> Mepam {
        Mepam { geometry: self.model.geometry(), elbows: self.model.elbows() }
    }

    /// The true robot (plant and camera): the model unless
    /// `plant.true_geometry` is set.
    pub fn true_robot(&self) -> Mepam {
        let g = self.plant.true_geometry.as_ref().unwrap_or(&self.model);
        Mepam { geometry: g.geometry(), elbows: g.elbows() }
    }

    pub fn start(&self) -> Pose {
        Pose::from_parts(&self.plant.start_position_m, &self.plant.start_rpy_rad)
    }

    pub fn target(&self) -> Pose {
        Pose::from_parts(&self.run.target_position_m, &self.run.target_rpy_rad)
    }

    /// Set the target from the six numbers `(x, y, z, φ1, φ2, φ3)`.
    pub fn set_target(&mut self, x: [f64; 6]) {
        self.run.target_position_m = [x[0], x[1], x[2]];
        self.run.target_rpy_rad = [x[3], x[4], x[5]];
    }

    /// The target as six numbers `(x, y, z, φ1, φ2, φ3)`.
    pub fn target_vector(&self) -> [f64; 6] {
        self.target().to_array()
    }

    /// The start as six numbers `(x, y, z, φ1, φ2, φ3)`.
    pub fn start_vector(&self) -> [f64; 6] {
        self.start().to_array()
    }
}

/// `π`, the largest orientation tolerance that means anything.
pub(crate) const MAX_ANGLE_RAD: f64 = PI;

impl ModelKeys for MepamModelSection {
    type Geometry = Self;

    fn geometry_keys(&self) -> Self {
        *self
    }
}

impl PlantKeys for MepamPlantSection {
    type Geometry = MepamModelSection;

    fn keys(&self) -> PlantCommon {
        PlantCommon {
            start: Pose::from_parts(&self.start_position_m, &self.start_rpy_rad).to_array(),
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
            actuator_lag_s: self.actuator_lag_s,
            substeps: self.substeps,
        }
    }

    fn true_geometry(&self) -> Option<&MepamModelSection> {
        self.true_geometry.as_ref()
    }

    fn check_start(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.finite("plant.start_position_m", &self.start_position_m)?;
        c.finite("plant.start_rpy_rad", &self.start_rpy_rad)
    }
}

impl ControllerKeys for MepamControllerSection {
    fn keys(&self) -> ControlCommon {
        ControlCommon {
            law: match self.law {
                MepamLawName::Line => "line",
                MepamLawName::LineJoint => "line-joint",
            },
            lambda_per_s: self.lambda_per_s,
            period_s: self.period_s,
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
        }
    }
}

impl RunKeys for MepamRunSection {
    fn keys(&self) -> RunCommon {
        RunCommon {
            target: Pose::from_parts(&self.target_position_m, &self.target_rpy_rad).to_array(),
            duration_s: self.duration_s,
            tolerance_m: self.tolerance_m,
            tolerance_rad: Some(self.tolerance_rad),
        }
    }

    fn duration_s_mut(&mut self) -> &mut f64 {
        &mut self.duration_s
    }

    fn check_target(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.range("run.tolerance_rad", self.tolerance_rad, 0.0, MAX_ANGLE_RAD, false)?;
        c.finite("run.target_position_m", &self.target_position_m)?;
        c.finite("run.target_rpy_rad", &self.target_rpy_rad)
    }
}

#[cfg(test)]
mod tests;
