//! `supervisor bench soak`: a short soak of the default scene writes its
//! report, minute by minute, with the supervisor's memory sampled, and the
//! supervisor's memory does not grow from run to run.

use crate::common;
use common::realtime::SERIAL;
use common::{json, supervisor, temp_dir, text};

/// How much the supervisor's resident memory may grow from the first two
/// runs to the last two (measured: 0 kB over 10 runs): a leak of one run's
/// trajectory (3000 rows of a few hundred bytes, ~1 MB) would exceed it.
const RSS_GROWTH_KB: i64 = 512;

#[test]
fn a_short_soak_reports_its_runs_and_memory() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let out = temp_dir("soak");
    let o = supervisor(&["bench", "soak", "--runs", "6", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("supervisor RSS"), "{}", text(&o));
    let r = json(&out.join("soak.json"));
    assert_eq!(r["runs"].as_u64(), Some(6), "{r}");
    let minutes = r["per_minute"].as_array().unwrap();
    assert_eq!(minutes.iter().map(|m| m["runs"].as_u64().unwrap()).sum::<u64>(), 6);
    let converged: u64 = minutes.iter().map(|m| m["converged"].as_u64().unwrap()).sum();
    assert_eq!(converged, 6, "the default scene converges to every target: {r}");
    let growth = r["rss_growth_kb"].as_i64().expect("rss_growth_kb");
    eprintln!("soak: RSS {} kB after the first run, growth {growth} kB over 6 runs", r["rss_first_kb"]);
    assert!(r["rss_first_kb"].as_u64().is_some_and(|kb| kb > 1000), "{r}");
    assert!(growth <= RSS_GROWTH_KB, "the supervisor grew {growth} kB over 6 runs: {r}");
    // a soak of no time, or of no run, is refused by name
    for (flag, value) in [("--minutes", "0"), ("--runs", "0")] {
        let o = supervisor(&["bench", "soak", flag, value, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(flag), "{}", text(&o));
    }
}
