//! The end of a run's report, the same for lockstep and real-time runs.

use std::path::Path;

/// The last lines of a run's report (lockstep and real time): why it
/// stopped early, if it did, and what it wrote, then `tail`.
pub fn print_run_end(stop_reason: Option<&str>, out: &Path, tail: &str) {
    if let Some(r) = stop_reason {
        println!("  stopped      {r}");
    }
    println!("  wrote        {}/summary.json, trajectory.csv, error.png, scenario.toml{tail}", out.display());
}

/// What a lockstep run's `wrote` line ends with: its wall time.
pub fn lockstep_tail(wall: std::time::Duration) -> String {
    format!("   ({:.0} ms)", wall.as_secs_f64() * 1e3)
}
