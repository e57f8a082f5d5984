//! Checking a five-bar scenario beyond every robot's keys
//! ([`ScenarioFile::validate`](crate::scenario_common::ScenarioFile::validate)):
//! the geometry, the start and the target reachable, the target off the
//! singularities, the camera poses proper rotations. Each error names the
//! file, the key and the value.

use scenario::validate::Checker;
use scenario::ScenarioError;

use super::schema::{GeometrySection, Scenario};
use crate::scenario_common::{GeometryKeys, Schema};

impl Schema for Scenario {
    const ROBOT: &'static str = "fivebar";

    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let run = &self.run;
        // Reachability, before anything moves: the start for the plant's
        // true robot and for the model, the target for the model.
        let start = self.start();
        for (robot, who) in [(self.true_robot(), "the plant's robot"), (self.model_robot(), "the model")] {
            let fail = |reason: String| c.fail("plant.start_m", format!("{:?}", self.plant.start_m), reason);
            let q = robot.ik(&start).map_err(|e| fail(format!("not reachable by {who}: {e}")))?;
            // the plant keeps the assembly mode it starts in: the start must be in the scenario's
            let mode = robot.assembly_mode_of(&q, &start);
            if mode != robot.assembly_mode {
                let (want, is) = (robot.assembly_mode.name(), mode.name());
                return Err(fail(format!(
                    "is in the \"{is}\" assembly mode of {who}, not the scenario's \"{want}\" (model.assembly_mode)"
                )));
            }
        }
        let model = self.model_robot();
        let q_target = model
            .ik(&self.target())
            .map_err(|e| c.fail("run.target_m", format!("{:?}", run.target_m), format!("not reachable: {e}")))?;
        model.inverse_jacobian(&q_target, &self.target()).map_err(|e| {
            c.fail("run.target_m", format!("{:?}", run.target_m), format!("lies on a singularity of the robot: {e}"))
        })?;
        self.checked_cameras(c)?;
        Ok(())
    }
}

impl GeometryKeys for GeometrySection {
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError> {
        let GeometrySection { base_m: base, proximal_m: l1, distal_m: l2, leg_radius_m: r } = self;
        c.finite(&format!("{prefix}.base_m"), &[base[0][0], base[0][1], base[1][0], base[1][1]])?;
        for (i, v) in l1.iter().enumerate() {
            c.range(&format!("{prefix}.proximal_m[{i}]"), *v, 0.0, 100.0, false)?;
        }
        for (i, v) in l2.iter().enumerate() {
            c.range(&format!("{prefix}.distal_m[{i}]"), *v, 0.0, 100.0, false)?;
        }
        c.range(&format!("{prefix}.leg_radius_m"), *r, 0.0, 1.0, false)?;
        let gap = ((base[1][0] - base[0][0]).powi(2) + (base[1][1] - base[0][1]).powi(2)).sqrt();
        if !(gap > 0.0) {
            return Err(c.fail(&format!("{prefix}.base_m"), format!("{base:?}"), "the two base points must differ"));
        }
        Ok(())
    }
}
