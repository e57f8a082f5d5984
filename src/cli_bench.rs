//! `supervisor bench …`: the camera, the real-time loop's latency, a soak,
//! and the fault campaign.

use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use legservo::record::Record;
use legservo::RunError;
use robots::registry::Scene;
use robots::with_scenario;

use crate::cli_realtime;

#[derive(Clone, Copy, ValueEnum)]
pub enum PlacementArg {
    Same,
    Free,
}

#[derive(Subcommand)]
pub enum BenchCommand {
    /// How near each way of integrating a pixel (4×4 and 8×8 supersamples,
    /// each with and without exact coverage of the single-limb pixels) comes
    /// to the f64 CPU reference at 32×32, on frames of the scene at its
    /// start, half-way and its target: the rim pixels' grey-level error,
    /// the detector's edge offset and the point's error. Writes
    /// DIR/coverage-bench.json.
    Coverage {
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// A rendered scene in lockstep, read out whole and in the estimator's
    /// windows, alternated over rounds: per readout the camera's time a
    /// frame (CPU part and device), the estimator's, frames/s, pixels
    /// listed, samples shaded, bytes a frame. Writes DIR/readout-bench.json.
    Readout {
        /// Ticks (frames) per run.
        #[arg(long, default_value_t = 1000)]
        ticks: u64,
        /// Rounds, each one run per readout.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The scene in real time, run after run for N minutes, cycling
    /// through targets: the supervisor's memory growth and, minute by
    /// minute, the runs, latency p50/p99 and faults. Writes DIR/soak.json.
    Soak {
        /// Minutes of running (default: 1, or until --runs are done).
        #[arg(long)]
        minutes: Option<f64>,
        /// Stop after this many runs (the first of the two limits ends it).
        #[arg(long)]
        runs: Option<u32>,
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/soak.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// A scene in real time through the four processes for N seconds, and
    /// in the same run the same pipeline in lockstep (function calls, no
    /// IPC) and a raw iceoryx2 one-hop ping-pong with the same payloads:
    /// per-stage and end-to-end latency p50/p90/p99/p99.9/max, control
    /// period jitter, rates, missed deadlines. Writes DIR/latency.json.
    Latency {
        /// Seconds of real-time running.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Where the stages run: `free` (the scheduler's choice: a CPU
        /// renderer's threads spread over every CPU; the loop stages preempt
        /// it under SCHED_FIFO) or `same` (all four on CPU 0: every wake-up
        /// stays on one CPU, ~5 µs a hop instead of ~40, but the renderer
        /// has that CPU only).
        #[arg(long, value_enum, default_value_t = PlacementArg::Free)]
        placement: PlacementArg,
        /// Niceness of the camera process (-20..=19), under SCHED_OTHER.
        /// Default: 0 where the loop stages run under SCHED_FIFO, else the
        /// camera runs under SCHED_IDLE (it then yields to them at once).
        #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(i32).range(-20..=19))]
        camera_nice: Option<i32>,
        /// Record the real-time run's samples into this MCAP file (as `run --record`).
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// Put every Nth frame into the recording's image channel.
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        record_every: u64,
    },
    /// Render + readback per frame (GL and Vulkan, 640×480 and the scene's
    /// size, its supersamples), reading a frame (detection and estimate), and
    /// the estimator's accuracy against the exact edges at the robot's bench
    /// poses (a sweep of its workspace where it names one, else from the
    /// scene's start to its target). Writes DIR/camera-bench.json.
    Camera {
        /// Timed frames per backend and size.
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Each stage of a scene stopped (SIGSTOP) and killed (SIGKILL) at
    /// seeded moments of the motion, restarted by the supervisor: per
    /// stage and signal, the time to detect the fault, to hold the robot
    /// still and to let it move again (p50, p99, max). Writes DIR/faults.json.
    Faults {
        /// Stops (SIGSTOP) per stage.
        #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(0..=1000))]
        stops: u32,
        /// Kills (SIGKILL) per stage.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=1000))]
        kills: u32,
        /// Length of each run (s); the faults come in its first second.
        #[arg(long, default_value_t = 1.5)]
        seconds: f64,
        /// See a stopped stage only by its silence, as a hang (not in
        /// `/proc` at once): the hang detection's own latency.
        #[arg(long)]
        by_silence: bool,
        /// Scenario file (default: the first robot's default scene, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs one `bench` subcommand.
pub fn bench_cmd(what: BenchCommand) -> Result<(), RunError> {
    match what {
        BenchCommand::Coverage { scenario, out } => bench_coverage_cmd(scenario, out),
        BenchCommand::Readout { ticks, rounds, scenario, out } => bench_readout_cmd(ticks, rounds, scenario, out),
        BenchCommand::Camera { frames, scenario, out } => bench_camera_cmd(frames, scenario, out),
        BenchCommand::Soak { minutes, runs, scenario, out } => {
            cli_realtime::bench_soak_cmd(minutes, runs, scenario, out)
        }
        BenchCommand::Faults { stops, kills, seconds, by_silence, scenario, out } => {
            let campaign =
                legservo::realtime::FaultCampaign { stops: stops as usize, kills: kills as usize, seconds, by_silence };
            cli_realtime::bench_faults_cmd(campaign, scenario, out)
        }
        BenchCommand::Latency { seconds, scenario, out, placement, camera_nice, record, record_every } => {
            let placement = match placement {
                PlacementArg::Same => legservo::realtime::Placement::SameCpu(0),
                PlacementArg::Free => legservo::realtime::Placement::Free,
            };
            let record = record.map(|path| Record { path: Some(path), every: record_every, live: None });
            cli_realtime::bench_latency_cmd(seconds, scenario, out, placement, camera_nice, record)
        }
    }
}

fn bench_camera_cmd(frames: usize, scenario: Option<PathBuf>, out: Option<PathBuf>) -> Result<(), RunError> {
    fn bench_camera<R: robots::Frames>(frames: usize, out: &Path, s: R::Scenario) -> Result<(), RunError> {
        robots::output::create_dir(out)?;
        let bench = robots::bench::camera_bench::<R>(&s, frames, &mut |what| eprintln!("  {what} ..."))?;
        robots::write_json(&out.join("camera-bench.json"), &bench)?;
        println!("{}", robots::bench::camera_table(&bench));
        println!("wrote {}/camera-bench.json", out.display());
        Ok(())
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => bench_camera::<R>(frames, &out, s))?
}

fn bench_readout_cmd(
    ticks: u64,
    rounds: usize,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    fn bench<R: robots::Robot>(ticks: u64, rounds: usize, out: &Path, s: R::Scenario) -> Result<(), RunError> {
        robots::output::create_dir(out)?;
        let b = legservo::readout_bench::readout_bench::<R>(&s, ticks, rounds, &mut |what| eprintln!("  {what} ..."))?;
        robots::write_json(&out.join("readout-bench.json"), &b)?;
        println!("{}", legservo::readout_bench::readout_table(&b));
        println!("wrote {}/readout-bench.json", out.display());
        Ok(())
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => bench::<R>(ticks, rounds, &out, s))?
}

fn bench_coverage_cmd(scenario: Option<PathBuf>, out: Option<PathBuf>) -> Result<(), RunError> {
    fn bench<R: robots::Frames>(out: &Path, s: R::Scenario) -> Result<(), RunError> {
        robots::output::create_dir(out)?;
        let b = robots::bench_coverage::coverage_bench::<R>(&s, &mut |what| eprintln!("  {what} ..."))?;
        robots::write_json(&out.join("coverage-bench.json"), &b)?;
        println!("{}", robots::bench_coverage::coverage_table(&b));
        println!("wrote {}/coverage-bench.json", out.display());
        Ok(())
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    with_scenario!(Scene::read_or_default(scenario.as_deref())?, R, s => bench::<R>(&out, s))?
}
