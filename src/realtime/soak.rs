//! `supervisor bench soak --minutes N [--runs K]`: the scene in real time, run after
//! run for N minutes (or K runs), cycling through targets (the scenario's own, then
//! 1 cm off the start along each position axis, both ways). Each run is a
//! full real-time run (four fresh stage processes); what can leak across
//! runs is the supervisor's, so its resident memory is sampled after every
//! run. Reported minute by minute: runs, converged runs, end-to-end latency
//! (median of the runs' p50, largest p99), faults (a run that failed, a
//! missed deadline, a refused sample, a hold on stale input) and the RSS.

use std::path::Path;
use std::time::Instant;

use robots::{Robot, MAX_COORDS};
use serde::Serialize;

use super::{run_realtime_with, RealtimeError, RealtimeOptions, Status};

/// One minute of a soak.
#[derive(Debug, Clone, Serialize)]
pub struct SoakMinute {
    pub minute: u32,
    pub runs: u32,
    pub converged: u32,
    /// Median over the minute's runs of their end-to-end p50 (µs).
    pub end_to_end_p50_us: Option<f64>,
    /// Largest end-to-end p99 of the minute's runs (µs).
    pub end_to_end_p99_us: Option<f64>,
    pub faults: u32,
    /// The supervisor's resident memory at the minute's last run's end (kB).
    pub rss_kb: Option<u64>,
}

/// `soak.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    pub scenario: String,
    /// How long it ran (min).
    pub minutes: f64,
    pub runs: u32,
    /// The supervisor's resident memory (kB) after the first run; the
    /// largest after any run of the first minute (of the first two runs in
    /// a soak shorter than two minutes): its allocations have settled by
    /// then; and the largest after either of the last two runs. Between
    /// runs the allocator keeps or returns a run's largest buffers (about
    /// 2 MB here), so single readings swing by that much without a leak.
    pub rss_first_kb: Option<u64>,
    pub rss_warm_kb: Option<u64>,
    pub rss_last_kb: Option<u64>,
    /// `rss_last_kb − rss_warm_kb`: what a leak adds run after run.
    pub rss_growth_kb: Option<i64>,
    pub per_minute: Vec<SoakMinute>,
    /// What went wrong, run by run (`run 12 (t = 1.3 min): …`).
    pub faults: Vec<String>,
}

/// This process's resident set size (kB), from `/proc/self/status`.
pub fn rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The soak's targets: the scenario's own (`None`), then the start moved by
/// ±1 cm along each position coordinate.
fn targets<R: Robot>(s: &R::Scenario) -> Vec<Option<Vec<f64>>> {
    let start = R::start_pose(s);
    let n = R::POSE.len().min(MAX_COORDS);
    let mut out = vec![None];
    for (axis, (_, unit)) in R::POSE.iter().enumerate().take(n) {
        if *unit != "m" {
            continue;
        }
        for step in [0.01, -0.01] {
            let mut t = start[..n].to_vec();
            t[axis] += step;
            out.push(Some(t));
        }
    }
    out
}

