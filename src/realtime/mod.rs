//! Real-time mode: the scenario through the four stage processes
//! (`legservo-plant`, `-camera`, `-estimator`, `-controller`, from the
//! `processes` crate) on wall-clock time, supervised from this process.
//! Every robot uses the same processes, services and supervision;
//! [`run_realtime`] is generic over the robot and writes the summary and
//! trajectory its lockstep run would.
//!
//! [`run_realtime`] gives the run its own iceoryx2 world (`messages::Run`,
//! a unique name), opens the recorder (which creates every service), starts
//! the four processes, waits until each has reported work in a heartbeat,
//! then starts its own heartbeat: only while that is fresh does the plant
//! move. It records states, camera stamps, lines, commands and heartbeats
//! as a passive subscriber, reports a live [`Status`], and stops after
//! `run.duration_s` or on Ctrl-C. A stage that exits, stops sending
//! heartbeats or is listed dead by iceoryx2 ends the run: the supervisor
//! falls silent (the plant holds), waits to see the plant stopped, and
//! returns [`RealtimeError::StageFailed`] naming the stage. Every path ends
//! with all four processes reaped and the run's files removed.
//!
//! [`bench_latency`] measures the same loop against lockstep and raw
//! iceoryx2 hops.
//!
//! This module knows processes, stamps and summaries. It does not know
//! iceoryx2: only `messages` and `processes` do.

mod bench;
mod faults;
mod inject;
mod latency;
mod output;
mod sched;
mod soak;
mod spawn;
mod supervise;

use std::path::{Path, PathBuf};
use std::time::Duration;

use messages::StageId;
use robots::Robot;

pub use bench::{bench_latency, bench_latency_with, BenchOptions, LatencyReport};
pub use faults::{FaultKind, FaultReport};
pub use inject::{
    bench_faults, run_with_fault, FaultBenchReport, FaultCampaign, FaultCase, FaultTimes, Injected, Moments, Spread,
};
pub use latency::{HealthByStage, LatencySection, Pct, StageHealth, StageLatencies};
pub use output::RealtimeOutput;
pub use soak::{rss_kb, soak, SoakMinute, SoakReport};
pub use spawn::{find_binaries, BINARIES, BIN_DIR_ENV};
pub use supervise::run_realtime_with;

/// How far past the newest sequence number the supervisor saw a restarted
/// stage's output starts (its predecessor's samples still queued for a
/// receiver are far fewer: the largest buffer holds 256).
const RESTART_SEQUENCE_GAP: u64 = 4096;

/// A stage process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StageName {
    Plant,
    Camera,
    Estimator,
    Controller,
}

/// The four stages, in the order of the loop.
pub const STAGES: [StageName; 4] = [StageName::Plant, StageName::Camera, StageName::Estimator, StageName::Controller];

impl StageName {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Camera => "camera",
            Self::Estimator => "estimator",
            Self::Controller => "controller",
        }
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }

    pub(crate) fn of(id: StageId) -> Option<Self> {
        match id {
            StageId::Plant => Some(Self::Plant),
            StageId::Camera => Some(Self::Camera),
            StageId::Estimator => Some(Self::Estimator),
            StageId::Controller => Some(Self::Controller),
            StageId::Supervisor => None,
        }
    }

    pub(crate) fn from_node(name: &str) -> Option<Self> {
        STAGES.into_iter().find(|s| s.as_str() == name)
    }
}

impl std::fmt::Display for StageName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where the stage processes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Wherever the scheduler puts them.
    Free,
    /// All four on one CPU (`taskset -c N`): every wake-up stays on that CPU.
    SameCpu(u32),
    /// Plant, camera, estimator, controller on these CPUs.
    PerStage([u32; 4]),
}

impl std::fmt::Display for Placement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Free => f.write_str("free (scheduler's choice)"),
            Self::SameCpu(c) => write!(f, "all stages on CPU {c}"),
            Self::PerStage([p, c, e, k]) => write!(f, "plant CPU {p}, camera {c}, estimator {e}, controller {k}"),
        }
    }
}

pub use sched::{fifo_priority, policy_of, Policy, SchedulingReport, DEFAULT_FIFO_PRIORITY, REALTIME_HINT};

