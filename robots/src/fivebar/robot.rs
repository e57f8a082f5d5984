//! The five-bar as a [`Robot`]: its stages, wire, truth and outputs.

use std::path::Path;

use crate::fivebar::schema::{LawName, Scenario};
use crate::fivebar::stage::{EdgeObservation, JointCommand, LegLines, PlantState};
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector2;
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{BuildError, Experiment, RenderFailure, Robot, Settings, Supervision, Truth};
use crate::run::{RunAll, RunRecord, MAX_COORDS};

use super::build::{self, CameraKind};
use super::summary::{self, Summary};
use super::{bench, experiment, frame, map, wire};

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
    const HAS_ORIENTATION: bool = false;
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/fivebar.toml");
    const DEFAULT_SCENARIO_PATH: &'static str = "scenarios/fivebar.toml";
    /// Frames come every 3–4 ms (exact edges faster): lines older than 30 ms
    /// mean a stage has stopped.
    const SUPERVISION: Supervision = Supervision {
        max_lines_age_s: 0.030,
        max_state_age_s: 0.020,
        command_timeout_s: 0.005,
        hang_timeout_s: crate::robot::DEFAULT_HANG_TIMEOUT_S,
        restarts: 0,
    };

    type Scenario = Scenario;
    type State = PlantState;
    type Edges = EdgeObservation;
    type Lines = LegLines;
    type Command = JointCommand;
    type Plant = super::sim::Plant;
    type Camera = CameraKind;
    type Estimator = super::estimate::Estimator;
    type Controller = super::law::Controller;
    type Summary = Summary;

    fn parse(text: &str, origin: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::parse(text, origin)
    }

    fn to_toml(s: &Scenario) -> Result<String, String> {
        toml::to_string(s).map_err(|e| e.to_string())
    }

    fn settings(s: &Scenario) -> Settings<'_> {
        Settings {
            name: &s.name,
            origin: &s.origin,
            noise: s.noise(),
            law: build::law_of(s).name(),
            period_s: s.controller.period_s,
            duration_s: s.run.duration_s,
            max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
            intrinsics: s.camera.intrinsics(),
            c_from_b: s.camera.calibrated().ok().map(|c| c.c_from_b),
            supervision: Supervision::resolve(&s.supervision, Self::SUPERVISION),
            frame_rate_hz: s.camera.frame_rate_hz,
        }
    }

    fn validate(s: &Scenario) -> Result<(), ScenarioError> {
        s.validate()
    }

    fn set_noise(s: &mut Scenario, noise: Noise) {
        s.measurement.noise = noise;
    }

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

    fn set_duration(s: &mut Self::Scenario, seconds: f64) {
        s.run.duration_s = seconds;
    }

    fn plant(s: &Scenario) -> Result<super::sim::Plant, BuildError> {
        build::plant(s)
    }

    fn camera(s: &Scenario) -> Result<CameraKind, BuildError> {
        build::camera(s)
    }

    fn estimator(s: &Scenario) -> Result<super::estimate::Estimator, BuildError> {
        build::estimator(s)
    }

    fn controller(s: &Scenario) -> Result<super::law::Controller, BuildError> {
        build::controller(s)
    }

    fn state_stamp_ns(state: &PlantState) -> u64 {
        state.stamp_ns
    }

    fn joints(state: &PlantState) -> ([f64; MAX_COORDS], [f64; MAX_COORDS]) {
        (two(&state.q), two(&state.qdot))
    }

    fn lines_stamp_ns(lines: &LegLines) -> u64 {
        lines.state_stamp_ns
    }

    fn lines_valid(lines: &LegLines) -> bool {
        lines.all_valid()
    }

    fn estimated_pose(lines: &LegLines) -> Option<[f64; MAX_COORDS]> {
        lines.end_effector_b.map(|p| two(&p.xy()))
    }

    fn command_stamp_ns(command: &JointCommand) -> u64 {
        command.state_stamp_ns
    }

    fn command_joints(command: &JointCommand) -> [f64; MAX_COORDS] {
        two(&command.qdot)
    }

    fn zero_command(state_stamp_ns: u64) -> JointCommand {
        JointCommand::zero(state_stamp_ns)
    }

    fn truth(s: &Scenario, state: &PlantState) -> Truth {
        let c = s.true_robot().fk(&state.q).unwrap_or(Vector2::new(f64::NAN, f64::NAN));
        Truth { pose: two(&c), error_m: (c - s.target()).norm(), orientation_error_rad: None }
    }

    fn encode_state(state: &PlantState, sequence: u64) -> StateSample {
        wire::encode_state(state, sequence).with_robot(Self::ID)
    }

    fn decode_state(w: &StateSample) -> Result<PlantState, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_state(w)
    }

    fn encode_edges(edges: &EdgeObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
        wire::encode_edges(edges, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_edges(w: &EdgesSample) -> Result<EdgeObservation, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_edges(w)
    }

    fn encode_lines(lines: &LegLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
        wire::encode_lines(lines, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_lines(w: &LinesSample) -> Result<LegLines, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_lines(w)
    }

    fn encode_command(command: &JointCommand, sequence: u64, issued_ns: u64) -> CommandSample {
        wire::encode_command(command, sequence, issued_ns).with_robot(Self::ID)
    }

    fn decode_command(w: &CommandSample) -> Result<JointCommand, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_command(w)
    }

    fn summary(s: &Scenario, record: &RunRecord<'_>) -> Summary {
        Summary::new(s, record)
    }

    fn report(m: &Summary, ticks: &str) -> String {
        summary::report(m, ticks)
    }

    fn stop_reason(m: &Summary) -> Option<&str> {
        m.stop_reason.as_deref()
    }

    fn final_error_m(m: &Summary) -> f64 {
        m.final_error_m
    }

    fn converged(m: &Summary) -> bool {
        m.converged
    }

    fn progress(m: &Summary) -> String {
        format!("final error {:.3e} m", m.final_error_m)
    }

    fn camera_mut(s: &mut Scenario) -> &mut scenario::CameraSection {
        &mut s.camera
    }

    fn cylinders(s: &Scenario, state: &PlantState) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    fn mismatched(s: &Scenario, m: crate::GeometryMismatch) -> Scenario {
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
        out
    }

    fn start_pose(s: &Scenario) -> [f64; MAX_COORDS] {
        map::start_pose(s)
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

    fn camera_bench(frames: usize, out: &Path, progress: &mut dyn FnMut(&str)) -> Option<Result<String, OutputError>> {
        let b = bench::camera_bench(frames, progress);
        Some(crate::write_json(&out.join("camera-bench.json"), &b).map(|()| bench::camera_table(&b)))
    }

    fn render(s: &Scenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
        frame::render_cmd(s, at_target, out, overlay)
    }
}
