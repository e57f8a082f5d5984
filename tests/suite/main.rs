//! The end-to-end and property tests that run no real-time process set,
//! one test binary (one link of the workspace instead of one per file).
//! Run one file's tests by its module name: `cargo test --release --test
//! suite golden::`.

#[path = "../common/mod.rs"]
mod common;

mod architecture;
mod cli;
mod delta_cli;
mod detector_props;
mod fixtures;
mod golden;
mod gough;
mod kinematics_props;
mod maps;
mod mepam_cli;
mod record;
mod shards;
mod studies;
mod untrusted;
mod windows;
