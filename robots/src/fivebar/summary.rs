//! The five-bar's `summary.json` and what `supervisor run` prints of it.

use crate::fivebar::schema::Scenario;
use serde::Serialize;

use crate::run::RunRecord;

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
    pub fn new(s: &Scenario, r: &RunRecord<'_>) -> Self {
        let last = r.trajectory.last().copied();
        let final_position = last.map_or([f64::NAN; 2], |l| [l.pose[0], l.pose[1]]);
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let q = last.map_or([f64::NAN; 2], |l| [l.q[0], l.q[1]]);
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
            final_position_estimated: last.and_then(|l| l.estimate).map(|p| [p[0], p[1]]),
            final_error_m,
            feature_error_final: r.feature_error_final,
            final_q_rad: q,
            final_q1_minus_q2_deg: (q[0] - q[1]).to_degrees(),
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

/// What `supervisor run` prints about a five-bar run's result.
pub fn report(m: &Summary, ticks: &str) -> String {
    format!(
        "{} · {} law · {} noise · {}\n  start        ({:.4}, {:.4}) m\n  target       ({:.4}, {:.4}) m\n  \
         final        ({:.6}, {:.6}) m after {:.3} s ({} {ticks})\n  final error  {:.3e} m   feature error {:.3e}\n  \
         converged    {} (tolerance {} m)",
        m.scenario,
        m.controller,
        m.noise,
        m.mode,
        m.start[0],
        m.start[1],
        m.target[0],
        m.target[1],
        m.final_position[0],
        m.final_position[1],
        m.duration_s,
        m.ticks,
        m.final_error_m,
        m.feature_error_final,
        if m.converged { "yes" } else { "no" },
        m.tolerance_m
    )
}
