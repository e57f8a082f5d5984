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
use serde::Serialize;

use super::figures::{write_singularity_map, Mark, HIDDEN_LEVELS};
use super::schema::{DeltaLawName, DeltaScenario};
use crate::output::{create_dir, write_json, OutputError};
use crate::robot::Experiment;
use crate::run::{error_figure, RunAll, RunOutput, Sample};
use crate::summary::Summary;

/// The experiment as `supervisor experiment` lists it.
pub const DELTA: Experiment = Experiment {
    name: "delta",
    about: "both laws from p0 to 5 targets over the working box, one across the leg-direction \
            law's hidden singularity; singularity map",
};

/// One target of the experiment.
pub struct Case {
    pub name: &'static str,
    pub target: [f64; 3],
    pub about: &'static str,
}

pub const DELTA_CASES: [Case; 5] = [
    Case { name: "T1", target: [0.12, 0.10, -0.52], about: "high, +x +y" },
    Case { name: "T2", target: [-0.15, 0.08, -0.72], about: "low, -x +y" },
    Case { name: "T3", target: [0.06, -0.15, -0.80], about: "near the floor, -y" },
    Case { name: "T4", target: [-0.12, -0.12, -0.58], about: "-x -y" },
    Case { name: "T5", target: [0.0, 0.0, -0.50], about: "above p0: across the hidden singular point" },
];

const LAWS: [DeltaLawName; 2] = [DeltaLawName::Direction, DeltaLawName::Line];

fn law_word(l: DeltaLawName) -> &'static str {
    match l {
        DeltaLawName::Direction => "direction",
        DeltaLawName::Line => "line",
        DeltaLawName::LineJoint => "line-joint",
    }
}

/// A run of the experiment: its summary with the case name.
#[derive(Debug, Clone, Serialize)]
pub struct CaseRun {
    pub case: String,
    #[serde(flatten)]
    pub summary: Summary,
}

#[derive(Debug, Clone, Serialize)]
pub struct Results {
    pub experiment: String,
    pub runs: Vec<CaseRun>,
}

/// Runs every case with both laws on `base` (its target and law replaced per
/// case), every run through `run_all`; writes `results.json`, `table.md`,
/// the figures and the singularity map to `out`; returns the table.
pub fn delta<E: From<OutputError> + From<ScenarioError>>(
    base: &DeltaScenario,
    noise: Noise,
    out: &Path,
    run_all: &mut RunAll<'_, DeltaScenario, Summary, E>,
) -> Result<String, E> {
    create_dir(out)?;
    let mut keys = Vec::with_capacity(DELTA_CASES.len() * LAWS.len());
    let mut cases = Vec::with_capacity(keys.capacity());
    for (ci, case) in DELTA_CASES.iter().enumerate() {
        for law in LAWS {
            let mut s = base.clone();
            s.run.target_m = case.target;
            s.controller.law = law;
            s.measurement.noise = noise;
            s.validate()?;
            keys.push((ci, law));
            cases.push((format!("{:<3} {:<9}", case.name, law_word(law)), s));
        }
    }
    let outputs: Vec<(usize, DeltaLawName, RunOutput<Summary>)> =
        keys.into_iter().zip(run_all(cases)?).map(|((ci, law), o)| (ci, law, o)).collect();
    let runs = outputs
        .iter()
        .map(|(ci, _, o)| CaseRun { case: DELTA_CASES[*ci].name.to_string(), summary: o.summary.clone() })
        .collect();
    let results = Results { experiment: "delta".to_string(), runs };
    write_json(&out.join("results.json"), &results)?;

    let mut figs = Vec::new();
    for (ci, case) in DELTA_CASES.iter().enumerate() {
        let runs: Vec<(&str, &[Sample])> = outputs
            .iter()
            .filter(|(c, _, _)| *c == ci)
            .map(|(_, law, o)| {
                (if *law == DeltaLawName::Line { "line-based" } else { "leg-direction" }, o.trajectory.as_slice())
            })
            .collect();
        let t = case.target;
        let fig = error_figure(&format!("{}: p_d = ({}, {}, {})", case.name, t[0], t[1], t[2]), &runs);
        let path = out.join(format!("{}.png", case.name.to_lowercase()));
        fig.save_png(&path).map_err(OutputError::plot(&path))?;
        figs.push(fig);
    }
    let grid = out.join("errors.png");
    plot::save_grid_png(&figs, 2, &grid).map_err(OutputError::plot(&grid))?;

    let mut marks: Vec<Mark> = vec![("p0".to_string(), base.plant.start_m)];
    marks.extend(DELTA_CASES.iter().map(|c| (c.name.to_string(), c.target)));
    // where a leg-direction run ended away from its target
    for (ci, law, o) in &outputs {
        if *law == DeltaLawName::Direction && !o.summary.converged {
            let f = &o.summary.final_position;
            marks.push((format!("{} dir. end", DELTA_CASES[*ci].name), [f[0], f[1], f[2]]));
        }
    }
    let [_, vertical] = write_singularity_map(&out.join("singularities.png"), &base.model_robot(), -0.536, &marks)?;

    let settle: Vec<(usize, DeltaLawName, Option<f64>)> = outputs
        .iter()
        .map(|(ci, law, o)| (*ci, *law, settle_time_s(&o.trajectory, settled_m(NoiseModel::from(noise)))))
        .collect();
    let table = delta_table(&results, &settle, NoiseModel::from(noise), vertical.hidden_min.0);
    let path = out.join("table.md");
    std::fs::write(&path, &table).map_err(OutputError::io(&path))?;
    Ok(table)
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

fn find<'a>(results: &'a Results, case: &str, law: &str) -> Option<&'a Summary> {
    results.runs.iter().find(|r| r.case == case && r.summary.controller == law).map(|r| &r.summary)
}

/// The experiment's table: final errors of both laws per target.
pub fn delta_table(
    results: &Results,
    settle: &[(usize, DeltaLawName, Option<f64>)],
    noise: NoiseModel,
    hidden_min: f64,
) -> String {
    let settled = |ci: usize, law: DeltaLawName| {
        settle
            .iter()
            .find(|(c, l, _)| *c == ci && *l == law)
            .and_then(|(_, _, t)| *t)
            .map_or("never".to_string(), |t| format!("{t:.3}"))
    };
    let mut t = String::new();
    let _ = writeln!(t, "# delta, noise `{}`, lockstep\n", noise.name());
    let _ = writeln!(
        t,
        "Final platform error |p(t_f) - p_d| (m). e1: leg-direction law, e2: line-based law. \
         h: the hidden robot's measure l_b s_min(N^T) where the leg-direction run ended (0 on its singularity). \
         t1, t2: from when each error stays within {:e} m.\n",
        settled_m(noise)
    );
    let _ = writeln!(t, "| case | p_d (m) | p_f leg-direction | e1 | h | t1 (s) | e2 | t2 (s) | about |");
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|");
    for (ci, case) in DELTA_CASES.iter().enumerate() {
        let (Some(d), Some(l)) = (find(results, case.name, "direction"), find(results, case.name, "line")) else {
            continue;
        };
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
            settled(ci, DeltaLawName::Direction),
            l.final_error_m,
            settled(ci, DeltaLawName::Line),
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
