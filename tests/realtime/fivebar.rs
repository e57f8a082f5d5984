//! The real-time process set end to end: the four stage binaries (built by
//! `cargo build --release --workspace`, or by `cargo test --workspace`)
//! under `legservo::realtime::run_realtime_with`.
//!
//! Every test is guarded by a timeout (a hang guard, generous); none asserts
//! a time. The runs are serialised by a lock (two CPUs: parallel runs would
//! only starve each other), except the one that runs two at once on purpose.
//! Each test checks that no process and no file of its run is left.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::realtime::{assert_clean, assert_killed, options, out_dir, run_name, with_timeout, SERIAL};
use legservo::realtime::{
    find_binaries, run_realtime_with, PlantStop, RealtimeError, RealtimeOptions, StageName, BINARIES,
};
use legservo::record::{topic, Record};
use processes::os::{send_signal, Kill};
use robots::fivebar::schema::Scenario;
use robots::fivebar::Fivebar;
use robots::Robot;
use scenario::Noise;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml")
}

fn scenario(noise: Noise, duration_s: f64) -> Scenario {
    let mut s = Scenario::load(&scenario_path()).expect("the default scene loads");
    s.measurement.noise = noise;
    s.run.duration_s = duration_s;
    s.validate().expect("still valid");
    s
}

#[test]
fn the_default_scene_converges_through_the_processes() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("conv"), out_dir("converges"));
        let s = scenario(Noise::ThesisRounding, 2.5);
        let mut statuses = 0;
        let result = run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| statuses += 1);
        assert_clean(&run);
        let r = result.unwrap();
        let m = &r.summary;
        assert_eq!((m.mode.as_str(), m.noise.as_str()), ("realtime", "thesis-rounding"));
        assert!(m.converged, "final error {} m: {m:?}", m.final_error_m);
        assert!(m.stop_reason.is_none());
        assert!(r.trajectory.len() > 100 && r.trajectory.windows(2).all(|w| w[1].t_s >= w[0].t_s));
        assert!(r.latency.end_to_end_us.is_some_and(|p| p.count > 10 && p.p50 > 0.0), "{:?}", r.latency);
        assert!(r.latency.control_period_jitter_us.is_some());
        assert!(r.latency.health.plant.cycles > 0 && r.latency.health.controller.cycles > 0);
        assert!(statuses > 0);
        let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["mode"], "realtime");
        assert!(v["latency"]["end_to_end_us"]["p99"].is_number(), "{json}");
        for file in ["trajectory.csv", "error.png", "plant.log", "camera.log", "estimator.log", "controller.log"] {
            assert!(out.join(file).is_file(), "{file} missing");
        }
    });
}

#[test]
fn a_rendered_run_converges_through_the_processes() {
    with_timeout(Duration::from_secs(180), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("rend"), out_dir("rendered"));
        let s = scenario(Noise::Rendered, 3.0);
        let mcap = out.join("run.mcap");
        let options = RealtimeOptions { record: Some(Record::file(mcap.clone())), ..options(&run) };
        let result = run_realtime_with::<Fivebar>(&s, &out, &options, |_| {});
        assert_clean(&run);
        let r = result.unwrap();
        check_recording(&mcap, &out);
        common::realtime::assert_first_samples_as_lockstep(&mcap, &out);
        assert_eq!(r.summary.noise, "rendered");
        // lockstep ends this case 6.6e-6 m off on rendered frames; so does
        // real time (measured 6.4e-6 – 6.6e-6 m), far inside the 2 mm flag
        assert!(r.summary.final_error_m < 2e-5, "final error {} m: {:?}", r.summary.final_error_m, r.summary);
        assert!(r.latency.stages.camera.is_some_and(|p| p.count > 5), "{:?}", r.latency);
        assert!(r.latency.frame_rate_hz > 0.0);
        // the GPU renderer splits the camera's work into its two parts
        let (prepare, shade) = (r.latency.stages.camera_prepare, r.latency.stages.camera_shade);
        assert!(prepare.zip(shade).is_some_and(|(p, s)| p.count == s.count && p.p50 > 0.0 && s.p50 > 0.0));
        // our own stages' samples are never refused in a healthy run (a sample
        // published just as the controller ticked once looked stamped in the future)
        let h = &r.latency.health;
        let rejected = [h.plant, h.camera, h.estimator, h.controller].map(|h| h.rejected_samples);
        assert_eq!(rejected, [0; 4], "rejected samples (plant, camera, estimator, controller)");
        assert_eq!(r.latency.rejected_by_supervisor, 0);
    });
}

