//! MEPaM as a [`Robot`].

use std::path::Path;

use crate::mepam::schema::{MepamLawName, MepamScenario};
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{Experiment, Robot, Truth};
use crate::run::{RunAll, MAX_COORDS};
use crate::stage::{JointState, Monitor, Sizes};
use crate::summary::Summary;

use super::build::{CameraKind, Estimator};
use super::model::{Pose, ARMS};
use super::{experiment, map};

/// MEPaM.
#[derive(Debug, Clone, Copy)]
pub struct Mepam;

impl Robot for Mepam {
    const NAME: &'static str = "mepam";
    const TITLE: &'static str = "MEPaM";
    const ID: u32 = 2;
    const LAWS: &'static [&'static str] = &["line", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1a", "1b", "2a", "2b", "3a", "3b"];
    const POSE: &'static [(&'static str, &'static str)] =
        &[("x", "m"), ("y", "m"), ("z", "m"), ("phi1", "rad"), ("phi2", "rad"), ("phi3", "rad")];
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/mepam.toml");
    const HAS_ORIENTATION: bool = true;
    /// Its joints do not fix the platform: the plant sends the pose it tracks.
    const TRUE_POSE: bool = true;
    const MONITOR: Monitor = Monitor::Pose;

    type Sizes = Sizes<6, ARMS>;
    type Scenario = MepamScenario;
    type Plant = crate::mepam::sim::MepamPlant;
    type Camera = CameraKind;
    type Estimator = Estimator;
    type Controller = crate::mepam::law::MepamController;

    fn set_law(s: &mut MepamScenario, law: &str) -> Result<(), String> {
        s.controller.law = match law {
            "line" => MepamLawName::Line,
            "line-joint" => MepamLawName::LineJoint,
            "direction" => {
                return Err("MEPaM's rods never turn, so the leg-direction law sees nothing: use `line`".into())
            }
            other => return Err(format!("MEPaM's laws are \"line\" and \"line-joint\", not \"{other}\"")),
        };
        Ok(())
    }

    fn set_target(s: &mut MepamScenario, values: &[f64]) -> Result<(), String> {
        let x = <[f64; 6]>::try_from(values).map_err(|_| {
            format!("MEPaM's target is 6 numbers \"x,y,z,phi1,phi2,phi3\" (m, rad), got {}", values.len())
        })?;
        s.set_target(x);
        Ok(())
    }

    fn truth(s: &MepamScenario, state: &JointState<6>) -> Truth {
        let target = s.target();
        let Some(pose) = state.true_pose.map(Pose::from_array) else {
            return Truth { pose: [f64::NAN; MAX_COORDS], error_m: f64::NAN, orientation_error_rad: Some(f64::NAN) };
        };
        Truth {
            pose: pose.to_array(),
            error_m: (pose.position_m - target.position_m).norm(),
            orientation_error_rad: Some(target.orientation_error_rad(&pose)),
        }
    }

    fn cylinders(s: &MepamScenario, state: &JointState<6>) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    /// Link lengths: both arm links and the rods; base points: the arms'
    /// base joints (`sun_m`, in each driving plane) moved along
    /// `(1, 1)/√2`; leg radius: the rods'.
    fn mismatched(s: &MepamScenario, m: crate::GeometryMismatch) -> Option<MepamScenario> {
        use crate::GeometryMismatch::*;
        let mut out = s.clone();
        let mut g = s.model;
        match m {
            LinkLengths(d) => {
                g.link_a_m += d;
                g.link_b_m += d;
                g.rod_length_m += d;
            }
            BasePoints(d) => {
                let [dx, dy] = crate::mismatch::base_point_direction(0, 1);
                g.sun_m = [g.sun_m[0] + d * dx, g.sun_m[1] + d * dy];
            }
            LegRadius(f) => g.rod_radius_m *= 1.0 + f,
        }
        out.plant.true_geometry = Some(g);
        Some(out)
    }

    fn map_slices(s: &MepamScenario) -> (Vec<crate::MapSlice>, usize) {
        (map::slices(s), map::GRID)
    }

    fn aspect(s: &MepamScenario, target: &[f64; MAX_COORDS]) -> Option<u32> {
        map::aspect(s, target)
    }

    fn experiments() -> &'static [Experiment] {
        &[experiment::THESIS_MEPAM]
    }

    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        _name: &str,
        base: &MepamScenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, Self::Scenario, Summary, E>,
    ) -> Result<String, E> {
        experiment::thesis_mepam(base, noise, out, run_all)
    }
}
