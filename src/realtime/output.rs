//! What a real-time run reports: the recorded rows turned into the same
//! [`Summary`] and trajectory the lockstep runner writes (mode `realtime`),
//! plus the `latency` section; and the files.
//!
//! A row is one plant state the supervisor received, with the newest
//! command and lines at that moment. The feature error of a row is the
//! law's, evaluated afterwards on that row's lines and joint positions by
//! the same controller the controller process runs; a row without usable
//! lines counts as an invalid tick.

use std::path::Path;

use controller::mepam::MepamController;
use controller::Controller;
use messages::Run;
use nalgebra::{Vector2, Vector6};
use processes::robot::{RobotCommand, RobotLines, RobotState};
use scenario::{orientation_error_rad, MepamScenario, Scenario};
use serde::Serialize;

use super::latency::LatencySection;
use crate::mepam_summary::{write_mepam_figure, write_mepam_trajectory, MepamCounts, MepamSample, MepamSummary};
use crate::summary::{write_json, write_trajectory, Sample, Summary};
use crate::OutputError;

/// One recorded plant state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub stamp_ns: u64,
    pub state: RobotState,
    /// The newest command the supervisor had seen.
    pub command: Option<RobotCommand>,
    pub lines: Option<RobotLines>,
}

/// A finished real-time run.
#[derive(Debug, Clone)]
pub struct RealtimeOutput {
    pub summary: Summary,
    pub latency: LatencySection,
    pub trajectory: Vec<Sample>,
    /// The iceoryx2 run name (its files were under `/dev/shm/lsv_<name>_*` and `/tmp/lsv-<name>/`).
    pub run_name: String,
}

/// `summary.json` of a real-time run: the lockstep summary's fields, then `latency`.
#[derive(Serialize)]
struct RealtimeSummaryJson<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    run_name: &'a str,
    latency: &'a LatencySection,
}

pub(crate) fn finish(
    s: &Scenario,
    controller: &Controller,
    rows: &[Row],
    go_ns: u64,
    latency: LatencySection,
    stop_reason: Option<String>,
    run: &Run,
) -> RealtimeOutput {
    let robot = s.true_robot();
    let target = s.target();
    let max_speed = s.controller.max_joint_speed_rad_s;
    let (mut saturated_ticks, mut invalid_ticks) = (0, 0);
    let trajectory: Vec<Sample> = rows
        .iter()
        .filter_map(|r| {
            let RobotState::Fivebar(state) = r.state else { return None };
            let command = match r.command {
                Some(RobotCommand::Fivebar(c)) => c.qdot,
                _ => Vector2::zeros(),
            };
            let lines = match r.lines {
                Some(RobotLines::Fivebar(l)) => Some(l),
                _ => None,
            };
            let position = robot.fk(&state.q).unwrap_or(Vector2::new(f64::NAN, f64::NAN));
            let output = lines.as_ref().and_then(|l| controller.step(&state, l).ok());
            let saturated = command.amax() >= max_speed * (1.0 - 1e-9);
            saturated_ticks += u64::from(saturated);
            invalid_ticks += u64::from(output.is_none());
            Some(Sample {
                t_s: r.stamp_ns.saturating_sub(go_ns) as f64 * 1e-9,
                q: state.q,
                qdot_cmd: command,
                position,
                estimate: lines.and_then(|l| l.end_effector_b).map(|p| p.xy()),
                error_m: (position - target).norm(),
                feature_error: output.map_or(f64::NAN, |o| o.feature_error),
                saturated,
                valid: lines.is_some_and(|l| l.all_valid()),
            })
        })
        .collect();
    let last = trajectory.last().copied();
    let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
    let q = last.map_or(Vector2::repeat(f64::NAN), |l| l.q);
    let summary = Summary {
        robot: s.robot.clone(),
        scenario: s.name.clone(),
        controller: processes::build::law_of(s).name().to_string(),
        noise: s.noise().name().to_string(),
        mode: "realtime".to_string(),
        start: s.plant.start_m,
        target: s.run.target_m,
        final_position: last.map_or([f64::NAN; 2], |l| [l.position.x, l.position.y]),
        final_position_estimated: last.and_then(|l| l.estimate).map(|p| [p.x, p.y]),
        final_error_m,
        feature_error_final: trajectory
            .iter()
            .rev()
            .map(|t| t.feature_error)
            .find(|f| f.is_finite())
            .unwrap_or(f64::NAN),
        final_q_rad: [q[0], q[1]],
        final_q1_minus_q2_deg: (q[0] - q[1]).to_degrees(),
        lambda_per_s: s.controller.lambda_per_s,
        period_s: s.controller.period_s,
        duration_s: last.map_or(0.0, |l| l.t_s),
        ticks: trajectory.len() as u64,
        converged: stop_reason.is_none() && final_error_m <= s.run.tolerance_m,
        tolerance_m: s.run.tolerance_m,
        saturated_ticks,
        invalid_ticks,
        stop_reason,
    };
    RealtimeOutput { summary, latency, trajectory, run_name: run.name().as_str().to_string() }
}

