//! `supervisor`: runs scenarios and the thesis experiments.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use cli_mepam::{mepam_experiment_cmd, mepam_render_cmd, mepam_run_cmd};
use legservo::experiment::thesis_fivebar;
use legservo::{lockstep, write_run, RunError, DEFAULT_FIVEBAR_SCENARIO};
use scenario::{AnyScenario, LawName, Noise, Scenario, ScenarioError};

mod cli_mepam;
mod cli_realtime;

#[derive(Parser)]
#[command(
    name = "supervisor",
    version,
    about = "legservo: vision-based control of parallel robots by observing their legs",
    long_about = "legservo simulates a camera watching a parallel robot's cylindrical legs, estimates each \
                  leg's line (Plücker coordinates) from its two image edges, and closes the control loop on \
                  those lines. Two robots: the planar five-bar (thesis chapter 4) and the 6-dof MEPaM \
                  (chapter 5); a scenario's `robot` key says which.\n\nWith no command, runs the default \
                  five-bar scene (line-based law, rendered camera) in real time through the four processes \
                  (plant, camera, estimator, controller over iceoryx2) and prints the summary."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario and write summary.json, trajectory.csv and error.png.
    Run {
        /// Scenario file (TOML), e.g. scenarios/fivebar.toml or scenarios/mepam.toml;
        /// its `robot` key ("fivebar" or "mepam") picks the robot.
        scenario: PathBuf,
        /// Run the stages in one process on simulated time (deterministic).
        /// Without it the run uses the real-time process set.
        #[arg(long)]
        lockstep: bool,
        /// Control law: `line` (Plücker lines, thesis eq. 4.36) or `direction`
        /// (leg directions, eq. 4.23). Overrides the scenario's controller.law.
        /// MEPaM has only `line` (its rods never turn).
        #[arg(long, value_enum)]
        controller: Option<LawArg>,
        /// Measurement noise: `ideal` (exact edges), `thesis-rounding` (edge cuts
        /// with the image border rounded to pixels) or `rendered` (edges detected
        /// in rendered images). Overrides measurement.noise.
        #[arg(long, value_enum)]
        noise: Option<NoiseArg>,
        /// Target, base frame. Five-bar: the end-effector position "X,Y" (m),
        /// overrides run.target_m. MEPaM: the platform pose "x,y,z,phi1,phi2,phi3"
        /// (m, rad; R = Rz(phi1) Ry(phi2) Rx(phi3)), overrides run.target_position_m
        /// and run.target_rpy_rad.
        #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
        target: Option<Numbers>,
        /// Output directory (created if needed). Default: out/run-<scenario name>.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Render one frame of the scenario's robot (at its start, or at --target)
    /// and write it as PNG; with --overlay, a colour PNG with the edge points
    /// the detector found (green: kept, red: rejected) and the fitted edges (yellow).
    Render {
        /// Scenario file (TOML), five-bar or MEPaM; its [camera] and
        /// [camera.render] settings are used.
        scenario: PathBuf,
        /// Where to render the robot (default: the scenario's start). Five-bar: the
        /// end-effector position "X,Y" (m). MEPaM: the pose "x,y,z,phi1,phi2,phi3" (m, rad).
        #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
        target: Option<Numbers>,
        /// Output PNG file.
        #[arg(long)]
        out: PathBuf,
        /// Draw what the estimator saw over the frame (colour PNG).
        #[arg(long)]
        overlay: bool,
    },
    /// Benchmarks: medians and tail percentiles, the machine named.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Run a thesis reproduction and write results.json, table.md and figures.
    Experiment {
        /// `thesis-fivebar`: E1 (5 targets × 2 controllers, Table 4.3.1), E2
        /// (crossing the hidden singularity, Fig. 4.12), E3 (singularity loci, Fig. 4.6).
        /// `thesis-mepam`: E4 (thesis 5.6), the line-based law from X0 to X_d1 … X_d5
        /// with λ = 1 and λ = 10; feature and pose error against time (Figs. 5.8–5.12).
        #[arg(value_enum)]
        name: ExperimentArg,
        /// Measurement noise for every run (default: thesis-rounding). `rendered`
        /// draws and reads a frame per 1 ms tick: thesis-mepam then takes about
        /// an hour on a software renderer (llvmpipe), seconds otherwise.
        #[arg(long, value_enum, default_value = "thesis-rounding")]
        noise: NoiseArg,
        /// Base scenario (default: the built-in copy of scenarios/fivebar.toml,
        /// or of scenarios/mepam.toml for thesis-mepam); each case replaces its
        /// target and control law (thesis-mepam: its target and λ).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory (created if needed). Default: out/<experiment>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at a time (each on its own thread, with its own renderer).
        /// Default: one per CPU. Results do not depend on it.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
        jobs: Option<u32>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum PlacementArg {
    Same,
    Free,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// The default scene in real time through the four processes for N
    /// seconds, and in the same run the same pipeline in lockstep (function
    /// calls, no IPC) and a raw iceoryx2 one-hop ping-pong with the same
    /// payloads: per-stage and end-to-end latency p50/p90/p99/p99.9/max,
    /// control period jitter, rates, missed deadlines. Writes DIR/latency.json.
    Latency {
        /// Seconds of real-time running.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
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
        /// Niceness of the camera process (-20..=19). Default: 0 where the
        /// loop stages run under SCHED_FIFO, else 10 (it then yields to them).
        #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(i32).range(-20..=19))]
        camera_nice: Option<i32>,
    },
    /// Render + readback per frame (GL and Vulkan, 640×480 and 1280×1024, 4×4
    /// supersamples), detection per frame, and the estimator's accuracy over a
    /// sweep of configurations. Writes DIR/camera-bench.json.
    Camera {
        /// Timed frames per backend and size.
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// Output directory. Default: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum LawArg {
    Direction,
    Line,
}

#[derive(Clone, Copy, ValueEnum)]
enum NoiseArg {
    Ideal,
    ThesisRounding,
    Rendered,
}

#[derive(Clone, Copy, ValueEnum)]
enum ExperimentArg {
    ThesisFivebar,
    ThesisMepam,
}

impl From<NoiseArg> for Noise {
    fn from(n: NoiseArg) -> Self {
        match n {
            NoiseArg::Ideal => Noise::Ideal,
            NoiseArg::ThesisRounding => Noise::ThesisRounding,
            NoiseArg::Rendered => Noise::Rendered,
        }
    }
}

/// Comma-separated finite numbers ("X,Y" or "x,y,z,phi1,phi2,phi3"), one
/// command-line value; the count is checked against the scenario's robot
/// once it is loaded.
#[derive(Clone, Debug)]
struct Numbers(Vec<f64>);

fn parse_numbers(s: &str) -> Result<Numbers, String> {
    let num = |v: &str| v.parse::<f64>().map_err(|_| format!("\"{v}\" is not a number (in \"{s}\")"));
    let values = s.split(',').map(|v| num(v.trim())).collect::<Result<Vec<f64>, String>>()?;
    if !values.iter().all(|v| v.is_finite()) {
        return Err(format!("\"{s}\" must be finite"));
    }
    Ok(Numbers(values))
}

/// `--target` for a robot: 2 numbers for the five-bar, 6 for MEPaM, or an
/// error (exit code 2) naming the robot and the count.
fn target_of<const N: usize>(path: &Path, robot: &str, what: &str, values: &[f64]) -> Result<[f64; N], RunError> {
    <[f64; N]>::try_from(values).map_err(|_| {
        RunError::Scenario(ScenarioError::Invalid {
            path: path.to_path_buf(),
            key: "--target".into(),
            value: format!("{values:?}"),
            reason: format!("the {robot} scenario's target is {N} numbers {what}, got {}", values.len()),
        })
    })
}

fn main() -> ExitCode {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let cli = Cli::parse();
    let result = match cli.command {
        None => cli_realtime::default_run(),
        Some(Command::Run { scenario, lockstep, controller, noise, target, out }) => {
            run_cmd(&scenario, lockstep, controller, noise, target, out)
        }
        Some(Command::Experiment { name, noise, scenario, out, jobs }) => {
            experiment_cmd(name, noise, scenario, out, jobs.map(|j| j as usize))
        }
        Some(Command::Render { scenario, target, out, overlay }) => render_cmd(&scenario, target, &out, overlay),
        Some(Command::Bench { what: BenchCommand::Camera { frames, out } }) => bench_camera_cmd(frames, out),
        Some(Command::Bench { what: BenchCommand::Latency { seconds, out, placement, camera_nice } }) => {
            let placement = match placement {
                PlacementArg::Same => legservo::realtime::Placement::SameCpu(0),
                PlacementArg::Free => legservo::realtime::Placement::Free,
            };
            cli_realtime::bench_latency_cmd(seconds, out, placement, camera_nice)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn bench_camera_cmd(frames: usize, out: Option<PathBuf>) -> Result<(), RunError> {
    let out = out.unwrap_or_else(|| PathBuf::from("out/bench"));
    std::fs::create_dir_all(&out).map_err(|source| legservo::OutputError::Io { path: out.clone(), source })?;
    let b = legservo::bench::camera_bench(frames, |what| eprintln!("  {what} ..."));
    legservo::summary::write_json(&out.join("camera-bench.json"), &b)?;
    println!("{}", legservo::bench::camera_table(&b));
    println!("wrote {}/camera-bench.json", out.display());
    Ok(())
}

fn render_cmd(path: &Path, target: Option<Numbers>, out: &Path, overlay: bool) -> Result<(), RunError> {
    let mut s = match AnyScenario::load(path)? {
        AnyScenario::Fivebar(s) => s,
        AnyScenario::Mepam(s) => return mepam_render_cmd(path, s, target, out, overlay),
    };
    let target = target.map(|t| target_of::<2>(path, "five-bar", "\"X,Y\" (m)", &t.0)).transpose()?;
    if let Some(t) = target {
        s.run.target_m = t;
        s.validate()?;
    }
    let frame = legservo::frame::render_frame(&s, target)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| legservo::OutputError::Io { path: dir.to_path_buf(), source })?;
    }
    if overlay {
        legservo::frame::write_overlay_png(out, &frame)?;
    } else {
        legservo::frame::write_grey_png(out, &frame)?;
    }
    println!("{} · {}×{} · {}", s.name, frame.width, frame.height, frame.renderer);
    println!("  robot at     ({:.4}, {:.4}) m", frame.truth.x, frame.truth.y);
    for (i, leg) in frame.lines.legs.iter().enumerate() {
        if leg.valid {
            println!("  leg {}        {} edge points, residual {:.3} px", i + 1, leg.points, leg.residual_px);
        } else {
            println!("  leg {}        not found", i + 1);
        }
    }
    match frame.lines.end_effector_b {
        Some(p) => {
            println!("  estimate     ({:.6}, {:.6}) m, error {:.3} mm", p.x, p.y, (p.xy() - frame.truth).norm() * 1e3)
        }
        None => println!("  estimate     none (a leg is missing)"),
    }
    println!("  wrote        {}", out.display());
    Ok(())
}

fn run_cmd(
    path: &Path,
    lockstep_mode: bool,
    controller: Option<LawArg>,
    noise: Option<NoiseArg>,
    target: Option<Numbers>,
    out: Option<PathBuf>,
) -> Result<(), RunError> {
    let mut s = match AnyScenario::load(path)? {
        AnyScenario::Fivebar(s) => s,
        AnyScenario::Mepam(s) => return mepam_run_cmd(path, s, lockstep_mode, controller, noise, target, out),
    };
    let target = target.map(|t| target_of::<2>(path, "five-bar", "\"X,Y\" (m)", &t.0)).transpose()?;
    if let Some(c) = controller {
        s.controller.law = match c {
            LawArg::Direction => LawName::Direction,
            LawArg::Line => LawName::Line,
        };
    }
    if let Some(n) = noise {
        s.measurement.noise = n.into();
    }
    if let Some(t) = target {
        s.run.target_m = t;
    }
    s.validate()?;
    if !lockstep_mode {
        return cli_realtime::realtime_run(&s, path, out);
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/run-{}", s.name)));
    let started = Instant::now();
    let run = lockstep::run(&s)?;
    let wall = started.elapsed();
    write_run(&out, &run)?;
    let m = &run.summary;
    println!("{} · {} law · {} noise · {}", m.scenario, m.controller, m.noise, m.mode);
    println!("  start        ({:.4}, {:.4}) m", m.start[0], m.start[1]);
    println!("  target       ({:.4}, {:.4}) m", m.target[0], m.target[1]);
    println!(
        "  final        ({:.6}, {:.6}) m after {:.3} s ({} ticks)",
        m.final_position[0], m.final_position[1], m.duration_s, m.ticks
    );
    println!("  final error  {:.3e} m   feature error {:.3e}", m.final_error_m, m.feature_error_final);
    println!("  converged    {} (tolerance {} m)", if m.converged { "yes" } else { "no" }, m.tolerance_m);
    print_run_end(m.stop_reason.as_deref(), &out, &lockstep_tail(wall));
    Ok(())
}

/// The last lines of a run's report (five-bar and MEPaM, lockstep and real
/// time): why it stopped early, if it did, and what it wrote, then `tail`.
fn print_run_end(stop_reason: Option<&str>, out: &Path, tail: &str) {
    if let Some(r) = stop_reason {
        println!("  stopped      {r}");
    }
    println!("  wrote        {}/summary.json, trajectory.csv, error.png{tail}", out.display());
}

/// What a lockstep run's `wrote` line ends with: its wall time.
fn lockstep_tail(wall: std::time::Duration) -> String {
    format!("   ({:.0} ms)", wall.as_secs_f64() * 1e3)
}

fn experiment_cmd(
    name: ExperimentArg,
    noise: NoiseArg,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
) -> Result<(), RunError> {
    if let ExperimentArg::ThesisMepam = name {
        return mepam_experiment_cmd(noise, scenario, out, jobs);
    }
    let base = match &scenario {
        Some(p) => match AnyScenario::load(p)? {
            AnyScenario::Fivebar(s) => s,
            AnyScenario::Mepam(_) => {
                return Err(RunError::Scenario(ScenarioError::Invalid {
                    path: p.clone(),
                    key: "robot".into(),
                    value: "\"mepam\"".into(),
                    reason: "thesis-fivebar needs a five-bar scenario (robot = \"fivebar\")".into(),
                }))
            }
        },
        None => Scenario::parse(DEFAULT_FIVEBAR_SCENARIO, Path::new("scenarios/fivebar.toml (built in)"))?,
    };
    let noise: Noise = noise.into();
    let out = out.unwrap_or_else(|| PathBuf::from("out/thesis-fivebar"));
    eprintln!(
        "thesis-fivebar: E1 (Table 4.3.1) + E2 (Fig. 4.12) in lockstep, noise {}, {} runs at a time",
        kinematics::NoiseModel::from(noise).name(),
        legservo::parallel::workers(jobs, 12)
    );
    let started = Instant::now();
    let exp = thesis_fivebar(&base, noise, &out, jobs, |i, n, case, law, s| {
        eprintln!(
            "  [{i:>2}/{n}] {case:<7} {law:<9} final error {:.3e} m   ({:.0} s)",
            s.final_error_m,
            started.elapsed().as_secs_f64()
        )
    })?;
    let wall = started.elapsed();
    println!("\n{}", exp.table);
    println!(
        "wrote {}/results.json, table.md, e1-cd1..5.png, e2.png, e2-features.png, errors.png, singularities.png ({:.2} s)",
        out.display(),
        wall.as_secs_f64()
    );
    Ok(())
}
