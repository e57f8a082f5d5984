//! Helpers of the real-time tests (`tests/realtime/`):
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

/// The first sample of each stage in the real-time recording `mcap` equals
/// the first of a lockstep recording of the run's own effective scenario
/// (`out/scenario.toml`), each without its stamps: the plant's start state,
/// the camera's first frame (rendered) or edges (exact), the estimator's
/// first lines, and the controller's first command computed from lines.
/// That is each stage *process* building the stage lockstep builds.
#[allow(dead_code)]
pub fn assert_first_samples_as_lockstep(mcap: &Path, out: &Path) {
    use legservo::record::topic;
    use messages::{CommandSample, EdgesSample, LinesSample, StateSample};
    let lock_mcap = out.join("lockstep.mcap");
    // the run's effective scenario, ten ticks long
    let mut table: toml::Table = std::fs::read_to_string(out.join("scenario.toml")).unwrap().parse().unwrap();
    table["run"].as_table_mut().unwrap().insert("duration_s".into(), toml::Value::Float(0.01));
    let scenario = out.join("lockstep.toml");
    std::fs::write(&scenario, toml::to_string(&table).unwrap()).unwrap();
    let o = super::supervisor(&[
        "run",
        scenario.to_str().unwrap(),
        "--lockstep",
        "--record",
        lock_mcap.to_str().unwrap(),
        "--out",
        out.join("lockstep").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", super::text(&o));
    let rt = recording::read(&std::fs::read(mcap).unwrap()).unwrap();
    let lock = recording::read(&std::fs::read(&lock_mcap).unwrap()).unwrap();
    let first = |rec: &recording::Recording, t: &str| rec.topic(t).next().map(|m| m.data.clone());
    let decode = |data: Option<Vec<u8>>, what: &str| data.unwrap_or_else(|| panic!("no {what} sample"));
    // the plant: its start state (the joints to the bit; the true pose of a
    // robot that has one to round-off: the process publishes it from its
    // forward kinematics, lockstep's first state holds the scenario's)
    let state = |rec| messages::from_bytes::<StateSample>(&decode(first(rec, topic::STATE), "state")).unwrap();
    let (a, b) = (state(&rt), state(&lock));
    assert_eq!((a.joints, a.q, a.has_true_pose), (b.joints, b.q, b.has_true_pose), "the plants' first states");
    let pose_gap = (0..6).map(|i| (a.true_pose[i] - b.true_pose[i]).abs()).fold(0.0, f64::max);
    assert!(pose_gap < 1e-12, "the plants' first true poses: {:?} / {:?}", a.true_pose, b.true_pose);
    // A robot with a true pose starts from that round-off apart, and so do
    // its edges, lines and commands: each is compared to 1e-12 of its unit
    // (px, m, rad/s), far below what any other build of a stage would change.
    let close = |a: &[f64], b: &[f64], what: &str| {
        let gap = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(a.len() == b.len() && gap < 1e-12, "{what}: {gap:e} apart: {a:?} / {b:?}");
    };
    // the camera: the first frame's pixels, or the first edges
    let header = std::mem::size_of::<messages::FrameHeader>();
    match (first(&rt, topic::FRAME), first(&lock, topic::FRAME)) {
        (Some(a), Some(b)) => assert!(a[header..] == b[header..], "the cameras' first frames differ"),
        (None, None) => {
            let edges = |rec| messages::from_bytes::<EdgesSample>(&decode(first(rec, topic::EDGES), "edges")).unwrap();
            let (a, b) = (edges(&rt), edges(&lock));
            assert_eq!(a.leg_count, b.leg_count, "the cameras' first edges");
            for (i, (x, y)) in a.legs.iter().zip(&b.legs).enumerate() {
                assert_eq!((x.points, x.present), (y.points, y.present), "leg {i}'s first edges");
                close(x.edges_px.as_flattened(), y.edges_px.as_flattened(), &format!("leg {i}'s first edges (px)"));
            }
        }
        (a, b) => panic!("one recording has frames, the other not: {} / {}", a.is_some(), b.is_some()),
    }
    // the estimator: the first lines (legs, point, pose)
    let lines = |rec| messages::from_bytes::<LinesSample>(&decode(first(rec, topic::LINES), "lines")).unwrap();
    let (a, b) = (lines(&rt), lines(&lock));
    assert_eq!((a.leg_count, a.has_end_effector, a.has_pose), (b.leg_count, b.has_end_effector, b.has_pose));
    for (i, (x, y)) in a.legs.iter().zip(&b.legs).enumerate() {
        assert_eq!((x.points, x.valid), (y.points, y.valid), "leg {i}'s first line");
        close(&[x.u, x.h].concat(), &[y.u, y.h].concat(), &format!("leg {i}'s first line"));
    }
    close(&a.end_effector_b, &b.end_effector_b, "the first lines' end-effector point (m)");
    close(&a.pose, &b.pose, "the first lines' pose");
    // the controller: its first command from lines (a real-time controller
    // holds, qdot = 0, until the first lines come)
    let commands = |rec: &recording::Recording| -> Vec<[f64; messages::MAX_JOINTS]> {
        rec.topic(topic::COMMAND).map(|m| messages::from_bytes::<CommandSample>(&m.data).unwrap().qdot).collect()
    };
    let moving =
        commands(&rt).into_iter().find(|q| q.iter().any(|v| *v != 0.0)).expect("a real-time command that moves");
    close(&moving, &commands(&lock)[0], "the controllers' first commands (rad/s)");
}

/// `supervisor bench latency --seconds 1` on `scenarios/ROBOT.toml`: the
/// report names the scene and its image, has every stage's latency (in
/// real time and in lockstep) and the raw iceoryx2 hops, each with samples.
#[allow(dead_code)]
pub fn bench_latency_of(robot: &str) {
    let out = super::temp_dir(&format!("bench-latency-{robot}"));
    let scenario = format!("scenarios/{robot}.toml");
    let o = super::supervisor(&[
        "bench",
        "latency",
        "--seconds",
        "1",
        "--scenario",
        &scenario,
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = super::text(&o);
    assert!(o.status.success(), "{robot}: {text}");
    assert!(text.contains("end to end: state → command") && text.contains("lockstep end to end"), "{text}");
    let r = super::json(&out.join("latency.json"));
    assert_eq!(r["scenario"], robot, "{r}");
    assert!(r["image_width"].as_u64().is_some_and(|w| w > 0), "{r}");
    let counted = |v: &serde_json::Value| {
        v["count"].as_u64().is_some_and(|n| n > 0) && v["p50"].as_f64().is_some_and(|p| p > 0.0)
    };
    for key in [
        "end_to_end_us",
        "control_period_jitter_us",
        "raw_iceoryx2_hop_us",
        "raw_iceoryx2_image_hop_us",
        "lockstep_end_to_end_us",
    ] {
        assert!(counted(&r[key]), "{robot}: {key}: {}", r[key]);
    }
    for stage in ["plant_to_camera", "camera", "camera_to_estimator", "estimator", "estimator_to_command"] {
        assert!(counted(&r["stages"][stage]), "{robot}: stages.{stage}: {}", r["stages"]);
    }
    assert!(counted(&r["lockstep_stages"]["camera_measure"]), "{robot}: {}", r["lockstep_stages"]);
    assert!(r["final_error_m"].as_f64().is_some_and(f64::is_finite), "{r}");
}
