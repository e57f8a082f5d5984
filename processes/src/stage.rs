//! What every stage process shares: its command line, its start-up (the
//! run's scenario file, the robot it names, node, heartbeat port), its heartbeat
//! bookkeeping, the WaitSet wait, and its exit codes.
//!
//! A stage never polls: it sleeps in a `WaitSet` (an interval, a
//! notification, or both). SIGTERM and SIGINT reach it through iceoryx2's
//! signal handling as a WaitSet result, and the stage returns from its loop
//! and exits 0. A stage whose supervisor is gone (it was re-parented) exits
//! with an error at its next heartbeat: no stage outlives its run.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use crate::os::{check_clock, ClockError, ParentWatch};
use clap::Args;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use messages::services::{open, Sender};
use messages::{Heartbeat, HeartbeatSample, Ipc, Run, RunName, StageId};
use robots::{BuildError, Robot};

/// The command line every stage takes.
#[derive(Debug, Clone, Args)]
pub struct StageArgs {
    /// Scenario file (TOML): the run's effective scenario, as the
    /// supervisor wrote it after its command line's overrides.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Run name (lowercase ASCII letters and digits): which iceoryx2 world to join.
    #[arg(long)]
    pub run: String,
    /// Heartbeat period (ms).
    #[arg(long, default_value_t = 50)]
    pub heartbeat_ms: u64,
    /// The sequence number of this stage's first output sample. A stage
    /// restarted in a run starts past its predecessor's last one, so that
    /// every receiver takes its samples as new.
    #[arg(long, default_value_t = 0)]
    pub first_sequence: u64,
}

/// A stage's work for one robot type (the registry picks it from the
/// scenario's `robot` key; everything after is monomorphised for it).
pub trait StageMain {
    fn run<R: Robot>(&self, scenario: R::Scenario) -> Result<(), StageError>;
}

impl StageArgs {
    /// Loads the scenario file (whichever robot its `robot` key names,
    /// validated) and runs `stage` for that robot.
    pub fn run<M: StageMain>(&self, stage: &M) -> Result<(), StageError> {
        let (kind, text) = robots::registry::read(&self.scenario)?;
        robots::with_robot!(kind, R => stage.run::<R>(R::parse(&text, &self.scenario)?))
    }
}

/// The control period of a scenario (ns).
pub fn period_ns<R: Robot>(s: &R::Scenario) -> u64 {
    R::settings(s).period_ns()
}

