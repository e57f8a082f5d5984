//! Restarts (`--restart`): each stage of the default scene killed (SIGKILL)
//! or stopped (SIGSTOP) at a seeded random moment of the motion, and
//! restarted by the supervisor. Every case must be detected within 20 ms
//! of the injection at p99 (each within 100 ms), hold the plant within two
//! control periods of the detection (at the median), move the robot at most
//! 0.01 rad on stale lines, converge to 0.1 mm in the end and leave no
//! process or file of the run behind.
//!
//! Ten kills and two stops per stage by default;
//! `LEGSERVO_FAULTS_PER_STAGE=N` sets the kills (the stops stay a fifth of
//! them, at least one). Guarded by a timeout (a hang guard); no time is
//! asserted but the detection latency the summary reports.

mod common;

use std::path::Path;
use std::time::Duration;

use common::realtime::{assert_clean, disturb_with, options, out_dir, run_name, with_timeout, SERIAL};
use legservo::realtime::{RealtimeOptions, StageName, STAGES};
use processes::os::{now_ns, send_signal, Kill};
use robots::fivebar::schema::Scenario;
use robots::fivebar::Fivebar;

/// A seeded generator of injection moments (SplitMix64).
struct Moments(u64);

impl Moments {
    /// Uniform in [lo, hi).
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn default_scene() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml");
    Scenario::load(&path).expect("the default scene loads")
}

/// What one injected fault gave.
struct Case {
    victim: StageName,
    signal: Kill,
    at_s: f64,
    detection_ms: f64,
    recovery_ms: f64,
    held_after_ms: f64,
    travel_rad: f64,
    final_error_m: f64,
}

/// The default run with one restart allowed; `signal` to `victim` once the
/// motion has gone on for `at_s`.
fn inject(victim: StageName, signal: Kill, at_s: f64, tag: &str) -> Case {
    let (run, out) = (run_name("restart"), out_dir(tag));
    let options = RealtimeOptions { restarts: Some(1), ..options(&run) };
    let mut injected_ns = 0;
    let result = disturb_with::<Fivebar>(default_scene(), &out, at_s, victim, options, |pid| {
        injected_ns = now_ns();
        send_signal(pid, signal).expect("the signal is sent")
    });
    assert_clean(&run);
    result.unwrap_or_else(|e| panic!("{tag}: the run fails: {e}"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).unwrap();
    let faults = summary["latency"]["faults"].as_array().expect("latency.faults");
    assert_eq!(faults.len(), 1, "{tag}: {faults:?}");
    let f = &faults[0];
    assert_eq!(f["stage"], victim.as_str(), "{f}");
    assert_eq!(f["kind"], if signal == Kill::Stop { "stopped" } else { "exited" }, "{f}");
    assert_eq!(f["restarted"], true, "{f}");
    let detected_ns = f["detected_ns"].as_u64().expect("detected_ns");
    let ms = |key: &str| f[key].as_f64().unwrap_or_else(|| panic!("{tag}: {key} in {f}"));
    let case = Case {
        victim,
        signal,
        at_s,
        detection_ms: detected_ns.saturating_sub(injected_ns) as f64 * 1e-6,
        recovery_ms: ms("recovery_ms"),
        held_after_ms: ms("held_after_ms"),
        travel_rad: ms("travel_on_stale_lines_rad"),
        final_error_m: summary["final_error_m"].as_f64().expect("final_error_m"),
    };
    eprintln!(
        "{tag}: {:?} at {:.2} s: detected {:.1} ms later, held {:.1} ms after that, moving again after {:.0} ms, \
         {:.1e} rad on stale lines, final error {:.2e} m",
        case.signal,
        case.at_s,
        case.detection_ms,
        case.held_after_ms,
        case.recovery_ms,
        case.travel_rad,
        case.final_error_m
    );
    case
}

fn faults_per_stage() -> usize {
    std::env::var("LEGSERVO_FAULTS_PER_STAGE").ok().and_then(|v| v.parse().ok()).unwrap_or(10).max(1)
}

#[test]
fn every_stage_killed_or_stopped_anywhere_in_the_motion_is_restarted_and_the_run_converges() {
    let kills = faults_per_stage();
    let stops = (kills / 5).max(1);
    let limit = Duration::from_secs(60 + 15 * (kills + stops) as u64 * 4);
    with_timeout(limit, move || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let mut moments = Moments(0x1e65_e440);
        let mut cases = Vec::new();
        for victim in STAGES {
            for k in 0..kills + stops {
                let signal = if k < kills { Kill::Kill } else { Kill::Stop };
                let at_s = moments.next(0.05, 1.0);
                cases.push(inject(victim, signal, at_s, &format!("restart-{victim}-{k}")));
            }
        }
        let mut detection: Vec<f64> = cases.iter().map(|c| c.detection_ms).collect();
        detection.sort_by(f64::total_cmp);
        let p99 = detection[((detection.len() as f64 * 0.99).ceil() as usize).clamp(1, detection.len()) - 1];
        eprintln!(
            "{} faults: detection p50 {:.1} ms, p99 {p99:.1} ms, max {:.1} ms",
            cases.len(),
            detection[detection.len() / 2],
            detection[detection.len() - 1]
        );
        for c in &cases {
            let what = format!("{:?} of the {} at {:.2} s", c.signal, c.victim, c.at_s);
            assert!(c.travel_rad <= 0.01, "{what}: {} rad on stale lines", c.travel_rad);
            assert!(c.final_error_m <= 1e-4, "{what}: final error {} m", c.final_error_m);
            assert!(c.detection_ms <= 100.0, "{what}: detected {} ms after the injection", c.detection_ms);
        }
        assert!(p99 <= 20.0, "detection p99 {p99} ms: {detection:?}");
        // the plant holds within two control periods (2 ms) of another
        // stage's detected fault (a dead plant moves nothing: its own faults
        // end with the restarted plant's first state)
        let mut held: Vec<f64> =
            cases.iter().filter(|c| c.victim != StageName::Plant).map(|c| c.held_after_ms).collect();
        held.sort_by(f64::total_cmp);
        eprintln!("held after the detection: p50 {:.1} ms, max {:.1} ms", held[held.len() / 2], held[held.len() - 1]);
        assert!(held[held.len() / 2] <= 2.0, "held after the detection, p50: {held:?}");
        assert!(held[held.len() - 1] <= 20.0, "held after the detection, max: {held:?}");
    });
}
