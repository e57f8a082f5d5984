//! Thesis reproduction `thesis-mepam` (thesis 5.6): the
//! line-based law from X0 to each of X_d1 … X_d5 with λ = 1 and λ = 10, in
//! lockstep on the default MEPaM scene; `results.json`, `table.md` (the
//! thesis gives no table for MEPaM: ours) and the feature-error and
//! pose-error figures against time (thesis Figs. 5.8–5.12).

use std::fmt::Write as _;
use std::path::Path;

use crate::mepam::schema::MepamScenario;
use kinematics::NoiseModel;
use scenario::{Noise, ScenarioError};
use serde::Serialize;

use crate::experiments::{self, run_cases, table_head, Runs};
use crate::output::OutputError;
use crate::robot::Experiment;
use crate::run::{time_figure, RunAll};
use crate::summary::Summary;

/// The experiment as `supervisor experiment` lists it.
pub const THESIS_MEPAM: Experiment = Experiment {
    name: "thesis-mepam",
    about: "E4 (thesis 5.6): the line-based law from X0 to X_d1 … X_d5 with λ = 1 and λ = 10; feature and \
            pose error against time (Figs. 5.8–5.12)",
};

/// One target of the thesis's MEPaM runs.
pub struct MepamCase {
    pub name: &'static str,
    /// `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub target: [f64; 6],
}

impl experiments::Case for MepamCase {
    fn name(&self) -> &'static str {
        self.name
    }
}

/// Thesis 5.6 targets (`docs/mepam.md`).
pub const MEPAM_CASES: [MepamCase; 5] = [
    MepamCase { name: "X_d1", target: [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722] },
    MepamCase { name: "X_d2", target: [0.052, 0.027, 0.174, -0.888, 0.298, 0.554] },
    MepamCase { name: "X_d3", target: [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013] },
    MepamCase { name: "X_d4", target: [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806] },
    MepamCase { name: "X_d5", target: [0.043, 0.059, 0.259, -1.096, -0.448, -1.200] },
];

/// The gains of the thesis runs (1/s).
pub const MEPAM_LAMBDAS: [f64; 2] = [1.0, 10.0];

/// What `results.json` says of a run besides its case and summary.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Gain {
    pub lambda: f64,
}

/// How often a series rose from one tick to the next, and its largest
/// rise relative to the value it rose from (non-finite samples skipped):
/// `(0, 0.0)` for a series that decreases monotonically.
pub fn rises(values: impl Iterator<Item = f64>) -> (usize, f64) {
    let (mut prev, mut count, mut largest) = (f64::NAN, 0, 0.0_f64);
    for v in values.filter(|v| v.is_finite()) {
        if v > prev {
            count += 1;
            largest = largest.max(if prev > 0.0 { (v - prev) / prev } else { f64::INFINITY });
        }
        prev = v;
    }
    (count, largest)
}

/// Runs the five targets with both gains on `base` (its target, gain and
/// noise are replaced per run), every run through `run_all`, writes
/// `results.json`, `table.md` and the figures to `out`; returns the table.
pub fn thesis_mepam<E: From<OutputError> + From<ScenarioError>>(
    base: &MepamScenario,
    noise: Noise,
    out: &Path,
    run_all: &mut RunAll<'_, MepamScenario, Summary, E>,
) -> Result<String, E> {
    let runs = run_cases(out, &MEPAM_CASES, &MEPAM_LAMBDAS, run_all, |case, lambda| {
        let mut s = base.clone();
        s.set_target(case.target);
        s.controller.lambda_per_s = lambda;
        s.measurement.noise = noise;
        s.validate()?;
        Ok((format!("{} lambda = {lambda:<4}", case.name), s))
    })?;
    runs.write_results(out, "thesis-mepam", |lambda| Gain { lambda })?;

    // per target: feature error, position error, orientation error against time
    runs.write_case_figures(
        out,
        "features.png",
        |lambda| format!("lambda = {lambda}"),
        |case, runs| {
            let title = |what: &str| format!("{} {what}", case.name);
            Ok(vec![
                time_figure(&title("feature error"), "feature error |e|", runs, false, |s| s.feature_error),
                time_figure(&title("position error"), "position error (m)", runs, false, |s| s.error_m),
                time_figure(&title("orientation error"), "orientation error (rad)", runs, false, |s| {
                    s.orientation_error_rad
                }),
            ])
        },
    )?;

    Ok(experiments::write_table(out, mepam_table(&runs, NoiseModel::from(noise)))?)
}

/// Our table of the MEPaM runs: final pose and errors per target and gain.
pub fn mepam_table(runs: &Runs<'_, MepamCase, f64>, noise: NoiseModel) -> String {
    let mut t = table_head(
        "thesis-mepam",
        noise,
        "Line-based law (thesis 5.3.3-5.3.4) from X0 = (0, 0, 0.180, -pi/4, 0, 0), 3 s. Position error |p(t_f) - p_d| (m), \
         orientation error = angle of R_d^T R(t_f) (rad), feature error |l - l_d|. The thesis gives no table for MEPaM, \
         only the error curves (Figs. 5.8-5.12). Rises: the ticks (of 3000) at which |e|, or the position or \
         orientation error, grew from the tick before, and |e|'s largest such rise relative to its value then \
         (0: decreasing monotonically; where a lambda = 10 run has reached its floor, round-off without noise, the \
         measurement's otherwise, the errors rise and fall there).",
        "case | lambda (1/s) | final pose (x, y, z m; phi1, phi2, phi3 rad) | position error (m) | orientation error (rad) \
         | feature error | rises of abs(e) | largest | rises of position, orientation error | converged",
    );
    for run in &runs.runs {
        let s = &run.output.summary;
        let p = &s.final_position;
        let traj = &run.output.trajectory;
        let (feature_rises, largest) = rises(traj.iter().map(|x| x.feature_error));
        let (position_rises, _) = rises(traj.iter().map(|x| x.error_m));
        let (orientation_rises, _) = rises(traj.iter().map(|x| x.orientation_error_rad));
        let _ = writeln!(
            t,
            "| {} | {} | ({:.5}, {:.5}, {:.5}; {:.5}, {:.5}, {:.5}) | {:.2e} | {:.2e} | {:.2e} | {} | {:.1e} | {}, {} | {} |",
            runs.cases[run.case].name,
            run.variant,
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            s.final_error_m,
            s.final_orientation_error_rad.unwrap_or(f64::NAN),
            s.feature_error_final,
            feature_rises,
            largest,
            position_rises,
            orientation_rises,
            if s.converged { "yes" } else { "no" }
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::rises;

    #[test]
    fn rises_counts_every_increase_and_the_largest_relative_one() {
        assert_eq!(rises([3.0, 2.0, 1.0, 0.5].into_iter()), (0, 0.0));
        let (count, largest) = rises([4.0, 2.0, 2.5, 1.0, 1.1, f64::NAN, 0.5].into_iter());
        assert_eq!(count, 2);
        assert!((largest - 0.25).abs() < 1e-12, "{largest}");
        // equal values are no rise; a rise from zero is infinitely large
        assert_eq!(rises([1.0, 1.0].into_iter()), (0, 0.0));
        assert_eq!(rises([0.0, 1e-9].into_iter()), (1, f64::INFINITY));
    }
}