/// How a real-time run is started and watched.
#[derive(Debug, Clone)]
pub struct RealtimeOptions {
    /// The run's name (lowercase letters and digits, ≤ 20); default: a unique one.
    pub run_name: Option<String>,
    pub placement: Placement,
    /// Niceness of the camera process (0: as the others). A renderer on
    /// llvmpipe fills every CPU with its threads; niced, it yields to the
    /// 1 kHz plant and controller, which need little CPU but need it on time.
    /// Default 0: with SCHED_FIFO the loop stages preempt it anyway (niced,
    /// it also yields to the supervisor and everything else: in 7
    /// alternated pairs of `bench latency --camera-nice 0` / `10` its frames
    /// took 0.1–0.5 ms less at p50 at nice 0, every time); without, it runs
    /// under SCHED_IDLE (`camera_idle`), where niceness does not count.
    pub camera_nice: i32,
    /// Run the camera under SCHED_IDLE (`chrt -i 0`, allowed to any user):
    /// a loop stage under SCHED_OTHER that wakes then preempts it at once,
    /// where a niced renderer would keep the CPU to the end of its time
    /// slice. Default: where the loop stages have no SCHED_FIFO.
    pub camera_idle: bool,
    /// Run the plant, the estimator and the controller under SCHED_FIFO at
    /// this priority (`chrt -f`; needs CAP_SYS_NICE). Their 1 kHz ticks and
    /// the estimator's short work on each frame then no longer queue behind
    /// other work on the CPU (the renderer's threads above all). Default:
    /// [`fifo_priority`] (root, CAP_SYS_NICE or an rtprio limit), else off.
    pub fifo_priority: Option<u8>,
    /// Where the stage binaries are; default: see [`find_binaries`].
    pub bin_dir: Option<PathBuf>,
    /// How long all four may take to report work after starting.
    pub startup_timeout: Duration,
    /// Restarts of failed stages allowed in the run (`--restart`); `None`:
    /// the scenario's `supervision.restarts`.
    pub restarts: Option<u32>,
    /// How long a failed run waits to see the plant stopped.
    pub stop_timeout: Duration,
    /// How long stages get to exit after SIGTERM before SIGKILL.
    pub shutdown_timeout: Duration,
    /// Period of the [`Status`] callback.
    pub status_period: Duration,
    /// Record every sample the supervisor receives into an MCAP file.
    pub record: Option<crate::record::Record>,
    /// See a stopped stage (SIGSTOP) in `/proc` at once. Off, a stop is
    /// seen as a hang is, by the stage's silence (`bench faults
    /// --by-silence` times that).
    pub watch_stops: bool,
}

impl Default for RealtimeOptions {
    fn default() -> Self {
        let fifo_priority = fifo_priority();
        Self {
            run_name: None,
            placement: Placement::Free,
            camera_nice: 0,
            camera_idle: fifo_priority.is_none(),
            fifo_priority,
            bin_dir: None,
            startup_timeout: Duration::from_secs(60),
            restarts: None,
            stop_timeout: Duration::from_secs(2),
            shutdown_timeout: Duration::from_secs(3),
            status_period: Duration::from_millis(250),
            record: None,
            watch_stops: true,
        }
    }
}

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Waiting for the stages' first work (`ready` of 4 so far).
    Starting {
        ready: usize,
    },
    Running,
    /// A stage failed and is being restarted; the plant holds.
    Recovering {
        stage: StageName,
    },
    /// A stage failed or the run ended: waiting for the plant to hold.
    Stopping,
}

/// The live status line of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub phase: Phase,
    /// Since the motion started (s).
    pub t_s: f64,
    pub duration_s: f64,
    /// True end-effector position error now (m).
    pub error_m: f64,
    /// Commands and frames per second over the last status period.
    pub control_rate_hz: f64,
    pub frame_rate_hz: f64,
    /// End-to-end latency so far (µs).
    pub e2e_p50_us: Option<f64>,
    pub e2e_p99_us: Option<f64>,
    pub rejected: u64,
    /// Each stage's process now (`STAGES` order), where it has one.
    pub pids: [Option<u32>; 4],
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.0}"));
        match self.phase {
            Phase::Starting { ready } => write!(f, "starting: {ready}/4 stages ready"),
            Phase::Recovering { stage } => {
                write!(f, "t {:5.2} s  holding: restarting the {stage}  error {:.3e} m", self.t_s, self.error_m)
            }
            Phase::Running | Phase::Stopping => write!(
                f,
                "{}t {:5.2}/{:.2} s  error {:.3e} m  control {:4.0} Hz  frames {:4.0} Hz  e2e p50 {} µs p99 {} µs{}",
                if self.phase == Phase::Stopping { "stopping  " } else { "" },
                self.t_s,
                self.duration_s,
                self.error_m,
                self.control_rate_hz,
                self.frame_rate_hz,
                us(self.e2e_p50_us),
                us(self.e2e_p99_us),
                if self.rejected > 0 { format!("  rejected {}", self.rejected) } else { String::new() }
            ),
        }
    }
}

