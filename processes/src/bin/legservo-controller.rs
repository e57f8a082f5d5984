//! `legservo-controller`: the control law as a process. Ticks at the
//! scenario's control period (a [`Ticker`]) and publishes a command every
//! tick: the law on the newest leg lines and the newest joint positions
//! (encoders), or zero velocity when the lines are older than
//! `--max-lines-age-ms`, the state older than `--max-state-age-ms`, or the
//! law has no answer (a leg not seen). A tick more than half a period late,
//! or skipped, is a missed deadline.
//!
//! The rate is fixed; the phase follows the lines. The camera draws fresh
//! plant states, so a lines sample is published a frame time after a plant
//! tick, and the tick that uses it comes at the first point of the
//! controller's grid after that: its state → command latency is the grid's
//! offset from the plant's plus whole periods. The ticks start
//! `--tick-offset-us` after the plant's; then each new lines sample moves
//! them a step (`--phase-step-us`) towards the plant's grid + the 60th
//! percentile of the age at publication of the last 1001 samples (a few
//! seconds) + `--tick-margin-us`, so the median sample is used by the first
//! tick after it: state → command p50 ≈ that age + the margin, where a phase
//! set by chance adds anything up to a period. (At the median itself the
//! p50 sat on the edge: a few samples too many late, and it jumped by a
//! whole period.) `--phase-step-us 0` keeps the first phase.

use std::process::ExitCode;

use clap::Parser;
use controller::ControllerStage;
use messages::services::open;
use messages::{CommandSample, LinesSample, StageId, StateSample};
use processes::os::now_ns;
use processes::stage::{
    exit_with, ns_since, period_ns, waitset, Flow, StageArgs, StageError, StageMain, StageNode, Ticker,
};
use robots::Robot;

const NAME: &str = "legservo-controller";

#[derive(Parser)]
#[command(name = NAME, about = "legservo controller process: joint velocities at each control period")]
struct Cli {
    #[command(flatten)]
    stage: StageArgs,
    /// Lines finished longer ago than this (ms) mean zero velocity.
    /// Default: the scenario's `supervision.max_lines_age_ms`, else the
    /// robot's.
    #[arg(long)]
    max_lines_age_ms: Option<f64>,
    /// A plant state older than this (ms) means zero velocity. Default: the
    /// scenario's `supervision.max_state_age_ms`, else the robot's.
    #[arg(long)]
    max_state_age_ms: Option<f64>,
    /// Tick this long after the plant's ticks (µs) at first.
    #[arg(long, default_value_t = 300)]
    tick_offset_us: u64,
    /// How long (µs) after the aimed-at age (see above) the phase lock puts
    /// a tick.
    #[arg(long, default_value_t = 20)]
    tick_margin_us: u64,
    /// How far (µs) each new lines sample moves the ticks (0: a fixed phase).
    #[arg(long, default_value_t = 8)]
    phase_step_us: u64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_with(NAME, cli.stage.run(&cli))
}

impl StageMain for Cli {
    fn run<R: Robot>(&self, s: R::Scenario) -> Result<(), StageError> {
        run::<R>(self, &s)
    }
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

/// Lines samples whose ages set the phase lock's aim: a few seconds of
/// frames. A sample just before its tick costs nothing, one just after a
/// whole period, so the phase must not follow every swing of the frame
/// time: replaying a 10 s trace of this machine, the median of the last 51
/// samples gave state → command p50 3.56 ms, of 301 3.38, of 1001 3.27, the
/// best fixed phase in hindsight 3.09 (median age 3.06 ms); the 60th
/// percentile of 1001, 3.32.
const AGES: usize = 1001;
/// The percentile of the ages aimed at (as a fraction).
const AIM: (usize, usize) = (3, 5);
/// The aim is recomputed every this many samples.
const AIM_EVERY: usize = 16;

/// The controller's phase lock (see the module's text).
struct PhaseLock {
    /// The ages at publication (ns) of the last [`AGES`] lines samples, a ring.
    ages: Box<[i64; AGES]>,
    count: usize,
    /// Their [`AIM`] percentile as of the last recomputation.
    aim: Option<i64>,
    step_ns: i64,
    margin_ns: i64,
}

impl PhaseLock {
    fn new(step_ns: u64, margin_ns: u64) -> Self {
        Self { ages: Box::new([0; AGES]), count: 0, aim: None, step_ns: step_ns as i64, margin_ns: margin_ns as i64 }
    }

