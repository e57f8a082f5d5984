//! The five-bar as a [`Robot`].

use std::path::Path;

use crate::fivebar::schema::{LawName, Scenario};
use nalgebra::Vector2;
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{Experiment, Robot, Truth};
use crate::run::{RunAll, Sample, MAX_COORDS};
use crate::settings::Supervision;
use crate::stage::{JointState, Sizes};
use crate::summary::Summary;

use super::build::CameraKind;
use super::model::LEGS;
use super::{experiment, map};

/// The five-bar.
#[derive(Debug, Clone, Copy)]
pub struct Fivebar;

fn two(v: &Vector2<f64>) -> [f64; MAX_COORDS] {
    [v[0], v[1], 0.0, 0.0, 0.0, 0.0]
}

impl Robot for Fivebar {
    const NAME: &'static str = "fivebar";
    const TITLE: &'static str = "five-bar";
    const ID: u32 = 1;
    const LAWS: &'static [&'static str] = &["line", "direction", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1", "2"];
    const POSE: &'static [(&'static str, &'static str)] = &[("x", "m"), ("y", "m")];
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/fivebar.toml");
    /// Frames come every 3–4 ms (exact edges faster): lines older than 30 ms
    /// mean a stage has stopped.
    const SUPERVISION: Supervision = Supervision { max_lines_age_s: 0.030, ..Supervision::DEFAULT };

    type Sizes = Sizes<LEGS, LEGS>;
    type Scenario = Scenario;
    type Plant = super::sim::Plant;
    type Camera = CameraKind;
    type Estimator = super::estimate::Estimator;
    type Controller = super::law::Controller;

    fn set_law(s: &mut Scenario, law: &str) -> Result<(), String> {
        s.controller.law = match law {
            "line" => LawName::Line,
            "direction" => LawName::Direction,
            "line-joint" => LawName::LineJoint,
            other => {
                return Err(format!(
                    "the five-bar's laws are \"line\", \"direction\" and \"line-joint\", not \"{other}\""
                ))
            }
        };
        Ok(())
    }

    fn set_target(s: &mut Scenario, values: &[f64]) -> Result<(), String> {
        s.run.target_m = <[f64; 2]>::try_from(values)
            .map_err(|_| format!("the five-bar's target is 2 numbers \"X,Y\" (m), got {}", values.len()))?;
        Ok(())
    }

    fn truth(s: &Scenario, state: &JointState<2>) -> Truth {
        let c = s.true_robot().fk(&state.q).unwrap_or(Vector2::new(f64::NAN, f64::NAN));
        Truth { pose: two(&c), error_m: (c - s.target()).norm(), orientation_error_rad: None }
    }

    /// `q1 − q2` at the end (deg): its sign tells on which side of the
    /// leg-direction law's hidden singular curve the robot ended.
    fn summary_fields(_: &Scenario, last: &Sample) -> Vec<(&'static str, f64)> {
        vec![("final_q1_minus_q2_deg", (last.q[0] - last.q[1]).to_degrees())]
    }

    fn cylinders(s: &Scenario, state: &JointState<2>) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    fn mismatched(s: &Scenario, m: crate::GeometryMismatch) -> Option<Scenario> {
        use crate::GeometryMismatch::*;
        let mut out = s.clone();
        let r = &s.model;
        let mut g = crate::fivebar::schema::GeometrySection {
            base_m: r.base_m,
            proximal_m: r.proximal_m,
            distal_m: r.distal_m,
            leg_radius_m: r.leg_radius_m,
        };
        match m {
            LinkLengths(d) => {
                g.proximal_m = g.proximal_m.map(|l| l + d);
                g.distal_m = g.distal_m.map(|l| l + d);
            }
            BasePoints(d) => {
                for (i, p) in g.base_m.iter_mut().enumerate() {
                    let [dx, dy] = crate::mismatch::base_point_direction(i, 2);
                    *p = [p[0] + d * dx, p[1] + d * dy];
                }
            }
            LegRadius(f) => g.leg_radius_m *= 1.0 + f,
        }
        out.plant.true_geometry = Some(g);
        Some(out)
    }

    fn map_slices(s: &Scenario) -> (Vec<crate::MapSlice>, usize) {
        (map::slices(s), map::GRID)
    }

    fn aspect(s: &Scenario, target: &[f64; MAX_COORDS]) -> Option<u32> {
        map::aspect(s, target)
    }

    fn experiments() -> &'static [Experiment] {
        &[experiment::THESIS_FIVEBAR]
    }

    fn experiment<E: From<OutputError> + From<ScenarioError>>(
        _name: &str,
        base: &Scenario,
        noise: Noise,
        out: &Path,
        run_all: &mut RunAll<'_, Self::Scenario, Summary, E>,
    ) -> Result<String, E> {
        experiment::thesis_fivebar(base, noise, out, run_all)
    }
}
