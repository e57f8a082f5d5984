//! Restarts (`--restart`): each stage of the default scene killed (SIGKILL)
//! or stopped (SIGSTOP) at a seeded random moment of the motion, and
//! restarted by the supervisor. Every case must be seen as that stage's
//! fault of that kind, restarted, the robot held still from the detection
//! until the stage is back (at most what one tick at the speed limit
//! moves), at most 0.01 rad moved on stale lines, the run converged as an
//! undisturbed run does, and nothing of the run left behind.
//!
//! How long detection, hold and recovery take is measured by `supervisor
//! bench faults` (docs/benchmarks.md), not asserted here: those are times
//! of a shared machine.
//!
//! Three kills and one stop per stage by default (`.ci/run` runs ten and
//! two); `LEGSERVO_FAULTS_PER_STAGE=N` sets the kills (the stops stay a
//! fifth of them, at least one). Guarded by a timeout (a hang guard).

use crate::common;

use std::path::Path;
use std::time::Duration;

use common::realtime::{assert_clean, options, out_dir, run_name, with_timeout, SERIAL};
use legservo::realtime::{run_with_fault, FaultKind, Moments, RealtimeOptions, StageName, STAGES};
use processes::os::Kill;
use robots::fivebar::schema::Scenario;
use robots::fivebar::Fivebar;

/// Kills per stage when `LEGSERVO_FAULTS_PER_STAGE` is not set.
const DEFAULT_FAULTS: usize = 3;

/// The final error a disturbed run must reach: the undisturbed default
/// scene ends within a few µm (rendered frames), and a restart only
/// lengthens the run by its outage.
const FINAL_ERROR_M: f64 = 2e-5;

fn default_scene() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml");
    Scenario::load(&path).expect("the default scene loads")
}

/// The default run with one restart allowed; `signal` to `victim` once the
/// motion has gone on for `at_s`. Asserts what the supervisor must have
/// done (one fault of that stage and kind, restarted, the robot held still
/// from the detection until the stage was back, nothing of the run left)
/// and returns the run's final error.
fn inject(victim: StageName, signal: Kill, at_s: f64, tag: &str) -> f64 {
    let kind = if signal == Kill::Stop { FaultKind::Stopped } else { FaultKind::Exited };
    inject_with(victim, signal, at_s, tag, true, kind)
}

/// [`inject`] with stops seen in `/proc` (`watch_stops`) or only by the
/// stage's silence, and the fault's `kind` expected.
fn inject_with(victim: StageName, signal: Kill, at_s: f64, tag: &str, watch_stops: bool, kind: FaultKind) -> f64 {
    let (run, out) = (run_name("restart"), out_dir(tag));
    let options =
        RealtimeOptions { restarts: Some(1), status_period: Duration::from_millis(2), watch_stops, ..options(&run) };
    let result = run_with_fault::<Fivebar>(&default_scene(), &out, &options, victim, signal, at_s);
    assert_clean(&run);
    let injected = result.unwrap_or_else(|e| panic!("{tag}: the run fails: {e}"));
    let faults = &injected.output.latency.faults;
    assert_eq!(faults.len(), 1, "{tag}: {faults:?}");
    let f = &faults[0];
    let what = format!("{tag}: {signal:?} of the {victim} at {at_s:.2} s");
    assert_eq!(f.stage, victim.as_str(), "{what}: {f:?}");
    assert_eq!(f.kind, kind, "{what}: {f:?}");
    assert!(f.restarted && f.recovery_ms.is_some(), "{what}: not restarted: {f:?}");
    assert!(f.detected_ns >= injected.injected_ns, "{what}: seen before it was injected: {f:?}");
    // while the supervisor held it, the robot moved at most what one
    // control tick at the commanded speed brings before the hold takes
    // (a dead plant moves nothing at all)
    assert!(f.held_after_ms.is_some(), "{what}: the robot never stood still: {f:?}");
    assert!(
        f.travel_after_detection_rad <= HOLD_TRAVEL_RAD,
        "{what}: {} rad after the detection",
        f.travel_after_detection_rad
    );
    assert!(f.travel_on_stale_lines_rad <= 0.01, "{what}: {} rad on stale lines", f.travel_on_stale_lines_rad);
    let summary = &injected.output.summary;
    eprintln!(
        "{what}: {} rad after the detection, {:.1e} rad on stale lines, final error {:.2e} m",
        f.travel_after_detection_rad, f.travel_on_stale_lines_rad, summary.final_error_m
    );
    summary.final_error_m
}

