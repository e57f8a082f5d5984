//! What a MEPaM run reports: `summary.json` (the five-bar's fields, with
//! six-number poses, plus the orientation error) and `trajectory.csv`.

use std::io::Write;
use std::path::Path;

use nalgebra::Vector6;
use scenario::MepamScenario;
use serde::Serialize;

use crate::mepam_experiment::mepam_figure;
use crate::mepam_lockstep::MepamRunOutput;
use crate::OutputError;

/// One tick of a MEPaM run.
#[derive(Debug, Clone, Copy)]
pub struct MepamSample {
    pub t_s: f64,
    /// Joints `(θ_1a, θ_1b, …, θ_3b)` (rad).
    pub q: Vector6<f64>,
    pub qdot_cmd: Vector6<f64>,
    /// True pose `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub pose: Vector6<f64>,
    /// The estimator's pose (forward problem on the rods' lines).
    pub estimate: Option<Vector6<f64>>,
    /// `|p − p_d|` (m).
    pub error_m: f64,
    /// Angle of `R_dᵀ R` (rad).
    pub orientation_error_rad: f64,
    /// `|l − l_d|`.
    pub feature_error: f64,
    pub saturated: bool,
    pub valid: bool,
}

/// MEPaM's `summary.json`. Field order is fixed, so equal runs give equal bytes.
#[derive(Debug, Clone, Serialize)]
pub struct MepamSummary {
    pub robot: String,
    pub scenario: String,
    /// Always `line` (the only law for MEPaM).
    pub controller: String,
    /// The noise word of the command line.
    pub noise: String,
    /// `lockstep` or `realtime`.
    pub mode: String,
    /// `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub start: [f64; 6],
    pub target: [f64; 6],
    /// The true final pose.
    pub final_position: [f64; 6],
    /// The estimator's view of the final pose.
    pub final_position_estimated: Option<[f64; 6]>,
    /// `|p(t_f) − p_d|` (m).
    pub final_error_m: f64,
    /// Angle of `R_dᵀ R(t_f)` (rad).
    pub final_orientation_error_rad: f64,
    pub feature_error_final: f64,
    pub final_q_rad: [f64; 6],
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub duration_s: f64,
    pub ticks: u64,
    /// Both final errors within their tolerances, and no early stop.
    pub converged: bool,
    pub tolerance_m: f64,
    pub tolerance_rad: f64,
    pub saturated_ticks: u64,
    /// Ticks where the estimator or the controller failed (zero commanded).
    pub invalid_ticks: u64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

/// Counts kept during a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct MepamCounts {
    pub ticks: u64,
    pub saturated: u64,
    pub invalid: u64,
}

impl MepamSummary {
    pub fn new(
        s: &MepamScenario,
        mode: &str,
        trajectory: &[MepamSample],
        counts: MepamCounts,
        stop_reason: Option<String>,
    ) -> Self {
        let last = trajectory.last().copied();
        let six = |v: Vector6<f64>| -> [f64; 6] { v.into() };
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let final_orientation_error_rad = last.map_or(f64::NAN, |l| l.orientation_error_rad);
        Self {
            robot: s.robot.clone(),
            scenario: s.name.clone(),
            controller: "line".to_string(),
            noise: s.noise().name().to_string(),
            mode: mode.to_string(),
            start: s.start_vector(),
            target: s.target_vector(),
            final_position: last.map_or([f64::NAN; 6], |l| six(l.pose)),
            final_position_estimated: last.and_then(|l| l.estimate).map(six),
            final_error_m,
            final_orientation_error_rad,
            feature_error_final: last.map_or(f64::NAN, |l| l.feature_error),
            final_q_rad: last.map_or([f64::NAN; 6], |l| six(l.q)),
            lambda_per_s: s.controller.lambda_per_s,
            period_s: s.controller.period_s,
            duration_s: last.map_or(0.0, |l| l.t_s),
            ticks: counts.ticks,
            converged: stop_reason.is_none()
                && final_error_m <= s.run.tolerance_m
                && final_orientation_error_rad <= s.run.tolerance_rad,
            tolerance_m: s.run.tolerance_m,
            tolerance_rad: s.run.tolerance_rad,
            saturated_ticks: counts.saturated,
            invalid_ticks: counts.invalid,
            stop_reason,
        }
    }
}

/// Write MEPaM's `trajectory.csv`: one row per tick.
pub fn write_mepam_trajectory(path: &Path, trajectory: &[MepamSample]) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    let joints = ["1a", "1b", "2a", "2b", "3a", "3b"];
    let mut header = vec!["t_s".to_string()];
    header.extend(joints.iter().map(|j| format!("q{j}_rad")));
    header.extend(joints.iter().map(|j| format!("qdot{j}_cmd_rad_s")));
    header.extend(["x_m", "y_m", "z_m", "phi1_rad", "phi2_rad", "phi3_rad"].map(String::from));
    header.extend(["x_est_m", "y_est_m", "z_est_m", "phi1_est_rad", "phi2_est_rad", "phi3_est_rad"].map(String::from));
    header.extend(["error_m", "orientation_error_rad", "feature_error", "saturated", "valid"].map(String::from));
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    for s in trajectory {
        let est = s.estimate.unwrap_or(Vector6::repeat(f64::NAN));
        write!(w, "{:.6}", s.t_s).map_err(io)?;
        for v in s.q.iter() {
            write!(w, ",{v:.12}").map_err(io)?;
        }
        for v in s.qdot_cmd.iter() {
            write!(w, ",{v:.9}").map_err(io)?;
        }
        for v in s.pose.iter().chain(est.iter()) {
            write!(w, ",{v:.12}").map_err(io)?;
        }
        writeln!(
            w,
            ",{:.6e},{:.6e},{:.6e},{},{}",
            s.error_m,
            s.orientation_error_rad,
            s.feature_error,
            u8::from(s.saturated),
            u8::from(s.valid)
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Write `summary.json`, `trajectory.csv` and `error.png` (feature,
/// position and orientation error against time) of one MEPaM run into `out`.
pub fn write_mepam_run(out: &Path, run: &MepamRunOutput) -> Result<(), OutputError> {
    std::fs::create_dir_all(out).map_err(|source| OutputError::Io { path: out.to_path_buf(), source })?;
    crate::summary::write_json(&out.join("summary.json"), &run.summary)?;
    write_mepam_trajectory(&out.join("trajectory.csv"), &run.trajectory)?;
    write_mepam_figure(&out.join("error.png"), &run.summary, &run.trajectory)
}

/// `error.png` of one MEPaM run: feature, position and orientation error against time.
pub fn write_mepam_figure(path: &Path, m: &MepamSummary, trajectory: &[MepamSample]) -> Result<(), OutputError> {
    let mode = if m.mode == "realtime" { " realtime" } else { "" };
    let title = |what: &str| format!("{} {} {}{mode}: {what}", m.scenario, m.controller, m.noise);
    let runs = [(format!("lambda = {}", m.lambda_per_s), trajectory)];
    let figs = [
        mepam_figure(&title("feature error"), "feature error |e|", &runs, |s| s.feature_error),
        mepam_figure(&title("position error"), "position error (m)", &runs, |s| s.error_m),
        mepam_figure(&title("orientation error"), "orientation error (rad)", &runs, |s| s.orientation_error_rad),
    ];
    plot::save_grid_png(&figs, 1, path)
        .map_err(|e| OutputError::Plot { path: path.to_path_buf(), message: e.to_string() })
}