/// Runs the soak for `minutes`, or `runs` runs when given (whichever ends
/// first), and writes `out/soak.json`; `progress` gets a line per run.
pub fn soak<R: Robot>(
    s: &R::Scenario,
    minutes: f64,
    max_runs: Option<u32>,
    out: &Path,
    options: &RealtimeOptions,
    mut progress: impl FnMut(&str),
) -> Result<SoakReport, RealtimeError> {
    robots::output::create_dir(out)?;
    let started = Instant::now();
    let targets = targets::<R>(s);
    let mut per_minute: Vec<SoakMinute> = Vec::new();
    let mut p50s: Vec<Vec<f64>> = Vec::new();
    let (mut faults, mut runs) = (Vec::new(), 0u32);
    let mut rss_after: Vec<Option<u64>> = Vec::new();
    while started.elapsed().as_secs_f64() < minutes * 60.0 && max_runs.is_none_or(|n| runs < n) {
        let mut run_s = s.clone();
        let target = &targets[runs as usize % targets.len()];
        if let Some(t) = target {
            R::set_target(&mut run_s, t).map_err(|reason| RealtimeError::Soak { reason })?;
        }
        let result = run_realtime_with::<R>(&run_s, &out.join("last-run"), options, |_: &Status| {});
        let t_min = started.elapsed().as_secs_f64() / 60.0;
        let minute = t_min.floor() as u32;
        if per_minute.last().is_none_or(|m| m.minute != minute) {
            per_minute.push(SoakMinute {
                minute,
                runs: 0,
                converged: 0,
                end_to_end_p50_us: None,
                end_to_end_p99_us: None,
                faults: 0,
                rss_kb: None,
            });
            p50s.push(Vec::new());
        }
        let m = per_minute.last_mut().expect("a minute");
        m.runs += 1;
        runs += 1;
        let mut fault = |what: String, m: &mut SoakMinute| {
            m.faults += 1;
            faults.push(format!("run {runs} (t = {t_min:.1} min): {what}"));
        };
        match &result {
            Err(e) => fault(e.to_string(), m),
            Ok(o) => {
                let l = &o.latency;
                m.converged += u32::from(R::converged(&o.summary));
                if let Some(p) = l.end_to_end_us {
                    p50s.last_mut().expect("a minute").push(p.p50);
                    m.end_to_end_p99_us = Some(m.end_to_end_p99_us.map_or(p.p99, |q| q.max(p.p99)));
                }
                let h = &l.health;
                let rejected: u64 =
                    [h.plant, h.camera, h.estimator, h.controller].iter().map(|s| s.rejected_samples).sum();
                let held = l.supervision.controller_held_ticks + l.supervision.plant_held_ticks;
                for (n, what) in [
                    (l.missed_deadlines, "missed deadlines"),
                    (rejected + l.rejected_by_supervisor, "refused samples"),
                    (held, "ticks held on stale input"),
                ] {
                    if n > 0 {
                        fault(format!("{n} {what}"), m);
                    }
                }
                if !R::converged(&o.summary) {
                    fault(format!("did not converge ({})", R::progress(&o.summary)), m);
                }
            }
        }
        let rss = rss_kb();
        m.rss_kb = rss;
        rss_after.push(rss);
        let p50 = p50s.last_mut().expect("a minute");
        p50.sort_by(f64::total_cmp);
        m.end_to_end_p50_us = p50.get(p50.len() / 2).copied();
        progress(&format!(
            "  run {runs:>4}  t {t_min:5.2} min  {}  rss {} kB",
            match &result {
                Ok(o) => R::progress(&o.summary),
                Err(e) => format!("failed: {e}"),
            },
            rss.map_or("?".into(), |r| r.to_string())
        ));
    }
    let warm_runs = if per_minute.len() >= 2 { per_minute[0].runs as usize } else { 2 };
    let largest = |runs: &[Option<u64>]| runs.iter().flatten().max().copied();
    let rss_warm = largest(&rss_after[..warm_runs.min(rss_after.len())]);
    let rss_last = largest(&rss_after[rss_after.len().saturating_sub(2)..]);
    let rss_first = rss_after.first().copied().flatten();
    let report = SoakReport {
        scenario: R::settings(s).name.to_string(),
        minutes: started.elapsed().as_secs_f64() / 60.0,
        runs,
        rss_first_kb: rss_first,
        rss_warm_kb: rss_warm,
        rss_last_kb: rss_last,
        rss_growth_kb: rss_warm.zip(rss_last).map(|(a, b)| b as i64 - a as i64),
        per_minute,
        faults,
    };
    robots::write_json(&out.join("soak.json"), &report)?;
    Ok(report)
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "soak: {} for {:.2} min, {} real-time runs", self.scenario, self.minutes, self.runs)?;
        writeln!(f, "| minute | runs | converged | e2e p50 (µs) | e2e p99 (µs) | faults | RSS (kB) |")?;
        writeln!(f, "|---:|---:|---:|---:|---:|---:|---:|")?;
        let v = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.0}"));
        for m in &self.per_minute {
            writeln!(
                f,
                "| {} | {} | {} | {} | {} | {} | {} |",
                m.minute,
                m.runs,
                m.converged,
                v(m.end_to_end_p50_us),
                v(m.end_to_end_p99_us),
                m.faults,
                m.rss_kb.map_or("–".into(), |r| r.to_string())
            )?;
        }
        let growth = self.rss_growth_kb.map_or("unknown".into(), |g| format!("{g:+} kB"));
        let kb = |v: Option<u64>| v.map_or("?".into(), |v| v.to_string());
        writeln!(
            f,
            "supervisor RSS: {} kB after the first run, {} kB once warm, {} kB at the end: growth {growth}",
            kb(self.rss_first_kb),
            kb(self.rss_warm_kb),
            kb(self.rss_last_kb)
        )?;
        for line in self.faults.iter().take(20) {
            writeln!(f, "  fault: {line}")?;
        }
        if self.faults.len() > 20 {
            writeln!(f, "  … and {} more (soak.json)", self.faults.len() - 20)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::rss_kb;

    #[test]
    fn the_resident_memory_is_read() {
        assert!(rss_kb().is_some_and(|kb| kb > 100));
    }
}
