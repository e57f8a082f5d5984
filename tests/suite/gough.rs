//! The Gough–Stewart platform end to end: the `supervisor` binary in
//! lockstep (a run from the command line, the `gough` experiment with exact
//! edges, bad input refused with its reason) and a rendered lockstep run
//! (`golden.rs` has its frame; `tests/realtime/gough.rs` the four processes).

use crate::common;

use std::path::{Path, PathBuf};

use common::{json, supervisor, temp_dir, text};
use robots::gough::{Gough, GoughScenario};

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/gough.toml")
}

fn default_scene() -> GoughScenario {
    GoughScenario::load(&scenario_path()).expect("the default scene loads")
}

#[test]
fn a_gough_run_takes_its_target_and_law_from_the_command_line() {
    let out = temp_dir("gough-run");
    let o = supervisor(&[
        "run",
        "scenarios/gough.toml",
        "--lockstep",
        "--noise",
        "ideal",
        "--controller",
        "direction",
        "--target",
        "-0.04,0.05,0.44,0.1,0.0,-0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!((s["robot"].as_str(), s["controller"].as_str()), (Some("gough"), Some("direction")));
    assert_eq!(s["target"], serde_json::json!([-0.04, 0.05, 0.44, 0.1, 0.0, -0.2]));
    // λ = 5 1/s for 3 s from 0.07 m away, legs saturated at 0.2 m/s at first
    assert!(s["final_error_m"].as_f64().unwrap() < 1e-7, "{s}");
    assert!(s["final_orientation_error_rad"].as_f64().unwrap() < 1e-6, "{s}");
    assert_eq!(s["final_q_m"].as_array().map(Vec::len), Some(6), "{s}");
    assert!(s["final_type2_measure"].as_f64().unwrap() > 0.01, "{s}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.starts_with("t_s,q1_m,q2_m,q3_m,q4_m,q5_m,q6_m,qdot1_cmd_m_s,"), "{}", &csv[..80]);
    assert!(csv.lines().next().unwrap().contains("rz_est_rad"));
}

#[test]
fn the_gough_experiment_with_exact_edges_reaches_every_target_with_both_laws() {
    let out = temp_dir("gough-exp");
    let o = supervisor(&["experiment", "gough", "--noise", "ideal", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["results.json", "table.md", "errors.png", "t1.png", "t6.png"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let runs = json(&out.join("results.json"))["runs"].as_array().unwrap().clone();
    assert_eq!(runs.len(), 12);
    for run in runs {
        let (e, a) = (run["final_error_m"].as_f64().unwrap(), run["final_orientation_error_rad"].as_f64().unwrap());
        assert!(e < 1e-6 && a < 1e-5, "{}: {e:.2e} m, {a:.2e} rad", run["case"]);
        assert_eq!(run["invalid_ticks"], 0);
    }
}

#[test]
fn bad_gough_input_is_refused_with_the_reason() {
    let refused = |args: &[&str], words: &[&str]| {
        let o = supervisor(args);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(words.iter().all(|w| text(&o).contains(w)), "{words:?} in {}", text(&o));
    };
    refused(&["run", "scenarios/gough.toml", "--lockstep", "--target", "0.1,0.2,0.5"], &["6 numbers"]);
    // 0.68 m up: every leg 0.698 m long, outside the 0.38–0.62 m stroke
    refused(
        &["run", "scenarios/gough.toml", "--lockstep", "--target", "0,0,0.68,0,0,0"],
        &["run.target_position_m", "leg 1 would be 0.6977 m long", "stroke [0.38, 0.62]"],
    );
    let dir = temp_dir("gough-bad");
    let text_of = std::fs::read_to_string(scenario_path()).unwrap();
    for (from, to, words) in [
        ("observed_legs = [1, 2, 3, 4, 5, 6]", "observed_legs = [1, 2]", ["controller.observed_legs", "three to six"]),
        ("observed_legs = [1, 2, 3, 4, 5, 6]", "observed_legs = [1, 2, 7]", ["controller.observed_legs", "[1, 2, 7]"]),
        (
            "start_position_m = [0.0, 0.0, 0.45]",
            "start_position_m = [0.0, 0.0, 0.30]",
            ["plant.start_position_m", "leg 1 would be 0.3"],
        ),
        (
            "lambda_per_s = 5.0",
            "lambda_per_s = 5.0\nsub_goals = false",
            ["controller.sub_goals", "line-joint law only"],
        ),
        (
            "max_joint_speed_m_s = 0.2                # the legs'",
            "max_joint_speed_m_s = -1.0 #",
            ["plant.max_joint_speed_m_s", "-1"],
        ),
    ] {
        assert!(text_of.contains(from), "{from}");
        let path = dir.join("bad.toml");
        std::fs::write(&path, text_of.replacen(from, to, 1)).unwrap();
        refused(&["run", path.to_str().unwrap(), "--lockstep"], &words);
    }
}

/// A rendered lockstep run of the default scene to a target 3 mm and
/// 5 mrad from home: the final errors the rendered measurement leaves
/// (7.1e-6 m and 4.1e-5 rad; ideal edges reach 1e-8 m here).
#[test]
fn a_rendered_lockstep_run_ends_within_the_rendered_measurement_s_accuracy() {
    let mut s = default_scene();
    s.set_target([0.002, -0.002, 0.451, 0.003, 0.0, -0.004]);
    s.run.duration_s = 1.2;
    s.validate().unwrap();
    let out = legservo::lockstep::run::<Gough>(&s).expect("the run");
    let m = &out.summary;
    let (e, a) = (m.final_error_m, m.final_orientation_error_rad.unwrap());
    eprintln!("rendered lockstep: {e:.3e} m, {a:.3e} rad");
    assert!(e < 2e-5 && a < 1.5e-4, "{m:?}");
    assert_eq!(m.invalid_ticks, 0);
}

/// The calibration study on the Gough–Stewart platform (ideal edges, every
/// law, the geometry's and the camera's errors): every run has a result
/// (a true geometry other than the model's still starts at home) and its
/// figure is drawn; the error grows with the mismatch.
#[test]
fn the_calibration_study_runs_on_the_gough() {
    let out = temp_dir("gough-cal");
    let o = supervisor(&[
        "experiment",
        "calibration",
        "--scenario",
        "scenarios/gough.toml",
        "--noise",
        "ideal",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("calibration.png").exists());
    let t = text(&o);
    let link: Vec<&str> = t.lines().filter(|l| l.contains("line       link lengths")).collect();
    assert_eq!(link.len(), 4, "{t}");
    assert!(link.iter().all(|l| !l.contains(": –")), "{link:?}");
}
