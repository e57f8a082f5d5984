//! The experiment runner, for any robot: the robot's experiment lays out
//! its cases and writes its tables and figures; this runs the cases in
//! lockstep on worker threads (one per CPU by default, each with its own
//! stages and renderer) and reports each run as it finishes. Results come
//! in case order and do not depend on the number of workers.

use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use robots::{Robot, RunOutput};
use scenario::Noise;

use crate::error::RunError;
use crate::shards::{self, Source};
use crate::{lockstep, parallel};

/// Runs experiment `name` of robot `R` on `base`; prints progress on
/// stderr (a line per finished run with the elapsed time and the time
/// left; on a terminal also a bar that moves while the runs go); returns
/// the experiment's table.
///
/// With `Source::Shard` it runs only the shard's share and stores it (the
/// returned text says where); with `Source::Merge` it runs nothing and
/// takes every run from the shards.
pub fn run<R: Robot>(
    name: &str,
    base: &R::Scenario,
    noise: Noise,
    out: &Path,
    jobs: Option<usize>,
    source: Source<'_>,
) -> Result<String, RunError> {
    match source {
        Source::Run => {}
        Source::Shard(shard) => {
            let mut written = None;
            let mut run_all = |cases: Vec<(String, R::Scenario)>| -> Result<Vec<RunOutput<robots::Summary>>, RunError> {
                let manifest = shards::Manifest {
                    experiment: name.into(),
                    robot: R::NAME.into(),
                    noise: Some(noise),
                    laws: None,
                    shard: [0, 0],
                    labels: Vec::new(),
                };
                let one = |s: &R::Scenario| Ok(lockstep::run::<R>(s)?);
                written = Some(shards::run_shard::<R>(manifest, base, &cases, shard, jobs, false, out, one)?);
                // the experiment's own summing up waits for the merge
                Err(RunError::Stored("shard written".into()))
            };
            let result = R::experiment(name, base, noise, out, &mut run_all);
            return match (written, result) {
                (Some(message), _) => Ok(message),
                (None, Err(e)) => Err(e),
                (None, Ok(_)) => Err(RunError::Stored(format!("{name} ran no cases to shard"))),
            };
        }
        Source::Merge(stored) => {
            let mut run_all = |cases: Vec<(String, R::Scenario)>| -> Result<Vec<RunOutput<robots::Summary>>, RunError> {
                stored.runs::<R>(&cases)?.into_iter().collect()
            };
            return R::experiment(name, base, noise, out, &mut run_all);
        }
    }
    let started = Instant::now();
    let mut run_all = |cases: Vec<(String, R::Scenario)>| -> Result<Vec<RunOutput<robots::Summary>>, RunError> {
        let total = cases.len();
        eprintln!(
            "{name}: {total} runs in lockstep, noise {}, {} at a time",
            kinematics::NoiseModel::from(noise).name(),
            parallel::workers(jobs, total)
        );
        let bar = std::io::stderr().is_terminal().then(|| progress_bar(total));
        let mut done = 0;
        let result = parallel::run_all(
            &cases,
            parallel::workers(jobs, total),
            |(_, s)| Ok(lockstep::run::<R>(s)?),
            |i, o: &RunOutput<robots::Summary>| {
                done += 1;
                let elapsed = started.elapsed().as_secs_f64();
                let line = format!(
                    "  [{done:>2}/{total}] {} {}   ({})",
                    cases[i].0,
                    R::progress(&o.summary),
                    timing(elapsed, done, total)
                );
                match &bar {
                    Some(bar) => {
                        bar.println(line);
                        bar.inc(1);
                    }
                    None => eprintln!("{line}"),
                }
            },
        );
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        result
    };
    R::experiment(name, base, noise, out, &mut run_all)
}

pub use crate::parallel::timing;

pub fn progress_bar(total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    let style = ProgressStyle::with_template("  {bar:30} {pos}/{len} runs · {elapsed} · about {eta} left")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.enable_steady_tick(Duration::from_millis(500));
    bar
}

#[cfg(test)]
mod tests {
    use super::timing;

    #[test]
    fn the_time_left_comes_from_the_mean_run() {
        assert_eq!(timing(10.0, 2, 6), "10 s, about 20 s left");
        assert_eq!(timing(30.0, 6, 6), "30 s");
        assert_eq!(timing(0.0, 0, 3), "0 s, about 0 s left");
    }
}
