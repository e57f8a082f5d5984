//! Studies beyond the thesis, for any robot: each law under a sweep of one
//! condition at a time, from the scenario's start to its target, every run
//! in lockstep and reduced at once to its final error and its steady-state
//! jitter.
//!
//! - `calibration`: the truth differs from the model in one way at a time,
//!   ideal edges, so the only error is the mismatch: the robot's link
//!   lengths or base points (0.1–3 mm) or its legs' radius (1–10 %)
//!   (`plant.true_geometry`, each robot saying what these are for it); the
//!   camera's position (0.1–3 mm along a fixed direction) or orientation
//!   (0.05–1° about a fixed axis) (`camera.true_pose`); its focal lengths
//!   (0.1–3 %) or principal point (0.3–10 px) (`camera.true_intrinsics`).
//! - `noise`: rendered frames with seeded Gaussian pixel noise σ ∈ {0, 0.5,
//!   1, 2, 4} grey levels and 1, 2, 4 or 8 supersamples per pixel axis.
//!
//! Each writes `results.json`, `table.md` and a figure (`calibration.png`,
//! log-log; `noise.png`), PNG and SVG.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Unit, UnitQuaternion, Vector3};
use plot::{Figure, Scale, Series, PALETTE};
use robots::{GeometryMismatch, OutputError, Robot, RunOutput};
use scenario::{Noise, PoseSection};
use serde::Serialize;

use crate::error::RunError;
use crate::shards::{self, Source};
use crate::{lockstep, parallel};

/// The studies, by the name `supervisor experiment` takes.
pub const STUDIES: [&str; 2] = ["calibration", "noise"];

/// Camera position mismatches (m), along [`POSITION_DIRECTION`].
pub const POSITION_SIZES_M: [f64; 4] = [1e-4, 3e-4, 1e-3, 3e-3];
/// Leg radius mismatches (%).
pub const RADIUS_SIZES_PCT: [f64; 3] = [1.0, 3.0, 10.0];
/// Focal length mismatches (%, both `fx` and `fy`).
pub const FOCAL_SIZES_PCT: [f64; 4] = [0.1, 0.3, 1.0, 3.0];
/// Principal point mismatches (px, along `(1, 1)/√2` in the image).
pub const PRINCIPAL_POINT_SIZES_PX: [f64; 4] = [0.3, 1.0, 3.0, 10.0];
/// Camera orientation mismatches (degrees), about [`ROTATION_AXIS`].
pub const ORIENTATION_SIZES_DEG: [f64; 4] = [0.05, 0.1, 0.3, 1.0];
/// Pixel noise σ (grey levels) of the noise study.
pub const NOISE_SIGMAS: [f64; 5] = [0.0, 0.5, 1.0, 2.0, 4.0];
/// Supersamples per pixel axis of the noise study.
pub const SUPERSAMPLING: [u32; 4] = [1, 2, 4, 8];
/// The camera's true position is off along `(1, 1, 1)/√3` (base frame).
pub const POSITION_DIRECTION: [f64; 3] = [1.0, 1.0, 1.0];
/// The camera's true axes are turned about `(1, −1, 1)/√3` (base frame).
pub const ROTATION_AXIS: [f64; 3] = [1.0, -1.0, 1.0];
/// The jitter is taken over the run's last this many seconds (or its last
/// fifth, if shorter).
pub const JITTER_WINDOW_S: f64 = 0.5;

/// One run of a study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyPoint {
    /// What was varied (`camera position`, `camera orientation`, `pixel
    /// noise, 4×4 supersamples`).
    pub kind: String,
    /// Its size, in `unit`.
    pub size: f64,
    pub unit: String,
    pub law: String,
    pub final_error_m: Option<f64>,
    /// The final orientation error (rad), for a robot whose pose has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_orientation_error_rad: Option<f64>,
    /// RMS distance of the position from its mean over the run's end (m).
    pub jitter_m: Option<f64>,
    pub converged: bool,
    /// Why the run stopped early, or why it could not run.
    pub stop_reason: Option<String>,
}

/// `results.json` of a study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResults {
    pub experiment: String,
    pub robot: String,
    pub noise: String,
    pub laws: Vec<String>,
    pub points: Vec<StudyPoint>,
}

