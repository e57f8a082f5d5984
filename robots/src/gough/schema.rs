//! The Gough–Stewart platform's scenario (`robot = "gough"`): its
//! `[model]`, `[plant]`, `[controller]` and `[run]` tables, the rest every
//! robot's ([`ScenarioFile`]). Field names carry their units; the joints are
//! leg lengths, so their speeds are `m/s`. Poses are a position and a
//! rotation vector (`*_rotation_rad`: axis × angle).
//!
//! Checked beyond the ranges ([`Schema`]): the observed legs, the start and
//! the target inside the stroke (the error names the leg and its length),
//! in the model's assembly mode, off a Type 2 singularity, and every leg's
//! fitted stretch inside the image.

use scenario::validate::Checker;
use scenario::{LawName, ScenarioError};
use serde::{Deserialize, Serialize};

use super::estimate::FIT_WINDOW;
use super::model::{Gough, GoughGeometry, Pose, LEGS};
use crate::scenario_common::{
    ControlCommon, ControllerKeys, GeometryKeys, ModelKeys, PlantCommon, PlantKeys, RunCommon, RunKeys, ScenarioFile,
    Schema,
};

/// A whole Gough–Stewart scenario file.
pub type GoughScenario = ScenarioFile<GoughModelSection, GoughPlantSection, GoughControllerSection, GoughRunSection>;

/// The geometry: two circles of joints, the stroke, the legs' radius.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoughModelSection {
    /// `r_b` and the azimuths of the base joints `A_i` (plane `z = 0`).
    pub base_radius_m: f64,
    pub base_angles_deg: [f64; LEGS],
    /// `r_p` and the azimuths of the platform joints `b_i` (platform frame).
    pub platform_radius_m: f64,
    pub platform_angles_deg: [f64; LEGS],
    /// `[l_min, l_max]`: every leg's length stays inside.
    pub stroke_m: [f64; 2],
    /// The legs' radius (the observed cylinders).
    pub leg_radius_m: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoughPlantSection {
    /// The start pose: the platform's position and rotation vector.
    pub start_position_m: [f64; 3],
    pub start_rotation_rad: [f64; 3],
    /// The legs' speed limit (m/s).
    pub max_joint_speed_m_s: f64,
    pub actuator_lag_s: f64,
    pub substeps: u32,
    /// The true robot's geometry, if it differs from the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_geometry: Option<GoughModelSection>,
}

#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoughControllerSection {
    pub law: LawName,
    pub lambda_per_s: f64,
    pub period_s: f64,
    /// Saturation (m/s), keeps the direction of `q̇`.
    pub max_joint_speed_m_s: f64,
    /// The legs (1–6) whose lines the law servoes on: three or more.
    #[serde(default = "all_legs")]
    pub observed_legs: Vec<u32>,
    /// Optional, `line-joint` only: sub-goals along the joint-space segment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sub_goals: Option<bool>,
}

