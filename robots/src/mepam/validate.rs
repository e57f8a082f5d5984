//! Checks of a MEPaM scenario beyond every robot's keys
//! ([`ScenarioFile::validate`](crate::scenario_common::ScenarioFile::validate)):
//! the geometry, the start and the target reachable and off
//! the singularities, every rod in view. Each error names the file, the key
//! and the value.

use crate::mepam::model::{Mepam, Pose, ARMS};

use crate::mepam::schema::{MepamModelSection, MepamScenario};
use crate::scenario_common::{GeometryKeys, Schema};
use scenario::validate::Checker;
use scenario::ScenarioError;

impl Schema for MepamScenario {
    const ROBOT: &'static str = "mepam";

    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let camera = self.checked_cameras(c)?;
        let model = self.model_robot();
        reachable(c, &model, "plant.start_position_m", &self.start(), &self.start_vector(), "the start")?;
        reachable(c, &model, "run.target_position_m", &self.target(), &self.target_vector(), "the target")?;
        if self.plant.true_geometry.is_some() {
            let what = "the start, by the true robot,";
            reachable(c, &self.true_robot(), "plant.true_geometry", &self.start(), &self.start_vector(), what)?;
        }
        model.inverse_jacobian(&self.target()).map_err(|e| {
            c.fail(
                "run.target_position_m",
                format!("{:?}", self.target_vector()),
                format!("lies on a singularity: {e}"),
            )
        })?;
        let parallel = model.parallel_singularity(&self.target());
        if !(parallel.abs() > 1e-6) {
            let reason = format!("lies on a parallel singularity of the platform (det A_t/ρ³ = {parallel:.3e})");
            return Err(c.fail("run.target_position_m", format!("{:?}", self.target_vector()), reason));
        }
        // the camera must see every rod, whole, at the start and at the target
        for (key, pose, what) in [
            ("plant.start_position_m", self.start(), "the start"),
            ("run.target_position_m", self.target(), "the target"),
        ] {
            let (arm_points, _) = model.arm_points_of_pose(&pose);
            for (i, (a, b)) in model.rod_segments_b(&arm_points).iter().enumerate() {
                let seen = [a, b].iter().all(|p| camera.project_b(p).is_ok_and(|px| camera.intrinsics.contains(&px)));
                if !seen {
                    let reason = format!("rod {} is not wholly in the image at {what}", i + 1);
                    return Err(c.fail("camera.pose", format!("{key} = {:?}", pose.to_vector().as_slice()), reason));
                }
            }
        }
        Ok(())
    }
}

/// `Err` naming `key` unless `robot` can take the platform to `pose`
/// (every arm reaches, every vertex on its rod).
fn reachable(
    c: &Checker<'_>,
    robot: &Mepam,
    key: &str,
    pose: &Pose,
    x: &[f64; 6],
    what: &str,
) -> Result<(), ScenarioError> {
    let fail = |e: kinematics::GeometryError| c.fail(key, format!("{x:?}"), format!("{what} is not reachable: {e}"));
    let ik = robot.ik_full(pose).map_err(fail)?;
    robot.check_slides(&ik.slides_m).map_err(fail)
}

/// A MEPaM geometry table (`[model]` or `[plant.true_geometry]`).
impl GeometryKeys for MepamModelSection {
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError> {
        c.range(&format!("{prefix}.plane_radius_m"), self.plane_radius_m, 0.0, 10.0, false)?;
        c.finite(&format!("{prefix}.azimuths_deg"), &self.azimuths_deg)?;
        for i in 0..ARMS {
            let j = (i + 1) % ARMS;
            let apart = (self.azimuths_deg[i] - self.azimuths_deg[j]).rem_euclid(360.0);
            if !(apart > 1e-6 && apart < 360.0 - 1e-6) {
                let value = format!("{:?}", self.azimuths_deg);
                return Err(c.fail(&format!("{prefix}.azimuths_deg"), value, "the three driving planes must differ"));
            }
        }
        c.finite(&format!("{prefix}.sun_m"), &self.sun_m)?;
        c.range(&format!("{prefix}.link_a_m"), self.link_a_m, 0.0, 10.0, false)?;
        c.range(&format!("{prefix}.link_b_m"), self.link_b_m, 0.0, 10.0, false)?;
        for (i, v) in self.platform_vertices_m.iter().enumerate() {
            c.finite(&format!("{prefix}.platform_vertices_m[{i}]"), v)?;
        }
        let v = self.geometry().vertices_e_m;
        let area_m2 = (v[1] - v[0]).cross(&(v[2] - v[0])).norm() / 2.0;
        if !(area_m2 > 1e-8) {
            let value = format!("{:?}", self.platform_vertices_m);
            return Err(c.fail(
                &format!("{prefix}.platform_vertices_m"),
                value,
                "the platform's vertices must not be collinear",
            ));
        }
        c.range(&format!("{prefix}.rod_radius_m"), self.rod_radius_m, 0.0, 1.0, false)?;
        c.range(&format!("{prefix}.rod_length_m"), self.rod_length_m, 0.0, 100.0, false)?;
        Ok(())
    }
}
