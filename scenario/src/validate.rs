//! Range checks that the types cannot express. Each error names the key.

use std::fmt::Display;
use std::path::Path;

use crate::error::ScenarioError;
use crate::model::{CameraSection, GeometrySection, PoseSection, RobotSection, Scenario};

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

    fn geometry(
        &self,
        prefix: &str,
        base: &[[f64; 2]; 2],
        l1: &[f64; 2],
        l2: &[f64; 2],
        r: f64,
    ) -> Result<(), ScenarioError> {
        self.finite(&format!("{prefix}.base_m"), &[base[0][0], base[0][1], base[1][0], base[1][1]])?;
        for (i, v) in l1.iter().enumerate() {
            self.range(&format!("{prefix}.proximal_m[{i}]"), *v, 0.0, 100.0, false)?;
        }
        for (i, v) in l2.iter().enumerate() {
            self.range(&format!("{prefix}.distal_m[{i}]"), *v, 0.0, 100.0, false)?;
        }
        self.range(&format!("{prefix}.leg_radius_m"), r, 0.0, 1.0, false)?;
        let gap = ((base[1][0] - base[0][0]).powi(2) + (base[1][1] - base[0][1]).powi(2)).sqrt();
        if !(gap > 0.0) {
            return Err(self.fail(&format!("{prefix}.base_m"), format!("{base:?}"), "the two base points must differ"));
        }
        Ok(())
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
        c.range("camera.fx_px", cam.fx_px, 0.0, 1e6, false)?;
        c.range("camera.fy_px", cam.fy_px, 0.0, 1e6, false)?;
        c.range("camera.skew_px", cam.skew_px, -1e6, 1e6, true)?;
        c.finite("camera.principal_point_px", &cam.principal_point_px)?;
        c.pose("camera.pose", &cam.pose)?;
        if !(1..=16).contains(&cam.render.samples_per_axis) {
            return Err(c.fail("camera.render.samples_per_axis", cam.render.samples_per_axis, "must be in [1, 16]"));
        }
        c.range("camera.render.noise_sigma_grey", cam.render.noise_sigma_grey, 0.0, 128.0, true)?;
        if let Some(p) = &cam.true_pose {
            c.pose("camera.true_pose", p)?;
        }
        Ok(())
    }
}

impl Scenario {
    /// Check every value; called by `load`/`parse`, and again after overrides.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        if self.robot != "fivebar" {
            return Err(c.fail("robot", format!("\"{}\"", self.robot), "unknown robot (known: \"fivebar\")"));
        }
        if self.name.trim().is_empty() {
            return Err(c.fail("name", "\"\"", "must not be empty"));
        }
        let RobotSection { base_m, proximal_m, distal_m, leg_radius_m, .. } = &self.model;
        c.geometry("model", base_m, proximal_m, distal_m, *leg_radius_m)?;
        if let Some(GeometrySection { base_m, proximal_m, distal_m, leg_radius_m }) = &self.plant.true_geometry {
            c.geometry("plant.true_geometry", base_m, proximal_m, distal_m, *leg_radius_m)?;
        }
        c.finite("plant.start_m", &self.plant.start_m)?;
        c.range("plant.max_joint_speed_rad_s", self.plant.max_joint_speed_rad_s, 0.0, 1e3, false)?;
        c.range("plant.actuator_lag_s", self.plant.actuator_lag_s, 0.0, 10.0, true)?;
        if !(1..=1000).contains(&self.plant.substeps) {
            return Err(c.fail("plant.substeps", self.plant.substeps, "must be in [1, 1000]"));
        }

        c.camera(&self.camera)?;

        let ctl = &self.controller;
        c.range("controller.lambda_per_s", ctl.lambda_per_s, 0.0, 1e4, false)?;
        c.range("controller.period_s", ctl.period_s, 1e-6, 1.0, true)?;
        c.range("controller.max_joint_speed_rad_s", ctl.max_joint_speed_rad_s, 0.0, 1e3, false)?;

        let run = &self.run;
        c.range("run.duration_s", run.duration_s, 0.0, 3600.0, false)?;
        if run.duration_s < ctl.period_s {
            return Err(c.fail(
                "run.duration_s",
                run.duration_s,
                format!("is shorter than one control period ({} s)", ctl.period_s),
            ));
        }
        if self.ticks() > 100_000_000 {
            return Err(c.fail("run.duration_s", run.duration_s, "gives more than 1e8 control ticks"));
        }
        c.range("run.tolerance_m", run.tolerance_m, 0.0, 10.0, false)?;
        c.finite("run.target_m", &run.target_m)?;

        // Reachability, before anything moves: the start for the plant's
        // true robot and for the model, the target for the model.
        let start = self.start();
        for (robot, who) in [(self.true_robot(), "the plant's robot"), (self.model_robot(), "the model")] {
            robot.ik(&start).map_err(|e| {
                c.fail("plant.start_m", format!("{:?}", self.plant.start_m), format!("not reachable by {who}: {e}"))
            })?;
        }
        let model = self.model_robot();
        let q_target = model
            .ik(&self.target())
            .map_err(|e| c.fail("run.target_m", format!("{:?}", run.target_m), format!("not reachable: {e}")))?;
        model.inverse_jacobian(&q_target, &self.target()).map_err(|e| {
            c.fail("run.target_m", format!("{:?}", run.target_m), format!("lies on a singularity of the robot: {e}"))
        })?;
        self.camera_model().map_err(|e| c.fail("camera.pose", "", e.to_string()))?;
        self.true_camera().map_err(|e| c.fail("camera.true_pose", "", e.to_string()))?;
        Ok(())
    }
}
