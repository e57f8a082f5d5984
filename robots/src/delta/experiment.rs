//! `delta`: from the start `p0`, both laws to five targets spread over the
//! working box, in lockstep on the default scene; `results.json`,
//! `table.md`, error-against-time figures and the singularity map.
//!
//! The targets: four spread over the box (high and low, all four
//! quadrants, near its corners), and `T5` straight above the start on the
//! z axis, whose path crosses the leg-direction law's hidden singular point
//! (every upper arm horizontal, `(0, 0, −0.536)` for the default geometry).
//! On the z axis the forearm directions cannot tell `θ` from its mirror
//! image: the leg-direction law's desired directions are met at two points,
//! and it settles at the one on the start's side of the singular point, not
//! at the target. The map shows why.

use std::fmt::Write as _;
use std::path::Path;

use kinematics::NoiseModel;
use scenario::{Noise, ScenarioError};

use super::figures::{write_singularity_map, Mark, HIDDEN_LEVELS};
use super::schema::{DeltaLawName, DeltaScenario};
use crate::experiments::{self, leg_direction_and_line, run_cases, table_head, Law, Runs};
use crate::output::OutputError;
use crate::robot::Experiment;
use crate::run::{error_figure, RunAll, Sample};
use crate::summary::Summary;

/// The experiment as `supervisor experiment` lists it.
pub const DELTA: Experiment = Experiment {
    name: "delta",
    about: "both laws from p0 to 5 targets over the working box, one across the leg-direction \
            law's hidden singularity; singularity map",
};

/// One target of the experiment.
pub type Case = experiments::Target<[f64; 3]>;

pub const DELTA_CASES: [Case; 5] = [
    Case { name: "T1", target: [0.12, 0.10, -0.52], about: "high, +x +y" },
    Case { name: "T2", target: [-0.15, 0.08, -0.72], about: "low, -x +y" },
    Case { name: "T3", target: [0.06, -0.15, -0.80], about: "near the floor, -y" },
    Case { name: "T4", target: [-0.12, -0.12, -0.58], about: "-x -y" },
    Case { name: "T5", target: [0.0, 0.0, -0.50], about: "above p0: across the hidden singular point" },
];

const LAWS: [Law<DeltaLawName>; 2] = leg_direction_and_line(DeltaLawName::Direction, DeltaLawName::Line);

/// Runs every case with both laws on `base` (its target and law replaced per
/// case), every run through `run_all`; writes `results.json`, `table.md`,
/// the figures and the singularity map to `out`; returns the table.
pub fn delta<E: From<OutputError> + From<ScenarioError>>(
    base: &DeltaScenario,
    noise: Noise,
    out: &Path,
    run_all: &mut RunAll<'_, DeltaScenario, Summary, E>,
) -> Result<String, E> {
    let runs = run_cases(out, &DELTA_CASES, &LAWS, run_all, |case, law| {
        let mut s = base.clone();
        s.run.target_m = case.target;
        s.controller.law = law.law;
        s.measurement.noise = noise;
        s.validate()?;
        Ok((format!("{:<3} {:<9}", case.name, law.word), s))
    })?;
    runs.write_results(out, "delta", |_| ())?;

    runs.write_case_figures(
        out,
        "errors.png",
        |law| law.label.into(),
        |case, runs| {
            let t = case.target;
            Ok(vec![error_figure(&format!("{}: p_d = ({}, {}, {})", case.name, t[0], t[1], t[2]), runs)])
        },
    )?;

    let mut marks: Vec<Mark> = vec![("p0".to_string(), base.plant.start_m)];
    marks.extend(DELTA_CASES.iter().map(|c| (c.name.to_string(), c.target)));
    // where a leg-direction run ended away from its target
    for r in &runs.runs {
        if r.variant == LAWS[0] && !r.output.summary.converged {
            let f = &r.output.summary.final_position;
            marks.push((format!("{} dir. end", DELTA_CASES[r.case].name), [f[0], f[1], f[2]]));
        }
    }
    let [_, vertical] = write_singularity_map(&out.join("singularities.png"), &base.model_robot(), -0.536, &marks)?;

    let table = delta_table(&runs, NoiseModel::from(noise), vertical.hidden_min.0);
    Ok(experiments::write_table(out, table)?)
}

/// The error a run must stay under to count as settled in the table (m):
/// 1 µm with exact edges, 0.1 mm on rendered frames (what their sub-pixel
/// edges give), 1 cm with edges rounded to pixels.
pub fn settled_m(noise: NoiseModel) -> f64 {
    match noise {
        NoiseModel::Ideal => 1e-6,
        NoiseModel::Rendered => 1e-4,
        NoiseModel::ThesisRounding => 1e-2,
    }
}

/// The time from which the position error stays at or below `limit_m`, if
/// it does by the end of the run.
pub fn settle_time_s(trajectory: &[Sample], limit_m: f64) -> Option<f64> {
    let last_above = trajectory.iter().rposition(|s| !(s.error_m <= limit_m));
    match last_above {
        None => trajectory.first().map(|s| s.t_s),
        Some(k) => trajectory.get(k + 1).map(|s| s.t_s),
    }
}

/// The experiment's table: final errors of both laws per target.
pub fn delta_table(runs: &Runs<'_, Case, Law<DeltaLawName>>, noise: NoiseModel, hidden_min: f64) -> String {
    let settled = |ci: usize, law: Law<DeltaLawName>| {
        runs.find(ci, law)
            .and_then(|o| settle_time_s(&o.trajectory, settled_m(noise)))
            .map_or("never".to_string(), |t| format!("{t:.3}"))
    };
    let about = format!(
        "Final platform error |p(t_f) - p_d| (m). e1: leg-direction law, e2: line-based law. \
         h: the hidden robot's measure l_b s_min(N^T) where the leg-direction run ended (0 on its singularity). \
         t1, t2: from when each error stays within {:e} m.",
        settled_m(noise)
    );
    let columns = "case | p_d (m) | p_f leg-direction | e1 | h | t1 (s) | e2 | t2 (s) | about";
    let mut t = table_head("delta", noise, &about, columns);
    for (ci, case) in runs.cases.iter().enumerate() {
        let (Some(d), Some(l)) = (runs.find(ci, LAWS[0]), runs.find(ci, LAWS[1])) else {
            continue;
        };
        let (d, l) = (&d.summary, &l.summary);
        let p = case.target;
        let f = &d.final_position;
        let _ = writeln!(
            t,
            "| {} | ({:.3}, {:.3}, {:.3}) | ({:.4}, {:.4}, {:.4}) | {:.2e} | {:.3} | {} | {:.2e} | {} | {} |",
            case.name,
            p[0],
            p[1],
            p[2],
            f[0],
            f[1],
            f[2],
            d.final_error_m,
            d.fields.get("final_hidden_robot_measure").unwrap_or(f64::NAN),
            settled(ci, LAWS[0]),
            l.final_error_m,
            settled(ci, LAWS[1]),
            case.about
        );
    }
    let _ = writeln!(
        t,
        "\nThe map (singularities.png) marks the hidden robot's measure below {} and {}; its smallest value on \
         the vertical slice y = 0 is {hidden_min:.3}.",
        HIDDEN_LEVELS[0], HIDDEN_LEVELS[1]
    );
    t
}
