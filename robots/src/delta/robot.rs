//! The Delta as a [`Robot`]: its stages, wire, truth and outputs.

use std::path::Path;

use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector3;
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{BuildError, Experiment, RenderFailure, Robot, Settings, Supervision, Truth};
use crate::run::{RunAll, RunRecord, MAX_COORDS};

use super::build::{self, CameraKind};
use super::schema::{DeltaLawName, DeltaScenario};
use super::stage::{DeltaCommand, DeltaLines, DeltaObservation, DeltaState};
use super::summary::{self, Summary};
use super::{experiment, frame, map, wire};

/// The Delta.
#[derive(Debug, Clone, Copy)]
pub struct Delta;

fn three(v: &Vector3<f64>) -> [f64; MAX_COORDS] {
    [v[0], v[1], v[2], 0.0, 0.0, 0.0]
}

impl Robot for Delta {
    const NAME: &'static str = "delta";
    const TITLE: &'static str = "Delta";
    const ID: u32 = 3;
    const LAWS: &'static [&'static str] = &["line", "direction", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1", "2", "3"];
    const POSE: &'static [(&'static str, &'static str)] = &[("x", "m"), ("y", "m"), ("z", "m")];
    const HAS_ORIENTATION: bool = false;
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/delta.toml");
    const DEFAULT_SCENARIO_PATH: &'static str = "scenarios/delta.toml";
    /// Rendered frames of the default scene come every 40–65 ms on the
    /// software renderer: lines older than 250 ms mean a stage has stopped.
    const SUPERVISION: Supervision = Supervision {
        max_lines_age_s: 0.250,
        max_state_age_s: 0.020,
        command_timeout_s: 0.005,
        hang_timeout_s: crate::robot::DEFAULT_HANG_TIMEOUT_S,
        restarts: 0,
    };

    type Scenario = DeltaScenario;
    type State = DeltaState;
    type Edges = DeltaObservation;
    type Lines = DeltaLines;
    type Command = DeltaCommand;
    type Plant = super::sim::Plant;
    type Camera = CameraKind;
    type Estimator = super::estimate::Estimator;
    type Controller = super::law::Controller;
    type Summary = Summary;

    fn parse(text: &str, origin: &Path) -> Result<DeltaScenario, ScenarioError> {
        DeltaScenario::parse(text, origin)
    }

    fn to_toml(s: &DeltaScenario) -> Result<String, String> {
        toml::to_string(s).map_err(|e| e.to_string())
    }

    fn settings(s: &DeltaScenario) -> Settings<'_> {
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

    fn validate(s: &DeltaScenario) -> Result<(), ScenarioError> {
        s.validate()
    }

    fn set_noise(s: &mut DeltaScenario, noise: Noise) {
        s.measurement.noise = noise;
    }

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

    fn set_duration(s: &mut DeltaScenario, seconds: f64) {
        s.run.duration_s = seconds;
    }

    fn plant(s: &DeltaScenario) -> Result<super::sim::Plant, BuildError> {
        build::plant(s)
    }

    fn camera(s: &DeltaScenario) -> Result<CameraKind, BuildError> {
        build::camera(s)
    }

    fn estimator(s: &DeltaScenario) -> Result<super::estimate::Estimator, BuildError> {
        build::estimator(s)
    }

    fn controller(s: &DeltaScenario) -> Result<super::law::Controller, BuildError> {
        build::controller(s)
    }

    fn state_stamp_ns(state: &DeltaState) -> u64 {
        state.stamp_ns
    }

    fn joints(state: &DeltaState) -> ([f64; MAX_COORDS], [f64; MAX_COORDS]) {
        (three(&state.q), three(&state.qdot))
    }

    fn lines_stamp_ns(lines: &DeltaLines) -> u64 {
        lines.state_stamp_ns
    }

    fn lines_valid(lines: &DeltaLines) -> bool {
        lines.all_valid()
    }

    fn estimated_pose(lines: &DeltaLines) -> Option<[f64; MAX_COORDS]> {
        lines.platform_b.as_ref().map(three)
    }

    fn command_stamp_ns(command: &DeltaCommand) -> u64 {
        command.state_stamp_ns
    }

    fn command_joints(command: &DeltaCommand) -> [f64; MAX_COORDS] {
        three(&command.qdot)
    }

    fn zero_command(state_stamp_ns: u64) -> DeltaCommand {
        DeltaCommand::zero(state_stamp_ns)
    }

    fn truth(s: &DeltaScenario, state: &DeltaState) -> Truth {
        let p = s.true_robot().fk(&state.q, s.assembly()).unwrap_or(Vector3::repeat(f64::NAN));
        Truth { pose: three(&p), error_m: (p - s.target()).norm(), orientation_error_rad: None }
    }

    fn encode_state(state: &DeltaState, sequence: u64) -> StateSample {
        wire::encode_state(state, sequence).with_robot(Self::ID)
    }

    fn decode_state(w: &StateSample) -> Result<DeltaState, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_state(w)
    }

    fn encode_edges(edges: &DeltaObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
        wire::encode_edges(edges, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_edges(w: &EdgesSample) -> Result<DeltaObservation, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_edges(w)
    }

    fn encode_lines(lines: &DeltaLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
        wire::encode_lines(lines, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_lines(w: &LinesSample) -> Result<DeltaLines, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_lines(w)
    }

    fn encode_command(command: &DeltaCommand, sequence: u64, issued_ns: u64) -> CommandSample {
        wire::encode_command(command, sequence, issued_ns).with_robot(Self::ID)
    }

    fn decode_command(w: &CommandSample) -> Result<DeltaCommand, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_command(w)
    }

    fn summary(s: &DeltaScenario, record: &RunRecord<'_>) -> Summary {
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

    fn camera_mut(s: &mut DeltaScenario) -> &mut scenario::CameraSection {
        &mut s.camera
    }

    fn cylinders(s: &DeltaScenario, state: &DeltaState) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    /// Link lengths: the upper arms and forearms; base points: the actuated
    /// joints, moved out from the base centre (the Delta's base points lie on
    /// one circle: `base_radius_m`); leg radius: the forearms'.
    fn mismatched(s: &DeltaScenario, m: crate::GeometryMismatch) -> DeltaScenario {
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
        out
    }

    fn start_pose(s: &DeltaScenario) -> [f64; MAX_COORDS] {
        map::start_pose(s)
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

    fn render(s: &DeltaScenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
        frame::render_cmd(s, at_target, out, overlay)
    }
}
