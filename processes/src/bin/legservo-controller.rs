//! `legservo-controller`: the control law as a process. Ticks at the
//! scenario's control period (a [`Ticker`]) and publishes a command every
//! tick: the law on the newest leg lines and the newest joint positions
//! (encoders), or zero velocity when the lines are older than
//! `--max-lines-age-ms`, the state older than `--max-state-age-ms`, or the
//! law has no answer (a leg not seen). A tick more than half a period late,
//! or skipped, is a missed deadline.
//!
//! The rate is fixed; the phase follows the lines. The ticks start
//! `--tick-offset-us` after the plant's, then each new lines sample moves
//! them a step (`--phase-step-us`) towards where half the samples wait less
//! than `--tick-lag-us` from their publication to the tick that uses them:
//! the camera draws fresh plant states, so lines arrive at a steady phase of
//! the plant's schedule, a whole frame time later, and a tick just after
//! that phase spares most of a period of waiting. `--phase-step-us 0` keeps
//! the first phase.

use std::process::ExitCode;

use clap::Parser;
use messages::services::open;
use messages::{CommandSample, LinesSample, StageId, StateSample};
use processes::os::now_ns;
use processes::robot::{AnyController, Robot, RobotCommand, RobotLines, RobotState};
use processes::stage::{exit_with, ns_since, period_ns, waitset, Flow, StageArgs, StageError, StageNode, Ticker};

const NAME: &str = "legservo-controller";

#[derive(Parser)]
#[command(name = NAME, about = "legservo controller process: joint velocities at each control period")]
struct Cli {
    #[command(flatten)]
    stage: StageArgs,
    /// Lines finished longer ago than this (ms) mean zero velocity.
    #[arg(long, default_value_t = 200.0)]
    max_lines_age_ms: f64,
    /// A plant state older than this (ms) means zero velocity.
    #[arg(long, default_value_t = 20.0)]
    max_state_age_ms: f64,
    /// Tick this long after the plant's ticks (µs) at first.
    #[arg(long, default_value_t = 300)]
    tick_offset_us: u64,
    /// The wait (µs) from a lines sample's publication to the tick that uses
    /// it that the phase lock aims at for half the samples.
    #[arg(long, default_value_t = 150)]
    tick_lag_us: u64,
    /// How far (µs) each new lines sample moves the ticks (0: a fixed phase).
    #[arg(long, default_value_t = 4)]
    phase_step_us: u64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_with(NAME, run(&cli))
}

/// The newest accepted input of one kind and when it became valid.
struct Newest<T> {
    value: T,
    sequence: u64,
    stamp_ns: u64,
}

fn accept<T>(slot: &mut Option<Newest<T>>, value: T, sequence: u64, stamp_ns: u64, now: u64) -> bool {
    let newer = slot.as_ref().is_none_or(|n| sequence > n.sequence);
    let plausible = stamp_ns <= now;
    if newer && plausible {
        *slot = Some(Newest { value, sequence, stamp_ns });
    }
    newer && plausible
}

/// How far to move the ticks after a lines sample waited `waited_ns` for
/// its tick (see the module's text): earlier when it waited longer than
/// `target_ns` (less than half a period longer: a longer wait means it just
/// missed a tick), else later; by `step_ns`.
fn phase_step(waited_ns: u64, target_ns: u64, period_ns: u64, step_ns: u64) -> i64 {
    let p = period_ns.max(1) as i128;
    // the wait's excess over the target, wrapped into (−p/2, p/2]
    let excess = (i128::from(waited_ns) - i128::from(target_ns)).rem_euclid(p);
    let excess = if excess > p / 2 { excess - p } else { excess };
    let step = step_ns.min(period_ns / 4) as i64;
    if excess > 0 {
        -step
    } else {
        step
    }
}

