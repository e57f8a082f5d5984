//! Independent runs of an experiment on a few worker threads.
//!
//! Each run is deterministic and shares nothing with the others (its own
//! plant, camera, renderer and estimator), so running them side by side
//! changes no result, only the wall time: a rendered run on llvmpipe keeps
//! about one CPU busy. Results come back in job order; `done` hears of each
//! run as it finishes (in finishing order, with its job index).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use crate::error::RunError;

/// Worker threads for `jobs` runs: `requested`, or one per available CPU,
/// never more than the runs.
pub fn workers(requested: Option<usize>, jobs: usize) -> usize {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    requested.unwrap_or(cpus).clamp(1, jobs.max(1))
}

/// Run `run` on every job with `workers` threads. On a failure, no new run
/// starts and the failure of the lowest job index is returned.
pub fn run_all<J: Sync, T: Send>(
    jobs: &[J],
    workers: usize,
    run: impl Fn(&J) -> Result<T, RunError> + Sync,
    mut done: impl FnMut(usize, &T),
) -> Result<Vec<T>, RunError> {
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let mut results: Vec<Option<Result<T, RunError>>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        for _ in 0..workers.clamp(1, jobs.len().max(1)) {
            let tx = tx.clone();
            let (next, failed, run) = (&next, &failed, &run);
            scope.spawn(move || loop {
                if failed.load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let result = run(job);
                if result.is_err() {
                    failed.store(true, Ordering::Relaxed);
                }
                if tx.send((i, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (i, result) in rx {
            if let Ok(t) = &result {
                done(i, t);
            }
            results[i] = Some(result);
        }
    });
    let mut out = Vec::with_capacity(jobs.len());
    for r in results {
        match r {
            Some(Ok(t)) => out.push(t),
            Some(Err(e)) => return Err(e),
            // a run not started because an earlier one failed: that failure comes first
            None => continue,
        }
    }
    Ok(out)
}

/// "12 s, about 30 s left": the elapsed time and, from the mean time per
/// run so far, the time left.
pub fn timing(elapsed_s: f64, done: usize, total: usize) -> String {
    let left = (elapsed_s / done.max(1) as f64) * total.saturating_sub(done) as f64;
    if done >= total {
        format!("{elapsed_s:.0} s")
    } else {
        format!("{elapsed_s:.0} s, about {left:.0} s left")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_job_order_and_every_run_is_reported() {
        let jobs: Vec<u64> = (0..9).collect();
        let mut seen = Vec::new();
        let out = run_all(
            &jobs,
            3,
            |&j| {
                std::thread::sleep(std::time::Duration::from_millis(10 * (9 - j)));
                Ok(j * j)
            },
            |i, &t| seen.push((i, t)),
        )
        .unwrap();
        assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
        seen.sort_unstable();
        assert_eq!(seen, (0..9).map(|i| (i as usize, i * i)).collect::<Vec<_>>());
    }

    fn failing_at_3(j: u32) -> Result<u32, RunError> {
        if j == 3 {
            let source = std::io::Error::other(format!("job {j} failed"));
            Err(RunError::Output(robots::OutputError::Io { path: "x".into(), source }))
        } else {
            Ok(j)
        }
    }

    #[test]
    fn a_failure_is_returned_and_stops_new_runs() {
        let jobs: Vec<u32> = (0..20).collect();
        // One worker: the order is fixed, so exactly jobs 0..=3 start.
        let started = AtomicUsize::new(0);
        let r = run_all(
            &jobs,
            1,
            |&j| {
                started.fetch_add(1, Ordering::Relaxed);
                failing_at_3(j)
            },
            |_, _| {},
        );
        assert!(matches!(r, Err(RunError::Output(e)) if e.to_string().contains("job 3 failed")));
        assert_eq!(started.load(Ordering::Relaxed), 4);
        // Two workers: how many start depends on scheduling, the failure returned does not.
        let r = run_all(&jobs, 2, |&j| failing_at_3(j), |_, _| {});
        assert!(matches!(r, Err(RunError::Output(e)) if e.to_string().contains("job 3 failed")));
        assert_eq!(workers(Some(8), 3), 3);
        assert_eq!(workers(Some(0), 3), 1);
    }
}
