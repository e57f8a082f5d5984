//! Range checks that the types cannot express, for every robot's schema.
//! Each error names the file, the key and the value.

use std::fmt::Display;
use std::path::Path;

use crate::error::ScenarioError;
use crate::model::{CameraSection, IntrinsicsSection, PoseSection, SupervisionSection};

/// Builds the errors of one file (shared by every robot's schema).
pub struct Checker<'a> {
    pub origin: &'a Path,
}

impl Checker<'_> {
    pub fn fail(&self, key: &str, value: impl Display, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.origin.to_path_buf(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// `lo < v ≤ hi` (or `lo ≤ v` with `inclusive_lo`), finite.
    pub fn range(&self, key: &str, v: f64, lo: f64, hi: f64, inclusive_lo: bool) -> Result<(), ScenarioError> {
        let ok = v.is_finite() && v <= hi && if inclusive_lo { v >= lo } else { v > lo };
        if ok {
            Ok(())
        } else {
            let bracket = if inclusive_lo { "[" } else { "(" };
            Err(self.fail(key, v, format!("must be a finite number in {bracket}{lo}, {hi}]")))
        }
    }

    pub fn finite(&self, key: &str, values: &[f64]) -> Result<(), ScenarioError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.fail(key, v, "must be finite")),
            None => Ok(()),
        }
    }

    /// The scenario's `name` and `robot` keys: `robot` must be `expected`
    /// (the schema being read), `name` not empty.
    pub fn names(&self, name: &str, robot: &str, expected: &str) -> Result<(), ScenarioError> {
        if robot != expected {
            let reason = format!("this is a {expected} scenario: robot must be \"{expected}\"");
            return Err(self.fail("robot", format!("\"{robot}\""), reason));
        }
        if name.trim().is_empty() {
            return Err(self.fail("name", "\"\"", "must not be empty"));
        }
        Ok(())
    }

    /// A plant's actuators: `plant.<speed_key>` (its joints' speed limit,
    /// `max_joint_speed_rad_s` for revolute joints), `plant.actuator_lag_s`,
    /// `plant.substeps`.
    pub fn actuators(
        &self,
        speed_key: &str,
        max_joint_speed_rad_s: f64,
        actuator_lag_s: f64,
        substeps: u32,
    ) -> Result<(), ScenarioError> {
        self.range(&format!("plant.{speed_key}"), max_joint_speed_rad_s, 0.0, 1e3, false)?;
        self.range("plant.actuator_lag_s", actuator_lag_s, 0.0, 10.0, true)?;
        if !(1..=1000).contains(&substeps) {
            return Err(self.fail("plant.substeps", substeps, "must be in [1, 1000]"));
        }
        Ok(())
    }

    /// The controller's gain, period and speed limit, and the run's length
    /// in those periods and its position tolerance.
    pub fn control_and_run(&self, c: &ControlRun) -> Result<(), ScenarioError> {
        self.range("controller.lambda_per_s", c.lambda_per_s, 0.0, 1e4, false)?;
        self.range("controller.period_s", c.period_s, 1e-6, 1.0, true)?;
        self.range(&format!("controller.{}", c.speed_key), c.max_joint_speed_rad_s, 0.0, 1e3, false)?;
        self.range("run.duration_s", c.duration_s, 0.0, 3600.0, false)?;
        if c.duration_s < c.period_s {
            let reason = format!("is shorter than one control period ({} s)", c.period_s);
            return Err(self.fail("run.duration_s", c.duration_s, reason));
        }
        if (c.duration_s / c.period_s).round() > 1e8 {
            return Err(self.fail("run.duration_s", c.duration_s, "gives more than 1e8 control ticks"));
        }
        self.range("run.tolerance_m", c.tolerance_m, 0.0, 10.0, false)
    }

    /// Focal lengths, skew and principal point under `prefix`.
    pub fn intrinsics(&self, prefix: &str, i: &IntrinsicsSection) -> Result<(), ScenarioError> {
        self.range(&format!("{prefix}.fx_px"), i.fx_px, 0.0, 1e6, false)?;
        self.range(&format!("{prefix}.fy_px"), i.fy_px, 0.0, 1e6, false)?;
        self.range(&format!("{prefix}.skew_px"), i.skew_px, -1e6, 1e6, true)?;
        self.finite(&format!("{prefix}.principal_point_px"), &i.principal_point_px)
    }

    pub fn pose(&self, prefix: &str, p: &PoseSection) -> Result<(), ScenarioError> {
        self.finite(&format!("{prefix}.position_b_m"), &p.position_b_m)?;
        self.finite(&format!("{prefix}.x_axis_b"), &p.x_axis_b)?;
        self.finite(&format!("{prefix}.z_axis_b"), &p.z_axis_b)?;
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (nx, nz) = (norm(&p.x_axis_b), norm(&p.z_axis_b));
        if !(nz > 1e-9) {
            return Err(self.fail(&format!("{prefix}.z_axis_b"), format!("{:?}", p.z_axis_b), "must not be zero"));
        }
        if !(nx > 1e-9) {
            return Err(self.fail(&format!("{prefix}.x_axis_b"), format!("{:?}", p.x_axis_b), "must not be zero"));
        }
        let cos =
            (p.x_axis_b[0] * p.z_axis_b[0] + p.x_axis_b[1] * p.z_axis_b[1] + p.x_axis_b[2] * p.z_axis_b[2]) / (nx * nz);
        if cos.abs() > 1e-6 {
            return Err(self.fail(
                &format!("{prefix}.x_axis_b"),
                format!("{:?}", p.x_axis_b),
                format!("must be orthogonal to the optical axis z_axis_b (cos = {cos:.3e})"),
            ));
        }
        Ok(())
    }

    /// The `[camera]` table: sizes, intrinsics, poses, render settings.
    pub fn camera(&self, cam: &CameraSection) -> Result<(), ScenarioError> {
        let c = self;
        for (key, v) in [("camera.width_px", cam.width_px), ("camera.height_px", cam.height_px)] {
            if !(16..=16384).contains(&v) {
                return Err(c.fail(key, v, "must be in [16, 16384]"));
            }
        }
        c.intrinsics("camera", &cam.section_intrinsics())?;
        if let Some(t) = &cam.true_intrinsics {
            c.intrinsics("camera.true_intrinsics", t)?;
        }
        c.pose("camera.pose", &cam.pose)?;
        if !(1..=16).contains(&cam.render.samples_per_axis) {
            return Err(c.fail("camera.render.samples_per_axis", cam.render.samples_per_axis, "must be in [1, 16]"));
        }
        c.range("camera.render.noise_sigma_grey", cam.render.noise_sigma_grey, 0.0, 128.0, true)?;
        if let Some(f) = cam.frame_rate_hz {
            c.range("camera.frame_rate_hz", f, 0.0, 100_000.0, false)?;
        }
        if let Some(p) = &cam.true_pose {
            c.pose("camera.true_pose", p)?;
        }
        Ok(())
    }
}

