//! A robot's scenario file ([`ScenarioFile`]): the robot's own `[model]`,
//! `[plant]`, `[controller]` and `[run]` tables around every robot's `name`,
//! `robot`, `[camera]`, `[measurement]`, `[supervision]` and `[estimator]`.
//! Written here once: reading and checking the file (the keys every robot
//! has, then the robot's own checks, [`Schema`]), and the [`Settings`] and
//! [`Common`] sections it gives. The generic code reads a robot's tables
//! through [`ModelKeys`], [`PlantKeys`], [`ControllerKeys`] and
//! [`RunKeys`] (the last three implemented here for `scenario`'s
//! point-start tables) and checks its geometry through [`GeometryKeys`].

use std::path::{Path, PathBuf};

use kinematics::{CameraModel, GeometryError, NoiseModel};
use scenario::validate::{Checker, ControlRun};
use scenario::{
    CameraSection, ControllerSection, EstimatorSection, MeasurementSection, PlantSection, RunSection, ScenarioError,
    SupervisionSection,
};
use serde::{Deserialize, Serialize};

use crate::run::MAX_COORDS;
use crate::settings::{Common, Settings, Supervision};

/// A whole scenario file of a robot whose `[model]`, `[plant]`,
/// `[controller]` and `[run]` tables are `M`, `P`, `C` and `R`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile<M, P, C, R> {
    /// A short name for outputs.
    pub name: String,
    /// Must be the robot's name ([`Schema::ROBOT`]).
    pub robot: String,
    /// The robot the controller and the estimator believe.
    pub model: M,
    pub plant: P,
    pub camera: CameraSection,
    pub measurement: MeasurementSection,
    pub controller: C,
    pub run: R,
    /// Optional: the real-time loop's age bounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supervision: Option<SupervisionSection>,
    /// Optional: the edge detector's settings (`[estimator.detector]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorSection>,
    /// The file it came from (for error messages); not a key.
    #[serde(skip)]
    pub origin: PathBuf,
}

/// The keys of `[plant]` every robot has, as one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantCommon {
    /// The start in the robot's pose coordinates (`Robot::POSE` order, zeros after).
    pub start: [f64; MAX_COORDS],
    pub max_joint_speed_rad_s: f64,
    pub actuator_lag_s: f64,
    pub substeps: u32,
}

/// The keys of `[controller]` every robot has, as one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlCommon {
    /// The control law's name.
    pub law: &'static str,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub max_joint_speed_rad_s: f64,
}

/// The keys of `[run]` every robot has, as one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunCommon {
    /// The target in the robot's pose coordinates (`Robot::POSE` order, zeros after).
    pub target: [f64; MAX_COORDS],
    pub duration_s: f64,
    pub tolerance_m: f64,
    /// The orientation tolerance, for a robot with an orientation.
    pub tolerance_rad: Option<f64>,
}

/// A robot's geometry table: `[model]`'s geometry keys or
/// `[plant.true_geometry]`.
pub trait GeometryKeys {
    /// `Err` naming the key (under `prefix`) whose value makes no robot.
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError>;
}

/// A robot's `[model]` table.
pub trait ModelKeys {
    type Geometry: GeometryKeys;
    /// Its geometry keys, as `[plant.true_geometry]` writes them.
    fn geometry_keys(&self) -> Self::Geometry;
}

