//! The Delta's scenario schema (`robot = "delta"`): its geometry and modes,
//! start, laws and target; the `[camera]` and `[measurement]` tables are
//! every robot's (`scenario`). Field names carry their units. Read and
//! checked in [`super::validate`].
//!
//! Knows nothing of the stages: it turns text into validated parameters.

use std::path::PathBuf;

use kinematics::{CameraModel, GeometryError, NoiseModel};
use nalgebra::Vector3;
use serde::Deserialize;

use scenario::{CameraSection, MeasurementSection, SupervisionSection};

use super::model::{AssemblyMode, Delta, DeltaGeometry, ElbowMode, ARMS};

/// A whole Delta scenario file.
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct DeltaScenario {
    /// A short name for outputs.
    pub name: String,
    /// Must be `"delta"`.
    pub robot: String,
    /// The robot the controller and the estimator believe.
    pub model: DeltaModelSection,
    pub plant: DeltaPlantSection,
    pub camera: CameraSection,
    pub measurement: MeasurementSection,
    pub controller: DeltaControllerSection,
    pub run: DeltaRunSection,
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

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Assembly {
    Below,
    Above,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeltaPlantSection {
    /// Initial platform point (the plant starts at its true robot's IK of it).
    pub start_m: [f64; 3],
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per control period.
    pub substeps: u32,
    /// The plant's true geometry, if it differs from the model (calibration error).
    pub true_geometry: Option<DeltaGeometrySection>,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DeltaLawName {
    Direction,
    Line,
    /// The line features servoed through the joints.
    #[serde(rename = "line-joint")]
    LineJoint,
}

/// Where the desired features come from.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DeltaDesired {
    /// The model's forearm lines at the target.
    Model,
    /// The lines measured in an image taken at the target ("teach by showing").
    Image,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeltaControllerSection {
    pub law: DeltaLawName,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub max_joint_speed_rad_s: f64,
    pub desired: DeltaDesired,
    /// Optional, `line-joint` only (default `true`): aim at sub-goals along
    /// the joint-space segment while far from the target's joints; `false`
    /// servoes on the target's lines from the first tick (the law as
    /// written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sub_goals: Option<bool>,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeltaRunSection {
    /// The platform point to reach.
    pub target_m: [f64; 3],
    pub duration_s: f64,
    /// Final position error under which the run counts as converged.
    pub tolerance_m: f64,
    /// Seed of every random choice (image noise).
    pub seed: u64,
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
        match self.model.assembly_mode {
            Assembly::Below => AssemblyMode::Below,
            Assembly::Above => AssemblyMode::Above,
        }
    }

    /// The calibrated camera. Valid after `validate`.
    pub fn camera_model(&self) -> Result<CameraModel, GeometryError> {
        self.camera.calibrated()
    }

    /// The true camera: the calibrated one unless `camera.true_pose` is set.
    pub fn true_camera(&self) -> Result<CameraModel, GeometryError> {
        self.camera.actual()
    }

    pub fn start(&self) -> Vector3<f64> {
        Vector3::from(self.plant.start_m)
    }

    pub fn target(&self) -> Vector3<f64> {
        Vector3::from(self.run.target_m)
    }

    pub fn noise(&self) -> NoiseModel {
        self.measurement.noise.into()
    }

    /// Number of control ticks in the run.
    pub fn ticks(&self) -> u64 {
        (self.run.duration_s / self.controller.period_s).round() as u64
    }
}
