//! MEPaM's `summary.json` (the five-bar's fields with six-number poses,
//! plus the orientation error and its tolerance) and what `supervisor run`
//! prints of it.

use crate::mepam::schema::MepamScenario;
use serde::Serialize;

use crate::run::RunRecord;

/// MEPaM's `summary.json`. Field order is fixed, so equal runs give equal bytes.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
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
    /// Both final errors within their tolerances, whatever ended the run
    /// (`stop_reason` says what did).
    pub converged: bool,
    pub tolerance_m: f64,
    pub tolerance_rad: f64,
    pub saturated_ticks: u64,
    /// Ticks where the estimator or the controller failed (zero commanded).
    pub invalid_ticks: u64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

impl Summary {
    pub fn new(s: &MepamScenario, r: &RunRecord<'_>) -> Self {
        let last = r.trajectory.last().copied();
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let final_orientation_error_rad = last.map_or(f64::NAN, |l| l.orientation_error_rad);
        let stop_reason = r.stop_reason.map(str::to_string);
        Self {
            robot: s.robot.clone(),
            scenario: s.name.clone(),
            controller: r.law.to_string(),
            noise: s.noise().name().to_string(),
            mode: r.mode.to_string(),
            start: s.start_vector(),
            target: s.target_vector(),
            final_position: last.map_or([f64::NAN; 6], |l| l.pose),
            final_position_estimated: last.and_then(|l| l.estimate),
            final_error_m,
            final_orientation_error_rad,
            feature_error_final: r.feature_error_final,
            final_q_rad: last.map_or([f64::NAN; 6], |l| l.q),
            lambda_per_s: s.controller.lambda_per_s,
            period_s: s.controller.period_s,
            duration_s: last.map_or(0.0, |l| l.t_s),
            ticks: r.counts.ticks,
            converged: final_error_m <= s.run.tolerance_m && final_orientation_error_rad <= s.run.tolerance_rad,
            tolerance_m: s.run.tolerance_m,
            tolerance_rad: s.run.tolerance_rad,
            saturated_ticks: r.counts.saturated,
            invalid_ticks: r.counts.invalid,
            stop_reason,
        }
    }
}

/// What `supervisor run` prints about a MEPaM run's result.
pub fn report(m: &Summary, ticks: &str) -> String {
    let pose = |x: &[f64; 6]| {
        format!("({:.4}, {:.4}, {:.4}) m, ({:.4}, {:.4}, {:.4}) rad", x[0], x[1], x[2], x[3], x[4], x[5])
    };
    let mut text = format!(
        "{} · {} law · {} noise · {} · λ = {} 1/s\n",
        m.scenario, m.controller, m.noise, m.mode, m.lambda_per_s
    );
    text += &format!("  start        {}\n", pose(&m.start));
    text += &format!("  target       {}\n", pose(&m.target));
    text += &format!("  final        {} after {:.3} s ({} {ticks})\n", pose(&m.final_position), m.duration_s, m.ticks);
    text += &format!(
        "  final error  {:.3e} m, {:.3e} rad   feature error {:.3e}\n",
        m.final_error_m, m.final_orientation_error_rad, m.feature_error_final
    );
    text += &format!(
        "  converged    {} (tolerances {} m, {} rad)",
        if m.converged { "yes" } else { "no" },
        m.tolerance_m,
        m.tolerance_rad
    );
    if m.invalid_ticks > 0 {
        text += &format!("\n  invalid      {} ticks without an estimate (zero commanded)", m.invalid_ticks);
    }
    text
}
