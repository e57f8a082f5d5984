//! `legservo-plant`: the simulated robot as a process. Ticks at the
//! scenario's control period (a [`Ticker`]: absolute schedule, slept in the
//! WaitSet and a final `nanosleep`), integrates the newest
//! command over the time actually elapsed since the last tick, publishes its
//! state stamped with the shared monotonic clock, for whichever robot the
//! scenario names (with the true pose where the joints do not fix it).
//!
//! Watchdogs: a command issued more than `--command-timeout-ms` ago counts
//! as none (zero velocity); the plant holds still until the supervisor's
//! heartbeat arrives and again as soon as it is older than
//! `--supervisor-timeout-ms` (the supervisor starts the motion once all four
//! stages are ready, and stops it by falling silent), and from the tick
//! after a supervisor heartbeat that orders it to hold (a stage failed).
//! It reads them on the supervisor's own beacon topic (one publisher), and
//! only from the process that started it.
//! `--resume FILE` starts it at a state it published (a restart).

use std::process::ExitCode;

use clap::Parser;
use messages::services::{open, open_beacon};
use messages::{CommandSample, Heartbeat, StageId, StateSample};
use plant::PlantStage;
use processes::os::now_ns;
use processes::stage::{
    exit_with, ns_since, period_ns, supervisor_order, waitset, Flow, StageArgs, StageError, StageMain, StageNode,
    Ticker,
};
use robots::Robot;

const NAME: &str = "legservo-plant";

#[derive(Parser)]
#[command(name = NAME, about = "legservo plant process: the simulated robot, state at each control period")]
struct Cli {
    #[command(flatten)]
    stage: StageArgs,
    /// A command older than this (ms since it was issued) means zero
    /// velocity. Default: the scenario's `supervision.command_timeout_ms`,
    /// else the robot's.
    #[arg(long)]
    command_timeout_ms: Option<f64>,
    /// Move only while the supervisor's last heartbeat is younger than this (ms).
    #[arg(long, default_value_t = 250.0)]
    supervisor_timeout_ms: f64,
    /// Longest time integrated in one tick (ms); a longer gap is a missed deadline.
    #[arg(long, default_value_t = 20.0)]
    max_step_ms: f64,
    /// Start from the state in this file (the bytes of a `StateSample` this
    /// robot's plant published) instead of the scenario's start: how the
    /// supervisor restarts a dead plant where the robot stands.
    #[arg(long)]
    resume: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_with(NAME, cli.stage.run(&cli))
}

/// The newest accepted command and when it was issued.
#[derive(Clone, Copy)]
struct Held<C> {
    command: C,
    issued_ns: u64,
    sequence: u64,
}

fn ms_ns(ms: f64) -> u64 {
    (ms.max(0.0) * 1e6) as u64
}

impl StageMain for Cli {
    fn run<R: Robot>(&self, s: R::Scenario) -> Result<(), StageError> {
        run::<R>(self, &s)
    }
}