/// A robot's `[plant]` table.
pub trait PlantKeys {
    type Geometry: GeometryKeys;
    fn keys(&self) -> PlantCommon;
    /// The true robot's geometry, where it differs from the model's.
    fn true_geometry(&self) -> Option<&Self::Geometry>;
    /// `Err` naming the start's key where one of its numbers is not finite.
    fn check_start(&self, c: &Checker<'_>) -> Result<(), ScenarioError>;
}

/// A robot's `[controller]` table.
pub trait ControllerKeys {
    fn keys(&self) -> ControlCommon;
    /// `Err` naming a key of this table that does not apply as set (a
    /// `line-joint`-only key under another law): none by default.
    fn check(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let _ = c;
        Ok(())
    }
}

/// `Err` when `sub_goals` is set for a law other than `line-joint`, the
/// only one it applies to.
pub fn check_sub_goals(c: &Checker<'_>, sub_goals: Option<bool>, law: scenario::LawName) -> Result<(), ScenarioError> {
    match sub_goals {
        Some(v) if law != scenario::LawName::LineJoint => Err(c.fail(
            "controller.sub_goals",
            v,
            format!("applies to the line-joint law only, not \"{}\"", law.name()),
        )),
        _ => Ok(()),
    }
}

/// A robot's `[run]` table.
pub trait RunKeys {
    fn keys(&self) -> RunCommon;
    /// The run's duration (s), for the overrides.
    fn duration_s_mut(&mut self) -> &mut f64;
    /// `Err` naming the key where the target (or a tolerance only this
    /// robot has) is out of range.
    fn check_target(&self, c: &Checker<'_>) -> Result<(), ScenarioError>;
}

/// What a robot checks of its whole scenario; [`ScenarioFile::validate`]
/// checks every table first, in file order.
pub trait Schema {
    /// The `robot` key's value.
    const ROBOT: &'static str;
    /// The key of the joints' speed limit in `[plant]` and `[controller]`.
    const SPEED_KEY: &'static str = "max_joint_speed_rad_s";
    /// What needs the whole scenario (the start and the target reachable,
    /// off the singularities, the legs in view), after every table's ranges.
    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError>;
}

/// The first coordinates `v`, zeros after.
pub fn padded(v: &[f64]) -> [f64; MAX_COORDS] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

impl<S: AsRef<[f64]>, G: GeometryKeys> PlantKeys for PlantSection<S, G> {
    type Geometry = G;

    fn keys(&self) -> PlantCommon {
        PlantCommon {
            start: padded(self.start_m.as_ref()),
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
            actuator_lag_s: self.actuator_lag_s,
            substeps: self.substeps,
        }
    }

    fn true_geometry(&self) -> Option<&G> {
        self.true_geometry.as_ref()
    }

    fn check_start(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.finite("plant.start_m", self.start_m.as_ref())
    }
}

impl ControllerKeys for ControllerSection {
    fn keys(&self) -> ControlCommon {
        ControlCommon {
            law: self.law.name(),
            lambda_per_s: self.lambda_per_s,
            period_s: self.period_s,
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
        }
    }

    fn check(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        check_sub_goals(c, self.sub_goals, self.law)
    }
}

impl<T: AsRef<[f64]>> RunKeys for RunSection<T> {
    fn keys(&self) -> RunCommon {
        RunCommon {
            target: padded(self.target_m.as_ref()),
            duration_s: self.duration_s,
            tolerance_m: self.tolerance_m,
            tolerance_rad: None,
        }
    }

    fn duration_s_mut(&mut self) -> &mut f64 {
        &mut self.duration_s
    }

    fn check_target(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        c.finite("run.target_m", self.target_m.as_ref())
    }
}

impl<M, P, C, R> ScenarioFile<M, P, C, R> {
    /// The calibrated camera. Valid after `validate`.
    pub fn camera_model(&self) -> Result<CameraModel, GeometryError> {
        self.camera.calibrated()
    }

    /// The true camera: the calibrated one unless `camera.true_pose` is set.
    pub fn true_camera(&self) -> Result<CameraModel, GeometryError> {
        self.camera.actual()
    }

    pub fn noise(&self) -> NoiseModel {
        self.measurement.noise.into()
    }

    /// The calibrated camera, `Err` naming `camera.pose` or
    /// `camera.true_pose` where either makes none.
    pub fn checked_cameras(&self, c: &Checker<'_>) -> Result<CameraModel, ScenarioError> {
        let camera = self.camera_model().map_err(|e| c.fail("camera.pose", "", e.to_string()))?;
        self.true_camera().map_err(|e| c.fail("camera.true_pose", "", e.to_string()))?;
        Ok(camera)
    }
}

impl<M, P: PlantKeys, C: ControllerKeys, R: RunKeys> ScenarioFile<M, P, C, R> {
    /// Number of control ticks in the run.
    pub fn ticks(&self) -> u64 {
        (self.run.keys().duration_s / self.controller.keys().period_s).round() as u64
    }

