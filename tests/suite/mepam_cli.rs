//! End-to-end tests of the `supervisor` binary on MEPaM in lockstep mode:
//! the thesis 5.6 runs without noise, determinism, one run of the default
//! scene, and how bad input is refused. (The rendered experiment takes most
//! of an hour on a software renderer: it is measured, not tested here.)

use std::path::Path;

use crate::common;
use common::{assert_matches_fixture, json, supervisor, temp_dir, text};

fn default_scenario() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/mepam.toml")).unwrap()
}

#[test]
fn thesis_mepam_without_noise_reaches_every_target_and_is_byte_identical() {
    let a = temp_dir("mepam-exp-a");
    let b = temp_dir("mepam-exp-b");
    for dir in [&a, &b] {
        let o = supervisor(&["experiment", "thesis-mepam", "--noise", "ideal", "--out", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("| X_d5 | 10 |"), "{}", text(&o));
    }
    let ra = std::fs::read(a.join("results.json")).unwrap();
    assert_eq!(ra, std::fs::read(b.join("results.json")).unwrap(), "results.json differs between two runs");
    assert_matches_fixture(&a.join("results.json"), "thesis-mepam-ideal.json");
    for f in ["table.md", "x_d1.png", "x_d5.png", "features.png"] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    let r = json(&a.join("results.json"));
    assert_eq!(r["experiment"], "thesis-mepam");
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10);
    for k in 1..=5 {
        let case = format!("X_d{k}");
        for lambda in [1.0, 10.0] {
            let run = runs.iter().find(|x| x["case"] == case.as_str() && x["lambda"] == lambda).unwrap();
            assert_eq!(run["robot"], "mepam");
            assert_eq!(run["controller"], "line");
            assert_eq!(run["target"].as_array().unwrap().len(), 6);
            assert_eq!(run["invalid_ticks"], 0);
            if lambda == 10.0 {
                let (e, r) =
                    (run["final_error_m"].as_f64().unwrap(), run["final_orientation_error_rad"].as_f64().unwrap());
                assert!(e <= 1e-6 && r <= 1e-5, "{case}, λ = 10: {e} m, {r} rad");
                assert_eq!(run["converged"], true);
            }
        }
    }
}

#[test]
fn mepam_lockstep_run_converges_and_writes_its_outputs() {
    let out = temp_dir("mepam-run");
    let o =
        supervisor(&["run", "scenarios/mepam.toml", "--lockstep", "--noise", "ideal", "--out", out.to_str().unwrap()]);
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
        "final_orientation_error_rad",
        "feature_error_final",
        "duration_s",
        "ticks",
        "converged",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["robot"], "mepam");
    assert_eq!(s["mode"], "lockstep");
    assert_eq!(s["noise"], "ideal");
    assert_eq!(s["ticks"], 3000);
    assert_eq!(s["converged"], true);
    assert_eq!(s["final_position"].as_array().unwrap().len(), 6);
    assert!(s["final_error_m"].as_f64().unwrap() < 1e-6);
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3001);
    assert!(csv.starts_with("t_s,q1a_rad,q1b_rad"));
    assert_eq!(&std::fs::read(out.join("error.png")).unwrap()[1..4], b"PNG");

    // a six-number target overrides the scenario's (X_d3)
    let o = supervisor(&[
        "run",
        "scenarios/mepam.toml",
        "--lockstep",
        "--noise",
        "ideal",
        "--target",
        "4.2e-05,0.049,0.329,-0.520,0.271,0.013",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["target"][2], 0.329);
    assert_eq!(s["converged"], true);
}

#[test]
fn bad_mepam_scenario_names_file_key_and_value() {
    let dir = temp_dir("mepam-bad");
    let base = default_scenario();
    let cases = [
        ("unknown.toml", base.replace("seed = 0", "seed = 0\nsede = 1"), "sede"),
        // the five-bar's law: the schema shows the line and names MEPaM's laws
        (
            "fivebar-law.toml",
            base.replacen("law = \"line\"", "law = \"direction\"", 1),
            "expected `line` or `line-joint`",
        ),
        // a five-bar key: named as the five-bar's
        ("fivebar-key.toml", base.replace("seed = 0", "seed = 0\ntarget_m = [0.0, 0.1]"), "run.target_m"),
        ("range.toml", base.replace("tolerance_rad = 0.001", "tolerance_rad = -1.0"), "run.tolerance_rad"),
        ("robot.toml", base.replace("robot = \"mepam\"", "robot = \"hexapod\""), "robot"),
        (
            "unreachable.toml",
            base.replace("target_position_m = [-0.051, -0.016, 0.223]", "target_position_m = [0.0, 0.0, 0.7]"),
            "run.target_position_m",
        ),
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
    assert!(!dir.join("summary.json").exists());
}

#[test]
fn targets_must_have_the_robots_number_of_values() {
    let o = supervisor(&["run", "scenarios/mepam.toml", "--lockstep", "--target", "0.1,0.2"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("--target") && t.contains("MEPaM") && t.contains("6 numbers") && t.contains("got 2"), "{t}");
    let o = supervisor(&["run", "scenarios/fivebar.toml", "--lockstep", "--target", "0,0,0.2,0,0,0"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("five-bar") && t.contains("2 numbers") && t.contains("got 6"), "{t}");
    let o = supervisor(&["run", "scenarios/mepam.toml", "--lockstep", "--controller", "direction"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("--controller") && t.contains("line"), "{t}");
    assert!(!t.contains("panicked"), "{t}");
}
