//! `supervisor`: runs scenarios and experiments of any robot in the registry.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use legservo::record::Record;
use legservo::shards::Source;
use legservo::{lockstep, write_run, RunError};
use robots::registry::{self, Kind, Scene};
use robots::Robot;
use robots::{with_robot, with_scenario};
use scenario::{Noise, ScenarioError};

mod cli_bench;
mod cli_maps;
mod cli_realtime;
mod cli_replay;
mod cli_report;

use cli_report::{lockstep_tail, print_run_end};

#[derive(Parser)]
#[command(
    name = "supervisor",
    version,
    about = "legservo: vision-based control of parallel robots by observing their legs",
    long_about = "legservo simulates a camera watching a parallel robot's cylindrical legs, estimates each \
                  leg's line (Plücker coordinates) from its two image edges, and closes the control loop on \
                  those lines; a scenario's `robot` key says which robot.\n\nWith no command, runs the default \
                  scene (the first robot's, line-based law, rendered camera) in real time through the four \
                  processes (plant, camera, estimator, controller over iceoryx2) and prints the summary."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario and write summary.json, trajectory.csv, error.png and
    /// the effective scenario.toml.
    Run {
        /// Scenario file (TOML); its `robot` key picks the robot.
        scenario: PathBuf,
        /// Run the stages in one process on simulated time (deterministic).
        /// Without it the run uses the real-time process set.
        #[arg(long)]
        lockstep: bool,
        /// Control law (overrides the scenario's): one of the robot's laws.
        #[arg(long)]
        controller: Option<String>,
        /// Measurement noise: `ideal` (exact edges), `thesis-rounding` (edge cuts
        /// with the image border rounded to pixels) or `rendered` (edges detected
        /// in rendered images). Overrides measurement.noise.
        #[arg(long, value_enum)]
        noise: Option<NoiseArg>,
        /// Target, base frame, in the robot's pose coordinates, comma-separated.
        #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
        target: Option<Numbers>,
        /// Output directory (created if needed). Default: out/run-<scenario name>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Record every sample into this MCAP file (raw wire samples for
        /// `supervisor replay`, and Foxglove channels: frames, leg lines,
        /// transforms, joint and error series).
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// Put every Nth frame into the recording's image channel (the raw
        /// channel keeps every frame).
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        record_every: u64,
        /// Serve the recording's channels live on a local Foxglove WebSocket
        /// (127.0.0.1; a build with the `live` feature).
        #[arg(long)]
        live: bool,
        /// The live view's port.
        #[arg(long, value_name = "PORT", default_value_t = recording::live::DEFAULT_PORT)]
        live_port: u16,
        /// Restart a stage that dies, stops or hangs, up to N times in the
        /// run (3 without N; overrides supervision.restarts). Real time only.
        #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "3", conflicts_with = "lockstep")]
        restart: Option<u32>,
    },
    /// Re-run the estimator and the controller on a recording's frames (or
    /// edges) in lockstep; check that lines and commands come out bit for
    /// bit as recorded, or, with other estimator or controller settings,
    /// report how the lines, the pose estimate and the commands change.
    Replay {
        /// The recording (`supervisor run … --record FILE.mcap`).
        recording: PathBuf,
        /// A scenario file to replay with instead of the recorded one (same robot).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Change one key of the recorded scenario, e.g.
        /// `--set estimator.detector.search_px=12` (TOML value; repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Where to write replay.csv (frame by frame). Default: next to the recording.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Render one frame of the scenario's robot (at its start, or at --target)
    /// and write it as PNG; with --overlay, a colour PNG with the edge points
    /// the detector found (green: kept, red: rejected) and the fitted edges (yellow).
    Render {
        /// Scenario file (TOML); its [camera] and [camera.render] settings are used.
        scenario: PathBuf,
        /// Where to render the robot (default: the scenario's start), in the
        /// robot's pose coordinates.
        #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
        target: Option<Numbers>,
        /// Output PNG file.
        #[arg(long)]
        out: PathBuf,
        /// Draw what the estimator saw over the frame (colour PNG).
        #[arg(long)]
        overlay: bool,
    },
    /// Remove what real-time runs whose supervisor died left behind (shared
    /// memory under /dev/shm, root folders under /tmp); a run still in use is
    /// left alone. Every real-time run does this first.
    Clean,
    /// Benchmarks: medians and tail percentiles, the machine named.
    Bench {
        #[command(subcommand)]
        what: cli_bench::BenchCommand,
    },
    /// Run an experiment and write results.json, table.md and figures.
    /// `convergence-map` works for every robot (the scenario's); `merge DIR…`
    /// assembles the shards of a sharded one.
    Experiment {
        /// Which experiment (each robot lists its own; `convergence-map` and
        /// `merge` are every robot's).
        #[arg(index = 1)]
        name: String,
        /// For `merge`: the shards' output folders.
        #[arg(index = 2)]
        dirs: Vec<PathBuf>,
        /// Measurement noise for every run (default: ideal for
        /// convergence-map, thesis-rounding otherwise). `rendered` draws and
        /// reads a frame per 1 ms tick: on a software renderer (llvmpipe) an
        /// experiment then takes minutes to an hour, seconds otherwise.
        #[arg(long, value_enum)]
        noise: Option<NoiseArg>,
        /// Base scenario (default: the robot's built-in default scene; for
        /// convergence-map and the studies, the first robot's); each case replaces what it
        /// varies (target, law, gain).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory (created if needed). Default: out/<experiment>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at a time (each on its own thread, with its own renderer).
        /// Default: one per CPU. Results do not depend on it.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
        jobs: Option<u32>,
        /// convergence-map: the laws, comma-separated (default: all of the robot's).
        #[arg(long, value_delimiter = ',')]
        laws: Option<Vec<String>>,
        /// convergence-map: targets per axis of each slice (default: the robot's).
        #[arg(long)]
        grid: Option<usize>,
        /// Run only share I of N (`--shard 2/4`) of any experiment, study or
        /// map, deterministically; merge the shards' folders with
        /// `experiment merge`.
        #[arg(long)]
        shard: Option<legservo::maps::Shard>,
    },
}

