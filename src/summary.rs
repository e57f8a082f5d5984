//! What a run reports: `summary.json` and `trajectory.csv`.

use std::io::Write;
use std::path::Path;

use nalgebra::Vector2;
use scenario::Scenario;
use serde::Serialize;

use crate::lockstep::Stages;
use crate::OutputError;

/// One tick of a run.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t_s: f64,
    pub q: Vector2<f64>,
    pub qdot_cmd: Vector2<f64>,
    /// True end-effector position.
    pub position: Vector2<f64>,
    /// The estimator's end-effector position (intersection of the leg lines).
    pub estimate: Option<Vector2<f64>>,
    pub error_m: f64,
    pub feature_error: f64,
    pub saturated: bool,
    pub valid: bool,
}

/// `summary.json`. Field order is fixed, so equal runs give equal bytes.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub robot: String,
    pub scenario: String,
    /// `direction` or `line`.
    pub controller: String,
    /// The noise word of the command line.
    pub noise: String,
    /// `lockstep` or `realtime`.
    pub mode: String,
    pub start: [f64; 2],
    pub target: [f64; 2],
    pub final_position: [f64; 2],
    /// The estimator's view of the final position (intersection of the lines).
    pub final_position_estimated: Option<[f64; 2]>,
    pub final_error_m: f64,
    pub feature_error_final: f64,
    pub final_q_rad: [f64; 2],
    /// `q1 − q2` at the end (deg): its sign tells on which side of the
    /// leg-direction controller's hidden singular curve the robot ended.
    pub final_q1_minus_q2_deg: f64,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub duration_s: f64,
    pub ticks: u64,
    pub converged: bool,
    pub tolerance_m: f64,
    pub saturated_ticks: u64,
    pub invalid_ticks: u64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

impl Summary {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        s: &Scenario,
        mode: &str,
        stages: &Stages,
        trajectory: &[Sample],
        ticks: u64,
        saturated_ticks: u64,
        invalid_ticks: u64,
        stop_reason: Option<String>,
    ) -> Self {
        let last = trajectory.last().copied();
        let final_position = last.map_or([f64::NAN; 2], |l| [l.position.x, l.position.y]);
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let q = last.map_or(Vector2::repeat(f64::NAN), |l| l.q);
        Self {
            robot: s.robot.clone(),
            scenario: s.name.clone(),
            controller: stages.controller.config().law.name().to_string(),
            noise: s.noise().name().to_string(),
            mode: mode.to_string(),
            start: s.plant.start_m,
            target: s.run.target_m,
            final_position,
            final_position_estimated: last.and_then(|l| l.estimate).map(|p| [p.x, p.y]),
            final_error_m,
            feature_error_final: last.map_or(f64::NAN, |l| l.feature_error),
            final_q_rad: [q[0], q[1]],
            final_q1_minus_q2_deg: (q[0] - q[1]).to_degrees(),
            lambda_per_s: s.controller.lambda_per_s,
            period_s: s.controller.period_s,
            duration_s: last.map_or(0.0, |l| l.t_s),
            ticks,
            converged: stop_reason.is_none() && final_error_m <= s.run.tolerance_m,
            tolerance_m: s.run.tolerance_m,
            saturated_ticks,
            invalid_ticks,
            stop_reason,
        }
    }
}

/// Write `trajectory.csv`: one row per tick.
pub fn write_trajectory(path: &Path, trajectory: &[Sample]) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "t_s,q1_rad,q2_rad,qdot1_cmd_rad_s,qdot2_cmd_rad_s,x_m,y_m,x_est_m,y_est_m,error_m,feature_error,saturated,valid").map_err(io)?;
    for s in trajectory {
        let (xe, ye) = s.estimate.map_or((f64::NAN, f64::NAN), |p| (p.x, p.y));
        writeln!(
            w,
            "{:.6},{:.12},{:.12},{:.9},{:.9},{:.12},{:.12},{:.12},{:.12},{:.6e},{:.6e},{},{}",
            s.t_s,
            s.q[0],
            s.q[1],
            s.qdot_cmd[0],
            s.qdot_cmd[1],
            s.position.x,
            s.position.y,
            xe,
            ye,
            s.error_m,
            s.feature_error,
            u8::from(s.saturated),
            u8::from(s.valid)
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Write any serialisable value as pretty JSON with a final newline.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| OutputError::Json { path: path.to_path_buf(), message: e.to_string() })?;
    text.push('\n');
    std::fs::write(path, text).map_err(|source| OutputError::Io { path: path.to_path_buf(), source })
}