/// A real-time recording: every topic, log times forward, frames of the
/// camera's size, the summary attached; and its replay runs.
fn check_recording(mcap: &Path, out: &Path) {
    let rec = recording::read(&std::fs::read(mcap).unwrap()).unwrap();
    assert!(rec.complete, "{:?}", rec.cut_off);
    let counts = rec.counts();
    for t in [topic::STATE, topic::FRAME, topic::LINES, topic::COMMAND, topic::HEARTBEAT, topic::IMAGE, topic::TICK] {
        assert!(counts.get(t).is_some_and(|n| *n > 10), "{t}: {counts:?}");
    }
    assert!(rec.messages.windows(2).all(|w| w[0].log_time_ns <= w[1].log_time_ns));
    let header = std::mem::size_of::<messages::FrameHeader>();
    assert!(rec.topic(topic::FRAME).all(|m| m.data.len() == header + 1280 * 1024));
    // a rendered run's frames after the first are read out in windows (a
    // frame whose searches reached outside its windows asks for a whole one)
    let frames: Vec<messages::FrameHeader> =
        rec.topic(topic::FRAME).map(|m| messages::from_bytes(&m.data[..header]).unwrap()).collect();
    if !frames.is_empty() {
        let windowed = frames.iter().filter(|h| h.windows.whole == 0 && h.windows.count > 0).count();
        assert!(frames[0].windows.whole == 1, "the first frame is whole");
        assert!(windowed * 100 >= frames.len() * 95, "{windowed} of {} frames in windows", frames.len());
    }
    assert_eq!(rec.topic(topic::IMAGE).next().unwrap().schema, "foxglove.RawImage");
    assert_eq!(rec.metadata["run"]["mode"], "realtime");
    // over the shown frames: the leg axes and, found again from the recorded
    // frame (rendered) or from the edges sample (exact), the fitted edges
    // and the edge points; in 3-D the robot's cylinders
    use foxglove::messages::points_annotation::Type;
    use foxglove::Decode;
    let last = rec.topic(topic::LEG_AXES).last().expect("leg annotations");
    let legs = foxglove::messages::ImageAnnotations::decode(&last.data[..]).unwrap();
    let lists = legs.points.iter().filter(|p| p.r#type == Type::LineList as i32).count();
    assert!(lists >= 3, "two axes and the fitted edges: {legs:?}");
    if rec.topic(topic::EDGES).next().is_none() {
        let points: usize =
            legs.points.iter().filter(|p| p.r#type == Type::Points as i32).map(|p| p.points.len()).sum();
        assert!(points > 100, "edge points of a rendered frame: {points}");
    }
    let scene = rec.topic(topic::LEGS_3D).last().expect("a 3-D view");
    let scene = foxglove::messages::SceneUpdate::decode(&scene.data[..]).unwrap();
    assert!(scene.entities.iter().any(|e| e.id == "robot" && e.cylinders.len() >= 4), "{scene:?}");
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    assert_eq!(rec.attachments[legservo::record::SUMMARY_ATTACHMENT], summary);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["replay", &mcap.display().to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("commands: not re-computed"), "{text}");
}

/// Starts a long run, waits until it has moved for a while, applies `act`
/// to `victim`'s process and returns the run's result.
fn disturb(tag: &str, victim: StageName, act: impl FnOnce(u32)) -> (String, Result<(), RealtimeError>) {
    let (run, out) = (run_name(tag), out_dir(&format!("{tag}-{victim}")));
    let result = common::realtime::disturb::<Fivebar>(scenario(Noise::Ideal, 60.0), &run, &out, 0.3, victim, act);
    (run, result)
}

#[test]
fn a_killed_stage_is_named_and_the_plant_stops() {
    with_timeout(Duration::from_secs(180), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Controller, StageName::Camera, StageName::Estimator, StageName::Plant] {
            let (run, result) = disturb("kill", victim, |pid| send_signal(pid, Kill::Kill).unwrap());
            assert_clean(&run);
            if let Err(e) = &result {
                eprintln!("killed the {victim}: {e}");
            }
            assert_killed(victim, result);
        }
    });
}

#[test]
fn a_hung_stage_is_named_and_the_plant_stops() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, result) = disturb("hang", StageName::Estimator, |pid| send_signal(pid, Kill::Stop).unwrap());
        assert_clean(&run);
        if let Err(e) = &result {
            eprintln!("stopped the estimator: {e}");
        }
        match result {
            Err(RealtimeError::StageFailed {
                stage: StageName::Estimator,
                plant: PlantStop::Observed { .. },
                reason,
                ..
            }) => {
                assert!(reason.contains("stopped (SIGSTOP)"), "{reason}")
            }
            other => panic!("stopping the estimator: {other:?}"),
        }
    });
}