/// The longest age bound `[supervision]` accepts (ms).
pub const MAX_AGE_BOUND_MS: f64 = 10_000.0;

/// The most restarts `supervision.restarts` accepts in one run.
pub const MAX_RESTARTS: u32 = 1000;

impl Checker<'_> {
    /// `[supervision]`: each bound given is in (0, 10 s].
    pub fn supervision(&self, s: &Option<SupervisionSection>) -> Result<(), ScenarioError> {
        let Some(s) = s else { return Ok(()) };
        for (key, v) in [
            ("supervision.max_lines_age_ms", s.max_lines_age_ms),
            ("supervision.max_state_age_ms", s.max_state_age_ms),
            ("supervision.command_timeout_ms", s.command_timeout_ms),
            ("supervision.hang_timeout_ms", s.hang_timeout_ms),
        ] {
            if let Some(v) = v {
                self.range(key, v, 0.0, MAX_AGE_BOUND_MS, false)?;
            }
        }
        if let Some(n) = s.restarts {
            self.range("supervision.restarts", f64::from(n), 0.0, f64::from(MAX_RESTARTS), true)?;
        }
        Ok(())
    }
}

/// The keys of `[controller]` and `[run]` every robot's schema has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlRun {
    pub lambda_per_s: f64,
    pub period_s: f64,
    /// The joints' speed limit and its key (`max_joint_speed_rad_s` for
    /// revolute joints).
    pub max_joint_speed_rad_s: f64,
    pub speed_key: &'static str,
    pub duration_s: f64,
    pub tolerance_m: f64,
}
