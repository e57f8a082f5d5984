//! Faults injected into a real-time run, and `supervisor bench faults`:
//! each stage of a scene killed (SIGKILL) or stopped (SIGSTOP) at seeded
//! moments of the motion and restarted by the supervisor. Per stage and
//! signal it reports how long the supervisor took to see the fault, to
//! have the robot held still and to let it move again (p50, p99, max), and
//! what the robot did meanwhile. Writes `DIR/faults.json`.
//!
//! These durations are measurements of a shared machine, not properties
//! of the code: the tests assert what the run did (the stage restarted,
//! the robot held still, the run converged), this benchmark times it.

use std::path::Path;
use std::time::Duration;

use processes::os::{now_ns, send_signal, Kill};
use robots::Robot;
use serde::Serialize;

use super::{run_realtime_with, FaultReport, Phase, RealtimeError, RealtimeOptions, RealtimeOutput, StageName, STAGES};

/// A run with one fault injected.
#[derive(Debug)]
pub struct Injected {
    /// When the signal was sent (the run's clock, ns).
    pub injected_ns: u64,
    pub output: RealtimeOutput,
}

impl Injected {
    /// The one fault the supervisor reported, if it reported exactly one.
    pub fn fault(&self) -> Option<&FaultReport> {
        match self.output.latency.faults.as_slice() {
            [f] => Some(f),
            _ => None,
        }
    }

    /// Injection → detection (ms).
    pub fn detection_ms(&self) -> Option<f64> {
        self.fault().map(|f| f.detected_ns.saturating_sub(self.injected_ns) as f64 * 1e-6)
    }
}

/// Runs robot `R`'s scene `s` in real time into `out`; once the motion has
/// gone on for `at_s` sends `signal` to `victim`'s process (once), from a
/// thread of its own that sleeps to that moment: the supervisor's ticks
/// do not pace it. A run that ends before `at_s`, or a signal that cannot
/// be sent, is an error.
pub fn run_with_fault<R: Robot>(
    s: &R::Scenario,
    out: &Path,
    options: &RealtimeOptions,
    victim: StageName,
    signal: Kill,
    at_s: f64,
) -> Result<Injected, RealtimeError> {
    /// How early the status callback hands the victim over.
    const LEAD_S: f64 = 0.05;
    let (tx, rx) = std::sync::mpsc::channel::<Result<(u32, u64), String>>();
    let (output, injected) = std::thread::scope(|scope| {
        let injector = scope.spawn(move || -> Option<Result<u64, String>> {
            let (pid, at_ns) = match rx.recv().ok()? {
                Ok(v) => v,
                Err(why) => return Some(Err(why)),
            };
            std::thread::sleep(Duration::from_nanos(at_ns.saturating_sub(now_ns())));
            let sent = now_ns();
            Some(send_signal(pid, signal).map(|()| sent))
        });
        let mut told = false;
        let output = run_realtime_with::<R>(s, out, options, |st| {
            if !told && st.phase == Phase::Running && st.t_s >= at_s - LEAD_S {
                told = true;
                let go_ns = now_ns().saturating_sub((st.t_s * 1e9) as u64);
                let _ = tx.send(match st.pids[victim.index()] {
                    Some(pid) => Ok((pid, go_ns + (at_s * 1e9) as u64)),
                    None => Err(format!("the {victim} has no process")),
                });
            }
        });
        drop(tx);
        (output, injector.join().unwrap_or_else(|_| Some(Err("the injector panicked".into()))))
    });
    let reason =
        |why: String| RealtimeError::Bench { reason: format!("{signal:?} of the {victim} at {at_s:.3} s: {why}") };
    match injected {
        Some(Ok(injected_ns)) => Ok(Injected { injected_ns, output: output? }),
        Some(Err(why)) => Err(reason(why)),
        None => Err(reason(match output {
            Ok(_) => "the motion ended before".into(),
            Err(e) => e.to_string(),
        })),
    }
}

/// A seeded generator of injection moments (SplitMix64).
#[derive(Debug, Clone)]
pub struct Moments(pub u64);