/// The cases of study `name` on `base`: (kind, size, unit, law, scenario).
fn cases<R: Robot>(
    name: &str,
    base: &R::Scenario,
    laws: &[String],
) -> Result<Vec<(StudyPoint, R::Scenario)>, RunError> {
    let mut out = Vec::new();
    let point = |kind: &str, size: f64, unit: &str, law: &str| StudyPoint {
        kind: kind.into(),
        size,
        unit: unit.into(),
        law: law.into(),
        final_error_m: None,
        final_orientation_error_rad: None,
        jitter_m: None,
        converged: false,
        stop_reason: None,
    };
    for law in laws {
        let mut s = base.clone();
        R::set_law(&mut s, law).map_err(|reason| bad("--laws", law, reason))?;
        match name {
            "calibration" => {
                R::set_noise(&mut s, Noise::Ideal);
                out.push((point("none", 0.0, "", law), s.clone()));
                // the geometry's cases, for a robot that offers them
                let mut mismatch = |p: StudyPoint, m: GeometryMismatch| {
                    if let Some(c) = R::mismatched(&s, m) {
                        out.push((p, c));
                    }
                };
                for size in POSITION_SIZES_M {
                    mismatch(point("link lengths", size, "m", law), GeometryMismatch::LinkLengths(size));
                }
                for size in POSITION_SIZES_M {
                    mismatch(point("base points", size, "m", law), GeometryMismatch::BasePoints(size));
                }
                for pct in RADIUS_SIZES_PCT {
                    mismatch(point("leg radius", pct, "%", law), GeometryMismatch::LegRadius(pct / 100.0));
                }
                let pose = R::camera_mut(&mut s).pose;
                let dir = Vector3::from(POSITION_DIRECTION).normalize();
                for size in POSITION_SIZES_M {
                    let mut c = s.clone();
                    let mut truth = pose;
                    truth.position_b_m = (Vector3::from(pose.position_b_m) + dir * size).into();
                    R::camera_mut(&mut c).true_pose = Some(truth);
                    out.push((point("camera position", size, "m", law), c));
                }
                for deg in ORIENTATION_SIZES_DEG {
                    let mut c = s.clone();
                    R::camera_mut(&mut c).true_pose = Some(turned(&pose, deg));
                    out.push((point("camera orientation", deg, "deg", law), c));
                }
                let calibrated = R::camera_mut(&mut s).section_intrinsics();
                for pct in FOCAL_SIZES_PCT {
                    let mut c = s.clone();
                    let mut truth = calibrated;
                    truth.fx_px *= 1.0 + pct / 100.0;
                    truth.fy_px *= 1.0 + pct / 100.0;
                    R::camera_mut(&mut c).true_intrinsics = Some(truth);
                    out.push((point("focal length", pct, "%", law), c));
                }
                for px in PRINCIPAL_POINT_SIZES_PX {
                    let mut c = s.clone();
                    let mut truth = calibrated;
                    let d = px / std::f64::consts::SQRT_2;
                    truth.principal_point_px = [truth.principal_point_px[0] + d, truth.principal_point_px[1] + d];
                    R::camera_mut(&mut c).true_intrinsics = Some(truth);
                    out.push((point("principal point", px, "px", law), c));
                }
            }
            "noise" => {
                R::set_noise(&mut s, Noise::Rendered);
                for ss in SUPERSAMPLING {
                    for sigma in NOISE_SIGMAS {
                        let mut c = s.clone();
                        let cam = R::camera_mut(&mut c);
                        cam.render.samples_per_axis = ss;
                        cam.render.noise_sigma_grey = sigma;
                        out.push((point(&format!("{ss}×{ss} supersamples"), sigma, "grey levels", law), c));
                    }
                }
            }
            other => return Err(bad("experiment", other, format!("the studies are {}", STUDIES.join(", ")))),
        }
    }
    Ok(out)
}

/// The pose's axes turned by `deg` about [`ROTATION_AXIS`].
fn turned(pose: &PoseSection, deg: f64) -> PoseSection {
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::from(ROTATION_AXIS)), deg.to_radians());
    let mut t = *pose;
    t.x_axis_b = (q * Vector3::from(pose.x_axis_b)).into();
    t.z_axis_b = (q * Vector3::from(pose.z_axis_b)).into();
    t
}

