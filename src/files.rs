//! What a run writes: `summary.json`, `trajectory.csv`, `error.png` and the
//! effective `scenario.toml`, for any robot.

use std::path::Path;

use robots::{OutputError, Robot};

/// Writes `summary.json`, `trajectory.csv` and `error.png` of one run into `out`.
pub fn write_run<R: Robot>(
    out: &Path,
    run: &robots::RunOutput<robots::Summary>,
    title: &str,
) -> Result<(), OutputError> {
    robots::output::create_dir(out)?;
    robots::write_json(&out.join("summary.json"), &run.summary)?;
    robots::run::write_trajectory(&out.join("trajectory.csv"), &R::COLUMNS, &run.trajectory)?;
    if run.trajectory.is_empty() {
        return Ok(()); // stopped before the robot moved: nothing to draw
    }
    robots::run::write_run_figure(&out.join("error.png"), &R::COLUMNS, title, &run.trajectory)
}

/// Writes the scenario a run uses, after the command line's overrides, as
/// `scenario.toml` in `out`: the stage processes read this file, so they
/// run exactly this scenario (each robot's `to_toml` round trip is tested).
pub fn write_effective_scenario<R: Robot>(out: &Path, s: &R::Scenario) -> Result<std::path::PathBuf, OutputError> {
    robots::output::create_dir(out)?;
    let path = out.join("scenario.toml");
    let text = R::to_toml(s).map_err(|message| OutputError::Json { path: path.clone(), message })?;
    std::fs::write(&path, text).map_err(OutputError::io(&path))?;
    Ok(path)
}

/// A run's figure title: scenario, law, noise and, in real time, the mode.
pub fn run_title<R: Robot>(s: &R::Scenario, mode: &str) -> String {
    let settings = R::settings(s);
    let mode = if mode == "lockstep" { String::new() } else { format!(" {mode}") };
    format!("{} {} {}{mode}", settings.name, settings.law, settings.noise.name())
}

/// A run's summary as the bytes of its `summary.json`.
pub fn summary_json<R: Robot>(summary: &robots::Summary) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(summary).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}
