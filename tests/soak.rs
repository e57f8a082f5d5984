//! `supervisor bench soak`: a short soak of the default scene writes its
//! report, minute by minute, with the supervisor's memory sampled.

mod common;
use common::{json, supervisor, temp_dir, text};

#[test]
fn a_short_soak_reports_its_runs_and_memory() {
    let out = temp_dir("soak");
    let o = supervisor(&["bench", "soak", "--minutes", "0.1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("supervisor RSS"), "{}", text(&o));
    let r = json(&out.join("soak.json"));
    let runs = r["runs"].as_u64().unwrap();
    assert!(runs >= 1, "{r}");
    let minutes = r["per_minute"].as_array().unwrap();
    assert_eq!(minutes.iter().map(|m| m["runs"].as_u64().unwrap()).sum::<u64>(), runs);
    assert!(minutes[0]["converged"].as_u64().unwrap() >= 1, "the default scene converges: {r}");
    assert!(r["rss_first_kb"].as_u64().is_some_and(|kb| kb > 1000) && r["rss_growth_kb"].is_i64(), "{r}");
    // a soak of no time is refused by name
    let o = supervisor(&["bench", "soak", "--minutes", "0", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--minutes"), "{}", text(&o));
}