fn all_legs() -> Vec<u32> {
    (1..=LEGS as u32).collect()
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoughRunSection {
    pub target_position_m: [f64; 3],
    pub target_rotation_rad: [f64; 3],
    pub duration_s: f64,
    pub tolerance_m: f64,
    /// Final orientation error (angle of `R Rᵈᵀ`) under which it has converged.
    pub tolerance_rad: f64,
    pub seed: u64,
}

fn pose(position: &[f64; 3], rotation: &[f64; 3]) -> [f64; 6] {
    [position[0], position[1], position[2], rotation[0], rotation[1], rotation[2]]
}

impl GoughModelSection {
    pub fn geometry(&self) -> GoughGeometry {
        GoughGeometry::on_circles(
            (self.base_radius_m, self.base_angles_deg),
            (self.platform_radius_m, self.platform_angles_deg),
            self.stroke_m,
            self.leg_radius_m,
        )
    }
}

impl GoughScenario {
    /// The model (controller, estimator), its assembly mode that of the start.
    pub fn model_robot(&self) -> Gough {
        Gough { geometry: self.model.geometry(), home: self.start() }
    }

    /// The true robot (plant, camera).
    pub fn true_robot(&self) -> Gough {
        let g = self.plant.true_geometry.as_ref().unwrap_or(&self.model);
        Gough { geometry: g.geometry(), home: self.start() }
    }

    pub fn start(&self) -> Pose {
        Pose::from_array(pose(&self.plant.start_position_m, &self.plant.start_rotation_rad))
    }

    pub fn target(&self) -> Pose {
        Pose::from_array(pose(&self.run.target_position_m, &self.run.target_rotation_rad))
    }

    pub fn set_target(&mut self, x: [f64; 6]) {
        (self.run.target_position_m, self.run.target_rotation_rad) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
    }

    pub fn set_start(&mut self, x: [f64; 6]) {
        (self.plant.start_position_m, self.plant.start_rotation_rad) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
    }

    /// Which legs the law servoes on. Valid after `validate`.
    pub fn observed(&self) -> [bool; LEGS] {
        std::array::from_fn(|i| self.controller.observed_legs.contains(&(i as u32 + 1)))
    }
}

impl ModelKeys for GoughModelSection {
    type Geometry = Self;
    fn geometry_keys(&self) -> Self {
        *self
    }
}

impl GeometryKeys for GoughModelSection {
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError> {
        let key = |k: &str| format!("{prefix}.{k}");
        c.range(&key("base_radius_m"), self.base_radius_m, 0.0, 100.0, false)?;
        c.range(&key("platform_radius_m"), self.platform_radius_m, 0.0, 100.0, false)?;
        c.range(&key("leg_radius_m"), self.leg_radius_m, 0.0, 1.0, false)?;
        c.finite(&key("base_angles_deg"), &self.base_angles_deg)?;
        c.finite(&key("platform_angles_deg"), &self.platform_angles_deg)?;
        let [lo, hi] = self.stroke_m;
        c.range(&key("stroke_m"), lo, 0.0, 100.0, false)?;
        if !(hi > lo && hi <= 100.0) {
            return Err(c.fail(
                &key("stroke_m"),
                format!("{:?}", self.stroke_m),
                "must be [l_min, l_max] with l_min < l_max",
            ));
        }
        Ok(())
    }
}

impl PlantKeys for GoughPlantSection {
    type Geometry = GoughModelSection;
    fn keys(&self) -> PlantCommon {
        PlantCommon {
            start: crate::scenario_common::padded(&pose(&self.start_position_m, &self.start_rotation_rad)),
            max_joint_speed_rad_s: self.max_joint_speed_m_s,
            actuator_lag_s: self.actuator_lag_s,
            substeps: self.substeps,
        }
    }
    fn true_geometry(&self) -> Option<&GoughModelSection> {
        self.true_geometry.as_ref()
    }
    fn check_start(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.finite("plant.start_position_m", &self.start_position_m)?;
        c.finite("plant.start_rotation_rad", &self.start_rotation_rad)
    }
}

impl ControllerKeys for GoughControllerSection {
    fn keys(&self) -> ControlCommon {
        ControlCommon {
            law: self.law.name(),
            lambda_per_s: self.lambda_per_s,
            period_s: self.period_s,
            max_joint_speed_rad_s: self.max_joint_speed_m_s,
        }
    }

    fn check(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        crate::scenario_common::check_sub_goals(c, self.sub_goals, self.law)
    }
}

impl RunKeys for GoughRunSection {
    fn keys(&self) -> RunCommon {
        RunCommon {
            target: crate::scenario_common::padded(&pose(&self.target_position_m, &self.target_rotation_rad)),
            duration_s: self.duration_s,
            tolerance_m: self.tolerance_m,
            tolerance_rad: Some(self.tolerance_rad),
        }
    }
    fn duration_s_mut(&mut self) -> &mut f64 {
        &mut self.duration_s
    }
    fn check_target(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.range("run.tolerance_rad", self.tolerance_rad, 0.0, std::f64::consts::PI, false)?;
        c.finite("run.target_position_m", &self.target_position_m)?;
        c.finite("run.target_rotation_rad", &self.target_rotation_rad)
    }
}

/// The smallest Type 2 measure ([`Gough::type2`]) a start or target may have.
pub const MIN_TYPE2: f64 = 1e-3;

impl Schema for GoughScenario {
    const ROBOT: &'static str = "gough";
    const SPEED_KEY: &'static str = "max_joint_speed_m_s";

    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let ctl = &self.controller;
        let legs = &ctl.observed_legs;
        let distinct = legs.iter().enumerate().all(|(k, l)| !legs[..k].contains(l));
        if legs.len() < 3 || !distinct || legs.iter().any(|l| !(1..=LEGS as u32).contains(l)) {
            let reason = "must name three to six different legs, each 1 to 6";
            return Err(c.fail("controller.observed_legs", format!("{legs:?}"), reason));
        }
        let camera = self.checked_cameras(c)?;
        let (model, start, target) = (self.model_robot(), self.start(), self.target());
        let places = [
            ("plant.start_position_m", start, "the start", self.true_robot()),
            ("run.target_position_m", target, "the target", model),
        ];
        for (key, at, what, robot) in places {
            let value = format!("{:?}", at.to_array());
            let fail = |reason: String| c.fail(key, &value, reason);
            let legs = robot.ik(&at).map_err(|e| fail(e.to_string()))?;
            if let Some((i, l)) = robot.out_of_stroke(&legs.lengths_m) {
                let [lo, hi] = robot.geometry.stroke_m;
                return Err(fail(format!(
                    "at {what} leg {} would be {l:.4} m long, outside its stroke [{lo}, {hi}] m",
                    i + 1
                )));
            }
            let back =
                robot.fk(&legs.lengths_m).map_err(|e| fail(format!("{what} is not reached from the start: {e}")))?;
            if (back.p - at.p).norm() > 1e-9 || back.orientation_error_rad(&at) > 1e-9 {
                return Err(fail(format!("{what} is in another assembly mode than the start")));
            }
            let measure = robot.type2(&at).map_err(|e| fail(e.to_string()))?;
            if !(measure >= MIN_TYPE2) {
                return Err(fail(format!("{what} is on a Type 2 singularity (measure {measure:.2e} < {MIN_TYPE2})")));
            }
            for (i, b) in legs.platform_b.iter().enumerate() {
                let a = robot.geometry.base_m[i];
                for w in [FIT_WINDOW.0, FIT_WINDOW.1] {
                    let point = a + (b - a) * w;
                    if !camera.project_b(&point).is_ok_and(|px| camera.intrinsics.contains(&px)) {
                        let reason = format!(
                            "leg {} is out of view at {what}: its point {:?} m is not in the image",
                            i + 1,
                            point.as_slice()
                        );
                        return Err(c.fail("camera.pose", format!("{:?}", self.camera.pose.position_b_m), reason));
                    }
                }
            }
        }
        Ok(())
    }
}
