//! The thesis experiments' `results.json`, byte for byte as recorded in
//! `tests/fixtures/` (the cases the other end-to-end tests do not run
//! already: MEPaM with rounded edges, the five-bar on rendered frames).
//! A change that moves any number of these runs shows up here first.
//!
//! Rendered frames differ in the last bits between wgpu's backends (GL and
//! Vulkan on llvmpipe shade in different orders), so the rendered fixture
//! is pinned to GL through EGL, which every Mesa machine has.

use std::process::Command;

use crate::common;
use common::{assert_matches_fixture, temp_dir, text};

fn experiment_matches(name: &str, noise: &str) {
    let out = temp_dir(&format!("fixture-{name}-{noise}"));
    let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["experiment", name, "--noise", noise, "--out", out.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("WGPU_BACKEND", "gl")
        .output()
        .expect("supervisor runs");
    assert!(o.status.success(), "{}", text(&o));
    assert_matches_fixture(&out.join("results.json"), &format!("{name}-{noise}.json"));
}

#[test]
fn thesis_mepam_with_rounded_edges_is_unchanged() {
    experiment_matches("thesis-mepam", "thesis-rounding");
}

#[test]
fn thesis_fivebar_on_rendered_frames_is_unchanged() {
    experiment_matches("thesis-fivebar", "rendered");
}