/// What a joint can travel between the detection and the hold: two control
/// periods (the beacon's and the plant's tick) at the scene's joint-speed limit.
const HOLD_TRAVEL_RAD: f64 = 2.0 * 1e-3 * 2.0;

fn faults_per_stage() -> usize {
    std::env::var("LEGSERVO_FAULTS_PER_STAGE").ok().and_then(|v| v.parse().ok()).unwrap_or(DEFAULT_FAULTS).max(1)
}

#[test]
fn every_stage_killed_or_stopped_anywhere_in_the_motion_is_restarted_and_the_run_converges() {
    let kills = faults_per_stage();
    let stops = (kills / 5).max(1);
    let limit = Duration::from_secs(60 + 15 * (kills + stops) as u64 * 4);
    with_timeout(limit, move || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let mut moments = Moments(0x1e65_e440);
        for victim in STAGES {
            for k in 0..kills + stops {
                let signal = if k < kills { Kill::Kill } else { Kill::Stop };
                let at_s = moments.next(0.05, 1.0);
                let error = inject(victim, signal, at_s, &format!("restart-{victim}-{k}"));
                assert!(error <= FINAL_ERROR_M, "{signal:?} of the {victim} at {at_s:.2} s: final error {error} m");
            }
        }
    });
}

/// A stage that stops answering without the kernel saying so (the
/// `/proc` watch off: a SIGSTOP then looks like a hang) is seen by its
/// silence, from its own period (the plant and the controller: 12 control
/// periods; the camera and the estimator: an input waiting 4 frame periods,
/// at least 10 ms), restarted, and the run ends as an undisturbed one.
#[test]
fn a_stage_that_stops_answering_is_seen_by_its_silence_and_restarted() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (k, victim) in STAGES.into_iter().enumerate() {
        let at_s = 0.3 + 0.1 * k as f64;
        let error = inject_with(victim, Kill::Stop, at_s, &format!("silent-{victim}"), false, FaultKind::Hung);
        assert!(error <= FINAL_ERROR_M, "the {victim} silent from {at_s} s: final error {error} m");
    }
}

/// `supervisor bench faults`: a stop and a kill of each stage, timed; the
/// report has every case, each seen, held and restarted, and a row per
/// stage and signal (its durations are the benchmark's, not asserted).
#[test]
fn the_fault_benchmark_times_every_case_it_injects() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let out = crate::common::temp_dir("bench-faults");
    let o = crate::common::supervisor(&[
        "bench",
        "faults",
        "--stops",
        "1",
        "--kills",
        "1",
        "--seconds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = crate::common::text(&o);
    assert!(o.status.success(), "{text}");
    let r = crate::common::json(&out.join("faults.json"));
    assert_eq!(r["problems"], serde_json::json!([]), "{r}");
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 8, "{r}");
    for c in cases {
        for key in ["detection_ms", "held_after_ms", "recovery_ms"] {
            assert!(c[key].as_f64().is_some_and(|v| v >= 0.0), "{key}: {c}");
        }
        assert_eq!(c["converged"], true, "{c}");
    }
    let rows: Vec<(String, String, u64)> = r["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (t["stage"].as_str().unwrap().into(), t["signal"].as_str().unwrap().into(), t["cases"].as_u64().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 8, "{rows:?}");
    assert!(rows.iter().all(|(_, _, n)| *n == 1), "{rows:?}");
    assert!(text.contains("| controller | stop |"), "{text}");
    // nothing to inject is refused by name
    let o = crate::common::supervisor(&["bench", "faults", "--stops", "0", "--kills", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", crate::common::text(&o));
    assert!(crate::common::text(&o).contains("--stops/--kills"), "{}", crate::common::text(&o));
}