/// Writes `summary.json`, `trajectory.csv` and `error.png` into `out`.
pub(crate) fn write(out: &Path, run: &RealtimeOutput) -> Result<(), OutputError> {
    let json = RealtimeSummaryJson { summary: &run.summary, run_name: &run.run_name, latency: &run.latency };
    write_json(&out.join("summary.json"), &json)?;
    write_trajectory(&out.join("trajectory.csv"), &run.trajectory)?;
    if run.trajectory.is_empty() {
        return Ok(()); // stopped before the plant moved: nothing to draw
    }
    let m = &run.summary;
    let title = format!("{} {} {} realtime", m.scenario, m.controller, m.noise);
    crate::figures::write_run_figure(&out.join("error.png"), &title, &run.trajectory)
}

/// A finished real-time MEPaM run.
#[derive(Debug, Clone)]
pub struct MepamRealtimeOutput {
    pub summary: MepamSummary,
    pub latency: LatencySection,
    pub trajectory: Vec<MepamSample>,
    /// The iceoryx2 run name.
    pub run_name: String,
}

/// MEPaM's real-time `summary.json`: the lockstep summary's fields, then `latency`.
#[derive(Serialize)]
struct MepamRealtimeSummaryJson<'a> {
    #[serde(flatten)]
    summary: &'a MepamSummary,
    run_name: &'a str,
    latency: &'a LatencySection,
}

/// The MEPaM rows as the lockstep MEPaM run reports its ticks: the true
/// pose (the plant's, carried by its state), the estimator's pose, and the
/// law's feature error evaluated afterwards on each row's lines.
pub(crate) fn finish_mepam(
    s: &MepamScenario,
    controller: &MepamController,
    rows: &[Row],
    go_ns: u64,
    latency: LatencySection,
    stop_reason: Option<String>,
    run: &Run,
) -> MepamRealtimeOutput {
    let target = s.target();
    let max_speed = s.controller.max_joint_speed_rad_s;
    let mut counts = MepamCounts::default();
    let trajectory: Vec<MepamSample> = rows
        .iter()
        .filter_map(|r| {
            let RobotState::Mepam(state) = r.state else { return None };
            let command = match r.command {
                Some(RobotCommand::Mepam(c)) => c.qdot,
                _ => Vector6::zeros(),
            };
            let lines = match r.lines {
                Some(RobotLines::Mepam(l)) => Some(l),
                _ => None,
            };
            let output = lines.and_then(|l| l.pose.and_then(|p| controller.step(&p, &l.lines_c).ok()));
            let saturated = command.amax() >= max_speed * (1.0 - 1e-9);
            counts.saturated += u64::from(saturated);
            counts.invalid += u64::from(output.is_none());
            let pose = state.true_pose;
            Some(MepamSample {
                t_s: r.stamp_ns.saturating_sub(go_ns) as f64 * 1e-9,
                q: state.state.q,
                qdot_cmd: command,
                pose: pose.to_vector(),
                estimate: lines.and_then(|l| l.pose).map(|p| p.to_vector()),
                error_m: (pose.position_m - target.position_m).norm(),
                orientation_error_rad: orientation_error_rad(&target, &pose),
                feature_error: output.map_or(f64::NAN, |o| o.feature_error),
                saturated,
                valid: output.is_some(),
            })
        })
        .collect();
    counts.ticks = trajectory.len() as u64;
    let mut summary = MepamSummary::new(s, "realtime", &trajectory, counts, stop_reason);
    // as the five-bar's: the last feature error the law had (the last rows may lack lines)
    summary.feature_error_final =
        trajectory.iter().rev().map(|t| t.feature_error).find(|f| f.is_finite()).unwrap_or(f64::NAN);
    MepamRealtimeOutput { summary, latency, trajectory, run_name: run.name().as_str().to_string() }
}

/// Writes MEPaM's `summary.json`, `trajectory.csv` and `error.png` into `out`.
pub(crate) fn write_mepam(out: &Path, run: &MepamRealtimeOutput) -> Result<(), OutputError> {
    let json = MepamRealtimeSummaryJson { summary: &run.summary, run_name: &run.run_name, latency: &run.latency };
    write_json(&out.join("summary.json"), &json)?;
    write_mepam_trajectory(&out.join("trajectory.csv"), &run.trajectory)?;
    if run.trajectory.is_empty() {
        return Ok(()); // stopped before the platform moved: nothing to draw
    }
    write_mepam_figure(&out.join("error.png"), &run.summary, &run.trajectory)
}
