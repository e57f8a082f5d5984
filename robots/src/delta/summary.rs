//! The Delta's `summary.json` and what `supervisor run` prints of it.

use serde::Serialize;

use crate::run::RunRecord;

use super::model::Delta;
use super::schema::DeltaScenario;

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
    /// Platform points (m).
    pub start: [f64; 3],
    pub target: [f64; 3],
    pub final_position: [f64; 3],
    /// The estimator's view of the final platform point (from the three lines).
    pub final_position_estimated: Option<[f64; 3]>,
    pub final_error_m: f64,
    pub feature_error_final: f64,
    pub final_q_rad: [f64; 3],
    /// `l_b σ_min(Nᵀ)` of the model at the final point: how far the
    /// leg-direction law's hidden robot is from its singularity (0 on it).
    pub final_hidden_robot_measure: f64,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub duration_s: f64,
    pub ticks: u64,
    pub converged: bool,
    pub tolerance_m: f64,
    pub saturated_ticks: u64,
    /// Ticks where the estimator or the controller failed (zero commanded).
    pub invalid_ticks: u64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

fn three(v: &[f64; crate::run::MAX_COORDS]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// The hidden-robot measure of `model` at `p` (NaN where it has none).
pub fn hidden_robot_measure(model: &Delta, p: &[f64; 3]) -> f64 {
    let p = nalgebra::Vector3::from(*p);
    model.ik(&p).and_then(|theta| model.hidden_robot_measure(&p, &theta)).map_or(f64::NAN, |m| m.normalised)
}

impl Summary {
    pub fn new(s: &DeltaScenario, r: &RunRecord<'_>) -> Self {
        let last = r.trajectory.last().copied();
        let final_position = last.map_or([f64::NAN; 3], |l| three(&l.pose));
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let stop_reason = r.stop_reason.map(str::to_string);
        Self {
            robot: s.robot.clone(),
            scenario: s.name.clone(),
            controller: r.law.to_string(),
            noise: s.noise().name().to_string(),
            mode: r.mode.to_string(),
            start: s.plant.start_m,
            target: s.run.target_m,
            final_position,
            final_position_estimated: last.and_then(|l| l.estimate).map(|p| three(&p)),
            final_error_m,
            feature_error_final: r.feature_error_final,
            final_q_rad: last.map_or([f64::NAN; 3], |l| three(&l.q)),
            final_hidden_robot_measure: hidden_robot_measure(&s.model_robot(), &final_position),
            lambda_per_s: s.controller.lambda_per_s,
            period_s: s.controller.period_s,
            duration_s: last.map_or(0.0, |l| l.t_s),
            ticks: r.counts.ticks,
            converged: final_error_m <= s.run.tolerance_m,
            tolerance_m: s.run.tolerance_m,
            saturated_ticks: r.counts.saturated,
            invalid_ticks: r.counts.invalid,
            stop_reason,
        }
    }
}

/// What `supervisor run` prints about a Delta run's result.
pub fn report(m: &Summary, ticks: &str) -> String {
    let p = |x: &[f64; 3]| format!("({:.4}, {:.4}, {:.4}) m", x[0], x[1], x[2]);
    let mut text = format!(
        "{} · {} law · {} noise · {} · λ = {} 1/s\n",
        m.scenario, m.controller, m.noise, m.mode, m.lambda_per_s
    );
    text += &format!("  start        {}\n", p(&m.start));
    text += &format!("  target       {}\n", p(&m.target));
    let f = &m.final_position;
    text += &format!(
        "  final        ({:.6}, {:.6}, {:.6}) m after {:.3} s ({} {ticks})\n",
        f[0], f[1], f[2], m.duration_s, m.ticks
    );
    text += &format!("  final error  {:.3e} m   feature error {:.3e}\n", m.final_error_m, m.feature_error_final);
    text += &format!("  converged    {} (tolerance {} m)", if m.converged { "yes" } else { "no" }, m.tolerance_m);
    if m.invalid_ticks > 0 {
        text += &format!("\n  invalid      {} ticks without an estimate (zero commanded)", m.invalid_ticks);
    }
    text
}
