//! A rogue process in a running run: it joins the run's iceoryx2 world
//! while the default scene moves and tries every service.
//!
//! - The data services (state, frame, lines, command) and the
//!   supervisor's beacon take one publisher, the stage's (the
//!   supervisor's): a second one is refused, so garbage, NaN, stale,
//!   out-of-order or wrong-robot samples cannot reach a receiver through
//!   them (what a receiver does with such bytes, had they come, is the
//!   decoders' property test in `untrusted.rs`).
//! - The heartbeat service takes several publishers. The rogue floods it
//!   with garbage (an unknown stage, broken time order, a bad flag), stale
//!   and out-of-order stage heartbeats, a plant heartbeat from another
//!   binary's sources (which, believed, would end the run), and forged
//!   supervisor heartbeats that order the plant to hold (the plant reads
//!   the beacon topic only, and only its parent's). The run must not
//!   notice beyond counting the garbage: the robot keeps moving through the
//!   flood, no fault is recorded, and the run converges.

use crate::common;

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use common::realtime::{assert_clean, options, out_dir, run_name, with_timeout, SERIAL};
use legservo::realtime::{run_realtime_with, Phase};
use messages::services::{open, open_beacon, open_frames};
use messages::{CommandSample, Heartbeat, HeartbeatSample, LinesSample, Run, RunName, StageId, StateSample};
use processes::os::now_ns;
use robots::fivebar::schema::Scenario;
use robots::fivebar::Fivebar;

/// What the rogue found.
struct Rogue {
    /// Data services that took the rogue's publisher (should be none).
    accepted: Vec<&'static str>,
    heartbeats_sent: u64,
}

/// Rounds of the flood: six forged heartbeats each, a millisecond apart.
const ROUNDS: u64 = 500;

/// Joins `run`, tries to publish on every data service, floods the
/// heartbeat service for [`ROUNDS`] rounds; drops its node before returning.
fn rogue(run: &str) -> Rogue {
    let run = Run::new(RunName::new(run).unwrap()).unwrap();
    let node = run.node("rogue").expect("the rogue joins the run");
    let mut accepted = Vec::new();
    if open::<StateSample>(&node, &run).unwrap().sender().is_ok() {
        accepted.push("state");
    }
    if open::<LinesSample>(&node, &run).unwrap().sender().is_ok() {
        accepted.push("lines");
    }
    if open::<CommandSample>(&node, &run).unwrap().sender().is_ok() {
        accepted.push("command");
    }
    if open_frames(&node, &run).unwrap().sender(16).is_ok() {
        accepted.push("frame");
    }
    if open_beacon(&node, &run).unwrap().sender().is_ok() {
        accepted.push("beacon");
    }
    let beats = open::<HeartbeatSample>(&node, &run).unwrap().sender().expect("the heartbeat service takes more");
    let me = std::process::id();
    let honest = |stage, stamp_ns| Heartbeat {
        stage,
        pid: me,
        sequence: 1,
        stamp_ns,
        cycles: 10,
        last_work_ns: 1,
        max_work_ns: 2,
        missed_deadlines: 0,
        rejected_samples: 0,
        held_ticks: 0,
        source_id: processes::SOURCE_ID,
        hold: false,
    };
    let mut sent = 0u64;
    for _ in 0..ROUNDS {
        let now = now_ns();
        let mut garbage = HeartbeatSample::from(&honest(StageId::Camera, now));
        let samples = [
            HeartbeatSample { stage: 99, ..garbage },
            HeartbeatSample { last_work_ns: 9, max_work_ns: 1, ..garbage },
            HeartbeatSample { hold: 7, ..garbage },
            // stale and out of order
            HeartbeatSample::from(&Heartbeat { sequence: 0, ..honest(StageId::Estimator, now / 2) }),
            // another binary's plant
            HeartbeatSample::from(&Heartbeat { source_id: !processes::SOURCE_ID, ..honest(StageId::Plant, now) }),
            // an impostor supervisor that orders the plant to hold
            HeartbeatSample::from(&Heartbeat { hold: true, ..honest(StageId::Supervisor, now) }),
        ];
        for s in samples {
            if beats.send(s).is_ok() {
                sent += 1;
            }
        }
        garbage.sequence += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    drop(beats);
    drop(node);
    Rogue { accepted, heartbeats_sent: sent }
}

#[test]
fn a_rogue_publisher_can_neither_feed_the_loop_nor_stop_or_fail_it() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("rogue"), out_dir("rogue"));
        let s = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml")).unwrap();
        let (moving_tx, moving_rx) = mpsc::channel();
        let handle = {
            let (run, out) = (run.clone(), out.clone());
            std::thread::spawn(move || {
                let mut told = false;
                run_realtime_with::<Fivebar>(&s, &out, &options(&run), |st| {
                    if !told && st.phase == Phase::Running && st.t_s >= 0.05 {
                        told = true;
                        // when the motion started, on the run's clock
                        let _ = moving_tx.send(now_ns() - (st.t_s * 1e9) as u64);
                    }
                })
            })
        };
        let go_ns = moving_rx.recv().expect("the run starts moving");
        let flood_start_ns = now_ns();
        let r = rogue(&run);
        let flood_end_ns = now_ns();
        let result = handle.join().expect("the supervisor does not panic");
        assert_clean(&run);
        let output = result.expect("the run goes on");
        assert_eq!(r.accepted, Vec::<&str>::new(), "data services that took a second publisher");
        assert_eq!(r.heartbeats_sent, 6 * ROUNDS, "heartbeats the service took");
        // it converges as an undisturbed run does (a few µm)
        assert!(output.summary.converged && output.summary.final_error_m < 2e-5, "{:?}", output.summary);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        let l = &summary["latency"];
        assert_eq!(l["faults"], serde_json::json!([]), "{l}");
        assert!(l["rejected_by_supervisor"].as_u64().is_some_and(|n| n > 100), "{}", l["rejected_by_supervisor"]);
        // the robot kept moving through the flood: the impostor's hold was not obeyed
        let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let t = |ns: u64| ns.saturating_sub(go_ns) as f64 * 1e-9;
        let (still, rows) = still_rows(&text, t(flood_start_ns), t(flood_end_ns));
        eprintln!(
            "rogue: {} heartbeats, {} refused by the supervisor; the joints stood still in {still} of the flood's {rows} ticks",
            r.heartbeats_sent, l["rejected_by_supervisor"]
        );
        // far from the target the joints move every tick; a plant that
        // obeyed the impostor would stand still for most of the flood (50
        // ticks at least, else the flood missed the motion: nothing tested)
        assert!(rows >= 50 && still * 20 < rows, "the joints stood still in {still} of {rows} ticks");
    });
}

/// Of the rows of a `trajectory.csv` between `t0` and `t1` (s): how many
/// have every joint where the row before had it, and how many there are.
fn still_rows(csv: &str, t0: f64, t1: f64) -> (usize, usize) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let joints: Vec<usize> =
        (0..header.len()).filter(|&i| header[i].starts_with('q') && !header[i].contains("dot")).collect();
    let (mut still, mut rows) = (0, 0);
    let mut previous: Option<Vec<f64>> = None;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
        if v[0] < t0 || v[0] > t1 {
            continue;
        }
        let q: Vec<f64> = joints.iter().map(|&i| v[i]).collect();
        if let Some(p) = &previous {
            rows += 1;
            still += usize::from(p == &q);
        }
        previous = Some(q);
    }
    (still, rows)
}
