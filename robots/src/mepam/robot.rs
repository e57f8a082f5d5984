//! MEPaM as a [`Robot`]: its stages, wire, truth and outputs.

use std::path::Path;

use crate::mepam::schema::{orientation_error_rad, MepamLawName, MepamScenario};
use crate::mepam::stage::{MepamJointCommand, MepamLines, MepamObservation, MepamTrueState};
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector6;
use scenario::{Noise, ScenarioError};

use crate::output::OutputError;
use crate::robot::{BuildError, Experiment, RenderFailure, Robot, Settings, Supervision, Truth};
use crate::run::{RunAll, RunRecord, MAX_COORDS};

use super::build::{self, CameraKind, Estimator};
use super::summary::{self, Summary};
use super::{experiment, frame, map, wire};

/// MEPaM.
#[derive(Debug, Clone, Copy)]
pub struct Mepam;

fn six(v: &Vector6<f64>) -> [f64; MAX_COORDS] {
    (*v).into()
}

impl Robot for Mepam {
    const NAME: &'static str = "mepam";
    const TITLE: &'static str = "MEPaM";
    const ID: u32 = 2;
    const LAWS: &'static [&'static str] = &["line", "line-joint"];
    const JOINTS: &'static [&'static str] = &["1a", "1b", "2a", "2b", "3a", "3b"];
    const POSE: &'static [(&'static str, &'static str)] =
        &[("x", "m"), ("y", "m"), ("z", "m"), ("phi1", "rad"), ("phi2", "rad"), ("phi3", "rad")];
    const HAS_ORIENTATION: bool = true;
    const DEFAULT_SCENARIO: &'static str = include_str!("../../../scenarios/mepam.toml");
    const DEFAULT_SCENARIO_PATH: &'static str = "scenarios/mepam.toml";
    /// Rendered frames come about every 13 ms (79 frames/s on the software
    /// renderer): lines older than 100 ms mean a stage has stopped.
    const SUPERVISION: Supervision = Supervision {
        max_lines_age_s: 0.100,
        max_state_age_s: 0.020,
        command_timeout_s: 0.005,
        hang_timeout_s: crate::robot::DEFAULT_HANG_TIMEOUT_S,
        restarts: 0,
    };

    type Scenario = MepamScenario;
    type State = MepamTrueState;
    type Edges = MepamObservation;
    type Lines = MepamLines;
    type Command = MepamJointCommand;
    type Plant = crate::mepam::sim::MepamPlant;
    type Camera = CameraKind;
    type Estimator = Estimator;
    type Controller = crate::mepam::law::MepamController;
    type Summary = Summary;

    fn parse(text: &str, origin: &Path) -> Result<MepamScenario, ScenarioError> {
        MepamScenario::parse(text, origin)
    }

    fn to_toml(s: &MepamScenario) -> Result<String, String> {
        toml::to_string(s).map_err(|e| e.to_string())
    }

    fn settings(s: &MepamScenario) -> Settings<'_> {
        Settings {
            name: &s.name,
            origin: &s.origin,
            noise: s.noise(),
            law: match s.controller.law {
                MepamLawName::Line => "line",
                MepamLawName::LineJoint => "line-joint",
            },
            period_s: s.controller.period_s,
            duration_s: s.run.duration_s,
            max_joint_speed_rad_s: s.controller.max_joint_speed_rad_s,
            intrinsics: s.camera.intrinsics(),
            c_from_b: s.camera.calibrated().ok().map(|c| c.c_from_b),
            supervision: Supervision::resolve(&s.supervision, Self::SUPERVISION),
            frame_rate_hz: s.camera.frame_rate_hz,
        }
    }

    fn validate(s: &MepamScenario) -> Result<(), ScenarioError> {
        s.validate()
    }

    fn set_noise(s: &mut MepamScenario, noise: Noise) {
        s.measurement.noise = noise;
    }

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

    fn set_duration(s: &mut Self::Scenario, seconds: f64) {
        s.run.duration_s = seconds;
    }

    fn plant(s: &MepamScenario) -> Result<crate::mepam::sim::MepamPlant, BuildError> {
        build::plant(s)
    }

    fn camera(s: &MepamScenario) -> Result<CameraKind, BuildError> {
        build::camera(s)
    }

    fn estimator(s: &MepamScenario) -> Result<Estimator, BuildError> {
        Ok(Estimator { estimator: build::estimator(s)?, detector: build::detector(s), trace: Default::default() })
    }

    fn controller(s: &MepamScenario) -> Result<crate::mepam::law::MepamController, BuildError> {
        build::controller(s)
    }

    fn state_stamp_ns(state: &MepamTrueState) -> u64 {
        state.state.stamp_ns
    }

    fn joints(state: &MepamTrueState) -> ([f64; MAX_COORDS], [f64; MAX_COORDS]) {
        (six(&state.state.q), six(&state.state.qdot))
    }

    fn lines_stamp_ns(lines: &MepamLines) -> u64 {
        lines.state_stamp_ns
    }

    fn lines_valid(lines: &MepamLines) -> bool {
        lines.pose.is_some()
    }

    fn estimated_pose(lines: &MepamLines) -> Option<[f64; MAX_COORDS]> {
        lines.pose.map(|p| six(&p.to_vector()))
    }

    fn command_stamp_ns(command: &MepamJointCommand) -> u64 {
        command.state_stamp_ns
    }

    fn command_joints(command: &MepamJointCommand) -> [f64; MAX_COORDS] {
        six(&command.qdot)
    }

    fn zero_command(state_stamp_ns: u64) -> MepamJointCommand {
        MepamJointCommand::zero(state_stamp_ns)
    }

    fn truth(s: &MepamScenario, state: &MepamTrueState) -> Truth {
        let (pose, target) = (&state.true_pose, s.target());
        Truth {
            pose: six(&pose.to_vector()),
            error_m: (pose.position_m - target.position_m).norm(),
            orientation_error_rad: Some(orientation_error_rad(&target, pose)),
        }
    }

    fn encode_state(state: &MepamTrueState, sequence: u64) -> StateSample {
        wire::encode_state(state, sequence).with_robot(Self::ID)
    }

    fn decode_state(w: &StateSample) -> Result<MepamTrueState, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_state(w)
    }

    fn encode_edges(edges: &MepamObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
        wire::encode_edges(edges, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_edges(w: &EdgesSample) -> Result<MepamObservation, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_edges(w)
    }

    fn encode_lines(lines: &MepamLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
        wire::encode_lines(lines, sequence, start_ns, end_ns).with_robot(Self::ID)
    }

    fn decode_lines(w: &LinesSample) -> Result<MepamLines, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_lines(w)
    }

    fn encode_command(command: &MepamJointCommand, sequence: u64, issued_ns: u64) -> CommandSample {
        wire::encode_command(command, sequence, issued_ns).with_robot(Self::ID)
    }

    fn decode_command(w: &CommandSample) -> Result<MepamJointCommand, DecodeError> {
        w.check_robot(Self::ID)?;
        wire::decode_command(w)
    }

    fn summary(s: &MepamScenario, record: &RunRecord<'_>) -> Summary {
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
        format!("final error {:.3e} m, {:.3e} rad", m.final_error_m, m.final_orientation_error_rad)
    }

    fn camera_mut(s: &mut MepamScenario) -> &mut scenario::CameraSection {
        &mut s.camera
    }

    fn cylinders(s: &MepamScenario, state: &MepamTrueState) -> Option<Vec<camera::Cylinder>> {
        crate::robot::body_cylinders(&super::build::body(s), state, s.true_camera())
    }

    /// Link lengths: both arm links and the rods; base points: the arms'
    /// base joints (`sun_m`, in each driving plane) moved along
    /// `(1, 1)/√2`; leg radius: the rods'.
    fn mismatched(s: &MepamScenario, m: crate::GeometryMismatch) -> MepamScenario {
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
        out
    }

    fn start_pose(s: &MepamScenario) -> [f64; MAX_COORDS] {
        map::start_pose(s)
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

    fn render(s: &MepamScenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
        frame::render_cmd(s, at_target, out, overlay)
    }
}
