//! `--shard I/N` and `experiment merge` for the thesis experiments and the
//! studies: the shards' stored runs, merged, give the unsharded outputs
//! byte for byte; shards that do not belong together are refused.

use crate::common;
use common::{supervisor, temp_dir, text, TempDir};
use std::path::{Path, PathBuf};

fn ok(args: &[&str]) -> String {
    let o = supervisor(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o));
    text(&o)
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect();
    v.sort();
    v
}

/// Runs `args` whole and in `n` shards, merges the shards (in reverse
/// order) and compares every file the whole run wrote.
fn sharded_equals_whole(label: &str, args: &[&str], n: usize) -> Vec<TempDir> {
    let whole = temp_dir(&format!("{label}-whole"));
    ok(&[args, &["--out", whole.to_str().unwrap()]].concat());
    let shards: Vec<TempDir> = (1..=n).map(|i| temp_dir(&format!("{label}-shard-{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{}/{n}", i + 1);
        let out = ok(&[args, &["--shard", &shard, "--out", dir.to_str().unwrap()]].concat());
        assert!(out.contains("runs"), "{out}");
        assert!(dir.join("shard.json").exists() && !dir.join("results.json").exists(), "a shard stores runs only");
    }
    let merged = temp_dir(&format!("{label}-merged"));
    let mut merge = vec!["experiment", "merge"];
    merge.extend(shards.iter().rev().map(|d| d.to_str().unwrap()));
    merge.extend(["--out", merged.to_str().unwrap()]);
    ok(&merge);
    let written = files(&whole);
    assert!(written.iter().any(|p| p.ends_with("results.json")) && written.iter().any(|p| p.ends_with("table.md")));
    for f in &written {
        let name = f.file_name().unwrap();
        let (a, b) = (std::fs::read(f).unwrap(), std::fs::read(merged.join(name)).unwrap_or_default());
        assert!(a == b, "{label}: {name:?} differs between the merged shards and the whole run");
    }
    shards
}

#[test]
fn a_sharded_thesis_experiment_merges_into_the_whole_one() {
    let shards = sharded_equals_whole("thesis", &["experiment", "thesis-fivebar"], 3);
    // a shard twice, a shard missing, a shard of another experiment
    let s = |i: usize| shards[i].to_str().unwrap().to_string();
    let out = temp_dir("thesis-bad-merge");
    let out = out.to_str().unwrap();
    for (dirs, says) in [(vec![s(0), s(0), s(1)], "must come once"), (vec![s(0), s(2)], "shard 2 of 3 is missing")] {
        let mut args = vec!["experiment", "merge"];
        args.extend(dirs.iter().map(String::as_str));
        args.extend(["--out", out]);
        let o = supervisor(&args);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(says), "{}", text(&o));
    }
    let other = temp_dir("thesis-other");
    ok(&["experiment", "thesis-fivebar", "--noise", "ideal", "--shard", "2/3", "--out", other.to_str().unwrap()]);
    let o = supervisor(&["experiment", "merge", &s(0), other.to_str().unwrap(), &s(2), "--out", out]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("another experiment"), "{}", text(&o));
    // a stored run cut short is named
    let run = shards[1].join("runs").join("1.run");
    let bytes = std::fs::read(&run).unwrap();
    std::fs::write(&run, &bytes[..bytes.len() / 2]).unwrap();
    let o = supervisor(&["experiment", "merge", &s(0), &s(1), &s(2), "--out", out]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("1.run") && text(&o).contains("cut off"), "{}", text(&o));
}

#[test]
fn a_sharded_study_merges_into_the_whole_one() {
    sharded_equals_whole("calibration", &["experiment", "calibration", "--scenario", "scenarios/delta.toml"], 2);
}