/// The measurement noise of the command line.
#[derive(Clone, Copy, ValueEnum)]
enum NoiseArg {
    Ideal,
    ThesisRounding,
    Rendered,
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

/// Comma-separated finite numbers (a target), one command-line value; the
/// count is checked against the scenario's robot once it is loaded.
#[derive(Clone, Debug, PartialEq)]
struct Numbers(Vec<f64>);

fn parse_numbers(s: &str) -> Result<Numbers, String> {
    let num = |v: &str| v.parse::<f64>().map_err(|_| format!("\"{v}\" is not a number (in \"{s}\")"));
    let values = s.split(',').map(|v| num(v.trim())).collect::<Result<Vec<f64>, String>>()?;
    if !values.iter().all(|v| v.is_finite()) {
        return Err(format!("\"{s}\" must be finite"));
    }
    Ok(Numbers(values))
}

/// The robots' laws, experiments and target coordinates, for `--help`.
struct Catalogue {
    laws: Vec<String>,
    experiments: Vec<String>,
    targets: Vec<String>,
}

impl Catalogue {
    /// Every robot's.
    fn of_all() -> Self {
        let mut cat = Catalogue { laws: Vec::new(), experiments: Vec::new(), targets: Vec::new() };
        for kind in Kind::ALL {
            with_robot!(kind, R => cat.add::<R>());
        }
        cat
    }

