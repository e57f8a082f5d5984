//! Shards of the thesis experiments and the studies (the maps shard on
//! their own, point by point: `maps_out`). `--shard I/N` runs only the cases
//! `k` with `k mod N = I − 1`, stores each finished run in `runs/<k>.run`
//! ([`robots::runfile`]: the record's facts and the trajectory, bit for bit)
//! and writes `shard.json` and the base `scenario.toml`. `experiment merge`
//! then hands the experiment or study every run from the shards' folders
//! instead of running it, and the experiment summarises and writes them as
//! it would have: the merged files are the unsharded ones, byte for byte.

use std::path::{Path, PathBuf};

use robots::runfile::{self, StoredRun};
use robots::{OutputError, Robot, RunOutput};
use scenario::{Noise, ScenarioError};
use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::maps::Shard;
use crate::parallel;

/// Where an experiment's or a study's runs come from.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// Run them all here.
    Run,
    /// Run this shard's share and store it.
    Shard(Shard),
    /// Take them from the shards' folders.
    Merge(&'a Shards),
}

/// The file naming a shard's experiment, its share and its cases.
pub const MANIFEST: &str = "shard.json";

/// One case's run, or the error it stopped with.
pub type RunOutcome<S> = Result<RunOutput<S>, RunError>;

/// `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The experiment or study (`supervisor experiment NAME`).
    pub experiment: String,
    pub robot: String,
    /// The noise an experiment runs with (a study sets its own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<Noise>,
    /// A study's laws.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laws: Option<Vec<String>>,
    /// `[I, N]`.
    pub shard: [usize; 2],
    /// Every case's label, in order (the merge checks it gets the same).
    pub labels: Vec<String>,
}

fn invalid(path: &Path, key: &str, value: String, reason: String) -> RunError {
    RunError::Scenario(ScenarioError::Invalid { path: path.to_path_buf(), key: key.into(), value, reason })
}

/// Runs this shard's share of `cases` (labels and scenarios) with `run`,
/// stores each in `out/runs/<k>.run`, and writes `shard.json` and
/// `scenario.toml` (`base`). A failed run is stored as its message when
/// `keep_errors` (a study reports it), else it ends the shard (an
/// experiment would end). Returns what to print.
#[allow(clippy::too_many_arguments)]
pub fn run_shard<R: Robot>(
    mut manifest: Manifest,
    base: &R::Scenario,
    cases: &[(String, R::Scenario)],
    shard: Shard,
    jobs: Option<usize>,
    keep_errors: bool,
    out: &Path,
    run: impl Fn(&R::Scenario) -> Result<RunOutput<robots::Summary>, RunError> + Sync,
) -> Result<String, RunError> {
    let runs_dir = out.join("runs");
    robots::output::create_dir(&runs_dir)?;
    manifest.shard = [shard.index, shard.count];
    manifest.labels = cases.iter().map(|(l, _)| l.clone()).collect();
    let owned: Vec<usize> = (0..cases.len()).filter(|&k| shard.owns(k)).collect();
    let total = owned.len();
    eprintln!(
        "{}: {}, shard {}/{}: {total} of {} runs, {} at a time",
        manifest.experiment,
        R::TITLE,
        shard.index,
        shard.count,
        cases.len(),
        parallel::workers(jobs, total)
    );
    let started = std::time::Instant::now();
    let mut done = 0;
    parallel::run_all(
        &owned,
        parallel::workers(jobs, total),
        |&k| {
            let stored: StoredRun = match run(&cases[k].1) {
                Ok(o) => Ok((o.facts, o.trajectory)),
                Err(e) if keep_errors => Err(e.to_string()),
                Err(e) => return Err(e),
            };
            let path = runs_dir.join(format!("{k}.run"));
            std::fs::write(&path, runfile::encode(&stored)).map_err(OutputError::io(&path))?;
            Ok(())
        },
        |i, _| {
            done += 1;
            let t = crate::parallel::timing(started.elapsed().as_secs_f64(), done, total);
            eprintln!("  [{done:>3}/{total}] {}   ({t})", cases[owned[i]].0);
        },
    )?;
    let toml = R::to_toml(base).map_err(|message| OutputError::Json { path: out.join("scenario.toml"), message })?;
    let path = out.join("scenario.toml");
    std::fs::write(&path, toml).map_err(OutputError::io(&path))?;
    robots::write_json(&out.join(MANIFEST), &manifest)?;
    Ok(format!(
        "wrote {total} runs of {} into {}/runs (shard {}/{}; `experiment merge` the shards' folders for the results)",
        cases.len(),
        out.display(),
        shard.index,
        shard.count
    ))
}

