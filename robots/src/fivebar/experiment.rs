//! `thesis-fivebar`: E1 (Table 4.3.1, Figs. 4.7–4.11), E2 (Fig. 4.12) and
//! E3 (Fig. 4.6), in lockstep on the default scene.

use std::fmt::Write as _;
use std::path::Path;

use crate::fivebar::schema::{LawName, Scenario};
use kinematics::NoiseModel;
use scenario::{Noise, ScenarioError};

use super::figures::write_singularity_figure;
use crate::experiments::{self, leg_direction_and_line, run_cases, save_grid, table_head, Law, Runs};
use crate::output::OutputError;
use crate::robot::Experiment;
use crate::run::{error_figure, feature_figure, RunAll};
use crate::summary::Summary;

/// The experiment as `supervisor experiment` lists it.
pub const THESIS_FIVEBAR: Experiment = Experiment {
    name: "thesis-fivebar",
    about: "E1 (5 targets × 2 laws, Table 4.3.1), E2 (crossing the hidden singularity, Fig. 4.12), \
            E3 (singularity loci, Fig. 4.6)",
};

/// One case of an experiment.
pub struct Case {
    pub name: &'static str,
    pub target: [f64; 2],
    /// The thesis's final errors (leg-direction, line-based), where it gives them.
    pub thesis_errors_m: Option<(f64, f64)>,
}

impl experiments::Case for Case {
    fn name(&self) -> &'static str {
        self.name
    }
}

/// E1 targets (thesis Table 4.3.1) and E2 (thesis Fig. 4.12).
pub const FIVEBAR_CASES: [Case; 6] = [
    Case { name: "E1-Cd1", target: [-0.172, 0.030], thesis_errors_m: Some((0.0184, 0.0013)) },
    Case { name: "E1-Cd2", target: [-0.050, 0.080], thesis_errors_m: Some((0.0232, 0.0004)) },
    Case { name: "E1-Cd3", target: [0.036, 0.082], thesis_errors_m: Some((0.0255, 0.0007)) },
    Case { name: "E1-Cd4", target: [0.092, 0.070], thesis_errors_m: Some((0.0158, 0.0003)) },
    Case { name: "E1-Cd5", target: [0.193, 0.013], thesis_errors_m: Some((0.0471, 0.0001)) },
    Case { name: "E2", target: [0.104, 0.036], thesis_errors_m: None },
];

const LAWS: [Law<LawName>; 2] = leg_direction_and_line(LawName::Direction, LawName::Line);

/// Runs E1 + E2 with both laws on `base` (its target and law are replaced
/// per case), every run through `run_all`, writes `results.json`,
/// `table.md` and the figures to `out`; returns the table.
pub fn thesis_fivebar<E: From<OutputError> + From<ScenarioError>>(
    base: &Scenario,
    noise: Noise,
    out: &Path,
    run_all: &mut RunAll<'_, Scenario, Summary, E>,
) -> Result<String, E> {
    let runs = run_cases(out, &FIVEBAR_CASES, &LAWS, run_all, |case, law| {
        let mut s = base.clone();
        s.run.target_m = case.target;
        s.controller.law = law.law;
        s.measurement.noise = noise;
        s.validate()?;
        Ok((format!("{:<7} {:<9}", case.name, law.word), s))
    })?;
    runs.write_results(out, "thesis-fivebar", |_| ())?;

    // Figures: error against time per case (thesis Figs. 4.7–4.12).
    runs.write_case_figures(
        out,
        "errors.png",
        |law| law.label.into(),
        |case, runs| {
            let title = format!("{}: C_d = ({}, {})", case.name, case.target[0], case.target[1]);
            let fig = error_figure(&title, runs);
            if case.name == "E2" {
                let feat = feature_figure("E2: feature error (each law's own)", runs);
                save_grid(&[fig.clone(), feat], 1, &out.join("e2-features.png"))?;
            }
            Ok(vec![fig])
        },
    )?;

    // E3: singularity loci with the targets (thesis Fig. 4.6).
    let targets: Vec<(String, (f64, f64))> = FIVEBAR_CASES
        .iter()
        .map(|c| (c.name.trim_start_matches("E1-").to_string(), (c.target[0], c.target[1])))
        .collect();
    write_singularity_figure(
        &out.join("singularities.png"),
        &base.model_robot(),
        (base.plant.start_m[0], base.plant.start_m[1]),
        &targets,
    )?;

    Ok(experiments::write_table(out, fivebar_table(&runs, NoiseModel::from(noise)))?)
}

/// The thesis Table 4.3.1 with our numbers beside the thesis's.
pub fn fivebar_table(runs: &Runs<'_, Case, Law<LawName>>, noise: NoiseModel) -> String {
    let mut t = table_head(
        "thesis-fivebar",
        noise,
        "Final position error |C(t_f) - C_d| at t_f = 3 s (m). e1: leg-direction (eq. 4.23), e2: line-based (eq. 4.36).",
        "case | C_d (m) | C_f1 leg-direction | C_f2 line-based | e1 | e2 | e1/e2 | thesis e1 | thesis e2",
    );
    for (ci, case) in runs.cases.iter().enumerate() {
        let (Some(d), Some(l)) = (runs.find(ci, LAWS[0]), runs.find(ci, LAWS[1])) else {
            continue;
        };
        let (d, l) = (&d.summary, &l.summary);
        let (te1, te2) =
            case.thesis_errors_m.map_or(("-".into(), "-".into()), |(a, b)| (format!("{a:.4}"), format!("{b:.4}")));
        let _ = writeln!(
            t,
            "| {} | ({:.3}, {:.3}) | ({:.4}, {:.4}) | ({:.4}, {:.4}) | {:.2e} | {:.2e} | {:.1} | {} | {} |",
            case.name,
            case.target[0],
            case.target[1],
            d.final_position[0],
            d.final_position[1],
            l.final_position[0],
            l.final_position[1],
            d.final_error_m,
            l.final_error_m,
            d.final_error_m / l.final_error_m,
            te1,
            te2
        );
    }
    let _ = writeln!(t, "\nThesis values: Adams + Simulink with 1-pixel rounding (Table 4.3.1). E2 crosses the hidden robot's singular curve q1 = q2 (thesis Fig. 4.12).");
    t
}
