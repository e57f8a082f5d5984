//! The experiment runner, for any robot: the robot's experiment lays out
//! its cases and writes its tables and figures; this runs the cases in
//! lockstep on worker threads (one per CPU by default, each with its own
//! stages and renderer) and reports each run as it finishes. Results come
//! in case order and do not depend on the number of workers.

use std::path::Path;
use std::time::Instant;

use robots::{Robot, RunOutput};
use scenario::Noise;

use crate::error::RunError;
use crate::{lockstep, parallel};

/// Runs experiment `name` of robot `R` on `base`; prints progress on
/// stderr; returns the experiment's table.
pub fn run<R: Robot>(
    name: &str,
    base: &R::Scenario,
    noise: Noise,
    out: &Path,
    jobs: Option<usize>,
) -> Result<String, RunError> {
    let started = Instant::now();
    let mut run_all = |cases: Vec<(String, R::Scenario)>| -> Result<Vec<RunOutput<R::Summary>>, RunError> {
        let total = cases.len();
        eprintln!(
            "{name}: {total} runs in lockstep, noise {}, {} at a time",
            kinematics::NoiseModel::from(noise).name(),
            parallel::workers(jobs, total)
        );
        parallel::run_all(
            &cases,
            parallel::workers(jobs, total),
            |(_, s)| Ok(lockstep::run::<R>(s)?),
            |i, o: &RunOutput<R::Summary>| {
                eprintln!(
                    "  [{:>2}/{total}] {} {}   ({:.0} s)",
                    i + 1,
                    cases[i].0,
                    R::progress(&o.summary),
                    started.elapsed().as_secs_f64()
                )
            },
        )
    };
    R::experiment(name, base, noise, out, &mut run_all)
}