    /// The aimed-at percentile of the last samples' ages (ns), as of the last recomputation.
    fn aim_ns(&self) -> Option<i64> {
        self.aim
    }

    /// For a new lines sample of the state stamped `stamp_ns`, published at
    /// `published_ns`: how far to move the next tick (`next_ns`) of a
    /// `period_ns` grid, at most a step (and a quarter period) either way.
    fn step(&mut self, stamp_ns: u64, published_ns: u64, next_ns: u64, period_ns: u64) -> i64 {
        self.ages[self.count % AGES] = published_ns as i64 - stamp_ns as i64;
        self.count += 1;
        if self.count <= AIM_EVERY || self.count.is_multiple_of(AIM_EVERY) {
            let n = self.count.min(AGES);
            let mut ages = *self.ages;
            self.aim = Some(*ages[..n].select_nth_unstable(n * AIM.0 / AIM.1).1);
        }
        let Some(aim) = self.aim_ns() else { return 0 };
        // the grid point wanted: the plant's tick + the aimed-at age + the margin
        let p = period_ns.max(1) as i64;
        let error = (stamp_ns as i64 + aim + self.margin_ns - next_ns as i64).rem_euclid(p);
        let error = if error > p / 2 { error - p } else { error };
        let most = self.step_ns.min(p / 4);
        error.clamp(-most, most)
    }
}

fn run<R: Robot>(cli: &Cli, s: &R::Scenario) -> Result<(), StageError> {
    let controller = R::controller(s)?;
    let mut node = StageNode::open(StageId::Controller, &cli.stage)?;
    let lines_rx = open::<LinesSample>(node.node(), node.run())?.receiver()?;
    let state_rx = open::<StateSample>(node.node(), node.run())?.receiver()?;
    let command_tx = open::<CommandSample>(node.node(), node.run())?.sender()?;

    let period_ns = period_ns::<R>(s);
    let waitset = waitset()?;
    // The WaitSet needs an attachment; the ticks come from the ticker.
    let _beat = waitset
        .attach_interval(node.heartbeat_period())
        .map_err(|e| StageError::waitset("attach the heartbeat")(&e))?;
    let mut ticker = Ticker::new(now_ns() + period_ns, period_ns);
    let mut lock = PhaseLock::new(cli.phase_step_us * 1000, cli.tick_margin_us * 1000);
    let mut phased = false;
    let bounds = R::settings(s).supervision;
    let ms_ns = |ms: f64| (ms.max(0.0) * 1e6) as u64;
    let max_lines_age = cli.max_lines_age_ms.map_or(bounds.max_lines_age_ns(), ms_ns);
    let max_state_age = cli.max_state_age_ms.map_or(bounds.max_state_age_ns(), ms_ns);
    eprintln!("{NAME}: ready (run {}, pid {}, {} law)", cli.stage.run, std::process::id(), controller.law());

    let mut lines: Option<Newest<robots::Lines<R>>> = None;
    let mut state: Option<Newest<robots::State<R>>> = None;
    let mut sequence = cli.stage.first_sequence;
    loop {
        let (flow, missed) = ticker.wait(&waitset, |_| ())?;
        if flow == Flow::Stop {
            return Ok(());
        }
        for _ in 0..missed {
            node.missed_deadline();
        }
        // the samples first, then the tick's time: a sample published between
        // the two would otherwise look stamped in the future (and be lost)
        let new_lines = lines_rx.take_newest()?.map(|sample| *sample.payload());
        let new_state = state_rx.take_newest()?.map(|sample| *sample.payload());
        let now = now_ns();
        if let Some(w) = new_lines {
            let ok = R::decode_lines(&w).is_ok_and(|l| accept(&mut lines, l, w.sequence, w.estimate_end_ns, now));
            if !ok {
                node.rejected();
            } else if phased {
                ticker.shift(lock.step(w.state_stamp_ns, w.estimate_end_ns, ticker.next_ns(), period_ns));
            }
        }
        if let Some(w) = new_state {
            let ok = R::decode_state(&w).is_ok_and(|st| accept(&mut state, st, w.sequence, w.stamp_ns, now));
            if !ok {
                node.rejected();
            }
        }
        if let (false, Some(st)) = (phased, &state) {
            // The plant's ticks are on its own absolute schedule: lock onto it once.
            ticker.rephase(R::state_stamp_ns(&st.value) + cli.tick_offset_us * 1000, now_ns());
            phased = true;
        }
        let fresh = |stamp: u64, limit: u64| ns_since(now, stamp).is_some_and(|age| age <= limit);
        // (command, computed by the law, held for want of fresh inputs)
        let (command, computed, held) = match (&lines, &state) {
            (Some(l), Some(st)) if fresh(l.stamp_ns, max_lines_age) && fresh(st.stamp_ns, max_state_age) => {
                match controller.step(&st.value, &l.value) {
                    Some(step) => (step.command, true, false),
                    None => (R::zero_command(R::lines_stamp_ns(&l.value)), false, false),
                }
            }
            (Some(l), _) => (R::zero_command(R::lines_stamp_ns(&l.value)), false, true),
            (None, Some(st)) => (R::zero_command(R::state_stamp_ns(&st.value)), false, true),
            (None, None) => (R::zero_command(0), false, true),
        };
        if held {
            node.held();
        }
        let issued = now_ns();
        command_tx.send(R::encode_command(&command, sequence, issued.max(R::command_stamp_ns(&command))))?;
        sequence += 1;
        if computed {
            node.worked(issued.saturating_sub(now));
        }
        node.beat_if_due(issued)?;
    }
}

#[cfg(test)]
mod tests {
    use super::{PhaseLock, AGES};

