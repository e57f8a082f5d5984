//! The real-time commands of `supervisor`: `run` through the four processes,
//! and `bench latency`. They print a live status line and exit with the
//! real-time error's code (2 for bad input, 1 otherwise).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command as Process;

use legservo::realtime::{
    bench_latency_with, run_mepam_realtime, run_realtime, BenchOptions, LatencySection, Placement, Status, BINARIES,
    BIN_DIR_ENV,
};
use legservo::RunError;
use scenario::{MepamScenario, Scenario};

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
        eprintln!("building the four stage processes (once): cargo build -p processes --bins");
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let mut cmd = Process::new(cargo);
    cmd.args(["build", "--quiet", "-p", "processes", "--bins", "--manifest-path"]).arg(&manifest);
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

/// `supervisor run SCENARIO` (real time).
pub fn realtime_run(s: &Scenario, scenario_path: &Path, out: Option<PathBuf>) -> Result<(), RunError> {
    ensure_stage_binaries();
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/run-{}", s.name)));
    eprintln!("{} · real time through the plant, camera, estimator and controller processes", s.name);
    let result = run_realtime(s, scenario_path, &out, show_status);
    eprintln!();
    let run = result?;
    let m = &run.summary;
    let l = &run.latency;
    println!("{} · {} law · {} noise · {}", m.scenario, m.controller, m.noise, m.mode);
    println!("  start        ({:.4}, {:.4}) m", m.start[0], m.start[1]);
    println!("  target       ({:.4}, {:.4}) m", m.target[0], m.target[1]);
    println!(
        "  final        ({:.6}, {:.6}) m after {:.3} s ({} control ticks)",
        m.final_position[0], m.final_position[1], m.duration_s, m.ticks
    );
    println!("  final error  {:.3e} m   feature error {:.3e}", m.final_error_m, m.feature_error_final);
    println!("  converged    {} (tolerance {} m)", if m.converged { "yes" } else { "no" }, m.tolerance_m);
    print_latency(l);
    crate::print_run_end(m.stop_reason.as_deref(), &out, &realtime_tail(&run.run_name));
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
}

/// `supervisor run MEPAM_SCENARIO` (real time): the same four processes on MEPaM.
pub fn mepam_realtime_run(s: &MepamScenario, scenario_path: &Path, out: Option<PathBuf>) -> Result<(), RunError> {
    ensure_stage_binaries();
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/run-{}", s.name)));
    eprintln!("{} · real time through the plant, camera, estimator and controller processes", s.name);
    let result = run_mepam_realtime(s, scenario_path, &out, show_status);
    eprintln!();
    let run = result?;
    let m = &run.summary;
    crate::cli_mepam::print_mepam_summary(m, "control ticks");
    print_latency(&run.latency);
    crate::print_run_end(m.stop_reason.as_deref(), &out, &realtime_tail(&run.run_name));
    Ok(())
}

/// `supervisor bench latency`.
pub fn bench_latency_cmd(
    seconds: f64,
    out: Option<PathBuf>,
    placement: Placement,
    camera_nice: Option<i32>,
) -> Result<(), RunError> {
    ensure_stage_binaries();
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    let mut options = BenchOptions { placement, ..BenchOptions::default() };
    if let Some(nice) = camera_nice {
        options.realtime.camera_nice = nice;
    }
    let report = bench_latency_with(seconds, &out, &options, |_| {})?;
    println!("{report}");
    println!("wrote {}/latency.json", out.display());
    Ok(())
}

/// `supervisor` with no command: the default five-bar scene (line-based,
/// rendered) through the four processes in real time. The stages read the
/// scenario from a file, so the built-in copy is written next to the outputs.
pub fn default_run() -> Result<(), RunError> {
    let out = PathBuf::from("out/run-fivebar");
    std::fs::create_dir_all(&out).map_err(|source| legservo::OutputError::Io { path: out.clone(), source })?;
    let path = out.join("scenario.toml");
    std::fs::write(&path, legservo::DEFAULT_FIVEBAR_SCENARIO)
        .map_err(|source| legservo::OutputError::Io { path: path.clone(), source })?;
    let s = Scenario::load(&path)?;
    realtime_run(&s, &path, Some(out))
}
