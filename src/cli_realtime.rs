//! The real-time commands of `supervisor`: `run` through the four processes,
//! and `bench latency`. They print a live status line and exit with the
//! real-time error's code (2 for bad input, 1 otherwise).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command as Process;

use legservo::realtime::{
    bench_latency_with, run_realtime_with, BenchOptions, LatencySection, Placement, RealtimeOptions, Status, BINARIES,
    BIN_DIR_ENV,
};
use legservo::record::Record;
use legservo::RunError;
use robots::registry::{self, Scene};
use robots::Robot;

/// Make sure the four stage binaries sit next to this executable and are
/// up to date. Under `cargo run` (which builds only `supervisor`) they are
/// built here with the same profile, every time (a no-op when nothing
/// changed; without it an edit would reach the supervisor but not the
/// stages); elsewhere a missing binary is the run's own clear error, and a
/// stale one is refused by its heartbeat's source id.
pub fn ensure_stage_binaries() {
    let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) else { return };
    if std::env::var_os(BIN_DIR_ENV).is_some() {
        return;
    }
    let Some(cargo) = std::env::var_os("CARGO") else { return };
    let missing = !BINARIES.iter().all(|b| dir.join(b).is_file());
    if missing {
        eprintln!("building the four stage processes (once): cargo build -p legservo -p processes --bins");
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let mut cmd = Process::new(cargo);
    cmd.args(["build", "--quiet", "-p", "legservo", "-p", "processes", "--bins", "--manifest-path"]).arg(&manifest);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    match cmd.status() {
        Ok(st) if st.success() => {}
        Ok(st) => eprintln!("warning: building the stage processes failed ({st})"),
        Err(e) => eprintln!("warning: cannot run cargo to build the stage processes: {e}"),
    }
}

/// The live status line of a real-time run, rewritten in place on stderr.
fn show_status(status: &Status) {
    eprint!("\r  {status}\x1b[K");
    let _ = std::io::stderr().flush();
}

/// `supervisor run SCENARIO` (real time); `s` has the command line's overrides.
pub fn realtime_run<R: Robot>(
    s: &R::Scenario,
    out: &Path,
    record: Option<&Record>,
    restarts: Option<u32>,
) -> Result<(), RunError> {
    ensure_stage_binaries();
    eprintln!("{} · real time through the plant, camera, estimator and controller processes", R::settings(s).name);
    let options = RealtimeOptions { record: record.cloned(), restarts, ..RealtimeOptions::default() };
    if options.fifo_priority.is_none() {
        eprintln!("note: {}", legservo::realtime::REALTIME_HINT);
    }
    let result = run_realtime_with::<R>(s, out, &options, show_status);
    eprintln!();
    let run = result?;
    println!("{}", R::report(&run.summary, "control ticks"));
    print_latency(&run.latency);
    if let Some(r) = record {
        println!("recording: {}", r.describe());
    }
    crate::cli_report::print_run_end(R::stop_reason(&run.summary), out, &realtime_tail(&run.run_name));
    if run.interrupted {
        return Err(RunError::Interrupted);
    }
    Ok(())
}

/// What a real-time run's `wrote` line ends with: the stage logs and the run's name.
fn realtime_tail(run_name: &str) -> String {
    format!(", <stage>.log (run {run_name})")
}

fn print_latency(l: &LatencySection) {
    let pct = |p: &Option<legservo::realtime::Pct>| {
        p.map_or("-".to_string(), |p| format!("p50 {:.0} µs, p99 {:.0} µs", p.p50, p.p99))
    };
    println!("  state→command {}   control jitter {}", pct(&l.end_to_end_us), pct(&l.control_period_jitter_us));
    println!(
        "  rates        control {:.0} Hz, frames {:.1} Hz, missed deadlines {} ({})",
        l.control_rate_hz, l.frame_rate_hz, l.missed_deadlines, l.placement
    );
    if let Some(s) = &l.scheduling {
        println!("  scheduling   {s}{}", if s.realtime { "" } else { " (not real time: see the note above)" });
    }
    for f in &l.faults {
        let back = match (f.restarted, f.recovery_ms) {
            (true, Some(ms)) => format!("restarted, moving again {ms:.0} ms later"),
            (true, None) => "restarted, did not come back".to_string(),
            (false, _) => "not restarted".to_string(),
        };
        println!(
            "  fault        {} at {:.2} s: {} (silent {:.0} ms); {back}; {:.1e} rad on stale lines",
            f.stage, f.detected_s, f.reason, f.silent_ms, f.travel_on_stale_lines_rad
        );
    }
}

