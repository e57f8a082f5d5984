//! `gough`: from home, the leg-direction and the line-based law to six
//! targets spread over the working box (corners high and low, rotations up
//! to 0.25 rad about every axis), in lockstep on the scene given;
//! `results.json`, `table.md` and, per target, the position and orientation
//! errors against time.

use std::fmt::Write as _;
use std::path::Path;

use kinematics::NoiseModel;
use scenario::{LawName, Noise, ScenarioError};

use super::schema::GoughScenario;
use crate::experiments::{self, leg_direction_and_line, run_cases, table_head, Law};
use crate::output::OutputError;
use crate::robot::Experiment;
use crate::run::{error_figure, time_figure, RunAll};
use crate::summary::Summary;

pub const GOUGH: Experiment = Experiment {
    name: "gough",
    about: "the leg-direction and the line-based law from home to 6 targets over the working box",
};

/// One target: `(x, y, z)` (m) and a rotation vector (rad).
pub type Case = experiments::Target<[f64; 6]>;

pub const CASES: [Case; 6] = [
    Case { name: "T1", target: [0.05, 0.04, 0.50, 0.0, 0.0, 0.20], about: "+x +y, turned about z" },
    Case { name: "T2", target: [-0.05, 0.03, 0.42, 0.10, -0.10, 0.0], about: "low, -x +y, tilted" },
    Case { name: "T3", target: [0.04, -0.05, 0.54, -0.15, 0.05, -0.10], about: "high, +x -y" },
    Case { name: "T4", target: [-0.06, -0.06, 0.46, 0.0, 0.20, 0.15], about: "the -x -y corner" },
    Case { name: "T5", target: [0.0, 0.0, 0.56, 0.20, 0.10, -0.20], about: "top of the box, turned" },
    Case { name: "T6", target: [0.06, 0.0, 0.40, 0.0, -0.25, 0.0], about: "bottom, 0.25 rad about y" },
];

const LAWS: [Law<LawName>; 2] = leg_direction_and_line(LawName::Direction, LawName::Line);

pub fn gough<E: From<OutputError> + From<ScenarioError>>(
    base: &GoughScenario,
    noise: Noise,
    out: &Path,
    run_all: &mut RunAll<'_, GoughScenario, Summary, E>,
) -> Result<String, E> {
    let runs = run_cases(out, &CASES, &LAWS, run_all, |case, law| {
        let mut s = base.clone();
        s.set_target(case.target);
        s.controller.law = law.law;
        s.controller.sub_goals = None;
        s.measurement.noise = noise;
        s.validate()?;
        Ok((format!("{:<3} {:<9}", case.name, law.word), s))
    })?;
    runs.write_results(out, "gough", |_| ())?;
    runs.write_case_figures(
        out,
        "errors.png",
        |law| law.label.into(),
        |case, runs| {
            let t = case.target;
            let title =
                format!("{}: x_d = ({}, {}, {}), r_d = ({}, {}, {})", case.name, t[0], t[1], t[2], t[3], t[4], t[5]);
            let rotation =
                time_figure(&format!("{}: orientation", case.name), "orientation error (rad)", runs, false, |s| {
                    s.orientation_error_rad
                });
            Ok(vec![error_figure(&title, runs), rotation])
        },
    )?;
    let about = "Final platform errors |p(t_f) - p_d| (m) and angle of R R_d^T (rad). \
                 1: leg-direction law, 2: line-based law, both on the observed legs of the scene.";
    let mut t = table_head(
        "gough",
        NoiseModel::from(noise),
        about,
        "case | x_d | e1 (m) | a1 (rad) | e2 (m) | a2 (rad) | about",
    );
    for (ci, case) in CASES.iter().enumerate() {
        let (Some(d), Some(l)) = (runs.find(ci, LAWS[0]), runs.find(ci, LAWS[1])) else { continue };
        let (d, l) = (&d.summary, &l.summary);
        let angle = |s: &Summary| s.final_orientation_error_rad.unwrap_or(f64::NAN);
        let x = case.target.map(|v| format!("{v}")).join(", ");
        let _ = writeln!(
            t,
            "| {} | ({x}) | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} |",
            case.name,
            d.final_error_m,
            angle(d),
            l.final_error_m,
            angle(l),
            case.about
        );
    }
    Ok(experiments::write_table(out, t)?)
}