fn bad(key: &str, value: &str, reason: String) -> RunError {
    RunError::Scenario(scenario::ScenarioError::Invalid {
        path: "(command line)".into(),
        key: key.into(),
        value: format!("\"{value}\""),
        reason,
    })
}

/// Runs study `name` of robot `R` on `base` (every law unless `laws`),
/// writes its outputs into `out` and returns its table.
pub fn run<R: Robot>(
    name: &str,
    base: &R::Scenario,
    laws: Option<Vec<String>>,
    jobs: Option<usize>,
    source: Source<'_>,
    out: &Path,
) -> Result<String, RunError> {
    let laws: Vec<String> = laws.unwrap_or_else(|| R::LAWS.iter().map(|l| l.to_string()).collect());
    let cases = cases::<R>(name, base, &laws)?;
    let one = |s: &R::Scenario| R::validate(s).map_err(RunError::from).and_then(|_| Ok(lockstep::run::<R>(s)?));
    let labelled = || -> Vec<(String, R::Scenario)> {
        cases.iter().map(|(p, s)| (format!("{} {} {} {}", p.law, p.kind, p.size, p.unit), s.clone())).collect()
    };
    let points = match source {
        Source::Run => run_here::<R>(name, &cases, jobs, one)?,
        Source::Shard(shard) => {
            let manifest = shards::Manifest {
                experiment: name.into(),
                robot: R::NAME.into(),
                noise: None,
                laws: Some(laws),
                shard: [0, 0],
                labels: Vec::new(),
            };
            return shards::run_shard::<R>(manifest, base, &labelled(), shard, jobs, true, out, one);
        }
        Source::Merge(stored) => {
            let outcomes = stored.runs::<R>(&labelled())?;
            cases.iter().zip(outcomes).map(|((p, _), o)| reduce::<R>(p.clone(), o)).collect()
        }
    };
    let mut noise_s = base.clone();
    R::set_noise(&mut noise_s, if name == "noise" { Noise::Rendered } else { Noise::Ideal });
    let results = StudyResults {
        experiment: name.into(),
        robot: R::NAME.into(),
        noise: R::settings(&noise_s).noise.name().into(),
        laws,
        points,
    };
    write(&results, out)
}

/// Every case of a study, run here in parallel and reduced.
fn run_here<R: Robot>(
    name: &str,
    cases: &[(StudyPoint, R::Scenario)],
    jobs: Option<usize>,
    one: impl Fn(&R::Scenario) -> Result<RunOutput<robots::Summary>, RunError> + Sync,
) -> Result<Vec<StudyPoint>, RunError> {
    let total = cases.len();
    eprintln!("{name}: {}, {total} runs in lockstep, {} at a time", R::TITLE, parallel::workers(jobs, total));
    let started = std::time::Instant::now();
    let mut done = 0;
    parallel::run_all(
        cases,
        parallel::workers(jobs, total),
        |(p, s)| Ok(reduce::<R>(p.clone(), one(s))),
        |_, p: &StudyPoint| {
            done += 1;
            let e = p.final_error_m.map_or("–".into(), |e| format!("{e:.2e} m"));
            let t = crate::experiment::timing(started.elapsed().as_secs_f64(), done, total);
            eprintln!("  [{done:>3}/{total}] {:<10} {} {} {}: {e}   ({t})", p.law, p.kind, p.size, p.unit);
        },
    )
}

/// A run's final error, jitter and stop.
fn reduce<R: Robot>(mut p: StudyPoint, outcome: Result<RunOutput<robots::Summary>, RunError>) -> StudyPoint {
    match outcome {
        Err(e) => p.stop_reason = Some(e.to_string()),
        Ok(o) => {
            p.final_error_m = Some(R::final_error_m(&o.summary));
            p.converged = R::converged(&o.summary);
            p.stop_reason = R::stop_reason(&o.summary).map(String::from);
            p.jitter_m = jitter::<R>(&o.trajectory);
            p.final_orientation_error_rad =
                o.trajectory.last().map(|s| s.orientation_error_rad).filter(|_| R::HAS_ORIENTATION);
        }
    }
    p
}