/// `supervisor bench latency` on the given scenario (default: the first
/// robot's built-in default scene).
pub fn bench_latency_cmd(
    seconds: f64,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    placement: Placement,
    camera_nice: Option<i32>,
    record: Option<Record>,
) -> Result<(), RunError> {
    ensure_stage_binaries();
    let mut options = BenchOptions { placement, ..BenchOptions::default() };
    options.realtime.record = record;
    if let Some(nice) = camera_nice {
        options.realtime.camera_nice = nice;
        options.realtime.camera_idle = false;
    }
    let bench = Bench { seconds, out: out.unwrap_or_else(|| PathBuf::from("out/bench")), options };
    robots::with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => bench_for::<R>(bench, s))?
}

/// `bench soak`: the real-time soak of the scenario (default: the first
/// robot's default scene).
pub fn bench_soak_cmd(
    minutes: Option<f64>,
    runs: Option<u32>,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    ensure_stage_binaries();
    let invalid = |key: &str, value: String, reason: &str| {
        RunError::Scenario(scenario::ScenarioError::Invalid {
            path: PathBuf::from("(command line)"),
            key: key.into(),
            value,
            reason: reason.into(),
        })
    };
    if let Some(m) = minutes.filter(|m| !(*m > 0.0 && m.is_finite())) {
        return Err(invalid("--minutes", m.to_string(), "must be a positive number of minutes"));
    }
    if runs == Some(0) {
        return Err(invalid("--runs", "0".into(), "must be at least 1"));
    }
    // one minute unless only a number of runs is asked
    let minutes = minutes.unwrap_or(if runs.is_some() { f64::INFINITY } else { 1.0 });
    let soak = Soak { minutes, runs, out: out.unwrap_or_else(|| PathBuf::from("out/soak")) };
    robots::with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => soak_for::<R>(soak, s))?
}

struct Soak {
    minutes: f64,
    runs: Option<u32>,
    out: PathBuf,
}

fn soak_for<R: Robot>(cmd: Soak, s: R::Scenario) -> Result<(), RunError> {
    let options = legservo::realtime::RealtimeOptions::default();
    let report =
        legservo::realtime::soak::<R>(&s, cmd.minutes, cmd.runs, &cmd.out, &options, |line| eprintln!("{line}"))?;
    println!("{report}");
    println!("wrote {}/soak.json", cmd.out.display());
    Ok(())
}

struct Bench {
    seconds: f64,
    out: PathBuf,
    options: BenchOptions,
}

fn bench_for<R: Robot>(cmd: Bench, s: R::Scenario) -> Result<(), RunError> {
    let report = bench_latency_with::<R>(s, cmd.seconds, &cmd.out, &cmd.options, |_| {})?;
    println!("{report}");
    println!("wrote {}/latency.json", cmd.out.display());
    Ok(())
}

/// `supervisor` with no command: the first robot's default scene
/// (line-based, rendered) through the four processes in real time.
pub fn default_run() -> Result<(), RunError> {
    robots::with_scenario!(Scene::built_in(registry::DEFAULT), R, s => {
        realtime_run::<R>(&s, &PathBuf::from(format!("out/run-{}", R::NAME)), None, None)
    })?
}

/// `supervisor clean`: the stale runs' files removed, a line each.
pub fn clean_cmd() -> Result<(), RunError> {
    let lines = legservo::realtime::clean_stale_runs()?;
    if lines.is_empty() {
        println!("nothing to clean: no run left files behind");
    }
    for line in lines {
        println!("{line}");
    }
    Ok(())
}

/// `bench faults`: the fault campaign of the scenario (default: the first
/// robot's default scene).
pub fn bench_faults_cmd(
    campaign: legservo::realtime::FaultCampaign,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    ensure_stage_binaries();
    let none = campaign.stops + campaign.kills == 0;
    if none || !(campaign.seconds >= 0.5 && campaign.seconds <= 600.0) {
        return Err(RunError::Scenario(scenario::ScenarioError::Invalid {
            path: PathBuf::from("(command line)"),
            key: if none { "--stops/--kills" } else { "--seconds" }.into(),
            value: format!("{} s, {} stops, {} kills", campaign.seconds, campaign.stops, campaign.kills),
            reason: "a campaign needs a fault and runs of 0.5 to 600 s".into(),
        }));
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    robots::with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => {
        let options = legservo::realtime::RealtimeOptions::default();
        let report = legservo::realtime::bench_faults::<R>(&s, campaign, &out, &options, |line| eprintln!("{line}"))?;
        println!("{report}");
        println!("wrote {}/faults.json", out.display());
        Ok::<(), RunError>(())
    })?
}
