//! End-to-end tests of the `supervisor` binary on the Delta in lockstep:
//! the `delta` experiment without noise (both laws to every target, the
//! leg-direction law's failure across its hidden singularity), one run of
//! the default scene with `--target`, and bad input refused. (The rendered
//! experiment takes minutes on a software renderer: it is measured, not
//! tested here; `tests/golden.rs` checks the rendered measurement.)

use crate::common;
use common::{json, supervisor, temp_dir, text};

#[test]
fn the_delta_experiment_without_noise_reaches_every_target_but_one() {
    let out = temp_dir("delta-exp");
    let o = supervisor(&["experiment", "delta", "--noise", "ideal", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["results.json", "table.md", "errors.png", "t1.png", "t5.png", "singularities.png"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let r = json(&out.join("results.json"));
    assert_eq!(r["experiment"], "delta");
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10);
    for run in runs {
        let (case, law) = (run["case"].as_str().unwrap(), run["controller"].as_str().unwrap());
        let e = run["final_error_m"].as_f64().unwrap();
        assert_eq!(run["robot"], "delta");
        assert_eq!(run["invalid_ticks"], 0, "{case} {law}");
        if case == "T5" && law == "direction" {
            // the directions at the target are met again at its mirror image below
            // the hidden singular point (every upper arm horizontal): it stops there
            let p = run["final_position"].as_array().unwrap();
            let z = p[2].as_f64().unwrap();
            assert!(e > 0.05 && (z + 0.5765).abs() < 1e-3, "{case} {law}: ended at z = {z}, {e} m off");
            assert!(run["final_hidden_robot_measure"].as_f64().unwrap() > 0.1, "it stops before the singular point");
        } else {
            assert!(e <= 1e-6, "{case} {law}: final error {e} m");
        }
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("| T5 |") && table.contains("never"), "{table}");
}

#[test]
fn a_delta_run_takes_its_target_and_law_from_the_command_line() {
    let out = temp_dir("delta-run");
    let o = supervisor(&[
        "run",
        "scenarios/delta.toml",
        "--lockstep",
        "--noise",
        "ideal",
        "--controller",
        "direction",
        "--target",
        "-0.05,0.1,-0.75",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!((s["robot"].as_str(), s["controller"].as_str()), (Some("delta"), Some("direction")));
    assert_eq!(s["target"], serde_json::json!([-0.05, 0.1, -0.75]));
    assert!(s["final_error_m"].as_f64().unwrap() < 1e-6, "{s}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.starts_with("t_s,q1_rad,q2_rad,q3_rad,"), "{}", &csv[..80]);
    assert!(csv.lines().next().unwrap().contains("z_est_m"));
}

#[test]
fn bad_delta_input_is_refused_with_the_reason() {
    let o = supervisor(&["run", "scenarios/delta.toml", "--lockstep", "--target", "0.1,0.2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("3 numbers"), "{}", text(&o));
    let o = supervisor(&["run", "scenarios/delta.toml", "--lockstep", "--target", "0.0,0.0,-1.5"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("run.target_m") && text(&o).contains("not reachable"), "{}", text(&o));
}
