//! MEPaM through the real-time process set: the same four stage binaries
//! and the same supervisor as the five-bar (`fivebar.rs`), under
//! `legservo::realtime::run_realtime_with::<Mepam>`.
//!
//! Every test is guarded by a timeout (a hang guard, generous); none asserts
//! a time. Each checks that no process and no file of its run is left.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::realtime::{
    assert_clean, assert_killed, disturb, options, out_dir, restarted_mid_motion, run_name, with_timeout, SERIAL,
};
use legservo::realtime::{run_realtime_with, RealtimeOptions, StageName};
use legservo::record::Record;
use processes::os::{send_signal, Kill};
use robots::mepam::experiment::MEPAM_CASES;
use robots::mepam::schema::MepamScenario;
use robots::mepam::Mepam;
use robots::Robot;
use scenario::Noise;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/mepam.toml")
}

/// The default MEPaM scene (λ = 10) with ideal edges, `target`, `duration_s`.
fn scenario(target: [f64; 6], duration_s: f64) -> MepamScenario {
    let mut s = MepamScenario::load(&scenario_path()).expect("the default scene loads");
    s.measurement.noise = Noise::Ideal;
    s.set_target(target);
    s.run.duration_s = duration_s;
    s.validate().expect("still valid");
    s
}

#[test]
fn mepam_converges_through_the_processes_to_a_target_given_on_the_command_line() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("mconv"), out_dir("mepam-converges"));
        // X_d2, not the file's X_d1: the stages reach it only through `--target`.
        let target = MEPAM_CASES[1].target;
        let s = scenario(target, 2.0);
        let start_error_m = (s.start().position_m - s.target().position_m).norm();
        let mut statuses = 0;
        let mcap = out.join("run.mcap");
        let options = RealtimeOptions { record: Some(Record::file(mcap.clone())), ..options(&run) };
        let result = run_realtime_with::<Mepam>(&s, &out, &options, |_| statuses += 1);
        assert_clean(&run);
        let r = result.unwrap();
        let m = &r.summary;
        assert_eq!((m.robot.as_str(), m.mode.as_str(), m.noise.as_str()), ("mepam", "realtime", "ideal"));
        assert_eq!(m.target, target);
        assert!(m.stop_reason.is_none(), "{:?}", m.stop_reason);
        // Measured: 3.0e-10 m and 3.9e-9 rad after 2 s with λ = 10 from a
        // start 5.9 cm away; the bounds leave four orders of magnitude.
        assert!(m.final_error_m < 1e-5 && m.final_error_m < start_error_m * 1e-3, "{m:?}");
        assert!(m.final_orientation_error_rad.is_some_and(|e| e < 1e-4), "{m:?}");
        assert!(m.converged, "{m:?}");
        assert_eq!(m.invalid_ticks, 0, "ideal edges always give an estimate");
        let estimated = m.final_position_estimated.clone().expect("the estimator's final pose");
        assert!((0..6).all(|i| (estimated[i] - m.final_position[i]).abs() < 1e-6), "{m:?}");
        assert!(r.trajectory.len() > 100 && r.trajectory.windows(2).all(|w| w[1].t_s >= w[0].t_s));
        assert!(r.latency.end_to_end_us.is_some_and(|p| p.count > 10 && p.p50 > 0.0), "{:?}", r.latency);
        assert!(r.latency.health.plant.cycles > 0 && r.latency.health.controller.cycles > 0);
        assert!(statuses > 0);
        let v = common::json(&out.join("summary.json"));
        assert_eq!((v["robot"].as_str(), v["mode"].as_str()), (Some("mepam"), Some("realtime")));
        assert!(v["final_orientation_error_rad"].is_number() && v["latency"]["end_to_end_us"]["p99"].is_number());
        let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        assert!(csv.starts_with("t_s,q1a_rad,") && csv.lines().count() == r.trajectory.len() + 1);
        for file in ["error.png", "plant.log", "camera.log", "estimator.log", "controller.log"] {
            assert!(out.join(file).is_file(), "{file} missing");
        }
        common::realtime::assert_first_samples_as_lockstep(&mcap, &out);
    });
}

/// The line-joint law through the processes: MEPaM reaches X_d2 as the
/// line law does (measured: a few 1e-10 m after 2 s with ideal edges).
#[test]
fn mepam_s_line_joint_law_converges_through_the_processes() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("mlj"), out_dir("mepam-line-joint"));
        let mut s = scenario(MEPAM_CASES[1].target, 2.0);
        Mepam::set_law(&mut s, "line-joint").unwrap();
        let result = run_realtime_with::<Mepam>(&s, &out, &options(&run), |_| ());
        assert_clean(&run);
        let m = result.unwrap().summary;
        eprintln!("MEPaM line-joint in real time: {:e} m, {:?} rad", m.final_error_m, m.final_orientation_error_rad);
        assert_eq!(m.controller, "line-joint");
        assert!(m.final_error_m < 1e-6 && m.final_orientation_error_rad.is_some_and(|e| e < 1e-5), "{m:?}");
    });
}

#[test]
fn a_killed_mepam_stage_is_named_and_the_plant_stops() {
    with_timeout(Duration::from_secs(180), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Estimator, StageName::Plant] {
            let (run, out) = (run_name("mkill"), out_dir(&format!("mepam-kill-{victim}")));
            let s = scenario(MEPAM_CASES[0].target, 60.0);
            let kill = |pid| send_signal(pid, Kill::Kill).unwrap();
            let result = disturb::<Mepam>(s, &run, &out, 0.3, victim, kill);
            assert_clean(&run);
            assert_killed(victim, result);
        }
    });
}

/// MEPaM's four stages each killed 0.3 s into the motion of its default
/// (rendered) scene and restarted: the plant from the last state with its
/// true pose, the estimator from the last lines and pose, the controller
/// afresh from the newest lines and state.
#[test]
fn mepam_s_stages_restart_mid_motion_and_the_run_converges() {
    with_timeout(Duration::from_secs(240), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Plant, StageName::Camera, StageName::Estimator, StageName::Controller] {
            let s = MepamScenario::load(&scenario_path()).expect("the default scene loads");
            restarted_mid_motion::<Mepam>(s, &format!("mrestart-{victim}"), victim, 0.3);
        }
    });
}

/// `supervisor bench latency` on MEPaM's default scene: its report names
/// the robot's scene and has every stage's latency and the lockstep and
/// ping-pong baselines beside the real-time run.
#[test]
fn the_latency_benchmark_measures_mepam() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    crate::common::realtime::bench_latency_of("mepam");
}
