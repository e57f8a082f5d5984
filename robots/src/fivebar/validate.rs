//! Reading and checking a five-bar scenario: parse strictly, then every
//! range the types cannot express, the start and the target reachable, the
//! target off the singularities, the camera poses proper rotations. Each
//! error names the file, the key and the value.

use std::path::Path;

use scenario::validate::{Checker, ControlRun};
use scenario::ScenarioError;

use super::schema::{GeometrySection, RobotSection, Scenario};

impl Scenario {
    /// Read, parse and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and validate scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let mut s: Scenario = scenario::from_toml(text, origin)?;
        s.origin = origin.to_path_buf();
        s.validate()?;
        Ok(s)
    }
}

impl Scenario {
    /// Check every value; called by `load`/`parse`, and again after overrides.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        c.names(&self.name, &self.robot, "fivebar")?;
        let RobotSection { base_m, proximal_m, distal_m, leg_radius_m, .. } = &self.model;
        check_geometry(&c, "model", base_m, proximal_m, distal_m, *leg_radius_m)?;
        if let Some(GeometrySection { base_m, proximal_m, distal_m, leg_radius_m }) = &self.plant.true_geometry {
            check_geometry(&c, "plant.true_geometry", base_m, proximal_m, distal_m, *leg_radius_m)?;
        }
        c.finite("plant.start_m", &self.plant.start_m)?;
        c.actuators(self.plant.max_joint_speed_rad_s, self.plant.actuator_lag_s, self.plant.substeps)?;

        c.camera(&self.camera)?;
        c.supervision(&self.supervision)?;
        c.estimator(&self.estimator)?;

        let (ctl, run) = (&self.controller, &self.run);
        c.control_and_run(&ControlRun {
            lambda_per_s: ctl.lambda_per_s,
            period_s: ctl.period_s,
            max_joint_speed_rad_s: ctl.max_joint_speed_rad_s,
            duration_s: run.duration_s,
            tolerance_m: run.tolerance_m,
        })?;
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

fn check_geometry(
    c: &Checker<'_>,
    prefix: &str,
    base: &[[f64; 2]; 2],
    l1: &[f64; 2],
    l2: &[f64; 2],
    r: f64,
) -> Result<(), ScenarioError> {
    c.finite(&format!("{prefix}.base_m"), &[base[0][0], base[0][1], base[1][0], base[1][1]])?;
    for (i, v) in l1.iter().enumerate() {
        c.range(&format!("{prefix}.proximal_m[{i}]"), *v, 0.0, 100.0, false)?;
    }
    for (i, v) in l2.iter().enumerate() {
        c.range(&format!("{prefix}.distal_m[{i}]"), *v, 0.0, 100.0, false)?;
    }
    c.range(&format!("{prefix}.leg_radius_m"), r, 0.0, 1.0, false)?;
    let gap = ((base[1][0] - base[0][0]).powi(2) + (base[1][1] - base[0][1]).powi(2)).sqrt();
    if !(gap > 0.0) {
        return Err(c.fail(&format!("{prefix}.base_m"), format!("{base:?}"), "the two base points must differ"));
    }
    Ok(())
}
