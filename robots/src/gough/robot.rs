//! The Gough–Stewart platform as a [`Robot`], and what `supervisor render`
//! and `bench camera` need of it.

use std::path::Path;

use scenario::{LawName, Noise, ScenarioError};

use super::model::{Pose, LEGS};
use super::schema::GoughScenario;
use super::{experiment, map};
use crate::frame::Frames;
use crate::output::OutputError;
use crate::robot::{Experiment, Robot, Truth};
use crate::run::{RunAll, Sample, MAX_COORDS};
use crate::settings::Supervision;
use crate::stage::{JointState, Monitor, Sizes};
use crate::summary::Summary;

/// The Gough–Stewart platform.
#[derive(Debug, Clone, Copy)]
pub struct Gough;

impl Robot for Gough {
    const NAME: &'static str = "gough";
    const TITLE: &'static str = "Gough–Stewart platform";
    const ID: u32 = 4;
    const LAWS: &'static [&'static str] = &["line", "direction", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1", "2", "3", "4", "5", "6"];
    const JOINT_UNIT: &'static str = "m";
    const POSE: &'static [(&'static str, &'static str)] =
        &[("x", "m"), ("y", "m"), ("z", "m"), ("rx", "rad"), ("ry", "rad"), ("rz", "rad")];
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/gough.toml");
    const HAS_ORIENTATION: bool = true;
    /// Its leg lengths fix the platform only in an assembly mode: the plant
    /// sends the pose it tracks.
    const TRUE_POSE: bool = true;
    const MONITOR: Monitor = Monitor::Pose;
    /// Rendered frames of the default scene come every few tens of ms on
    /// the software renderer.
    const SUPERVISION: Supervision = Supervision { max_lines_age_s: 0.250, ..Supervision::DEFAULT };

    type Sizes = Sizes<LEGS, LEGS>;
    type Scenario = GoughScenario;
    type Plant = super::build::Plant;
    type Camera = super::build::CameraKind;
    type Estimator = super::estimate::Estimator;
    type Controller = super::law::Controller;

    fn set_law(s: &mut GoughScenario, law: &str) -> Result<(), String> {
        s.controller.law = match law {
            "line" => LawName::Line,
            "direction" => LawName::Direction,
            "line-joint" => LawName::LineJoint,
            other => {
                return Err(format!(
                    "the Gough–Stewart platform's laws are \"line\", \"direction\" and \"line-joint\", not \"{other}\""
                ))
            }
        };
        Ok(())
    }

    fn set_target(s: &mut GoughScenario, values: &[f64]) -> Result<(), String> {
        let x = <[f64; 6]>::try_from(values).map_err(|_| {
            format!("the Gough–Stewart platform's target is 6 numbers \"x,y,z,rx,ry,rz\" (m, rad: a rotation vector), got {}", values.len())
        })?;
        s.set_target(x);
        Ok(())
    }

    fn truth(s: &GoughScenario, state: &JointState<LEGS>) -> Truth {
        let Some(pose) = state.true_pose.map(Pose::from_array) else {
            return Truth { pose: [f64::NAN; MAX_COORDS], error_m: f64::NAN, orientation_error_rad: Some(f64::NAN) };
        };
        let target = s.target();
        Truth {
            pose: pose.to_array(),
            error_m: (pose.p - target.p).norm(),
            orientation_error_rad: Some(pose.orientation_error_rad(&target)),
        }
    }

    /// The Type 2 measure of the model at the final pose (0 on a singularity).
    fn summary_fields(s: &GoughScenario, last: &Sample) -> Vec<(&'static str, f64)> {
        let pose = Pose::from_array(std::array::from_fn(|i| last.pose[i]));
        vec![("final_type2_measure", s.model_robot().type2(&pose).unwrap_or(f64::NAN))]
    }

    fn cylinders(s: &GoughScenario, state: &JointState<LEGS>) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    /// Link lengths: the platform joints' radius; base points: the base
    /// joints' radius; leg radius: the legs'.
    fn mismatched(s: &GoughScenario, m: crate::GeometryMismatch) -> Option<GoughScenario> {
        use crate::GeometryMismatch::*;
        let mut out = s.clone();
        let mut g = s.model;
        match m {
            LinkLengths(d) => g.platform_radius_m += d,
            BasePoints(d) => g.base_radius_m += d,
            LegRadius(f) => g.leg_radius_m *= 1.0 + f,
        }
        out.plant.true_geometry = Some(g);
        Some(out)
    }

    fn map_slices(s: &GoughScenario) -> (Vec<crate::MapSlice>, usize) {
        (map::slices(s), map::GRID)
    }

    fn aspect(s: &GoughScenario, target: &[f64; MAX_COORDS]) -> Option<u32> {
        map::aspect(s, target)
    }

    fn experiments() -> &'static [Experiment] {
        &[experiment::GOUGH]
    }

    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        _name: &str,
        base: &GoughScenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, GoughScenario, Summary, E>,
    ) -> Result<String, E> {
        experiment::gough(base, noise, out, run_all)
    }
}

impl Frames for Gough {
    const PLACED: &'static str = "platform";

    fn start_at(s: &GoughScenario, pose: &[f64; MAX_COORDS]) -> GoughScenario {
        let mut s = s.clone();
        s.set_start(std::array::from_fn(|i| pose[i]));
        s
    }
}
