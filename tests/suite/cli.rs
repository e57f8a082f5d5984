//! End-to-end tests of the `supervisor` binary in lockstep mode: what a user
//! types, what comes out, and how bad input is refused.

use std::path::Path;

use crate::common;
use common::{assert_matches_fixture, json, supervisor, temp_dir, text};

#[test]
fn lockstep_run_writes_summary_trajectory_and_figure() {
    let out = temp_dir("run");
    let o = supervisor(&[
        "run",
        "scenarios/fivebar.toml",
        "--lockstep",
        "--noise",
        "ideal",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    for key in [
        "robot",
        "controller",
        "noise",
        "mode",
        "target",
        "final_position",
        "final_error_m",
        "feature_error_final",
        "duration_s",
        "ticks",
        "converged",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["mode"], "lockstep");
    assert_eq!(s["controller"], "line");
    assert_eq!(s["noise"], "ideal");
    assert_eq!(s["ticks"], 3000);
    assert_eq!(s["converged"], true);
    assert!(s["final_error_m"].as_f64().unwrap() < 1e-6);
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3001);
    assert!(csv.starts_with("t_s,q1_rad,q2_rad"));
    let png = std::fs::read(out.join("error.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(text(&o).contains("final error"));
}

#[test]
fn overrides_apply_on_top_of_the_scenario() {
    let out = temp_dir("override");
    let o = supervisor(&[
        "run",
        "scenarios/fivebar.toml",
        "--lockstep",
        "--controller",
        "direction",
        "--noise",
        "ideal",
        "--target",
        "-0.05,0.08",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["controller"], "direction");
    assert_eq!(s["target"][0], -0.05);
    assert!(s["final_error_m"].as_f64().unwrap() < 1e-4);
}

#[test]
fn unreachable_target_is_refused_before_anything_moves() {
    let out = temp_dir("unreachable");
    let o = supervisor(&[
        "run",
        "scenarios/fivebar.toml",
        "--lockstep",
        "--target",
        "0,0.9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("run.target_m") && t.contains("not reachable") && t.contains("scenarios/fivebar.toml"), "{t}");
    assert!(!out.join("summary.json").exists());
    assert!(!t.contains("panicked"));
}

#[test]
fn bad_scenario_names_file_key_and_value() {
    let dir = temp_dir("bad");
    let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml")).unwrap();
    let cases = [
        ("unknown.toml", base.replace("seed = 0", "seed = 0\nsede = 1"), "sede"),
        ("missing.toml", base.replace("lambda_per_s = 5.0\n", ""), "lambda_per_s"),
        ("range.toml", base.replace("duration_s = 3.0", "duration_s = -3.0"), "run.duration_s"),
    ];
    for (file, content, key) in cases {
        let path = dir.join(file);
        std::fs::write(&path, content).unwrap();
        let o = supervisor(&["run", path.to_str().unwrap(), "--lockstep", "--out", dir.to_str().unwrap()]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {t}");
        assert!(t.contains(file) && t.contains(key), "{file}: {t}");
        assert!(!t.contains("panicked"), "{t}");
    }
    let o = supervisor(&["run", "/nonexistent/scenario.toml", "--lockstep"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("/nonexistent/scenario.toml"));
}

#[test]
fn a_malformed_target_is_refused_by_the_command_line() {
    let o = supervisor(&["run", "scenarios/fivebar.toml", "--lockstep", "--target", "1,x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("not a number"), "{}", text(&o));
}

#[test]
fn thesis_fivebar_reproduces_table_4_3_1_and_is_byte_identical() {
    let a = temp_dir("exp-a");
    let b = temp_dir("exp-b");
    for dir in [&a, &b] {
        let o =
            supervisor(&["experiment", "thesis-fivebar", "--noise", "thesis-rounding", "--out", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("| E1-Cd1 |"));
    }
    let ra = std::fs::read(a.join("results.json")).unwrap();
    assert_eq!(ra, std::fs::read(b.join("results.json")).unwrap(), "results.json differs between two runs");
    assert_matches_fixture(&a.join("results.json"), "thesis-fivebar-thesis-rounding.json");
    for f in ["table.md", "e1-cd1.png", "e1-cd5.png", "e2.png", "errors.png", "singularities.png"] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    let r = json(&a.join("results.json"));
    assert_eq!(r["experiment"], "thesis-fivebar");
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12);
    let err = |case: &str, law: &str| {
        runs.iter().find(|x| x["case"] == case && x["controller"] == law).unwrap()["final_error_m"].as_f64().unwrap()
    };
    let mut ratio_ok = 0;
    for k in 1..=5 {
        let case = format!("E1-Cd{k}");
        let (e1, e2) = (err(&case, "direction"), err(&case, "line"));
        assert!(e2 <= 1.5e-3, "{case}: line-based error {e2}");
        ratio_ok += usize::from(e1 >= 5.0 * e2);
    }
    assert!(ratio_ok >= 4, "leg-direction ≥ 5× line-based on only {ratio_ok} targets");
    assert!(err("E2", "line") <= 5e-3);
    assert!(err("E2", "direction") > 0.05);
}

#[test]
fn thesis_fivebar_without_noise_converges_where_the_hidden_robot_allows() {
    let out = temp_dir("exp-ideal");
    let o = supervisor(&["experiment", "thesis-fivebar", "--noise", "ideal", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_matches_fixture(&out.join("results.json"), "thesis-fivebar-ideal.json");
    let r = json(&out.join("results.json"));
    let runs = r["runs"].as_array().unwrap();
    let get =
        |case: &str, law: &str| runs.iter().find(|x| x["case"] == case && x["controller"] == law).unwrap().clone();
    for k in 1..=5 {
        let case = format!("E1-Cd{k}");
        assert!(get(&case, "line")["final_error_m"].as_f64().unwrap() <= 1e-6, "{case} line");
        if k <= 4 {
            assert!(get(&case, "direction")["final_error_m"].as_f64().unwrap() <= 1e-4, "{case} direction");
        }
    }
    assert!(get("E2", "line")["final_error_m"].as_f64().unwrap() <= 1e-6);
    let e2d = get("E2", "direction");
    assert!(e2d["final_error_m"].as_f64().unwrap() > 0.05);
    // it reached its desired leg directions, in another assembly mode of its
    // hidden robot: q1 − q2 has the opposite sign of the target's (−11.1°)
    assert!(e2d["feature_error_final"].as_f64().unwrap() < 1e-3);
    assert!(e2d["final_q1_minus_q2_deg"].as_f64().unwrap() > 0.0);
}

#[test]
fn camera_benchmark_writes_its_report() {
    let out = temp_dir("bench-camera");
    let o = supervisor(&["bench", "camera", "--frames", "3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let b = json(&out.join("camera-bench.json"));
    assert!(b["machine"].as_str().is_some_and(|m| !m.is_empty()));
    let render = b["render"].as_array().unwrap();
    assert!(!render.is_empty(), "no backend rendered: {}", b["notes"]);
    assert!(render.iter().all(|r| r["frame_ms"]["p50"].as_f64().unwrap() > 0.0));
    let acc = &b["accuracy"];
    assert!(acc["configurations"].as_u64().unwrap() >= 10);
    // the sweep's edges are sub-pixel accurate
    assert!(acc["edge_offset_px"]["max"].as_f64().unwrap() < 0.2);
    assert!(text(&o).contains("detection of both legs"));
    // the end-effector error is the edges' (well under 0.1 mm) divided by
    // sin θ of the lines' crossing; the worst configuration is named with θ
    assert!(acc["end_effector_error_sin_mm"]["max"].as_f64().unwrap() < 0.1, "{acc}");
    // the worst configuration: its crossing angle is the model's at that
    // point (the angle between the two distal lines through it), and its
    // error too is within the edges' 0.1 mm once multiplied by sin θ
    let worst = &acc["worst_end_effector"];
    let c = nalgebra::Vector2::new(worst["c_m"][0].as_f64().unwrap(), worst["c_m"][1].as_f64().unwrap());
    let model = robots::fivebar::model::FiveBar::thesis();
    let lines = model.distal_lines_b(&model.ik(&c).unwrap(), &c).unwrap();
    let crossing = lines[0].u.dot(&lines[1].u).abs().clamp(0.0, 1.0).acos().to_degrees();
    let (theta, error_mm) = (worst["crossing_deg"].as_f64().unwrap(), worst["error_mm"].as_f64().unwrap());
    assert!((theta - crossing).abs() < 0.01, "crossing {theta}° reported, {crossing}° in the model at {c:?}");
    assert!(error_mm * theta.to_radians().sin() < 0.1, "{worst}");
    assert!(text(&o).contains("largest end-effector error"));
}

#[test]
fn the_camera_benchmark_measures_any_robot_s_scene() {
    let out = temp_dir("bench-camera-mepam");
    let o = supervisor(&[
        "bench",
        "camera",
        "--scenario",
        "scenarios/mepam.toml",
        "--frames",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let b = json(&out.join("camera-bench.json"));
    assert_eq!(b["scenario"], "mepam");
    assert_eq!(b["legs"]["count"], 3);
    let acc = &b["accuracy"];
    // eleven poses from the start to the target, every one read
    assert_eq!(acc["configurations"], 11);
    assert_eq!(acc["end_effector_error_mm"]["n"], 11);
    assert!(acc["edge_offset_px"]["max"].as_f64().unwrap() < 0.05, "{acc}");
    assert!(acc["end_effector_error_mm"]["max"].as_f64().unwrap() < 0.1, "{acc}");
    assert!(text(&o).contains("detection of all 3 rods (6 edges)"), "{}", text(&o));
}

#[test]
fn render_draws_and_reads_a_frame_of_every_robot() {
    let out = temp_dir("render");
    let cases: [(&str, &[&str], &[&str]); 3] = [
        (
            "fivebar",
            &["--target=0.036,0.082"],
            &[
                "fivebar · 1280×1024 · ",
                "  robot at     (0.0360, 0.0820) m\n",
                "  leg 2        ",
                "  estimate     (0.03",
            ],
        ),
        (
            "mepam",
            &[],
            &[
                "  platform at  (0.0000, 0.0000, 0.1800) m, (-0.7854, 0.0000, 0.0000) rad\n",
                "  rod 3        ",
                "path)\n",
            ],
        ),
        ("delta", &[], &["delta · 1600×1280 · ", "  platform at  (0.0000, 0.0000, -0.6000) m\n", "  forearm 3    "]),
    ];
    for (robot, args, lines) in cases {
        for overlay in [false, true] {
            let png = out.join(format!("{robot}-{overlay}.png"));
            let scenario = format!("scenarios/{robot}.toml");
            let mut a = vec!["render", &scenario, "--out", png.to_str().unwrap()];
            a.extend(args);
            if overlay {
                a.push("--overlay");
            }
            let o = supervisor(&a);
            assert!(o.status.success(), "{}", text(&o));
            for line in lines {
                assert!(text(&o).contains(line), "{robot}: no {line:?} in\n{}", text(&o));
            }
            assert!(text(&o).contains(&format!("  wrote        {}", png.display())));
            assert!(!text(&o).contains("not found") && !text(&o).contains("none"), "{}", text(&o));
            // a PNG: grey (colour type 0), or RGB (2) with the overlay
            let bytes = std::fs::read(&png).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
            assert_eq!(bytes[25], if overlay { 2 } else { 0 }, "{robot}");
        }
    }
}

#[test]
fn the_help_lists_every_robot_s_laws_experiments_and_targets_from_the_registry() {
    let o = supervisor(&["experiment", "--help"]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("thesis-fivebar") && t.contains("thesis-mepam"), "{t}");
    let t = text(&supervisor(&["run", "--help"]));
    assert!(t.contains("direction") && t.contains("\"fivebar\", \"mepam\"") && t.contains("phi1 (rad)"), "{t}");
    let o = supervisor(&["experiment", "thesis-hexapod"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("thesis-hexapod") && text(&o).contains("thesis-mepam"), "{}", text(&o));
}

#[test]
fn an_experiment_refuses_another_robot_s_scenario() {
    let o = supervisor(&["experiment", "thesis-mepam", "--scenario", "scenarios/fivebar.toml", "--noise", "ideal"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("robot") && t.contains("\"fivebar\"") && t.contains("MEPaM"), "{t}");
}