#[test]
fn two_runs_at_once_do_not_see_each_other() {
    with_timeout(Duration::from_secs(180), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        // Two targets: if either run saw the other's lines or commands it
        // would not end at its own.
        let targets = [[0.036, 0.082], [-0.172, 0.03]];
        let handles: Vec<_> = targets
            .iter()
            .enumerate()
            .map(|(i, &target)| {
                let mut s = scenario(Noise::Ideal, 3.0);
                s.run.target_m = target;
                s.validate().unwrap();
                let (run, out) = (run_name("two"), out_dir(&format!("two{i}")));
                let handle = std::thread::spawn({
                    let run = run.clone();
                    move || run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| {})
                });
                (run, handle)
            })
            .collect();
        for ((run, handle), target) in handles.into_iter().zip(targets) {
            let r = handle.join().unwrap();
            assert_clean(&run);
            let r = r.unwrap();
            assert_eq!(r.summary.target, target);
            assert!(r.summary.converged, "run {run}: final error {} m", r.summary.final_error_m);
        }
    });
}

#[test]
fn missing_binaries_are_explained() {
    let empty = out_dir("nobin");
    std::fs::create_dir_all(&empty).unwrap();
    let options = RealtimeOptions { bin_dir: Some(empty.clone()), ..RealtimeOptions::default() };
    let err = run_realtime_with::<Fivebar>(&scenario(Noise::Ideal, 1.0), &empty, &options, |_| {}).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, RealtimeError::MissingBinary { binary: "legservo-plant", .. }), "{text}");
    assert!(text.contains("cargo build --release --workspace"), "{text}");
}

/// A stage binary built from other sources than the supervisor (here the
/// camera's, its embedded source id changed) is refused by name before the
/// plant moves, and nothing of the run is left.
#[test]
fn a_stage_built_from_other_sources_is_refused() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, dir) = (run_name("stale"), out_dir("stale"));
        std::fs::create_dir_all(&dir).unwrap();
        let id = processes::SOURCE_ID.to_le_bytes();
        for (path, name) in find_binaries(None).unwrap().iter().zip(BINARIES) {
            let mut bytes = std::fs::read(path).unwrap();
            if name == "legservo-camera" {
                let at: Vec<usize> = (0..bytes.len().saturating_sub(7)).filter(|&i| bytes[i..i + 8] == id).collect();
                assert!(!at.is_empty(), "the camera binary holds its source id {:016x}", processes::SOURCE_ID);
                for i in at {
                    bytes[i] ^= 0x5a;
                }
            }
            let copy = dir.join(name);
            std::fs::write(&copy, bytes).unwrap();
            std::fs::set_permissions(&copy, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
        }
        let options = RealtimeOptions { bin_dir: Some(dir.clone()), ..options(&run) };
        let result = run_realtime_with::<Fivebar>(&scenario(Noise::Ideal, 5.0), &dir.join("out"), &options, |_| {});
        assert_clean(&run);
        match result {
            Err(RealtimeError::StageFailed {
                stage: StageName::Camera, plant: PlantStop::NeverMoved, reason, ..
            }) => {
                assert!(reason.contains("built from other sources"), "{reason}");
                assert!(reason.contains("cargo build --release --workspace"), "{reason}");
            }
            other => panic!("a camera built from other sources: {other:?}"),
        }
    });
}

#[test]
fn the_stages_run_the_scenario_in_memory_through_its_effective_file() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("file"), out_dir("effective-file"));
        // changed in memory only: no file on disk says so, no flag carries it
        let mut s = scenario(Noise::Ideal, 2.0);
        s.controller.lambda_per_s = 7.0;
        s.run.target_m = [0.036, 0.082];
        s.validate().unwrap();
        let result = run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| {});
        assert_clean(&run);
        let m = result.unwrap().summary;
        // the controller process steered to the in-memory target
        assert!(m.final_error_m < 1e-4 && m.converged, "{m:?}");
        let written = Fivebar::parse(&std::fs::read_to_string(out.join("scenario.toml")).unwrap(), &out).unwrap();
        assert_eq!((written.controller.lambda_per_s, written.run.target_m), (7.0, [0.036, 0.082]));
        assert_eq!(
            format!("{:?}", (&written.model, &written.plant, &written.camera)),
            format!("{:?}", (&s.model, &s.plant, &s.camera))
        );
    });
}

/// The line-joint law through the processes (ideal edges): the five-bar
/// reaches the default target as in lockstep.
#[test]
fn the_line_joint_law_converges_through_the_processes() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("lj"), out_dir("line-joint"));
        let mut s = scenario(Noise::Ideal, 2.5);
        Fivebar::set_law(&mut s, "line-joint").unwrap();
        let result = run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| {});
        assert_clean(&run);
        let m = result.unwrap().summary;
        eprintln!("five-bar line-joint in real time: final error {:e} m", m.final_error_m);
        assert_eq!(m.controller, "line-joint");
        assert!(m.stop_reason.is_none() && m.final_error_m < 1e-4, "{m:?}");
    });
}