    fn add<R: Robot>(&mut self) {
        self.laws.push(format!("{}: {}", R::TITLE, R::LAWS.join(", ")));
        for e in R::experiments() {
            self.experiments.push(format!("`{}` ({}): {}", e.name, R::TITLE, e.about));
        }
        let coords: Vec<String> = R::POSE.iter().map(|(c, u)| format!("{c} ({u})")).collect();
        self.targets.push(format!("{}: {}", R::TITLE, coords.join(",")));
    }
}

/// The command line, its help completed from the registry.
fn command() -> clap::Command {
    let cat = Catalogue::of_all();
    let robots = registry::known();
    let target_help = format!("Target, base frame, comma-separated; {}", cat.targets.join("; "));
    Cli::command()
        .mut_subcommand("run", |c| {
            c.mut_arg("scenario", |a| {
                a.help(format!("Scenario file (TOML); its `robot` key ({robots}) picks the robot"))
            })
            .mut_arg("controller", |a| {
                a.help(format!("Control law (overrides controller.law): {}", cat.laws.join("; ")))
            })
            .mut_arg("target", |a| a.help(target_help.clone()))
        })
        .mut_subcommand("render", |c| c.mut_arg("target", |a| a.help(target_help.clone())))
        .mut_subcommand("experiment", |c| c.mut_arg("name", |a| a.help(cat.experiments.join("\n"))))
}

fn main() -> ExitCode {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let cli = match Cli::from_arg_matches(&command().get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        None => cli_realtime::default_run(),
        Some(Command::Run {
            scenario,
            lockstep,
            controller,
            noise,
            target,
            out,
            record,
            record_every,
            live,
            live_port,
            restart,
        }) => {
            let live = live.then_some(live_port);
            let record =
                (record.is_some() || live.is_some()).then_some(Record { path: record, every: record_every, live });
            let run = RunCmd { path: &scenario, lockstep, controller, noise, target, out, record, restart };
            Scene::read(&scenario)
                .map_err(RunError::from)
                .and_then(|scene| with_scenario!(scene, R, s => run_for::<R>(run, s))?)
        }
        Some(Command::Experiment { name, dirs, noise, scenario, out, jobs, laws, grid, shard }) => {
            let jobs = jobs.map(|j| j as usize);
            match name.as_str() {
                "convergence-map" => {
                    let noise = noise.map_or(Noise::Ideal, Noise::from);
                    let opts = legservo::maps::MapOptions { laws, grid, noise, shard, jobs };
                    cli_maps::map_cmd(scenario.as_deref(), opts, out)
                }
                "merge" => cli_maps::merge_cmd(&dirs, out),
                "calibration" | "noise" => cli_maps::study_cmd(&name, scenario.as_deref(), laws, jobs, shard, out),
                _ => {
                    let noise = noise.map_or(Noise::ThesisRounding, Noise::from);
                    experiment_cmd(&name, noise, scenario, out, jobs, shard)
                }
            }
        }
        Some(Command::Render { scenario, target, out, overlay }) => {
            let render = RenderCmd { target, out: &out, overlay };
            Scene::read(&scenario)
                .map_err(RunError::from)
                .and_then(|scene| with_scenario!(scene, R, s => render_for::<R>(render, s))?)
        }
        Some(Command::Replay { recording, scenario, set, out }) => {
            cli_replay::replay_cmd(&recording, scenario.as_deref(), &set, out.as_deref())
        }
        Some(Command::Clean) => cli_realtime::clean_cmd(),
        Some(Command::Bench { what }) => cli_bench::bench_cmd(what),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// An override of the command line refused for this robot (exit code 2).
fn bad_flag<R: Robot>(s: &R::Scenario, key: &str, value: String, reason: String) -> RunError {
    RunError::Scenario(ScenarioError::Invalid {
        path: R::settings(s).origin.to_path_buf(),
        key: key.into(),
        value,
        reason,
    })
}

/// Applies `--controller`, `--noise` and `--target` and validates again.
fn apply_overrides<R: Robot>(
    s: &mut R::Scenario,
    law: Option<&str>,
    noise: Option<NoiseArg>,
    target: Option<&Numbers>,
) -> Result<(), RunError> {
    if let Some(law) = law {
        R::set_law(s, law).map_err(|reason| bad_flag::<R>(s, "--controller", law.to_string(), reason))?;
    }
    if let Some(n) = noise {
        R::set_noise(s, n.into());
    }
    if let Some(t) = target {
        R::set_target(s, &t.0).map_err(|reason| bad_flag::<R>(s, "--target", format!("{:?}", t.0), reason))?;
    }
    R::validate(s)?;
    Ok(())
}

/// `supervisor run SCENARIO`, once the robot is known.
struct RunCmd<'a> {
    path: &'a Path,
    lockstep: bool,
    controller: Option<String>,
    noise: Option<NoiseArg>,
    target: Option<Numbers>,
    out: Option<PathBuf>,
    record: Option<Record>,
    restart: Option<u32>,
}

fn run_for<R: Robot>(cmd: RunCmd<'_>, mut s: R::Scenario) -> Result<(), RunError> {
    apply_overrides::<R>(&mut s, cmd.controller.as_deref(), cmd.noise, cmd.target.as_ref())?;
    let out = cmd.out.unwrap_or_else(|| PathBuf::from(format!("out/run-{}", R::settings(&s).name)));
    if !cmd.lockstep {
        return cli_realtime::realtime_run::<R>(&s, &out, cmd.record.as_ref(), cmd.restart);
    }
    let _ = cmd.path;
    let started = Instant::now();
    let mut recorder = match &cmd.record {
        Some(r) => Some(r.create::<R>(&s, "lockstep")?),
        None => None,
    };
    if let Some(rec) = &recorder {
        rec.wait_for_viewer();
    }
    let run = lockstep::run_recorded::<R>(&s, recorder.as_mut())?;
    let wall = started.elapsed();
    write_run::<R>(&out, &run, &legservo::run_title::<R>(&s, "lockstep"))?;
    legservo::write_effective_scenario::<R>(&out, &s)?;
    println!("{}", R::report(&run.summary, "ticks"));
    if let Some(counts) = &run.readout {
        println!("  frames       {}", counts.describe(R::settings(&s).readout));
    }
    if let (Some(rec), Some(r)) = (recorder, &cmd.record) {
        let t_end = run.trajectory.last().map_or(0, |x| (x.t_s * 1e9).round() as u64);
        let messages = rec.finish(t_end, &legservo::summary_json::<R>(&run.summary))?;
        println!("recording: {} ({messages} messages)", r.describe());
    }
    print_run_end(R::stop_reason(&run.summary), &out, &lockstep_tail(wall));
    Ok(())
}

/// `supervisor render SCENARIO`, once the robot is known.
struct RenderCmd<'a> {
    target: Option<Numbers>,
    out: &'a Path,
    overlay: bool,
}

fn render_for<R: robots::Frames>(cmd: RenderCmd<'_>, mut s: R::Scenario) -> Result<(), RunError> {
    apply_overrides::<R>(&mut s, None, None, cmd.target.as_ref())?;
    if let Some(dir) = cmd.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        robots::output::create_dir(dir)?;
    }
    let text = robots::frame::render::<R>(&s, cmd.target.is_some(), cmd.out, cmd.overlay).map_err(|e| match e {
        robots::RenderFailure::Build(b) => RunError::from(b),
        robots::RenderFailure::Output(o) => RunError::Output(o),
    })?;
    println!("{text}");
    Ok(())
}

