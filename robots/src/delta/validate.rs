//! Reading and checking a Delta scenario: parse strictly, then every range
//! the types cannot express, the geometry, the start and the target
//! reachable and off the Type 1 and Type 2 singularities, and the camera:
//! every forearm wholly in the image, in front of the camera, at the start
//! and at the target. Each error names the file, the key and the value.

use std::path::Path;

use nalgebra::Vector3;
use scenario::validate::{Checker, ControlRun};
use scenario::ScenarioError;

use super::model::{Delta, ARMS};
use super::schema::{DeltaGeometrySection, DeltaScenario};

impl DeltaScenario {
    /// Read, parse and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and validate scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let mut s: DeltaScenario = scenario::from_toml(text, origin)?;
        s.origin = origin.to_path_buf();
        s.validate()?;
        Ok(s)
    }

    /// Check every value; called by `load`/`parse`, and again after overrides.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        c.names(&self.name, &self.robot, "delta")?;
        check_geometry(&c, "model", &self.model.geometry_section())?;
        if let Some(g) = &self.plant.true_geometry {
            check_geometry(&c, "plant.true_geometry", g)?;
        }
        let p = &self.plant;
        c.finite("plant.start_m", &p.start_m)?;
        c.actuators(p.max_joint_speed_rad_s, p.actuator_lag_s, p.substeps)?;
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

        let camera = self.camera_model().map_err(|e| c.fail("camera.pose", "", e.to_string()))?;
        self.true_camera().map_err(|e| c.fail("camera.true_pose", "", e.to_string()))?;
        let start = self.start();
        for (robot, who) in [(self.true_robot(), "the plant's robot"), (self.model_robot(), "the model")] {
            self.assemblable(&robot, &start).map_err(|e| {
                c.fail("plant.start_m", format!("{:?}", p.start_m), format!("not reachable by {who}: {e}"))
            })?;
        }
        let model = self.model_robot();
        let target = self.target();
        self.assemblable(&model, &target)
            .map_err(|e| c.fail("run.target_m", format!("{:?}", run.target_m), format!("not reachable: {e}")))?;
        model
            .forward_jacobian_at(&target, &model.ik(&target).map_err(|e| c.fail("run.target_m", "", e.to_string()))?)
            .map_err(|e| {
                c.fail(
                    "run.target_m",
                    format!("{:?}", run.target_m),
                    format!("lies on a singularity of the robot: {e}"),
                )
            })?;
        // the camera must see every forearm, whole, at the start and at the target
        for (key, point, what) in [("plant.start_m", start, "the start"), ("run.target_m", target, "the target")] {
            let theta = model.ik(&point).map_err(|e| c.fail(key, "", e.to_string()))?;
            let segments = model.segments_b(&point, &theta).map_err(|e| c.fail(key, "", e.to_string()))?;
            for (i, [_, (b, end)]) in segments.iter().enumerate() {
                for (end_name, q) in [("elbow", b), ("platform end", end)] {
                    let seen = camera.project_b(q).is_ok_and(|px| camera.intrinsics.contains(&px));
                    if !seen {
                        let reason = format!(
                            "forearm {} is out of view at {what} ({key} = {:?}): its {end_name} at {:?} m is not in the image",
                            i + 1,
                            point.as_slice(),
                            q.as_slice()
                        );
                        return Err(c.fail("camera.pose", format!("{:?}", self.camera.pose.position_b_m), reason));
                    }
                }
            }
        }
        Ok(())
    }

    /// `Ok` when `robot` reaches `p` in the scenario's working modes and its
    /// forward kinematics in the scenario's assembly mode gives `p` back.
    fn assemblable(&self, robot: &Delta, p: &Vector3<f64>) -> Result<(), String> {
        let theta = robot.ik(p).map_err(|e| e.to_string())?;
        let back = robot.fk(&theta, self.assembly()).map_err(|e| e.to_string())?;
        if (back - p).norm() > 1e-9 {
            let mode = self.assembly().name();
            return Err(format!("the platform would be there in the other assembly mode, not \"{mode}\""));
        }
        Ok(())
    }
}

fn check_geometry(c: &Checker<'_>, prefix: &str, g: &DeltaGeometrySection) -> Result<(), ScenarioError> {
    for (key, v) in [
        ("base_radius_m", g.base_radius_m),
        ("platform_radius_m", g.platform_radius_m),
        ("upper_arm_m", g.upper_arm_m),
        ("forearm_m", g.forearm_m),
    ] {
        c.range(&format!("{prefix}.{key}"), v, 0.0, 100.0, false)?;
    }
    c.range(&format!("{prefix}.forearm_radius_m"), g.forearm_radius_m, 0.0, 1.0, false)?;
    c.finite(&format!("{prefix}.arm_angles_deg"), &g.arm_angles_deg)?;
    for i in 0..ARMS {
        let apart = (g.arm_angles_deg[i] - g.arm_angles_deg[(i + 1) % ARMS]).rem_euclid(360.0);
        if !(apart > 1e-6 && apart < 360.0 - 1e-6) {
            let value = format!("{:?}", g.arm_angles_deg);
            return Err(c.fail(&format!("{prefix}.arm_angles_deg"), value, "the three arms' azimuths must differ"));
        }
    }
    g.geometry().validate().map_err(|e| c.fail(prefix, "", e.to_string()))
}
