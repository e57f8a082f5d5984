//! `supervisor experiment convergence-map`, `experiment merge` and the
//! calibration study, end to end: classes that tell the laws apart, shards
//! that merge into the very bytes of an unsharded map, shards that do not
//! belong together refused, and mismatches that each law sees or does not.

use crate::common;
use common::{json, supervisor, temp_dir, text};

fn map(out: &std::path::Path, extra: &[&str]) {
    let mut args = vec!["experiment", "convergence-map", "--grid", "11", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = supervisor(&args);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn four_shards_merge_into_the_unsharded_map_byte_for_byte() {
    let whole = temp_dir("map-whole");
    map(&whole, &[]);
    let shards: Vec<_> = (1..=4).map(|i| temp_dir(&format!("map-shard-{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        map(dir, &["--shard", &format!("{}/4", i + 1), "--jobs", "1"]);
        assert!(!dir.join("table.md").exists(), "a shard writes only its map.json");
    }
    let merged = temp_dir("map-merged");
    let mut args = vec!["experiment", "merge"];
    // out of order on purpose
    let order = [2, 0, 3, 1];
    args.extend(order.iter().map(|&k| shards[k].to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = supervisor(&args);
    assert!(o.status.success(), "{}", text(&o));
    for file in ["map.json", "table.md", "map-line.svg", "map-line-joint.svg", "map-direction.svg"] {
        let (a, b) = (std::fs::read(whole.join(file)).unwrap(), std::fs::read(merged.join(file)).unwrap());
        assert!(a == b, "{file} differs between the merged shards and the unsharded map");
    }

    // what the map says: every law classed on every target; line-joint
    // converges on every reachable target in the start's aspect, the line
    // law (eq. 4.36) stalls on some of them (measured at 11 × 11: 26/26
    // against 13/26)
    let m = json(&whole.join("map.json"));
    let points = m["points"].as_array().unwrap();
    assert_eq!(points.len(), 3 * 11 * 11);
    let share = |law: &str, class: &str| {
        let inside: Vec<_> = points.iter().filter(|p| p["law"] == law && p["in_start_aspect"] == true).collect();
        let k = inside.iter().filter(|p| p["class"] == class).count();
        (k, inside.len())
    };
    let (ok, n) = share("line-joint", "converged");
    assert!(n > 20 && ok == n, "line-joint converged on {ok}/{n}");
    let (stalled, n) = share("line", "stalled");
    assert!(stalled > 0, "the line law stalled on none of {n}");

    // shards that do not make a whole are refused, naming the problem
    let o = supervisor(&["experiment", "merge", shards[0].to_str().unwrap(), shards[0].to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("shard"), "{}", text(&o));
    let o = supervisor(&["experiment", "merge", shards[0].to_str().unwrap(), shards[1].to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("missing"), "{}", text(&o));
}

#[test]
fn bad_map_options_are_refused() {
    let out = temp_dir("map-bad");
    for (args, needle) in
        [(vec!["--laws", "bogus"], "bogus"), (vec!["--grid", "1"], "--grid"), (vec!["--shard", "5/4"], "shard")]
    {
        let mut all = vec!["experiment", "convergence-map", "--out", out.to_str().unwrap()];
        all.extend(args);
        let o = supervisor(&all);
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(text(&o).contains(needle), "{all:?}: {}", text(&o));
    }
}

#[test]
fn calibration_study_shows_what_each_law_sees() {
    let out = temp_dir("calibration");
    let o = supervisor(&["experiment", "calibration", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["results.json", "table.md", "calibration.png", "calibration.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let r = json(&out.join("results.json"));
    let points = r["points"].as_array().unwrap();
    let errors = |law: &str, kind: &str| -> Vec<f64> {
        points
            .iter()
            .filter(|p| p["law"] == law && p["kind"] == kind)
            .map(|p| p["final_error_m"].as_f64().unwrap())
            .collect()
    };
    // leg directions do not change when the camera moves: the direction law
    // ends where it ends without the mismatch, whatever its size
    let none = errors("direction", "none")[0];
    for e in errors("direction", "camera position") {
        assert!((e - none).abs() < 1e-9, "direction law moved by a camera translation: {e} vs {none}");
    }
    // the line features' moments do: both line laws end off by about the
    // mismatch's size, growing with it (0.1–3 mm)
    for law in ["line", "line-joint"] {
        let e = errors(law, "camera position");
        assert_eq!(e.len(), 4);
        assert!(e.windows(2).all(|w| w[1] > 2.0 * w[0]), "{law}: {e:?}");
        assert!(e[0] > 1e-5 && e[3] < 1e-2, "{law}: {e:?}");
    }
    // eq. 4.36 servos the lines' intersection, which the robot's own lengths
    // and base points do not move (measured ≤ 11 µm at 3 mm); the direction
    // law matches the model's directions, which the true robot shows
    // elsewhere (≥ 4.6 mm at 0.1 mm)
    for kind in ["link lengths", "base points"] {
        let (line, direction) = (errors("line", kind), errors("direction", kind));
        assert_eq!(line.len(), 4, "{kind}");
        assert!(line.iter().all(|e| *e < 1e-4), "line, {kind}: {line:?}");
        assert!(direction.iter().all(|e| *e > 1e-3), "direction, {kind}: {direction:?}");
    }
    // a leg's apparent width gives its depth: the radius moves eq. 4.36 by
    // about its share of the depth times the target's distance from the
    // optical axis (1 %: 0.77 mm); a direction sees neither the radius nor,
    // on a plane facing the camera, the principal point
    let radius = errors("line", "leg radius");
    assert!(radius.len() == 3 && radius[0] > 3e-4 && radius[0] < 2e-3, "{radius:?}");
    for kind in ["leg radius", "principal point", "focal length"] {
        for e in errors("direction", kind) {
            assert!((e - none).abs() < 1e-9, "direction law moved by the {kind}: {e} vs {none}");
        }
    }
    // a principal point off by d px shears the rays by d/f: both line laws
    // end about d/f × 1 m off (0.3 px: 0.25–0.30 mm)
    for law in ["line", "line-joint"] {
        let e = errors(law, "principal point");
        assert!(e.len() == 4 && e[0] > 1e-4 && e[0] < 5e-4, "{law}: {e:?}");
    }
}

/// `line-joint` from C0 to every target of the thesis's E1 and E2 (λ = 5,
/// 3 s): within 1 µm on ideal edges, within 0.1 mm on rendered frames
/// (measured 0.8–17 µm; E1-Cd1 shown here, the farthest, 17 µm).
#[test]
fn line_joint_reaches_the_thesis_targets() {
    let targets = ["-0.172,0.030", "-0.050,0.080", "0.036,0.082", "0.092,0.070", "0.193,0.013", "0.104,0.036"];
    let cases = targets.iter().map(|t| (*t, "ideal", 1e-6)).chain([("-0.172,0.030", "rendered", 1e-4)]);
    for (target, noise, tol) in cases {
        let out = temp_dir("line-joint");
        let target = format!("--target={target}");
        let args =
            ["run", "scenarios/fivebar.toml", "--lockstep", "--controller", "line-joint", "--noise", noise, &target];
        let o = supervisor(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", text(&o));
        let s = json(&out.join("summary.json"));
        assert_eq!(s["controller"], "line-joint");
        let e = s["final_error_m"].as_f64().unwrap();
        assert!(e <= tol, "{target} {noise}: {e:e} m");
    }
}

/// The default 41 × 41 five-bar map: `line-joint` converges from C0 on
/// every one of the 403 reachable targets in C0's aspect (lockstep, exact
/// edges: the same every time).
#[test]
fn line_joint_converges_on_the_default_five_bar_map() {
    let out = temp_dir("map-default");
    let o = supervisor(&["experiment", "convergence-map", "--laws", "line-joint", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let m = json(&out.join("map.json"));
    let inside: Vec<_> = m["points"].as_array().unwrap().iter().filter(|p| p["in_start_aspect"] == true).collect();
    let ok = inside.iter().filter(|p| p["class"] == "converged").count();
    assert_eq!(inside.len(), 403, "targets in C0's aspect");
    assert_eq!(ok, inside.len(), "line-joint converged on {ok}/{}", inside.len());
}

/// `controller.sub_goals = false`: `line-joint` as written, on the target's
/// lines from the first tick, misses the six targets below A1 and A2 of the
/// same map (measured: 397/403) and says so in its map.
#[test]
fn line_joint_without_sub_goals_is_the_law_as_written() {
    let dir = temp_dir("map-plain");
    let base = std::fs::read_to_string("scenarios/fivebar.toml").unwrap();
    // sub_goals applies to line-joint only: a scenario that sets it names that law
    let plain = base.replacen("law = \"line\"", "law = \"line-joint\"", 1);
    let plain = plain.replace("desired = \"model\"", "desired = \"model\"\nsub_goals = false");
    assert_ne!(plain, base);
    let scenario = dir.join("plain.toml");
    std::fs::write(&scenario, plain).unwrap();
    let out = dir.join("map");
    let args = ["experiment", "convergence-map", "--laws", "line-joint", "--scenario", scenario.to_str().unwrap()];
    let o = supervisor(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    let m = json(&out.join("map.json"));
    let inside: Vec<_> = m["points"].as_array().unwrap().iter().filter(|p| p["in_start_aspect"] == true).collect();
    let missed: Vec<_> = inside.iter().filter(|p| p["class"] != "converged").map(|p| &p["target"]).collect();
    assert_eq!(missed.len(), 6, "missed {missed:?}");
    assert!(missed.iter().all(|t| t[1].as_f64().unwrap() < 0.0), "the misses lie below the base: {missed:?}");
}
