//! Helpers of the real-time tests (`realtime.rs`, `mepam_realtime.rs`):
//! run names, output folders, a hang guard, and the check that nothing of
//! a run is left (no process, no file).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::Mutex;
use std::time::Duration;

use legservo::realtime::{PlantStop, RealtimeError, RealtimeOptions, StageName};
use messages::{Run, RunName};

/// Serialises the runs of one test binary (two CPUs: parallel runs would only starve each other).
pub static SERIAL: Mutex<()> = Mutex::new(());

pub fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("realtime").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

pub fn options(run: &str) -> RealtimeOptions {
    RealtimeOptions { run_name: Some(run.to_string()), ..RealtimeOptions::default() }
}

/// A fresh run name for this test process.
pub fn run_name(tag: &str) -> String {
    RunName::unique(tag).expect("valid tag").as_str().to_string()
}

/// Runs `body` on its own thread; fails the test after `limit` (a hang guard).
pub fn with_timeout<T: Send + 'static>(limit: Duration, body: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(body());
    });
    match rx.recv_timeout(limit) {
        Ok(value) => {
            let _ = handle.join();
            value
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => panic!("test body ended without a result"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("test did not finish within {limit:?}: hung?"),
    }
}

/// Pids of the live processes whose command line names `binary` and `--run run`.
pub fn stage_pids(run: &str, binary: Option<&str>) -> Vec<u32> {
    let mut pids = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { continue };
        let args: Vec<String> = cmdline.split(|&b| b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        let in_run = args.windows(2).any(|w| w[0] == "--run" && w[1] == run);
        let is_stage = args.first().is_some_and(|a| match binary {
            Some(b) => a.ends_with(b),
            None => a.contains("legservo-"),
        });
        // A zombie has an empty cmdline: it is not "left running" once reaped, and we reap.
        if in_run && is_stage {
            pids.push(pid);
        }
    }
    pids
}

/// Nothing of the run is left: no process, no file.
pub fn assert_clean(run: &str) {
    assert_eq!(stage_pids(run, None), Vec::<u32>::new(), "processes of run {run} left");
    let leftovers = Run::new(RunName::new(run).unwrap()).unwrap().leftovers().unwrap();
    assert!(leftovers.is_empty(), "files of run {run} left: {leftovers:?}");
}

/// A run whose `victim` stage was killed must end naming it, with the plant
/// seen to stop (or, when the plant itself died, reported dead).
pub fn assert_killed<T: std::fmt::Debug>(victim: StageName, result: Result<T, RealtimeError>) {
    match result {
        Err(RealtimeError::StageFailed { stage, plant, .. }) => {
            assert_eq!(stage, victim);
            let expected = if victim == StageName::Plant {
                matches!(plant, PlantStop::PlantDead)
            } else {
                matches!(plant, PlantStop::Observed { .. })
            };
            assert!(expected, "{victim}: {plant:?}");
        }
        other => panic!("killing the {victim}: {other:?}"),
    }
}

/// Runs robot `R`'s scenario `s` in real time as run `run` into `out`, and
/// once the motion has gone on for `after_s` applies `act` to `victim`'s
/// process (its pid); returns the run's result.
#[allow(dead_code)] // not every test binary disturbs a run
pub fn disturb<R: robots::Robot>(
    s: R::Scenario,
    run: &str,
    out: &Path,
    after_s: f64,
    victim: StageName,
    act: impl FnOnce(u32),
) -> Result<(), RealtimeError> {
    disturb_with::<R>(s, out, after_s, victim, options(run), act)
}

/// [`disturb`] with the run's options given.
#[allow(dead_code)]
pub fn disturb_with<R: robots::Robot>(
    s: R::Scenario,
    out: &Path,
    after_s: f64,
    victim: StageName,
    options: RealtimeOptions,
    act: impl FnOnce(u32),
) -> Result<(), RealtimeError> {
    let run = options.run_name.clone().expect("a named run");
    let (moving_tx, moving_rx) = mpsc::channel();
    let out = out.to_path_buf();
    let handle = std::thread::spawn(move || {
        let mut told = false;
        legservo::realtime::run_realtime_with::<R>(&s, &out, &options, |st| {
            if !told && st.phase == legservo::realtime::Phase::Running && st.t_s >= after_s {
                told = true;
                let _ = moving_tx.send(());
            }
        })
        .map(drop)
    });
    moving_rx.recv().expect("the run starts moving");
    let binary = format!("legservo-{}", victim.as_str());
    let pids = stage_pids(&run, Some(&binary));
    assert_eq!(pids.len(), 1, "one {binary} of run {run}");
    act(pids[0]);
    handle.join().expect("the supervisor does not panic")
}

/// Robot `R`'s scenario `s` in real time with one restart allowed, its
/// `victim` killed (SIGKILL) once the motion has gone on for `after_s`:
/// the run must go on and end well, with the fault restarted and nothing
/// of the run left. Returns its `summary.json`.
#[allow(dead_code)]
pub fn restarted_mid_motion<R: robots::Robot>(
    s: R::Scenario,
    tag: &str,
    victim: StageName,
    after_s: f64,
) -> serde_json::Value {
    let (run, out) = (run_name("restart"), out_dir(tag));
    let options = RealtimeOptions { restarts: Some(1), ..options(&run) };
    let result = disturb_with::<R>(s, &out, after_s, victim, options, |pid| {
        processes::os::send_signal(pid, processes::os::Kill::Kill).expect("SIGKILL")
    });
    assert_clean(&run);
    result.unwrap_or_else(|e| panic!("{tag}: the run fails: {e}"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).unwrap();
    let faults = &summary["latency"]["faults"];
    eprintln!("{tag}: {faults}; final error {}", summary["final_error_m"]);
    assert_eq!(faults.as_array().map(Vec::len), Some(1), "{tag}: {faults}");
    assert_eq!(faults[0]["stage"], victim.as_str(), "{faults}");
    assert_eq!(faults[0]["restarted"], true, "{faults}");
    assert!(faults[0]["recovery_ms"].as_f64().is_some(), "{faults}");
    assert!(faults[0]["travel_on_stale_lines_rad"].as_f64().is_some_and(|t| t <= 0.01), "{faults}");
    assert_eq!(summary["converged"], true, "{tag}: {summary}");
    summary
}
