//! Checking a Delta scenario beyond every robot's keys
//! ([`ScenarioFile::validate`](crate::scenario_common::ScenarioFile::validate)):
//! the geometry, the start and the target reachable and off the Type 1 and
//! Type 2 singularities, and the camera: every forearm wholly in the image,
//! in front of the camera, at the start and at the target. Each error names the file, the key and the value.

use nalgebra::Vector3;
use scenario::validate::Checker;
use scenario::ScenarioError;

use super::model::{Delta, ARMS};
use super::schema::{DeltaGeometrySection, DeltaScenario};
use crate::scenario_common::{GeometryKeys, Schema};

impl Schema for DeltaScenario {
    const ROBOT: &'static str = "delta";

    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let (p, run) = (&self.plant, &self.run);
        let camera = self.checked_cameras(c)?;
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
}

impl DeltaScenario {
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

impl GeometryKeys for DeltaGeometrySection {
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError> {
        for (key, v) in [
            ("base_radius_m", self.base_radius_m),
            ("platform_radius_m", self.platform_radius_m),
            ("upper_arm_m", self.upper_arm_m),
            ("forearm_m", self.forearm_m),
        ] {
            c.range(&format!("{prefix}.{key}"), v, 0.0, 100.0, false)?;
        }
        c.range(&format!("{prefix}.forearm_radius_m"), self.forearm_radius_m, 0.0, 1.0, false)?;
        c.finite(&format!("{prefix}.arm_angles_deg"), &self.arm_angles_deg)?;
        for i in 0..ARMS {
            let apart = (self.arm_angles_deg[i] - self.arm_angles_deg[(i + 1) % ARMS]).rem_euclid(360.0);
            if !(apart > 1e-6 && apart < 360.0 - 1e-6) {
                let value = format!("{:?}", self.arm_angles_deg);
                return Err(c.fail(&format!("{prefix}.arm_angles_deg"), value, "the three arms' azimuths must differ"));
            }
        }
        self.geometry().validate().map_err(|e| c.fail(prefix, "", e.to_string()))
    }
}