/// `supervisor experiment NAME` for the robot that offers it.
struct ExperimentCmd<'a> {
    kind: Kind,
    name: &'a str,
    noise: Noise,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<legservo::maps::Shard>,
}

fn experiment_for<R: Robot>(cmd: ExperimentCmd<'_>) -> Result<(), RunError> {
    let base = match &cmd.scenario {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|source| ScenarioError::Io { path: p.clone(), source })?;
            let robot = registry::robot_of(&text, p)?;
            if robot.name() != R::NAME {
                return Err(RunError::Scenario(ScenarioError::Invalid {
                    path: p.clone(),
                    key: "robot".into(),
                    value: format!("\"{}\"", robot.name()),
                    reason: format!("{} needs a {} scenario (robot = \"{}\")", cmd.name, R::TITLE, R::NAME),
                }));
            }
            R::parse(&text, p)?
        }
        None => {
            let scene = Scene::built_in(cmd.kind);
            R::parse(&scene.text, &scene.origin)?
        }
    };
    let out = cmd.out.unwrap_or_else(|| PathBuf::from(format!("out/{}", cmd.name)));
    let started = Instant::now();
    let source = cmd.shard.map_or(Source::Run, Source::Shard);
    let table = legservo::experiment::run::<R>(cmd.name, &base, cmd.noise, &out, cmd.jobs, source)?;
    println!("\n{table}");
    if cmd.shard.is_some() {
        return Ok(());
    }
    println!(
        "wrote {}/results.json, table.md and the figures ({:.2} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn experiment_cmd(
    name: &str,
    noise: Noise,
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<legservo::maps::Shard>,
) -> Result<(), RunError> {
    let offers = |kind: Kind| with_robot!(kind, R => R::experiments().iter().any(|e| e.name == name));
    let Some(kind) = Kind::ALL.into_iter().find(|k| offers(*k)) else {
        let cat = Catalogue::of_all();
        return Err(RunError::Scenario(ScenarioError::Invalid {
            path: PathBuf::from("(command line)"),
            key: "experiment".into(),
            value: format!("\"{name}\""),
            reason: format!("no robot offers it; the experiments are:\n  {}", cat.experiments.join("\n  ")),
        }));
    };
    let cmd = ExperimentCmd { kind, name, noise, scenario, out, jobs, shard };
    with_robot!(kind, R => experiment_for::<R>(cmd))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse_strictly() {
        assert_eq!(parse_numbers("0.1, -0.2"), Ok(Numbers(vec![0.1, -0.2])));
        assert_eq!(parse_numbers("0,0,0.2,-0.7,0,1").map(|n| n.0.len()), Ok(6));
        for bad in ["a,1", "NaN,1", "inf,0", "1,,2"] {
            assert!(parse_numbers(bad).is_err(), "{bad}");
        }
    }
}