    /// The settings every robot's scenario has; `[supervision]`'s missing
    /// keys from `supervision` (the robot's defaults).
    pub fn settings(&self, supervision: Supervision) -> Settings<'_> {
        let (ctl, run) = (self.controller.keys(), self.run.keys());
        Settings {
            name: &self.name,
            origin: &self.origin,
            noise: self.noise(),
            law: ctl.law,
            period_s: ctl.period_s,
            duration_s: run.duration_s,
            max_joint_speed_rad_s: ctl.max_joint_speed_rad_s,
            intrinsics: self.camera.intrinsics(),
            c_from_b: self.camera.calibrated().ok().map(|c| c.c_from_b),
            supervision: Supervision::resolve(&self.supervision, supervision),
            frame_rate_hz: self.camera.frame_rate_hz,
            readout: self.camera.render.readout.into(),
            lambda_per_s: ctl.lambda_per_s,
            tolerance_m: run.tolerance_m,
            tolerance_rad: run.tolerance_rad,
            start: self.plant.keys().start,
            target: run.target,
        }
    }

    /// The sections the generic overrides change.
    pub fn common(&mut self) -> Common<'_> {
        Common {
            origin: &mut self.origin,
            camera: &mut self.camera,
            measurement: &mut self.measurement,
            duration_s: self.run.duration_s_mut(),
        }
    }
}

/// What the generic code reads and sets of any robot's scenario.
pub trait Sections {
    /// What every robot's scenario says, `[supervision]`'s missing keys from `supervision`.
    fn settings(&self, supervision: Supervision) -> Settings<'_>;
    /// The common sections, for the generic overrides.
    fn common(&mut self) -> Common<'_>;
    /// Checks every value.
    fn validate(&self) -> Result<(), ScenarioError>;
}

impl<M, P, C, R> Sections for ScenarioFile<M, P, C, R>
where
    M: ModelKeys,
    P: PlantKeys,
    C: ControllerKeys,
    R: RunKeys,
    Self: Schema + serde::de::DeserializeOwned,
{
    fn settings(&self, supervision: Supervision) -> Settings<'_> {
        ScenarioFile::settings(self, supervision)
    }

    fn common(&mut self) -> Common<'_> {
        ScenarioFile::common(self)
    }

    fn validate(&self) -> Result<(), ScenarioError> {
        ScenarioFile::validate(self)
    }
}

impl<M, P, C, R> ScenarioFile<M, P, C, R>
where
    M: ModelKeys,
    P: PlantKeys,
    C: ControllerKeys,
    R: RunKeys,
    Self: Schema + serde::de::DeserializeOwned,
{
    /// Read, parse and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and validate scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let mut s: Self = scenario::from_toml(text, origin)?;
        s.origin = origin.to_path_buf();
        s.validate()?;
        Ok(s)
    }

    /// Check every value; called by `load`/`parse`, and again after
    /// overrides. Each error names the file, the key and the value.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        c.names(&self.name, &self.robot, Self::ROBOT)?;
        self.model.geometry_keys().check(&c, "model")?;
        if let Some(g) = self.plant.true_geometry() {
            g.check(&c, "plant.true_geometry")?;
        }
        let plant = self.plant.keys();
        self.plant.check_start(&c)?;
        c.actuators(Self::SPEED_KEY, plant.max_joint_speed_rad_s, plant.actuator_lag_s, plant.substeps)?;
        c.camera(&self.camera)?;
        c.supervision(&self.supervision)?;
        c.estimator(&self.estimator)?;
        let (ctl, run) = (self.controller.keys(), self.run.keys());
        c.control_and_run(&ControlRun {
            lambda_per_s: ctl.lambda_per_s,
            period_s: ctl.period_s,
            max_joint_speed_rad_s: ctl.max_joint_speed_rad_s,
            speed_key: Self::SPEED_KEY,
            duration_s: run.duration_s,
            tolerance_m: run.tolerance_m,
        })?;
        self.controller.check(&c)?;
        self.run.check_target(&c)?;
        self.check_robot(&c)
    }
}

#[cfg(test)]
#[path = "scenario_common_tests.rs"]
mod tests;
