//! The five-bar's scenario schema (`robot = "fivebar"`, thesis chapter 4):
//! its geometry and modes, start, laws and target; the `[camera]` and
//! `[measurement]` tables are every robot's (`scenario`). Field names carry
//! their units.
//!
//! Knows nothing of the stages: it turns text into validated parameters
//! ([`super::validate`]).

use std::path::PathBuf;

use kinematics::{CameraModel, GeometryError, NoiseModel};
use nalgebra::Vector2;
use serde::Deserialize;

use scenario::{CameraSection, MeasurementSection, Sign, SupervisionSection};

use super::model::{AssemblyMode, FiveBar, FiveBarGeometry, RootSign, WorkingMode};

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name for outputs.
    pub name: String,
    /// Must be `"fivebar"`.
    pub robot: String,
    /// The model the controller and the estimator believe.
    pub model: RobotSection,
    pub plant: PlantSection,
    pub camera: CameraSection,
    pub measurement: MeasurementSection,
    pub controller: ControllerSection,
    pub run: RunSection,
    /// Optional: the real-time loop's age bounds (every robot's `[supervision]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supervision: Option<SupervisionSection>,
    /// Optional: the edge detector's settings (every robot's `[estimator.detector]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<scenario::EstimatorSection>,
    /// The file it came from (for error messages); not a key.
    #[serde(skip)]
    pub origin: PathBuf,
}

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

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Assembly {
    Below,
    Above,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Initial end-effector position (the plant starts at its true robot's IK of it).
    pub start_m: [f64; 2],
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per control period.
    pub substeps: u32,
    /// The plant's true geometry, if it differs from the model.
    pub true_geometry: Option<GeometrySection>,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LawName {
    Direction,
    Line,
    /// The line features servoed through the joints.
    #[serde(rename = "line-joint")]
    LineJoint,
}

/// Where the desired features come from.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DesiredSource {
    /// The model's leg lines at the target.
    Model,
    /// The lines measured in an image taken at the target ("teach by showing").
    Image,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    pub law: LawName,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub max_joint_speed_rad_s: f64,
    pub desired: DesiredSource,
    /// Optional, `line-joint` only (default `true`): aim at sub-goals along
    /// the joint-space segment while far from the target's joints; `false`
    /// servoes on the target's lines from the first tick (the law as
    /// written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sub_goals: Option<bool>,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    pub target_m: [f64; 2],
    pub duration_s: f64,
    /// Final position error under which the run counts as converged.
    pub tolerance_m: f64,
    /// Seed of every random choice (image noise, later).
    pub seed: u64,
}

impl RobotSection {
    pub fn geometry(&self) -> FiveBarGeometry {
        FiveBarGeometry {
            base_m: self.base_m.map(|p| Vector2::new(p[0], p[1])),
            proximal_m: self.proximal_m,
            distal_m: self.distal_m,
            leg_radius_m: self.leg_radius_m,
        }
    }

    pub fn working_mode(&self) -> WorkingMode {
        WorkingMode(self.working_mode.map(|s| match s {
            Sign::Plus => RootSign::Plus,
            Sign::Minus => RootSign::Minus,
        }))
    }

    pub fn assembly_mode(&self) -> AssemblyMode {
        match self.assembly_mode {
            Assembly::Below => AssemblyMode::Below,
            Assembly::Above => AssemblyMode::Above,
        }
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

    /// The calibrated camera. Valid after `validate`.
    pub fn camera_model(&self) -> Result<CameraModel, GeometryError> {
        self.camera.calibrated()
    }

    /// The true camera: the calibrated one unless `camera.true_pose` is set.
    pub fn true_camera(&self) -> Result<CameraModel, GeometryError> {
        self.camera.actual()
    }

    pub fn start(&self) -> Vector2<f64> {
        Vector2::from(self.plant.start_m)
    }

    pub fn target(&self) -> Vector2<f64> {
        Vector2::from(self.run.target_m)
    }

    pub fn noise(&self) -> NoiseModel {
        self.measurement.noise.into()
    }

    /// Number of control ticks in the run.
    pub fn ticks(&self) -> u64 {
        (self.run.duration_s / self.controller.period_s).round() as u64
    }
}

#[cfg(test)]
mod tests;