/// Reads `dir/shard.json`, `None` when there is none.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, RunError> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| invalid(&path, MANIFEST, String::new(), format!("cannot read a shard's manifest: {e}")))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| invalid(&path, MANIFEST, String::new(), format!("not a shard's manifest: {e}")))
}

/// The shards of one experiment, checked: each of the `N` once, with the
/// same experiment, robot, settings and cases.
#[derive(Debug)]
pub struct Shards {
    /// The common manifest (its `shard` is `[0, N]`).
    pub manifest: Manifest,
    /// Shard `I`'s folder at `I − 1`.
    pub dirs: Vec<PathBuf>,
}

impl Shards {
    pub fn check(dirs: &[PathBuf]) -> Result<Self, RunError> {
        let command_line = Path::new("(command line)");
        let mut common: Option<Manifest> = None;
        let mut by_index: Vec<Option<PathBuf>> = Vec::new();
        for dir in dirs {
            let path = dir.join(MANIFEST);
            let Some(mut m) = read_manifest(dir)? else {
                return Err(invalid(&path, MANIFEST, String::new(), "missing: not a shard's folder".into()));
            };
            let [i, n] = m.shard;
            m.shard = [0, n];
            let first = common.get_or_insert_with(|| m.clone());
            if by_index.is_empty() {
                by_index = vec![None; n];
            }
            if *first != m {
                return Err(invalid(&path, MANIFEST, String::new(), "a shard of another experiment or sweep".into()));
            }
            if !(1..=n).contains(&i) || by_index[i - 1].is_some() {
                return Err(invalid(
                    &path,
                    "shard",
                    format!("{i}/{n}"),
                    format!("each of the {n} shards must come once"),
                ));
            }
            by_index[i - 1] = Some(dir.clone());
        }
        let Some(manifest) = common else {
            return Err(invalid(command_line, "DIR", String::new(), "merge needs the shards' folders".into()));
        };
        if let Some(missing) = by_index.iter().position(Option::is_none) {
            let reason = format!("shard {} of {} is missing", missing + 1, by_index.len());
            return Err(invalid(command_line, "DIR", String::new(), reason));
        }
        Ok(Self { manifest, dirs: by_index.into_iter().flatten().collect() })
    }

    /// The base scenario every shard ran from.
    pub fn scenario_path(&self) -> PathBuf {
        self.dirs[0].join("scenario.toml")
    }

    /// The stored runs for `cases`, which must be the shards' cases: each
    /// summarised again from its scenario; a run stored as an error comes
    /// back as that error.
    pub fn runs<R: Robot>(
        &self,
        cases: &[(String, R::Scenario)],
    ) -> Result<Vec<RunOutcome<robots::Summary>>, RunError> {
        let labels: Vec<&String> = cases.iter().map(|(l, _)| l).collect();
        if labels.len() != self.manifest.labels.len() || labels.iter().zip(&self.manifest.labels).any(|(a, b)| *a != b)
        {
            let reason = "the shards ran other cases than this build lays out".to_string();
            return Err(invalid(&self.dirs[0].join(MANIFEST), "labels", String::new(), reason));
        }
        let n = self.dirs.len();
        cases
            .iter()
            .enumerate()
            .map(|(k, (_, s))| {
                let path = self.dirs[k % n].join("runs").join(format!("{k}.run"));
                let bytes = std::fs::read(&path)
                    .map_err(|e| invalid(&path, "run", String::new(), format!("cannot read a stored run: {e}")))?;
                let stored = runfile::decode(&bytes).map_err(|e| invalid(&path, "run", String::new(), e))?;
                Ok(stored
                    .map(|(facts, trajectory)| {
                        let summary = R::summary(s, &facts.record(&trajectory));
                        RunOutput { summary, trajectory, facts, readout: None }
                    })
                    .map_err(RunError::Stored))
            })
            .collect()
    }
}
