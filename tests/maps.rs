//! `supervisor experiment convergence-map` and `experiment merge`, end to
//! end: classes that tell the laws apart, shards that merge into the very
//! bytes of an unsharded map, and shards that do not belong together refused.

mod common;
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
