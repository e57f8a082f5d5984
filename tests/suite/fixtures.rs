//! The thesis experiments' `results.json`, byte for byte as recorded in
//! `tests/fixtures/` (the cases the other end-to-end tests do not run
//! already: MEPaM with rounded edges, the five-bar on rendered frames).
//! A change that moves any number of these runs shows up here first.
//! Each is also held to a bound of its own, from the ideal run of the same
//! case (exact edges): a snapshot alone would pin a wrong result as well.
//!
//! Rendered frames differ in the last bits between wgpu's backends (GL and
//! Vulkan on llvmpipe shade in different orders), so the rendered fixture
//! is pinned to GL through EGL, which every Mesa machine has.

use std::process::Command;

use crate::common;
use common::{assert_matches_fixture, temp_dir, text};

/// The runs of a `results.json`, by (case, law, λ).
fn runs(path: &std::path::Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str::<serde_json::Value>(&text).unwrap()["runs"].as_array().unwrap().clone()
}

fn fixture(name: &str) -> Vec<serde_json::Value> {
    runs(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name))
}

/// The run of `among` with `r`'s case, law and λ.
fn same_case<'a>(r: &serde_json::Value, among: &'a [serde_json::Value]) -> &'a serde_json::Value {
    let key = |r: &serde_json::Value| (r["case"].clone(), r["controller"].clone(), r["lambda"].clone());
    among.iter().find(|o| key(o) == key(r)).unwrap_or_else(|| panic!("no run like {r}"))
}

/// The largest coordinate difference of two runs' final positions (m, rad).
fn apart(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let p = |r: &serde_json::Value| -> Vec<f64> {
        r["final_position"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    p(a).iter().zip(p(b)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn experiment_matches(name: &str, noise: &str) -> Vec<serde_json::Value> {
    let out = temp_dir(&format!("fixture-{name}-{noise}"));
    let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["experiment", name, "--noise", noise, "--out", out.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("WGPU_BACKEND", "gl")
        .output()
        .expect("supervisor runs");
    assert!(o.status.success(), "{}", text(&o));
    assert_matches_fixture(&out.join("results.json"), &format!("{name}-{noise}.json"));
    runs(&out.join("results.json"))
}

/// MEPaM on rounded edges: λ = 10 settles on the rounding's floor (each
/// run ends where its rounded lines say the target is, ≤ 8 mm off); λ = 1,
/// still on its way after 3 s, ends within that floor of where the ideal
/// λ = 1 run is then (the measurement error adds to the same transient).
#[test]
fn thesis_mepam_with_rounded_edges_is_unchanged() {
    let rounded = experiment_matches("thesis-mepam", "thesis-rounding");
    let ideal = fixture("thesis-mepam-ideal.json");
    let settled: Vec<&serde_json::Value> = rounded.iter().filter(|r| r["lambda"] == 10.0).collect();
    let floor = settled.iter().map(|r| r["final_error_m"].as_f64().unwrap()).fold(0.0, f64::max);
    assert!(settled.len() == 5 && floor > 1e-4 && floor < 1e-2, "the rounding floor: {floor} m");
    for r in rounded.iter().filter(|r| r["lambda"] == 1.0) {
        let i = same_case(r, &ideal);
        let position_gap = (0..3)
            .map(|k| (r["final_position"][k].as_f64().unwrap() - i["final_position"][k].as_f64().unwrap()).abs())
            .fold(0.0, f64::max);
        assert!(position_gap <= floor, "{}: {position_gap} m from the ideal λ = 1 run (floor {floor} m)", r["case"]);
    }
}

/// The five-bar on rendered frames: rendered edges are sub-pixel (the
/// camera benchmark: the end effector within 0.1 mm), rounded ones off by
/// up to half a pixel. Every run whose ideal run converges ends closer to
/// that run's end than the rounded run of the case does, and the line law
/// within 0.1 mm of it.
#[test]
fn thesis_fivebar_on_rendered_frames_is_unchanged() {
    let rendered = experiment_matches("thesis-fivebar", "rendered");
    let (ideal, rounded) = (fixture("thesis-fivebar-ideal.json"), fixture("thesis-fivebar-thesis-rounding.json"));
    let mut checked = 0;
    for r in &rendered {
        let i = same_case(r, &ideal);
        if i["converged"] != true {
            continue; // E1-Cd5 and E2 with the direction law: the ideal run ends elsewhere
        }
        let (to_ideal, rounded_to_ideal) = (apart(r, i), apart(same_case(r, &rounded), i));
        let what = format!("{} {}", r["case"], r["controller"]);
        assert!(to_ideal < rounded_to_ideal, "{what}: {to_ideal} m from the ideal end, rounded {rounded_to_ideal} m");
        if r["controller"] == "line" {
            assert!(to_ideal < 1e-4, "{what}: {to_ideal} m from the ideal end");
        }
        checked += 1;
    }
    assert_eq!(checked, 10, "runs whose ideal run converges");
}
