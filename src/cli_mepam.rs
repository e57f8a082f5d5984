//! The `supervisor` commands on MEPaM scenarios (a module of the binary):
//! `run`, `render` and `experiment thesis-mepam`, with what they print.

use std::path::{Path, PathBuf};
use std::time::Instant;

use legservo::mepam_experiment::thesis_mepam;
use legservo::mepam_summary::MepamSummary;
use legservo::{mepam_lockstep, RunError, DEFAULT_MEPAM_SCENARIO};
use scenario::{AnyScenario, MepamScenario, Noise, ScenarioError};

use crate::{cli_realtime, target_of, LawArg, NoiseArg, Numbers};

pub(crate) fn mepam_run_cmd(
    path: &Path,
    mut s: MepamScenario,
    lockstep_mode: bool,
    controller: Option<LawArg>,
    noise: Option<NoiseArg>,
    target: Option<Numbers>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    if let Some(LawArg::Direction) = controller {
        return Err(RunError::Scenario(ScenarioError::Invalid {
            path: path.to_path_buf(),
            key: "--controller".into(),
            value: "direction".into(),
            reason: "MEPaM's rods never turn, so the leg-direction law sees nothing: use `line`".into(),
        }));
    }
    if let Some(n) = noise {
        s.measurement.noise = n.into();
    }
    if let Some(t) = target {
        s.set_target(target_of::<6>(path, "MEPaM", "\"x,y,z,phi1,phi2,phi3\" (m, rad)", &t.0)?);
    }
    s.validate()?;
    if !lockstep_mode {
        return cli_realtime::mepam_realtime_run(&s, path, out);
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/run-{}", s.name)));
    let started = Instant::now();
    let run = mepam_lockstep::run_mepam(&s)?;
    let wall = started.elapsed();
    legservo::mepam_summary::write_mepam_run(&out, &run)?;
    let m = &run.summary;
    print_mepam_summary(m, "ticks");
    if m.invalid_ticks > 0 {
        println!("  invalid      {} ticks without an estimate (zero commanded)", m.invalid_ticks);
    }
    crate::print_run_end(m.stop_reason.as_deref(), &out, &crate::lockstep_tail(wall));
    Ok(())
}

/// The lines a MEPaM run prints about its result, lockstep or real time
/// (`ticks`: what its ticks are called).
pub(crate) fn print_mepam_summary(m: &MepamSummary, ticks: &str) {
    let pose = |x: &[f64; 6]| {
        format!("({:.4}, {:.4}, {:.4}) m, ({:.4}, {:.4}, {:.4}) rad", x[0], x[1], x[2], x[3], x[4], x[5])
    };
    println!("{} · {} law · {} noise · {} · λ = {} 1/s", m.scenario, m.controller, m.noise, m.mode, m.lambda_per_s);
    println!("  start        {}", pose(&m.start));
    println!("  target       {}", pose(&m.target));
    println!("  final        {} after {:.3} s ({} {ticks})", pose(&m.final_position), m.duration_s, m.ticks);
    println!(
        "  final error  {:.3e} m, {:.3e} rad   feature error {:.3e}",
        m.final_error_m, m.final_orientation_error_rad, m.feature_error_final
    );
    println!(
        "  converged    {} (tolerances {} m, {} rad)",
        if m.converged { "yes" } else { "no" },
        m.tolerance_m,
        m.tolerance_rad
    );
}

pub(crate) fn mepam_experiment_cmd(
    noise: NoiseArg,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
) -> Result<(), RunError> {
    let base = match &scenario {
        Some(p) => match AnyScenario::load(p)? {
            AnyScenario::Mepam(s) => s,
            AnyScenario::Fivebar(_) => {
                return Err(RunError::Scenario(ScenarioError::Invalid {
                    path: p.clone(),
                    key: "robot".into(),
                    value: "\"fivebar\"".into(),
                    reason: "thesis-mepam needs a MEPaM scenario (robot = \"mepam\")".into(),
                }))
            }
        },
        None => MepamScenario::parse(DEFAULT_MEPAM_SCENARIO, Path::new("scenarios/mepam.toml (built in)"))?,
    };
    let noise: Noise = noise.into();
    let out = out.unwrap_or_else(|| PathBuf::from("out/thesis-mepam"));
    eprintln!(
        "thesis-mepam: X0 -> X_d1 .. X_d5, lambda = 1 and 10, in lockstep, noise {}, {} runs at a time",
        kinematics::NoiseModel::from(noise).name(),
        legservo::parallel::workers(jobs, 10)
    );
    let started = Instant::now();
    let exp = thesis_mepam(&base, noise, &out, jobs, |i, n, case, lambda, s| {
        eprintln!(
            "  [{i:>2}/{n}] {case} lambda = {lambda:<4} final error {:.3e} m, {:.3e} rad   ({:.0} s)",
            s.final_error_m,
            s.final_orientation_error_rad,
            started.elapsed().as_secs_f64()
        )
    })?;
    let wall = started.elapsed();
    println!("\n{}", exp.table);
    println!("wrote {}/results.json, table.md, x_d1..5.png, features.png ({:.2} s)", out.display(), wall.as_secs_f64());
    Ok(())
}

pub(crate) fn mepam_render_cmd(
    path: &Path,
    mut s: MepamScenario,
    target: Option<Numbers>,
    out: &Path,
    overlay: bool,
) -> Result<(), RunError> {
    let at = match target {
        Some(t) => {
            s.set_target(target_of::<6>(path, "MEPaM", "\"x,y,z,phi1,phi2,phi3\" (m, rad)", &t.0)?);
            s.validate()?;
            Some(s.target())
        }
        None => None,
    };
    let frame = legservo::mepam_frame::render_mepam_frame(&s, at.as_ref())?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| legservo::OutputError::Io { path: dir.to_path_buf(), source })?;
    }
    if overlay {
        legservo::mepam_frame::write_mepam_overlay_png(out, &frame)?;
    } else {
        legservo::mepam_frame::write_mepam_grey_png(out, &frame)?;
    }
    let x = frame.truth.to_vector();
    println!("{} · {}×{} · {}", s.name, frame.width, frame.height, frame.renderer);
    println!("  platform at  ({:.4}, {:.4}, {:.4}) m, ({:.4}, {:.4}, {:.4}) rad", x[0], x[1], x[2], x[3], x[4], x[5]);
    for (i, points) in frame.trace.points.iter().enumerate() {
        let kept = |e: usize| points[e].iter().filter(|(_, k)| *k).count();
        let found = frame.trace.lines[i].iter().all(Option::is_some);
        println!(
            "  rod {}        {} + {} edge points{}",
            i + 1,
            kept(0),
            kept(1),
            if found { "" } else { ", not found" }
        );
    }
    match &frame.estimate {
        Ok(e) => println!(
            "  estimate     error {:.4} mm, {:.4} mrad ({:?} path)",
            (e.fk.pose.position_m - frame.truth.position_m).norm() * 1e3,
            scenario::orientation_error_rad(&frame.truth, &e.fk.pose) * 1e3,
            e.path
        ),
        Err(e) => println!("  estimate     none: {e}"),
    }
    println!("  wrote        {}", out.display());
    Ok(())
}
