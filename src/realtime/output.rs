//! What a real-time run reports: the recorded rows turned into the same
//! robot summary and trajectory the lockstep runner writes (mode
//! `realtime`), plus the `latency` section; and the files.
//!
//! A row is one plant state the supervisor received, with the newest
//! command and lines at that moment. The feature error of a row is the
//! law's, evaluated afterwards on that row's lines and state by the same
//! controller the controller process runs; a row without usable lines
//! counts as an invalid tick.

use std::path::Path;

use controller::ControllerStage;
use messages::Run;
use robots::{Counts, Robot, RunRecord, Sample};
use serde::Serialize;

use super::latency::LatencySection;
use crate::lockstep::tick_sample;
use robots::OutputError;

/// One recorded plant state.
pub(crate) struct Row<R: Robot> {
    pub stamp_ns: u64,
    pub state: robots::State<R>,
    /// The newest command the supervisor had seen.
    pub command: Option<robots::Command<R>>,
    pub lines: Option<robots::Lines<R>>,
}

/// A finished real-time run.
#[derive(Debug, Clone)]
pub struct RealtimeOutput {
    pub summary: robots::Summary,
    pub latency: LatencySection,
    pub trajectory: Vec<Sample>,
    /// The iceoryx2 run name (its files were under `/dev/shm/lsv_<name>_*` and `/tmp/lsv-<name>/`).
    pub run_name: String,
    /// SIGINT or SIGTERM ended the run before its duration.
    pub interrupted: bool,
}

/// `summary.json` of a real-time run: the lockstep summary's fields, then `latency`.
#[derive(Serialize)]
struct RealtimeSummaryJson<'a, S: Serialize> {
    #[serde(flatten)]
    summary: &'a S,
    run_name: &'a str,
    latency: &'a LatencySection,
}

/// The rows as a lockstep run reports its ticks: the true pose (from the
/// plant's state), the estimator's pose, and the law's feature error
/// evaluated afterwards on each row's lines.
pub(crate) fn finish<R: Robot>(
    s: &R::Scenario,
    controller: &R::Controller,
    rows: &[Row<R>],
    go_ns: u64,
    latency: LatencySection,
    stop_reason: Option<String>,
    run: &Run,
) -> RealtimeOutput {
    let mut counts = Counts::default();
    let trajectory: Vec<Sample> = rows
        .iter()
        .map(|r| {
            let (sample, invalid) = row_sample::<R>(s, controller, r, go_ns);
            counts.saturated += u64::from(sample.saturated);
            counts.invalid += u64::from(invalid);
            sample
        })
        .collect();
    counts.ticks = trajectory.len() as u64;
    // the last feature error the law had (the last rows may lack lines)
    let feature_error_final =
        trajectory.iter().rev().map(|t| t.feature_error).find(|f| f.is_finite()).unwrap_or(f64::NAN);
    let record = RunRecord {
        mode: "realtime",
        law: controller.law(),
        trajectory: &trajectory,
        counts,
        feature_error_final,
        stop_reason: stop_reason.as_deref(),
    };
    let summary = R::summary(s, &record);
    RealtimeOutput { summary, latency, trajectory, run_name: run.name().as_str().to_string(), interrupted: false }
}

/// A row as a trajectory sample, and whether the law had no command for it
/// (an invalid tick).
fn row_sample<R: Robot>(s: &R::Scenario, controller: &R::Controller, r: &Row<R>, go_ns: u64) -> (Sample, bool) {
    let max_speed = R::settings(s).max_joint_speed_rad_s;
    let step = r.lines.as_ref().and_then(|l| controller.step(&r.state, l));
    let commanded = r.command.as_ref().map_or([0.0; robots::MAX_COORDS], R::command_joints);
    let saturated = commanded.iter().fold(0.0_f64, |m, v| m.max(v.abs())) >= max_speed * (1.0 - 1e-9);
    let t_s = r.stamp_ns.saturating_sub(go_ns) as f64 * 1e-9;
    let sample = tick_sample::<R>(s, t_s, &r.state, r.command.as_ref(), r.lines.as_ref(), step.as_ref(), saturated);
    (sample, step.is_none())
}

/// How often the live `trajectory.csv` gets the rows since the last time.
pub const LIVE_TRAJECTORY_PERIOD_NS: u64 = 100_000_000;

/// `trajectory.csv` written while the run goes, every
/// [`LIVE_TRAJECTORY_PERIOD_NS`], so a supervisor that dies loses at most
/// the last 100 ms of it; the file written at the end replaces it with the
/// same rows and the last ones.
pub(crate) struct LiveTrajectory<R: Robot> {
    controller: R::Controller,
    w: std::io::BufWriter<std::fs::File>,
    written: usize,
    last_ns: u64,
}

impl<R: Robot> LiveTrajectory<R> {
    pub fn create(s: &R::Scenario, out: &Path) -> Result<Self, OutputError> {
        let path = out.join("trajectory.csv");
        let controller = R::controller(s)
            .map_err(|e| OutputError::Io { path: path.clone(), source: std::io::Error::other(e.to_string()) })?;
        let file = std::fs::File::create(&path).map_err(OutputError::io(&path))?;
        let mut w = std::io::BufWriter::new(file);
        robots::run::write_trajectory_header(&mut w, &R::COLUMNS).map_err(OutputError::io(&path))?;
        Ok(Self { controller, w, written: 0, last_ns: 0 })
    }

    /// Writes the rows not yet written, if the period has passed at `now_ns`.
    pub fn append(&mut self, s: &R::Scenario, rows: &[Row<R>], go_ns: u64, now_ns: u64) -> std::io::Result<()> {
        if now_ns < self.last_ns + LIVE_TRAJECTORY_PERIOD_NS || self.written >= rows.len() {
            return Ok(());
        }
        self.last_ns = now_ns;
        for r in &rows[self.written..] {
            let (sample, _) = row_sample::<R>(s, &self.controller, r, go_ns);
            robots::run::write_trajectory_row(&mut self.w, &R::COLUMNS, &sample)?;
        }
        self.written = rows.len();
        std::io::Write::flush(&mut self.w)
    }
}

/// Writes `summary.json`, `trajectory.csv` and `error.png` into `out`.
pub(crate) fn write<R: Robot>(out: &Path, run: &RealtimeOutput, title: &str) -> Result<(), OutputError> {
    let json = RealtimeSummaryJson { summary: &run.summary, run_name: &run.run_name, latency: &run.latency };
    robots::write_json(&out.join("summary.json"), &json)?;
    robots::run::write_trajectory(&out.join("trajectory.csv"), &R::COLUMNS, &run.trajectory)?;
    if run.trajectory.is_empty() {
        return Ok(()); // stopped before the plant moved: nothing to draw
    }
    robots::run::write_run_figure(&out.join("error.png"), &R::COLUMNS, title, &run.trajectory)
}