fn run(cli: &Cli) -> Result<(), StageError> {
    let s = cli.stage.load()?;
    let robot = Robot::of(&s);
    let controller = AnyController::build(&s)?;
    let mut node = StageNode::open(StageId::Controller, &cli.stage)?;
    let lines_rx = open::<LinesSample>(node.node(), node.run())?.receiver()?;
    let state_rx = open::<StateSample>(node.node(), node.run())?.receiver()?;
    let command_tx = open::<CommandSample>(node.node(), node.run())?.sender()?;

    let period_ns = period_ns(&s);
    let waitset = waitset()?;
    // The WaitSet needs an attachment; the ticks come from the ticker.
    let _beat = waitset
        .attach_interval(node.heartbeat_period())
        .map_err(|e| StageError::waitset("attach the heartbeat")(&e))?;
    let mut ticker = Ticker::new(now_ns() + period_ns, period_ns);
    let mut phased = false;
    let max_lines_age = (cli.max_lines_age_ms.max(0.0) * 1e6) as u64;
    let max_state_age = (cli.max_state_age_ms.max(0.0) * 1e6) as u64;
    eprintln!("{NAME}: ready (run {}, pid {}, {} law)", cli.stage.run, std::process::id(), controller.describe());

    let mut lines: Option<Newest<RobotLines>> = None;
    let mut state: Option<Newest<RobotState>> = None;
    let mut sequence = 0u64;
    loop {
        let (flow, missed) = ticker.wait(&waitset, |_| ())?;
        if flow == Flow::Stop {
            return Ok(());
        }
        for _ in 0..missed {
            node.missed_deadline();
        }
        let now = now_ns();
        if let Some(sample) = lines_rx.take_newest()? {
            let w = *sample.payload();
            drop(sample);
            let ok =
                RobotLines::decode(robot, &w).is_ok_and(|l| accept(&mut lines, l, w.sequence, w.estimate_end_ns, now));
            if !ok {
                node.rejected();
            } else if phased {
                ticker.shift(phase_step(
                    now - w.estimate_end_ns,
                    cli.tick_lag_us * 1000,
                    period_ns,
                    cli.phase_step_us * 1000,
                ));
            }
        }
        if let Some(sample) = state_rx.take_newest()? {
            let w = *sample.payload();
            drop(sample);
            let ok = RobotState::decode(robot, &w).is_ok_and(|st| accept(&mut state, st, w.sequence, w.stamp_ns, now));
            if !ok {
                node.rejected();
            }
        }
        if let (false, Some(st)) = (phased, &state) {
            // The plant's ticks are on its own absolute schedule: lock onto it once.
            ticker.rephase(st.value.stamp_ns() + cli.tick_offset_us * 1000, now_ns());
            phased = true;
        }
        let fresh = |stamp: u64, limit: u64| ns_since(now, stamp).is_some_and(|age| age <= limit);
        let (command, computed) = match (&lines, &state) {
            (Some(l), Some(st)) if fresh(l.stamp_ns, max_lines_age) && fresh(st.stamp_ns, max_state_age) => {
                match controller.step(&st.value, &l.value) {
                    Some(command) => (command, true),
                    None => (RobotCommand::zero(robot, l.value.state_stamp_ns()), false),
                }
            }
            (Some(l), _) => (RobotCommand::zero(robot, l.value.state_stamp_ns()), false),
            (None, Some(st)) => (RobotCommand::zero(robot, st.value.stamp_ns()), false),
            (None, None) => (RobotCommand::zero(robot, 0), false),
        };
        let issued = now_ns();
        command_tx.send(command.encode(sequence, issued.max(command.state_stamp_ns())))?;
        sequence += 1;
        if computed {
            node.worked(issued.saturating_sub(now));
        }
        node.beat_if_due(issued)?;
    }
}

#[cfg(test)]
mod tests {
    use super::phase_step;

    #[test]
    fn the_phase_moves_towards_the_target_wait() {
        let (p, target, step) = (1_000_000, 150_000, 4_000);
        // waited longer than the target: tick earlier
        assert_eq!(phase_step(400_000, target, p, step), -4_000);
        // waited less: tick later
        assert_eq!(phase_step(50_000, target, p, step), 4_000);
        // waited almost a whole period: it just missed a tick, tick later
        assert_eq!(phase_step(950_000, target, p, step), 4_000);
        // waited over a period (a late tick): as its wait modulo the period
        assert_eq!(phase_step(1_400_000, target, p, step), -4_000);
        // steps never exceed a quarter period
        assert_eq!(phase_step(400_000, target, 8_000, step), -2_000);
    }
}