impl Moments {
    /// Uniform in [lo, hi).
    pub fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// One injected fault as the benchmark saw it.
#[derive(Debug, Clone, Serialize)]
pub struct FaultCase {
    pub stage: &'static str,
    pub signal: &'static str,
    /// When it was injected, since the motion started (s).
    pub at_s: f64,
    pub detection_ms: Option<f64>,
    pub held_after_ms: Option<f64>,
    pub recovery_ms: Option<f64>,
    pub travel_after_detection_rad: Option<f64>,
    pub final_error_m: Option<f64>,
    pub converged: bool,
    /// What went wrong (no fault or several reported, no restart, the run failed).
    pub problem: Option<String>,
}

/// p50, p99 and max of a duration (ms) over `count` cases.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Spread {
    pub count: usize,
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

impl Spread {
    pub fn of(mut values: Vec<f64>) -> Option<Self> {
        values.retain(|v| v.is_finite());
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let at = |q: f64| values[((n as f64 * q).ceil() as usize).clamp(1, n) - 1];
        (n > 0).then(|| Self { count: n, p50: at(0.5), p99: at(0.99), max: values[n - 1] })
    }
}

/// The durations of one stage's faults of one signal.
#[derive(Debug, Clone, Serialize)]
pub struct FaultTimes {
    pub stage: &'static str,
    pub signal: &'static str,
    pub cases: usize,
    pub detection_ms: Option<Spread>,
    pub held_after_ms: Option<Spread>,
    pub recovery_ms: Option<Spread>,
}

/// `faults.json`.
#[derive(Debug, Clone, Serialize)]
pub struct FaultBenchReport {
    pub scenario: String,
    pub machine: String,
    /// Stops and kills per stage, and each run's length (s).
    pub stops: usize,
    pub kills: usize,
    pub seconds: f64,
    /// Stops seen only by silence (`--by-silence`): a hang's detection.
    pub by_silence: bool,
    /// `supervision.hang_timeout_ms`, the cap of every stage's hang bound (ms).
    pub hang_cap_ms: f64,
    pub times: Vec<FaultTimes>,
    pub cases: Vec<FaultCase>,
    pub problems: Vec<String>,
}

fn signal_name(signal: Kill) -> &'static str {
    if signal == Kill::Stop {
        "stop"
    } else {
        "kill"
    }
}

/// One case: the run with `signal` to `victim` at `at_s`, one restart allowed.
fn case<R: Robot>(
    s: &R::Scenario,
    out: &Path,
    options: &RealtimeOptions,
    victim: StageName,
    signal: Kill,
    at_s: f64,
) -> FaultCase {
    let options = RealtimeOptions { restarts: Some(1), ..options.clone() };
    let mut c = FaultCase {
        stage: victim.as_str(),
        signal: signal_name(signal),
        at_s,
        detection_ms: None,
        held_after_ms: None,
        recovery_ms: None,
        travel_after_detection_rad: None,
        final_error_m: None,
        converged: false,
        problem: None,
    };
    match run_with_fault::<R>(s, out, &options, victim, signal, at_s) {
        Err(e) => c.problem = Some(e.to_string()),
        Ok(run) => {
            c.final_error_m = Some(run.output.summary.final_error_m);
            c.converged = R::converged(&run.output.summary);
            c.detection_ms = run.detection_ms();
            match run.fault() {
                Some(f) if f.stage == victim.as_str() && f.restarted => {
                    c.held_after_ms = f.held_after_ms;
                    c.recovery_ms = f.recovery_ms;
                    c.travel_after_detection_rad = Some(f.travel_after_detection_rad);
                }
                _ => c.problem = Some(format!("faults reported: {:?}", run.output.latency.faults)),
            }
            if c.problem.is_none() && !c.converged {
                c.problem = Some(format!("did not converge: {}", R::progress(&run.output.summary)));
            }
        }
    }
    c
}

/// How many faults of each kind per stage, and how long each run is.
#[derive(Debug, Clone, Copy)]
pub struct FaultCampaign {
    pub stops: usize,
    pub kills: usize,
    /// Each run's length (s) before its outage is added; faults come in
    /// its first second (or its first 70 % when shorter).
    pub seconds: f64,
    /// Stops seen only by the stage's silence (`RealtimeOptions::watch_stops` off).
    pub by_silence: bool,
}