/// Why a stage process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    #[error(transparent)]
    Scenario(#[from] scenario::ScenarioError),
    #[error("cannot build the stage: {0}")]
    Build(#[from] BuildError),
    #[error(transparent)]
    Run(#[from] messages::RunError),
    #[error(transparent)]
    Service(#[from] messages::ServiceError),
    #[error(transparent)]
    Port(#[from] messages::PortError),
    #[error("WaitSet: cannot {what}: {reason}")]
    WaitSet { what: &'static str, reason: String },
    #[error(transparent)]
    Clock(#[from] ClockError),
    #[error("the supervisor (pid {parent}) is gone; stopping")]
    Orphaned { parent: u32 },
    #[error("{what}: {message}")]
    Stage { what: &'static str, message: String },
}

impl StageError {
    /// 2 for bad input (scenario, arguments), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_) | Self::Run(messages::RunError::BadName { .. }) => 2,
            _ => 1,
        }
    }

    pub fn waitset(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> Self {
        move |e| Self::WaitSet { what, reason: e.to_string() }
    }
}

/// Runs a stage's `body` and turns its result into the process's exit code
/// (errors on stderr, prefixed with the binary's name).
pub fn exit_with(binary: &str, result: Result<(), StageError>) -> ExitCode {
    match result {
        Ok(()) => {
            eprintln!("{binary}: stopped");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{binary}: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// A stage's place in the run: its node, its heartbeat, its counters.
pub struct StageNode {
    // Ports first: they drop before the node.
    heartbeat_tx: Sender<HeartbeatSample>,
    beat: Heartbeat,
    period_ns: u64,
    next_beat_ns: u64,
    parent: ParentWatch,
    node: Node<Ipc>,
    run: Run,
}

impl StageNode {
    /// Joins the run as `stage` (node named after it) and opens the heartbeat topic.
    pub fn open(stage: StageId, args: &StageArgs) -> Result<Self, StageError> {
        let start_ns = check_clock()?;
        let run = Run::new(RunName::new(&args.run)?)?;
        let node = run.node(stage_name(stage))?;
        let heartbeat_tx = open::<HeartbeatSample>(&node, &run)?.sender()?;
        let beat = Heartbeat {
            stage,
            pid: std::process::id(),
            sequence: 0,
            stamp_ns: start_ns,
            cycles: 0,
            last_work_ns: 0,
            max_work_ns: 0,
            missed_deadlines: 0,
            rejected_samples: 0,
            held_ticks: 0,
            source_id: crate::SOURCE_ID,
            hold: false,
        };
        let period_ns = args.heartbeat_ms.max(1) * 1_000_000;
        Ok(Self { heartbeat_tx, beat, period_ns, next_beat_ns: 0, parent: ParentWatch::new(), node, run })
    }

    pub fn node(&self) -> &Node<Ipc> {
        &self.node
    }

    pub fn run(&self) -> &Run {
        &self.run
    }

    /// Heartbeat period, for an interval attachment.
    pub fn heartbeat_period(&self) -> Duration {
        Duration::from_nanos(self.period_ns)
    }

    /// One work cycle done in `work_ns`.
    pub fn worked(&mut self, work_ns: u64) {
        self.beat.cycles += 1;
        self.beat.last_work_ns = work_ns;
        self.beat.max_work_ns = self.beat.max_work_ns.max(work_ns);
    }

    pub fn missed_deadline(&mut self) {
        self.beat.missed_deadlines += 1;
    }

    /// A received sample failed decoding or a plausibility check.
    pub fn rejected(&mut self) {
        self.beat.rejected_samples += 1;
    }

    /// This tick held the robot still for want of a fresh input.
    pub fn held(&mut self) {
        self.beat.held_ticks += 1;
    }

    pub fn cycles(&self) -> u64 {
        self.beat.cycles
    }

    /// The pid of the process that started this stage: its supervisor.
    pub fn supervisor_pid(&self) -> u32 {
        self.parent.pid()
    }

    /// Sends the heartbeat when due (the first one at once); fails when the supervisor is gone.
    pub fn beat_if_due(&mut self, now_ns: u64) -> Result<(), StageError> {
        if now_ns < self.next_beat_ns {
            return Ok(());
        }
        if let Some(parent) = self.parent.lost() {
            return Err(StageError::Orphaned { parent });
        }
        self.beat.stamp_ns = now_ns;
        self.beat.max_work_ns = self.beat.max_work_ns.max(self.beat.last_work_ns);
        self.heartbeat_tx.send(HeartbeatSample::from(&self.beat))?;
        self.beat.sequence += 1;
        self.beat.max_work_ns = 0;
        self.next_beat_ns = now_ns + self.period_ns;
        Ok(())
    }
}

/// The supervisor's order in heartbeat `h` as `(stamp_ns, hold)`, if it is
/// one to take: a supervisor heartbeat sent by `supervisor_pid` (the process
/// that started this stage; another sender of supervisor heartbeats is an
/// impostor) and stamped no later than `latest_ns`.
pub fn supervisor_order(h: &Heartbeat, supervisor_pid: u32, latest_ns: u64) -> Option<(u64, bool)> {
    (h.stage == StageId::Supervisor && h.pid == supervisor_pid && h.stamp_ns <= latest_ns)
        .then_some((h.stamp_ns, h.hold))
}

/// The node name of a stage (also how a supervisor finds it in node listings).
pub fn stage_name(stage: StageId) -> &'static str {
    match stage {
        StageId::Plant => "plant",
        StageId::Camera => "camera",
        StageId::Estimator => "estimator",
        StageId::Controller => "controller",
        StageId::Supervisor => "supervisor",
    }
}

/// A WaitSet that reports SIGTERM/SIGINT.
pub fn waitset() -> Result<WaitSet<Ipc>, StageError> {
    WaitSetBuilder::new().create::<Ipc>().map_err(|e| StageError::waitset("create a WaitSet")(&e))
}

/// Whether to go on after a wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// SIGTERM or SIGINT: leave the loop and exit cleanly.
    Stop,
}

/// Sleeps until an attachment fires (or `timeout`), calling `on` for each
/// attachment that did.
pub fn wait(
    waitset: &WaitSet<Ipc>,
    timeout: Duration,
    mut on: impl FnMut(WaitSetAttachmentId<Ipc>),
) -> Result<Flow, StageError> {
    let result = waitset
        .wait_and_process_once_with_timeout(
            |id| {
                on(id);
                CallbackProgression::Continue
            },
            timeout,
        )
        .map_err(|e| StageError::waitset("wait")(&e))?;
    Ok(match result {
        WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt => Flow::Stop,
        WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => Flow::Continue,
    })
}

/// The longest a stage sleeps without any attachment firing (its intervals fire sooner).
pub const MAX_SLEEP: Duration = Duration::from_millis(100);

/// `a − b` in ns, `None` when `b` is after `a` (clock order broken: untrusted stamp).
pub fn ns_since(a: u64, b: u64) -> Option<u64> {
    a.checked_sub(b)
}

/// A fixed-rate tick on an absolute schedule (`first + k · period` of the
/// shared clock), slept in the WaitSet.
///
/// Why not `WaitSet::attach_interval`: iceoryx2 0.10 waits in `epoll`,
/// whose timeout has 1 ms resolution and is rounded up, so a 1 ms interval
/// wakes a little after each deadline and drops a tick whenever the lateness
/// has added up to a period (measured here: period jitter p50 94 µs and
/// p90 145 µs with a 1 ms interval; 3 µs and 20 µs with this ticker).
/// Here the WaitSet sleeps while more than two milliseconds are left (any
/// notification or signal still wakes it), a `nanosleep` takes the rest,
/// and a non-blocking WaitSet pass collects what arrived meanwhile (SIGTERM
/// included). No polling: the thread sleeps until each tick.
#[derive(Debug, Clone, Copy)]
pub struct Ticker {
    period_ns: u64,
    next_ns: u64,
}

impl Ticker {
    pub fn new(first_ns: u64, period_ns: u64) -> Self {
        Self { period_ns: period_ns.max(1), next_ns: first_ns }
    }

    /// Moves the schedule onto `anchor_ns + k · period`, the next such tick after now.
    pub fn rephase(&mut self, anchor_ns: u64, now_ns: u64) {
        let p = self.period_ns;
        self.next_ns = if anchor_ns > now_ns { anchor_ns } else { anchor_ns + (now_ns - anchor_ns) / p * p + p };
    }

    /// When the next tick is due.
    pub fn next_ns(&self) -> u64 {
        self.next_ns
    }

    /// Moves the next tick (and every later one) by `delta_ns`.
    pub fn shift(&mut self, delta_ns: i64) {
        self.next_ns = self.next_ns.saturating_add_signed(delta_ns);
    }

    /// Sleeps until the next tick. Returns the flow and how many deadlines
    /// were missed: the tick came more than half a period late, and every
    /// tick skipped because an earlier one overran.
    pub fn wait(
        &mut self,
        waitset: &WaitSet<Ipc>,
        mut on: impl FnMut(WaitSetAttachmentId<Ipc>),
    ) -> Result<(Flow, u64), StageError> {
        const EPOLL_RESOLUTION_NS: u64 = 1_000_000;
        loop {
            let now = crate::os::now_ns();
            let Some(left) = self.next_ns.checked_sub(now).filter(|&l| l > 0) else { break };
            if left > 2 * EPOLL_RESOLUTION_NS {
                if wait(waitset, Duration::from_nanos(left - EPOLL_RESOLUTION_NS), &mut on)? == Flow::Stop {
                    return Ok((Flow::Stop, 0));
                }
            } else {
                std::thread::sleep(Duration::from_nanos(left));
            }
        }
        let flow = wait(waitset, Duration::ZERO, &mut on)?;
        let now = crate::os::now_ns();
        let late = now.saturating_sub(self.next_ns);
        let mut missed = u64::from(late > self.period_ns / 2);
        self.next_ns += self.period_ns;
        if self.next_ns <= now {
            let skipped = (now - self.next_ns) / self.period_ns + 1;
            missed += skipped;
            self.next_ns += skipped * self.period_ns;
        }
        Ok((flow, missed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rephase_puts_the_next_tick_on_the_anchor_grid_after_now() {
        let mut t = Ticker::new(0, 1_000);
        t.rephase(10_300, 5_000);
        assert_eq!(t.next_ns, 10_300, "an anchor in the future is the next tick");
        t.rephase(10_300, 12_050);
        assert_eq!(t.next_ns, 12_300);
        t.rephase(10_300, 12_300);
        assert_eq!(t.next_ns, 13_300, "a tick at exactly now is past");
    }

    #[test]
    fn only_the_supervisor_s_own_heartbeats_are_orders() {
        let beat = Heartbeat {
            stage: StageId::Supervisor,
            pid: 100,
            sequence: 1,
            stamp_ns: 5_000,
            cycles: 0,
            last_work_ns: 0,
            max_work_ns: 0,
            missed_deadlines: 0,
            rejected_samples: 0,
            held_ticks: 0,
            source_id: 0,
            hold: true,
        };
        assert_eq!(supervisor_order(&beat, 100, 6_000), Some((5_000, true)));
        assert_eq!(supervisor_order(&beat, 101, 6_000), None, "another process's supervisor heartbeat");
        assert_eq!(supervisor_order(&beat, 100, 4_000), None, "stamped in the future");
        let stage = Heartbeat { stage: StageId::Camera, ..beat };
        assert_eq!(supervisor_order(&stage, 100, 6_000), None, "a stage's heartbeat");
    }

    #[test]
    fn stage_names_are_the_node_names() {
        let names = [StageId::Plant, StageId::Camera, StageId::Estimator, StageId::Controller].map(stage_name);
        assert_eq!(names, ["plant", "camera", "estimator", "controller"]);
    }
}