/// RMS distance of the position (the pose's coordinates in metres) from its
/// mean over the run's last [`JITTER_WINDOW_S`] or fifth.
fn jitter<R: Robot>(traj: &[robots::Sample]) -> Option<f64> {
    let (first, last) = (traj.first()?, traj.last()?);
    let window = JITTER_WINDOW_S.min(0.2 * (last.t_s - first.t_s));
    let tail: Vec<&robots::Sample> = traj.iter().filter(|s| s.t_s >= last.t_s - window).collect();
    let axes: Vec<usize> = R::POSE.iter().enumerate().filter(|(_, (_, u))| *u == "m").map(|(k, _)| k).collect();
    if tail.is_empty() || axes.is_empty() {
        return None;
    }
    let n = tail.len() as f64;
    let mean: Vec<f64> = axes.iter().map(|&a| tail.iter().map(|s| s.pose[a]).sum::<f64>() / n).collect();
    let ms =
        tail.iter().map(|s| axes.iter().zip(&mean).map(|(&a, m)| (s.pose[a] - m).powi(2)).sum::<f64>()).sum::<f64>()
            / n;
    Some(ms.sqrt())
}

/// `results.json`, `table.md` and the figure; returns the table.
pub fn write(r: &StudyResults, out: &Path) -> Result<String, RunError> {
    robots::output::create_dir(out)?;
    robots::write_json(&out.join("results.json"), r)?;
    let table = table(r);
    let path = out.join("table.md");
    std::fs::write(&path, &table).map_err(OutputError::io(&path))?;
    let path = out.join(format!("{}.png", r.experiment));
    plot::save_grid_png(&figures(r), 2, &path).map_err(OutputError::plot(&path))?;
    Ok(table)
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.2e}"))
}

fn table(r: &StudyResults) -> String {
    let mut t = format!(
        "# {} study: {} ({} edges), from the scenario's start to its target\n\n",
        r.experiment, r.robot, r.noise
    );
    let oriented = r.points.iter().any(|p| p.final_orientation_error_rad.is_some());
    let (head, rule) = if oriented { (" orientation error (rad) |", "---:|") } else { ("", "") };
    let _ = writeln!(
        t,
        "| kind | size | law | final error (m) |{head} jitter (m) | converged | stop |\n|---|---:|---|---:|{rule}---:|---|---|"
    );
    for p in &r.points {
        let orientation = if oriented { format!(" {} |", fmt(p.final_orientation_error_rad)) } else { String::new() };
        let _ = writeln!(
            t,
            "| {} | {} {} | {} | {} |{orientation} {} | {} | {} |",
            p.kind,
            p.size,
            p.unit,
            p.law,
            fmt(p.final_error_m),
            fmt(p.jitter_m),
            if p.converged { "yes" } else { "no" },
            p.stop_reason.as_deref().unwrap_or("")
        );
    }
    t
}

/// What a panel draws of a run.
type Quantity = fn(&StudyPoint) -> Option<f64>;