/// `campaign.stops` stops and `campaign.kills` kills of every stage of
/// `s`, at moments drawn uniformly over the first second of the motion
/// (seeded: the same moments every time); `progress` gets a line per case.
pub fn bench_faults<R: Robot>(
    s: &R::Scenario,
    campaign: FaultCampaign,
    out: &Path,
    options: &RealtimeOptions,
    mut progress: impl FnMut(&str),
) -> Result<FaultBenchReport, RealtimeError> {
    robots::output::create_dir(out)?;
    // the status callback is where the signal is sent: call it often
    let options = RealtimeOptions {
        status_period: Duration::from_millis(2),
        watch_stops: !campaign.by_silence,
        ..options.clone()
    };
    let mut s = s.clone();
    R::set_duration(&mut s, campaign.seconds);
    let latest = (campaign.seconds * 0.7).min(1.0);
    let mut moments = Moments(0x1e65_e440);
    let mut cases = Vec::new();
    let count = |signal| if signal == Kill::Stop { campaign.stops } else { campaign.kills };
    for victim in STAGES {
        for signal in [Kill::Stop, Kill::Kill] {
            for _ in 0..count(signal) {
                let c = case::<R>(&s, &out.join("last-run"), &options, victim, signal, moments.next(0.05, latest));
                let ms = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2} ms"));
                progress(&format!(
                    "  {:<10} {:<4} at {:.3} s: detected {}, held {} later, moving again {} later{}",
                    c.stage,
                    c.signal,
                    c.at_s,
                    ms(c.detection_ms),
                    ms(c.held_after_ms),
                    ms(c.recovery_ms),
                    c.problem.as_ref().map_or(String::new(), |p| format!("  PROBLEM: {p}"))
                ));
                cases.push(c);
            }
        }
    }
    let mut times = Vec::new();
    for victim in STAGES {
        for signal in [Kill::Stop, Kill::Kill].into_iter().filter(|&k| count(k) > 0) {
            let of = |f: fn(&FaultCase) -> Option<f64>| {
                let v = cases.iter().filter(|c| c.stage == victim.as_str() && c.signal == signal_name(signal));
                Spread::of(v.filter_map(f).collect())
            };
            times.push(FaultTimes {
                stage: victim.as_str(),
                signal: signal_name(signal),
                cases: count(signal),
                detection_ms: of(|c| c.detection_ms),
                held_after_ms: of(|c| c.held_after_ms),
                recovery_ms: of(|c| c.recovery_ms),
            });
        }
    }
    let problems = cases
        .iter()
        .filter_map(|c| c.problem.as_ref().map(|p| format!("{} {} at {:.3} s: {p}", c.stage, c.signal, c.at_s)))
        .collect();
    let bounds = R::settings(&s).supervision;
    let report = FaultBenchReport {
        scenario: R::settings(&s).name.to_string(),
        machine: robots::bench::machine(),
        stops: campaign.stops,
        kills: campaign.kills,
        seconds: campaign.seconds,
        by_silence: campaign.by_silence,
        hang_cap_ms: bounds.hang_timeout_s * 1e3,
        times,
        cases,
        problems,
    };
    robots::write_json(&out.join("faults.json"), &report)?;
    Ok(report)
}

impl std::fmt::Display for FaultBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "faults: {} · {} stops{} and {} kills per stage · {}",
            self.scenario,
            self.stops,
            if self.by_silence { " (seen by silence)" } else { "" },
            self.kills,
            self.machine
        )?;
        writeln!(f, "| stage | signal | detection p50 / p99 / max (ms) | held after p50 / p99 (ms) | moving again p50 / p99 (ms) |")?;
        writeln!(f, "|---|---|---:|---:|---:|")?;
        let three =
            |s: &Option<Spread>| s.map_or("–".into(), |s| format!("{:.2} / {:.2} / {:.2}", s.p50, s.p99, s.max));
        let two = |s: &Option<Spread>| s.map_or("–".into(), |s| format!("{:.2} / {:.2}", s.p50, s.p99));
        for t in &self.times {
            writeln!(
                f,
                "| {} | {} | {} | {} | {} |",
                t.stage,
                t.signal,
                three(&t.detection_ms),
                two(&t.held_after_ms),
                two(&t.recovery_ms)
            )?;
        }
        for p in &self.problems {
            writeln!(f, "  problem: {p}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spreads_take_the_nearest_rank() {
        let s = Spread::of((1..=100).rev().map(f64::from).chain([f64::NAN]).collect()).unwrap();
        assert_eq!(s, Spread { count: 100, p50: 50.0, p99: 99.0, max: 100.0 });
        assert_eq!(Spread::of(vec![3.0]).unwrap().p99, 3.0);
        assert_eq!(Spread::of(Vec::new()), None);
    }

    #[test]
    fn moments_are_seeded_and_in_range() {
        let (mut a, mut b) = (Moments(7), Moments(7));
        let x: Vec<f64> = (0..100).map(|_| a.next(0.05, 1.0)).collect();
        assert!(x.iter().all(|v| (0.05..1.0).contains(v)));
        assert_eq!(x, (0..100).map(|_| b.next(0.05, 1.0)).collect::<Vec<_>>());
        assert!(x.iter().any(|&v| v < 0.3) && x.iter().any(|&v| v > 0.7), "{x:?}");
    }
}
