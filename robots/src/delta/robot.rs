//! The Delta as a [`Robot`].

use std::path::Path;

use nalgebra::Vector3;
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{Experiment, Robot, Truth};
use crate::run::{RunAll, Sample, MAX_COORDS};
use crate::settings::Supervision;
use crate::stage::{JointState, Monitor, Sizes};
use crate::summary::Summary;

use super::build::CameraKind;
use super::model::ARMS;
use super::schema::{DeltaLawName, DeltaScenario};
use super::{experiment, map};

/// The Delta.
#[derive(Debug, Clone, Copy)]
pub struct Delta;

fn three(v: &Vector3<f64>) -> [f64; MAX_COORDS] {
    [v[0], v[1], v[2], 0.0, 0.0, 0.0]
}

/// The hidden-robot measure of `model` at `p` (NaN where it has none).
pub fn hidden_robot_measure(model: &super::model::Delta, p: &[f64; 3]) -> f64 {
    let p = Vector3::from(*p);
    model.ik(&p).and_then(|theta| model.hidden_robot_measure(&p, &theta)).map_or(f64::NAN, |m| m.normalised)
}

impl Robot for Delta {
    const NAME: &'static str = "delta";
    const TITLE: &'static str = "Delta";
    const ID: u32 = 3;
    const LAWS: &'static [&'static str] = &["line", "direction", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1", "2", "3"];
    const POSE: &'static [(&'static str, &'static str)] = &[("x", "m"), ("y", "m"), ("z", "m")];
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/delta.toml");
    /// The platform point is sent exactly when all three forearms are measured.
    const MONITOR: Monitor = Monitor::PointWhenValid;
    /// Rendered frames of the default scene come every 40–65 ms on the
    /// software renderer: lines older than 250 ms mean a stage has stopped.
    const SUPERVISION: Supervision = Supervision { max_lines_age_s: 0.250, ..Supervision::DEFAULT };

    type Sizes = Sizes<ARMS, ARMS>;
    type Scenario = DeltaScenario;
    type Plant = super::sim::Plant;
    type Camera = CameraKind;
    type Estimator = super::estimate::Estimator;
    type Controller = super::law::Controller;

    fn set_law(s: &mut DeltaScenario, law: &str) -> Result<(), String> {
        s.controller.law = match law {
            "line" => DeltaLawName::Line,
            "direction" => DeltaLawName::Direction,
            "line-joint" => DeltaLawName::LineJoint,
            other => {
                return Err(format!("the Delta's laws are \"line\", \"direction\" and \"line-joint\", not \"{other}\""))
            }
        };
        Ok(())
    }

    fn set_target(s: &mut DeltaScenario, values: &[f64]) -> Result<(), String> {
        s.run.target_m = <[f64; 3]>::try_from(values)
            .map_err(|_| format!("the Delta's target is 3 numbers \"X,Y,Z\" (m), got {}", values.len()))?;
        Ok(())
    }

    fn truth(s: &DeltaScenario, state: &JointState<3>) -> Truth {
        let p = s.true_robot().fk(&state.q, s.assembly()).unwrap_or(Vector3::repeat(f64::NAN));
        Truth { pose: three(&p), error_m: (p - s.target()).norm(), orientation_error_rad: None }
    }

    /// `l_b σ_min(Nᵀ)` of the model at the final point: how far the
    /// leg-direction law's hidden robot is from its singularity (0 on it).
    fn summary_fields(s: &DeltaScenario, last: &Sample) -> Vec<(&'static str, f64)> {
        let p = [last.pose[0], last.pose[1], last.pose[2]];
        vec![("final_hidden_robot_measure", hidden_robot_measure(&s.model_robot(), &p))]
    }

    fn cylinders(s: &DeltaScenario, state: &JointState<3>) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    /// Link lengths: the upper arms and forearms; base points: the actuated
    /// joints, moved out from the base centre (the Delta's base points lie on
    /// one circle: `base_radius_m`); leg radius: the forearms'.
    fn mismatched(s: &DeltaScenario, m: crate::GeometryMismatch) -> Option<DeltaScenario> {
        use crate::GeometryMismatch::*;
        let mut out = s.clone();
        let mut g = s.model.geometry_section();
        match m {
            LinkLengths(d) => {
                g.upper_arm_m += d;
                g.forearm_m += d;
            }
            BasePoints(d) => g.base_radius_m += d,
            LegRadius(f) => g.forearm_radius_m *= 1.0 + f,
        }
        out.plant.true_geometry = Some(g);
        Some(out)
    }

    fn map_slices(s: &DeltaScenario) -> (Vec<crate::MapSlice>, usize) {
        (map::slices(s), map::GRID)
    }

    fn aspect(s: &DeltaScenario, target: &[f64; MAX_COORDS]) -> Option<u32> {
        map::aspect(s, target)
    }

    fn experiments() -> &'static [Experiment] {
        &[experiment::DELTA]
    }

    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        _name: &str,
        base: &DeltaScenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, DeltaScenario, Summary, E>,
    ) -> Result<String, E> {
        experiment::delta(base, noise, out, run_all)
    }
}
