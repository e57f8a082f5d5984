//! legservo's supervisor library, written once for every robot of
//! `robots::registry`: the lockstep runner, the experiment runner (runs in
//! parallel, results in case order), the convergence maps (`maps`, sharded
//! and merged by `maps_out`), what a run writes (`summary.json`,
//! `trajectory.csv`, `error.png`, the effective `scenario.toml`), the
//! real-time supervisor and the benchmarks.
//!
//! It wires the stages a robot builds; it adds no mathematics and names no
//! robot (the registry does).

pub mod error;
pub mod experiment;
pub mod files;
pub mod lockstep;
pub mod maps;
pub mod maps_out;
pub mod parallel;
pub mod readout_bench;
pub mod realtime;
pub mod record;
mod record_scene;
pub mod replay;
pub mod shards;
pub mod studies;

pub use error::RunError;
pub use files::{run_title, summary_json, write_effective_scenario, write_run};
pub use robots::OutputError;