/// The state saved in `path` (a `StateSample`'s bytes), decoded for robot `R`.
fn saved_state<R: Robot>(path: &std::path::Path) -> Result<robots::State<R>, StageError> {
    let bad = |message: String| StageError::Stage { what: "the state to resume from", message };
    let bytes = std::fs::read(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let wire = messages::from_bytes::<StateSample>(&bytes).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    R::decode_state(&wire).map_err(|e| bad(format!("{}: {e}", path.display())))
}

fn run<R: Robot>(cli: &Cli, s: &R::Scenario) -> Result<(), StageError> {
    let mut plant = R::plant(s)?;
    if let Some(path) = &cli.resume {
        let state = saved_state::<R>(path)?;
        plant.resume(&state).map_err(|e| StageError::Stage { what: "resume", message: e.to_string() })?;
    }
    let mut node = StageNode::open(StageId::Plant, &cli.stage)?;
    let state_tx = open::<StateSample>(node.node(), node.run())?.sender()?;
    let command_rx = open::<CommandSample>(node.node(), node.run())?.receiver()?;
    let beats_rx = open_beacon(node.node(), node.run())?.receiver()?;

    let period_ns = period_ns::<R>(s);
    let waitset = waitset()?;
    // The WaitSet needs an attachment; the ticks come from the ticker.
    let _beat = waitset
        .attach_interval(node.heartbeat_period())
        .map_err(|e| StageError::waitset("attach the heartbeat")(&e))?;
    let command_timeout = cli.command_timeout_ms.map_or(R::settings(s).supervision.command_timeout_ns(), ms_ns);
    let supervisor_timeout = ms_ns(cli.supervisor_timeout_ms);
    let max_step_ns = ms_ns(cli.max_step_ms).max(period_ns);

    let mut last_ns = now_ns();
    let mut ticker = Ticker::new(last_ns + period_ns, period_ns);
    // Stamp the initial state with the clock: a zero-length step moves nothing.
    plant
        .step(&R::zero_command(0), 0.0, last_ns)
        .map_err(|e| StageError::Stage { what: "plant", message: e.to_string() })?;
    let mut sequence = cli.stage.first_sequence;
    state_tx.send(R::encode_state(&plant.state(), sequence))?;
    let mut held: Option<Held<robots::Command<R>>> = None;
    // the newest supervisor heartbeat: (stamp, its order to hold)
    let mut supervisor: Option<(u64, bool)> = None;
    let mut refusals = 0u64;
    eprintln!("{NAME}: ready (run {}, pid {}, period {} µs)", cli.stage.run, std::process::id(), period_ns / 1000);

    loop {
        let (flow, missed) = ticker.wait(&waitset, |_| ())?;
        if flow == Flow::Stop {
            return Ok(());
        }
        for _ in 0..missed {
            node.missed_deadline();
        }
        // the command first, then the tick's time: a command issued in between
        // would otherwise look stale (or, after a stall, from the future)
        let new_command = command_rx.take_newest()?.map(|sample| *sample.payload());
        let now = now_ns();
        if let Some(c) = new_command {
            match R::decode_command(&c) {
                // Accept only a new command, issued after its state and not in the future.
                Ok(command)
                    if held.is_none_or(|h| c.sequence > h.sequence)
                        && c.issued_ns >= R::command_stamp_ns(&command)
                        && c.issued_ns <= now + period_ns =>
                {
                    held = Some(Held { command, issued_ns: c.issued_ns, sequence: c.sequence })
                }
                _ => node.rejected(),
            }
        }
        let mut rejected = 0;
        let supervisor_pid = node.supervisor_pid();
        beats_rx.take_each(|b| match Heartbeat::try_from(b) {
            Ok(h) => {
                if let Some((t, hold)) = supervisor_order(&h, supervisor_pid, now + period_ns) {
                    if supervisor.is_none_or(|(last, _)| t >= last) {
                        supervisor = Some((t, hold));
                    }
                }
            }
            Err(_) => rejected += 1,
        })?;
        for _ in 0..rejected {
            node.rejected();
        }
        let fresh = |stamp: u64, limit: u64| ns_since(now, stamp).is_some_and(|age| age <= limit);
        let moving = supervisor.is_some_and(|(t, hold)| !hold && fresh(t, supervisor_timeout));
        let command = match held {
            Some(h) if moving && fresh(h.issued_ns, command_timeout) => h.command,
            _ => {
                // held for want of a fresh command while the supervisor lets it move
                if moving {
                    node.held();
                }
                R::zero_command(R::state_stamp_ns(&plant.state()))
            }
        };
        let elapsed = now.saturating_sub(last_ns);
        last_ns = now;
        if let Err(e) = plant.step(&command, elapsed.min(max_step_ns) as f64 * 1e-9, now) {
            // The plant refused the step and holds; say so once, then count.
            if refusals == 0 {
                eprintln!("{NAME}: {e}");
            }
            refusals += 1;
        }
        sequence += 1;
        state_tx.send(R::encode_state(&plant.state(), sequence))?;
        node.worked(now_ns().saturating_sub(now));
        node.beat_if_due(now)?;
    }
}
