//! The Delta through the real-time process set: the same four stage
//! binaries and the same supervisor as the other robots, under
//! `legservo::realtime::run_realtime_with::<Delta>`.
//!
//! Guarded by a timeout (a hang guard, generous); it asserts no time. It
//! checks that no process and no file of its run is left.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::realtime::{
    assert_clean, assert_killed, disturb, options, out_dir, restarted_mid_motion, run_name, with_timeout, SERIAL,
};
use legservo::realtime::{run_realtime_with, StageName};
use processes::os::{send_signal, Kill};
use robots::delta::{Delta, DeltaScenario};
use scenario::Noise;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/delta.toml")
}

#[test]
fn the_delta_converges_through_the_processes_with_every_law() {
    with_timeout(Duration::from_secs(180), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for (law, tag) in [
            (robots::delta::schema::DeltaLawName::Line, "dline"),
            (robots::delta::schema::DeltaLawName::Direction, "ddir"),
            (robots::delta::schema::DeltaLawName::LineJoint, "dlj"),
        ] {
            let (run, out) = (run_name(tag), out_dir(tag));
            let mut s = DeltaScenario::load(&scenario_path()).expect("the default scene loads");
            s.measurement.noise = Noise::Ideal;
            s.controller.law = law;
            s.run.target_m = [-0.12, -0.12, -0.58];
            s.run.duration_s = 3.0;
            s.validate().expect("still valid");
            let result = run_realtime_with::<Delta>(&s, &out, &options(&run), |_| ());
            assert_clean(&run);
            let r = result.unwrap();
            let m = &r.summary;
            assert_eq!((m.robot.as_str(), m.mode.as_str(), m.controller.as_str()), ("delta", "realtime", law.name()));
            assert!(m.stop_reason.is_none(), "{:?}", m.stop_reason);
            // 0.22 m to go with λ = 5 and a 2 rad/s limit: lockstep ends 1e-7 m
            // off after 3 s; real time loses the start-up and a few ticks
            assert!(m.final_error_m < 1e-4, "{law:?}: {m:?}");
            assert!(m.converged && m.invalid_ticks == 0, "{m:?}");
            let est = m.final_position_estimated.clone().expect("the estimator's final platform point");
            assert!((0..3).all(|i| (est[i] - m.final_position[i]).abs() < 1e-6), "{m:?}");
            assert!(r.latency.end_to_end_us.is_some_and(|p| p.count > 10), "{:?}", r.latency);
            let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
            assert!(csv.starts_with("t_s,q1_rad,q2_rad,q3_rad,"));
        }
    });
}

/// The Delta's four stages each killed 0.4 s into the motion of its
/// default (rendered) scene and restarted: the plant from the last state,
/// the estimator's tracking from the last lines, the controller afresh.
#[test]
fn the_delta_s_stages_restart_mid_motion_and_the_run_converges() {
    with_timeout(Duration::from_secs(300), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Plant, StageName::Camera, StageName::Estimator, StageName::Controller] {
            let s = DeltaScenario::load(&scenario_path()).expect("the default scene loads");
            restarted_mid_motion::<Delta>(s, &format!("drestart-{victim}"), victim, 0.4);
        }
    });
}

/// Without a restart, a killed stage ends the run naming it, with the plant
/// seen to stop (a dead plant is reported dead).
#[test]
fn a_killed_delta_stage_is_named_and_the_plant_stops() {
    with_timeout(Duration::from_secs(240), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Controller, StageName::Camera, StageName::Estimator, StageName::Plant] {
            let run = run_name("dkill");
            let out = out_dir(&format!("dkill-{victim}"));
            let mut s = DeltaScenario::load(&scenario_path()).expect("the default scene loads");
            s.measurement.noise = Noise::Ideal;
            s.run.duration_s = 60.0;
            let kill = |pid| send_signal(pid, Kill::Kill).unwrap();
            let result = disturb::<Delta>(s, &run, &out, 0.3, victim, kill);
            assert_clean(&run);
            assert_killed(victim, result);
        }
    });
}

/// `supervisor bench latency` on the Delta's default scene (see `mepam.rs`).
#[test]
fn the_latency_benchmark_measures_the_delta() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    crate::common::realtime::bench_latency_of("delta");
}