/// What became of the plant after a stage failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantStop {
    /// A state with zero joint velocity arrived this long after the failure was noticed.
    Observed { after_ms: f64 },
    /// The plant process itself is gone: nothing moves.
    PlantDead,
    /// The failure came before the motion was started.
    NeverMoved,
    /// No stopped state arrived within the stop timeout.
    NotObserved,
}

impl std::fmt::Display for PlantStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Observed { after_ms } => write!(f, "the plant held still {after_ms:.0} ms later"),
            Self::PlantDead => f.write_str("the plant process is gone"),
            Self::NeverMoved => f.write_str("the plant had not started moving"),
            Self::NotObserved => f.write_str("the plant was NOT seen holding still"),
        }
    }
}

/// Why a real-time run failed.
#[derive(Debug, thiserror::Error)]
pub enum RealtimeError {
    #[error(transparent)]
    Scenario(#[from] scenario::ScenarioError),
    #[error("the soak cannot set its target: {reason}")]
    Soak { reason: String },
    #[error("the fault benchmark: {reason}")]
    Bench { reason: String },
    #[error("cannot build the supervisor's model: {0}")]
    Setup(#[from] robots::BuildError),
    #[error("cannot find this executable: {source}")]
    CurrentExe { source: std::io::Error },
    #[error(
        "stage binary {binary} not found in {dir}: build the process set with `cargo build --release --workspace` \
         (or set {env} to its directory)",
        env = BIN_DIR_ENV
    )]
    MissingBinary { binary: &'static str, dir: PathBuf },
    #[error("cannot start the {stage} process: {source}")]
    Spawn { stage: &'static str, source: std::io::Error },
    #[error("run set-up or teardown: {0}")]
    Run(#[from] messages::RunError),
    #[error("supervisor's recorder: {0}")]
    Recorder(#[from] processes::recorder::RecorderError),
    #[error("stage {stage} failed: {reason}; {plant} (log: {log})")]
    StageFailed { stage: StageName, reason: String, plant: PlantStop, log: PathBuf },
    #[error("stage(s) {waiting} did not report ready within {waited_s:.0} s (logs in {logs})")]
    StartupTimeout { waiting: String, waited_s: f64, logs: PathBuf },
    #[error("cannot write the results: {0}")]
    Output(#[from] robots::OutputError),
    #[error(transparent)]
    Record(#[from] recording::RecordError),
}

impl RealtimeError {
    /// 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_) => 2,
            _ => 1,
        }
    }
}

/// How long a run's files must have stood unchanged before a run whose
/// processes are gone counts as stale (a run being started has its first
/// live node within milliseconds of its first file).
pub const STALE_AFTER: Duration = Duration::from_secs(2);

/// Removes what earlier runs whose supervisor died left behind (their
/// shared-memory files and root folders); a run with a live process is left
/// alone. Returns a line per run removed.
pub fn clean_stale_runs() -> Result<Vec<String>, RealtimeError> {
    let mut lines = Vec::new();
    for (name, result) in messages::clean_stale_runs(STALE_AFTER)? {
        match result {
            Ok(r) => lines.push(format!(
                "removed run {}: {} dead node(s), {} shared-memory file(s){}",
                name.as_str(),
                r.dead_nodes_cleaned,
                r.shm_files_removed,
                if r.root_removed { ", its root folder" } else { "" }
            )),
            Err(messages::RunError::NodesAlive { .. }) => {} // in use
            Err(e) => lines.push(format!("left run {}: {e}", name.as_str())),
        }
    }
    Ok(lines)
}

/// Runs `s` (a validated scenario, the command line's overrides applied)
/// through the process set with the default options; writes the effective
/// `scenario.toml` the stages read, `summary.json` (mode `realtime`, with a
/// `latency` section), `trajectory.csv`, `error.png` and one log per stage
/// into `out`.
pub fn run_realtime<R: Robot>(
    s: &R::Scenario,
    out: &Path,
    progress: impl FnMut(&Status),
) -> Result<RealtimeOutput, RealtimeError> {
    run_realtime_with::<R>(s, out, &RealtimeOptions::default(), progress)
}
