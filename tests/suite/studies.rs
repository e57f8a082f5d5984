//! The studies end to end on the robots other than the five-bar (whose
//! own are in `cli.rs` and `maps.rs`): a convergence map on a 2 × 2 grid
//! of every slice, and the noise study on runs of ten ticks, for MEPaM and
//! the Delta. Each writes its results, its table and its figure, and every
//! run of it has a result.

use std::path::Path;

use crate::common;
use common::{json, supervisor, temp_dir, text};

/// `scenarios/NAME.toml` cut to `seconds`, written into `dir`.
fn short(dir: &Path, name: &str, seconds: f64) -> String {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"))).unwrap();
    let cut = text.replacen("duration_s = 3.0", &format!("duration_s = {seconds}"), 1);
    assert_ne!(cut, text, "{name}.toml names its duration");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, cut).unwrap();
    path.display().to_string()
}

fn map_of(robot: &str) {
    let dir = temp_dir(&format!("map-{robot}"));
    let scenario = short(&dir, robot, 0.5);
    let out = dir.join("map");
    let o = supervisor(&[
        "experiment",
        "convergence-map",
        "--scenario",
        &scenario,
        "--laws",
        "line",
        "--grid",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{robot}: {}", text(&o));
    for f in ["map.json", "table.md", "map-line.png", "map-line.svg"] {
        assert!(out.join(f).is_file(), "{robot}: {f} missing");
    }
    let m = json(&out.join("map.json"));
    let points = m["points"].as_array().unwrap();
    // two slices of 2 × 2 targets, each with its class
    assert_eq!(points.len(), 8, "{robot}: {m}");
    assert!(points.iter().all(|p| p["class"].is_string()), "{robot}: {m}");
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("line"), "{robot}: {table}");
}

fn noise_of(robot: &str) {
    let dir = temp_dir(&format!("noise-{robot}"));
    let scenario = short(&dir, robot, 0.01);
    let out = dir.join("noise");
    let o =
        supervisor(&["experiment", "noise", "--scenario", &scenario, "--laws", "line", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{robot}: {}", text(&o));
    for f in ["results.json", "table.md", "noise.png", "noise.svg"] {
        assert!(out.join(f).is_file(), "{robot}: {f} missing");
    }
    let r = json(&out.join("results.json"));
    assert_eq!((r["robot"].as_str(), r["noise"].as_str()), (Some(robot), Some("rendered")), "{r}");
    let points = r["points"].as_array().unwrap();
    // 4 supersamplings × 5 noise levels of the one law, each with its result
    assert_eq!(points.len(), 20, "{robot}: {r}");
    let kinds: std::collections::BTreeSet<&str> = points.iter().map(|p| p["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds.len(), 4, "{robot}: {kinds:?}");
    for p in points {
        assert_eq!(p["law"], "line", "{p}");
        assert!(p["final_error_m"].as_f64().is_some_and(f64::is_finite), "{p}");
        assert!(p["jitter_m"].as_f64().is_some_and(f64::is_finite), "{p}");
    }
}

#[test]
fn a_convergence_map_of_mepam_and_of_the_delta() {
    map_of("mepam");
    map_of("delta");
}

#[test]
fn the_noise_study_of_mepam_and_of_the_delta() {
    noise_of("mepam");
    noise_of("delta");
}