/// Calibration: one panel per kind, final error against the mismatch's
/// size (log-log), one curve per law. Noise: two panels, final error and
/// jitter against σ, one curve per law and supersampling.
fn figures(r: &StudyResults) -> Vec<Figure> {
    let mut kinds: Vec<&str> = Vec::new();
    for p in &r.points {
        if p.kind != "none" && !kinds.contains(&p.kind.as_str()) {
            kinds.push(&p.kind);
        }
    }
    let curve = |kind: &str, law: &str, value: Quantity| -> Vec<(f64, f64)> {
        let of_curve = r.points.iter().filter(|p| p.kind == kind && p.law == law);
        of_curve.filter_map(|p| value(p).filter(|v| *v > 0.0).map(|v| (p.size, v))).collect()
    };
    let title = |what: &str| format!("{} {}: {what}", r.robot, r.experiment);
    if r.experiment != "calibration" {
        let value_sets: [(&str, Quantity); 2] =
            [("final error (m)", |p| p.final_error_m), ("jitter (m)", |p| p.jitter_m)];
        let unit = r.points.first().map_or("", |p| p.unit.as_str());
        return value_sets
            .iter()
            .map(|(label, value)| {
                let x_label = format!("pixel noise σ ({unit})");
                let mut fig = Figure::new(&title(label), &x_label, label).with_y_scale(Scale::Log10);
                for (k, kind) in kinds.iter().enumerate() {
                    for (i, law) in r.laws.iter().enumerate() {
                        let pts = curve(kind, law, *value);
                        let name = if r.laws.len() == 1 { kind.to_string() } else { format!("{law}, {kind}") };
                        let colour = PALETTE[(k * r.laws.len() + i) % PALETTE.len()];
                        if !pts.is_empty() {
                            fig = fig.with_series(Series::line(&name, pts, colour));
                        }
                    }
                }
                fig
            })
            .collect();
    }
    kinds
        .iter()
        .map(|kind| {
            let unit = r.points.iter().find(|p| p.kind == *kind).map_or("", |p| p.unit.as_str());
            let label = "final error (m)";
            let mut fig = Figure::new(&title(kind), &format!("{kind} ({unit})"), label)
                .with_y_scale(Scale::Log10)
                .with_x_scale(Scale::Log10);
            for (i, law) in r.laws.iter().enumerate() {
                let pts = curve(kind, law, |p| p.final_error_m);
                if !pts.is_empty() {
                    fig = fig.with_series(Series::line(law, pts, PALETTE[i % PALETTE.len()]));
                }
            }
            fig
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turned_camera_keeps_orthonormal_axes_turned_by_the_angle() {
        let pose =
            PoseSection { position_b_m: [0.0, 0.15, 1.0], x_axis_b: [1.0, 0.0, 0.0], z_axis_b: [0.0, 0.0, -1.0] };
        let t = turned(&pose, 1.0);
        let (x, z) = (Vector3::from(t.x_axis_b), Vector3::from(t.z_axis_b));
        assert!((x.norm() - 1.0).abs() < 1e-15 && (z.norm() - 1.0).abs() < 1e-15 && x.dot(&z).abs() < 1e-15);
        let angle = x.angle(&Vector3::from(pose.x_axis_b)).to_degrees();
        // the x axis is not on the rotation axis, so it turns by at most 1°
        assert!(angle > 0.5 && angle <= 1.0 + 1e-12, "{angle}");
        assert_eq!(t.position_b_m, pose.position_b_m);
    }

    fn point(kind: &str, size: f64, law: &str, error: f64) -> StudyPoint {
        StudyPoint {
            kind: kind.into(),
            size,
            unit: "grey levels".into(),
            law: law.into(),
            final_error_m: Some(error),
            final_orientation_error_rad: None,
            jitter_m: Some(error / 10.0),
            converged: true,
            stop_reason: None,
        }
    }

    #[test]
    fn the_noise_figure_has_a_curve_per_law_and_supersampling_against_sigma() {
        let laws = ["line", "line-joint"];
        let mut points = Vec::new();
        for kind in ["1×1 supersamples", "2×2 supersamples", "4×4 supersamples"] {
            for sigma in NOISE_SIGMAS {
                points.extend(laws.iter().map(|law| point(kind, sigma, law, 1e-5 * (1.0 + sigma))));
            }
        }
        let r = StudyResults {
            experiment: "noise".into(),
            robot: "fivebar".into(),
            noise: "rendered".into(),
            laws: laws.map(String::from).to_vec(),
            points,
        };
        let figs = figures(&r);
        assert_eq!(figs.len(), 2, "final error and jitter");
        for (fig, scale) in figs.iter().zip([1.0, 0.1]) {
            assert_eq!(fig.series.len(), 6);
            assert_eq!(fig.series[5].name, "line-joint, 4×4 supersamples");
            let xs: Vec<f64> = fig.series[0].points.iter().map(|p| p.0).collect();
            assert_eq!(xs, NOISE_SIGMAS.to_vec());
            assert!((fig.series[0].points[4].1 - 5e-5 * scale).abs() < 1e-18);
        }
        assert!(figs[0].x_label.contains('σ'));
    }
}
