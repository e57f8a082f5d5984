//! `supervisor experiment convergence-map`, `experiment merge` and the
//! studies (`calibration`, `noise`).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use legservo::maps::{self, MapOptions, Shard};
use legservo::shards::{self, Shards, Source};
use legservo::{maps_out, studies, RunError};
use robots::registry::Scene;
use robots::Robot;
use scenario::Noise;

/// Runs the map of the scenario's robot (default: the first robot's
/// default scene) and writes it, or this shard's share of it.
pub fn map_cmd(scenario: Option<&Path>, opts: MapOptions, out: Option<PathBuf>) -> Result<(), RunError> {
    let out = out.unwrap_or_else(|| PathBuf::from("out/convergence-map"));
    let cmd = MapCmd { opts, out: &out };
    robots::with_scenario!(Scene::read_or_default(scenario)?, R, s => map_for::<R>(cmd, s))?
}

struct MapCmd<'a> {
    opts: MapOptions,
    out: &'a Path,
}

fn map_for<R: Robot>(cmd: MapCmd<'_>, mut s: R::Scenario) -> Result<(), RunError> {
    R::set_noise(&mut s, cmd.opts.noise);
    let started = Instant::now();
    let shard = cmd.opts.shard.map_or(String::new(), |sh| format!(", shard {}/{}", sh.index, sh.count));
    eprintln!("convergence-map: {} from the scenario's start{shard}", R::TITLE);
    let bar = std::io::stderr().is_terminal().then(|| legservo::experiment::progress_bar(0));
    let mut last_line = Instant::now();
    let mut progress = |done: usize, total: usize| {
        let elapsed = started.elapsed().as_secs_f64();
        match &bar {
            Some(bar) => {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            }
            None if done == total || last_line.elapsed().as_secs_f64() >= 10.0 => {
                last_line = Instant::now();
                eprintln!("  {done}/{total} runs ({})", legservo::experiment::timing(elapsed, done, total));
            }
            None => {}
        }
    };
    let map = maps::run::<R>(&s, &cmd.opts, &mut progress)?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let table = maps_out::write::<R>(&map, &s, cmd.out)?;
    println!("\n{table}");
    let what = if map.shard.is_some() {
        "map.json (merge the shards for the rest)"
    } else {
        "map.json, table.md and map-<law>.png/.svg"
    };
    println!("wrote {}/{what} ({:.1} s)", cmd.out.display(), started.elapsed().as_secs_f64());
    Ok(())
}

/// Merges the shards' folders into `out`: a map's (default
/// out/convergence-map), or an experiment's or a study's (those have a
/// `shard.json`; default out/NAME).
pub fn merge_cmd(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<(), RunError> {
    if let Some(first) = dirs.first() {
        if shards::read_manifest(first)?.is_some() {
            let stored = Shards::check(dirs)?;
            let name = stored.manifest.experiment.clone();
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/{name}")));
            let cmd = MergeRuns { stored: &stored, out: &out };
            let table =
                robots::with_scenario!(Scene::read(&stored.scenario_path())?, R, s => merge_runs_for::<R>(cmd, s))??;
            println!("{table}");
            println!("merged {} shards of {name} into {}", dirs.len(), out.display());
            return Ok(());
        }
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/convergence-map"));
    let table = maps_out::merge(dirs, &out)?;
    println!("{table}");
    println!("merged {} shards into {}/map.json, table.md and map-<law>.png/.svg", dirs.len(), out.display());
    Ok(())
}

/// An experiment's or a study's runs, taken from its shards.
struct MergeRuns<'a> {
    stored: &'a Shards,
    out: &'a Path,
}

fn merge_runs_for<R: Robot>(cmd: MergeRuns<'_>, s: R::Scenario) -> Result<String, RunError> {
    let m = &cmd.stored.manifest;
    let source = Source::Merge(cmd.stored);
    if studies::STUDIES.contains(&m.experiment.as_str()) {
        studies::run::<R>(&m.experiment, &s, m.laws.clone(), None, source, cmd.out)
    } else {
        let noise = m.noise.unwrap_or(Noise::ThesisRounding);
        legservo::experiment::run::<R>(&m.experiment, &s, noise, cmd.out, None, source)
    }
}

/// Runs a study (`calibration`, `noise`) on the scenario's robot (default:
/// the first robot's default scene), or its shard's share.
pub fn study_cmd(
    name: &str,
    scenario: Option<&Path>,
    laws: Option<Vec<String>>,
    jobs: Option<usize>,
    shard: Option<Shard>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/{name}")));
    let cmd = StudyCmd { name, laws, jobs, shard, out: &out };
    robots::with_scenario!(Scene::read_or_default(scenario)?, R, s => study_for::<R>(cmd, s))?
}

struct StudyCmd<'a> {
    name: &'a str,
    laws: Option<Vec<String>>,
    jobs: Option<usize>,
    shard: Option<Shard>,
    out: &'a Path,
}

fn study_for<R: Robot>(cmd: StudyCmd<'_>, s: R::Scenario) -> Result<(), RunError> {
    let started = Instant::now();
    let source = cmd.shard.map_or(Source::Run, Source::Shard);
    let table = studies::run::<R>(cmd.name, &s, cmd.laws, cmd.jobs, source, cmd.out)?;
    println!("\n{table}");
    if cmd.shard.is_some() {
        return Ok(());
    }
    println!(
        "wrote {}/results.json, table.md and {}.png/.svg ({:.1} s)",
        cmd.out.display(),
        cmd.name,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