    #[test]
    fn the_ticks_move_to_the_aimed_at_age_after_the_plant_s_grid() {
        let (p, step) = (1_000_000u64, 4_000u64);
        let mut lock = PhaseLock::new(step, 50_000);
        // plant ticks at k ms; lines published 2.3 ms after their state;
        // the controller's next tick at 10.9 ms: the wanted phase is 0.35 ms
        // after the plant's, the nearer way 0.45 ms later (0.55 earlier)
        assert_eq!(lock.step(7_000_000, 9_300_000, 10_900_000, p), 4_000);
        assert_eq!(lock.aim_ns(), Some(2_300_000));
        // a tick at 10.2 ms is 0.15 ms early: later; at 10.6, 0.25 ms late: earlier
        assert_eq!(lock.step(8_000_000, 10_300_000, 10_200_000, p), 4_000);
        assert_eq!(lock.step(8_000_000, 10_300_000, 10_600_000, p), -4_000);
        // close to the wanted phase: moves the remainder only
        assert_eq!(lock.step(8_000_000, 10_300_000, 10_349_000, p), 1_000);
        // the aim from the last samples: a slow first frame (a shader
        // compiled) is outvoted at once, and forgotten after AGES samples
        let mut lock = PhaseLock::new(step, 0);
        lock.step(0, 15_000_000, 0, p);
        lock.step(0, 2_400_000, 0, p);
        lock.step(0, 2_600_000, 0, p);
        assert_eq!(lock.aim_ns(), Some(2_600_000));
        for _ in 0..AGES {
            lock.step(0, 2_500_000, 0, p);
        }
        assert_eq!(lock.aim_ns(), Some(2_500_000));
        // later, recomputed every AIM_EVERY samples
        for _ in 0..AGES {
            lock.step(0, 3_000_000, 0, p);
        }
        assert_eq!(lock.aim_ns(), Some(3_000_000));
        // a step of 0 keeps the phase
        let mut fixed = PhaseLock::new(0, 50_000);
        assert_eq!(fixed.step(7_000_000, 9_300_000, 10_900_000, p), 0);
        // never more than a quarter period
        let mut fast = PhaseLock::new(800_000, 0);
        assert_eq!(fast.step(0, 500_000, 800_000, p), -250_000);
    }
}
