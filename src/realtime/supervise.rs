//! The supervisor's run: set-up, the state machine fed by the recorder's
//! events (starting → running → stopping, or recovering and running
//! again), fault detection, restarts, shutdown and teardown.
//!
//! Fault detection, on every recorder tick (5 ms): a stage process that
//! exited (`waitpid`) or is stopped (SIGSTOP, read in `/proc`), a running
//! stage that has sent neither output nor heartbeat for the hang timeout,
//! and, four times a second, a node of the run that iceoryx2 lists as
//! dead. On a fault the supervisor's heartbeat orders the plant to hold at
//! once; with restarts left the stage is restarted (see `restart`), else
//! the run ends.

use std::path::Path;
use std::time::Duration;

use messages::{Heartbeat, Run, RunName};
use processes::os::{now_ns, Condition};
use processes::recorder::{dead_nodes, Beacon, Ended, Event, Flow, Raw, Recorder};
use robots::Robot;

use super::faults::{self, travel_on_stale_lines, Fault, FaultKind};
use super::latency::{FreshnessReport, LatencySection, LatencyStats, StageHealth};
use super::output::{self, Row};
use super::spawn::{find_binaries, log_path, stage_args, ProcessSet};
use super::{policy_of, SchedulingReport};
use super::{PlantStop, RealtimeError, RealtimeOptions, RealtimeOutput, StageName, Status, STAGES};
use robots::OutputError;

use crate::record::RunRecorder;

mod hang;
mod restart;
mod status;

const TICK: Duration = Duration::from_millis(5);
const BEACON_PERIOD_NS: u64 = 20_000_000;
const NODE_CHECK_PERIOD_NS: u64 = 250_000_000;
/// A state with every joint slower than this counts as holding still (rad/s).
const STOPPED_RAD_S: f64 = 1e-9;

/// Runs `s` through the process set with `options`; see [`super::run_realtime`].
pub fn run_realtime_with<R: Robot>(
    s: &R::Scenario,
    out: &Path,
    options: &RealtimeOptions,
    progress: impl FnMut(&Status),
) -> Result<RealtimeOutput, RealtimeError> {
    let controller = R::controller(s)?;
    std::fs::create_dir_all(out).map_err(|source| OutputError::Io { path: out.to_path_buf(), source })?;
    let scenario_path = crate::files::write_effective_scenario::<R>(out, s)?;
    run_any::<R, _>(s, &scenario_path, out, options, progress, |recorded, stop_reason, run| {
        let interrupted = recorded.ended == Ended::Signal;
        let mut out_run =
            output::finish::<R>(s, &controller, &recorded.rows, recorded.go_ns, recorded.section, stop_reason, run);
        out_run.interrupted = interrupted;
        output::write::<R>(out, &out_run, &crate::files::run_title::<R>(s, "realtime"))?;
        if let (Some(rec), Some(r)) = (recorded.recording, &options.record) {
            // the summary as written, attached
            let json = std::fs::read(out.join("summary.json")).unwrap_or_default();
            let end_ns = recorded.rows.last().map_or(0, |row| row.stamp_ns);
            rec.finish(end_ns, &json)
                .map_err(|e| OutputError::Json { path: r.path.clone().unwrap_or_default(), message: e.to_string() })?;
        }
        Ok(out_run)
    })
}

/// Set-up, supervision and teardown of a run of either robot; `report`
/// turns what was recorded into the outputs and writes them (a failed run
/// still writes what it recorded up to the failure).
fn run_any<R: Robot, T>(
    s: &R::Scenario,
    scenario_path: &Path,
    out: &Path,
    options: &RealtimeOptions,
    mut progress: impl FnMut(&Status),
    report: impl FnOnce(Recorded<R>, Option<String>, &Run) -> Result<T, OutputError>,
) -> Result<T, RealtimeError> {
    let binaries = find_binaries(options.bin_dir.as_deref())?;
    // what runs whose supervisor died left behind goes first
    for line in super::clean_stale_runs()? {
        eprintln!("{line}");
    }
    std::fs::create_dir_all(out).map_err(|source| OutputError::Io { path: out.to_path_buf(), source })?;
    let name = match &options.run_name {
        Some(n) => RunName::new(n)?,
        None => RunName::unique("rt")?,
    };
    let run = Run::new(name)?;
    let result = supervise::<R>(s, scenario_path, out, options, &run, &binaries, &mut progress);
    // Every process is reaped and the recorder's node dropped by now.
    let teardown = run.teardown();
    let mut recorded = result?;
    teardown?;
    let stop_reason = match (&recorded.failure, recorded.ended) {
        (Some(e), _) => Some(e.to_string()),
        (None, Ended::Signal) => Some("interrupted (SIGINT/SIGTERM)".to_string()),
        (None, Ended::Stopped) => None,
    };
    let failure = recorded.failure.take();
    let written = report(recorded, stop_reason, &run);
    match (failure, written) {
        // the failure is the run's error; what could be written of it is
        (Some(e), written) => {
            if let Err(w) = written {
                eprintln!("warning: {w}");
            }
            Err(e)
        }
        (None, written) => Ok(written?),
    }
}

/// What the recorder collected, and the failure that ended the run, if one did.
struct Recorded<R: Robot> {
    rows: Vec<Row<R>>,
    go_ns: u64,
    section: LatencySection,
    ended: Ended,
    failure: Option<RealtimeError>,
    recording: Option<RunRecorder<R>>,
}

fn supervise<R: Robot>(
    s: &R::Scenario,
    scenario_path: &Path,
    out: &Path,
    options: &RealtimeOptions,
    run: &Run,
    binaries: &[std::path::PathBuf; 4],
    progress: &mut dyn FnMut(&Status),
) -> Result<Recorded<R>, RealtimeError> {
    let mut procs = ProcessSet::default();
    let rendered = R::settings(s).noise == kinematics::NoiseModel::Rendered;
    let mut recorder = Recorder::<R>::open(run, rendered)?;
    // its node made the run's root and node counter: other users keep out
    run.restrict_access()?;
    let launch = restart::Launch::new(binaries, stage_args(scenario_path, run.name().as_str()), options, out);
    for stage in STAGES {
        launch.start(&mut procs, stage, &[])?;
    }
    let mut recording = match &options.record {
        Some(r) => Some(r.create::<R>(s, "realtime")?),
        None => None,
    };
    let mut sup = Supervision::<R>::new(s, options, run, &mut procs, &launch, progress);
    sup.live = Some(output::LiveTrajectory::create(s, out)?);
    let mut tap = |raw: Raw<'_>| {
        if let Some(rec) = recording.as_mut() {
            let now = now_ns();
            rec.received(now, raw, |w| {
                let state = R::decode_state(w).ok()?;
                Some(crate::lockstep::tick_sample::<R>(s, now as f64 * 1e-9, &state, None, None, None, false))
            });
        }
    };
    let ended = recorder.record(TICK, &mut tap, |beacon, event| sup.on_event(beacon, event));
    let outcome = sup.outcome.take();
    let interrupted = sup.interrupted;
    let (rows, go_ns, health, rejected) = (std::mem::take(&mut sup.rows), sup.go_ns, sup.health(), sup.rejected);
    let (fault_log, restarts_used) = (std::mem::take(&mut sup.faults), sup.restarts_used);
    let stats = sup.stats;
    let scheduling = sup.scheduling.take();
    let (stalls, longest_stall_ns) = (sup.hang.stalls, sup.hang.longest_stall_ns);
    procs.shutdown(options.shutdown_timeout);
    drop(recorder);
    let ended = if interrupted { Ended::Signal } else { ended? };
    let failure = match outcome {
        Some(Outcome::Failed { stage, reason, plant }) => {
            Some(RealtimeError::StageFailed { stage, reason, plant, log: log_path(out, stage) })
        }
        Some(Outcome::StartupTimeout { waiting }) => Some(RealtimeError::StartupTimeout {
            waiting,
            waited_s: options.startup_timeout.as_secs_f64(),
            logs: out.to_path_buf(),
        }),
        Some(Outcome::Finished) | None => None,
    };
    let mut placement = options.placement.to_string();
    if let Some(p) = options.fifo_priority {
        placement += &format!("; plant, estimator and controller SCHED_FIFO {p}");
    }
    if options.camera_idle {
        placement += "; camera SCHED_IDLE";
    } else if options.camera_nice != 0 {
        placement += &format!("; camera nice {}", options.camera_nice);
    }
    let bounds = supervision_bounds::<R>(s, options);
    let travel_rows: Vec<faults::TravelRow> = rows
        .iter()
        .map(|r| (r.stamp_ns, R::joints(&r.state).0, r.lines.as_ref().map(|l| R::lines_stamp_ns(l))))
        .collect();
    let travel = travel_on_stale_lines(travel_rows.iter().copied(), bounds.max_lines_age_ns());
    let mut freshness = FreshnessReport::new(&bounds, &health, travel, restarts_used);
    (freshness.stalls, freshness.longest_stall_ms) = (stalls, longest_stall_ns as f64 * 1e-6);
    let still_ns: Vec<u64> = rows
        .iter()
        .filter(|r| R::joints(&r.state).1.iter().all(|v| v.abs() <= STOPPED_RAD_S))
        .map(|r| r.stamp_ns)
        .collect();
    let fault_reports =
        faults::reports(&fault_log, &travel_rows, &still_ns, go_ns.unwrap_or(0), bounds.max_lines_age_ns());
    let mut section = LatencySection::new(&stats, placement, health, rejected, freshness, fault_reports);
    section.scheduling = scheduling;
    Ok(Recorded { rows, go_ns: go_ns.unwrap_or(0), section, ended, failure, recording })
}

/// The scenario's `[supervision]` bounds, with the command line's restarts.
fn supervision_bounds<R: Robot>(s: &R::Scenario, options: &RealtimeOptions) -> robots::Supervision {
    let mut bounds = R::settings(s).supervision;
    if let Some(n) = options.restarts {
        bounds.restarts = n;
    }
    bounds
}

enum Outcome {
    Finished,
    Failed { stage: StageName, reason: String, plant: PlantStop },
    StartupTimeout { waiting: String },
}

/// Why a stage whose heartbeat carries `source_id` is refused.
fn stale_binary(pid: u32, source_id: u64) -> String {
    format!(
        "its binary (pid {pid}) was built from other sources than this supervisor (source id {source_id:016x}, \
         the supervisor's {:016x}): rebuild the process set with `cargo build --release --workspace`",
        processes::SOURCE_ID
    )
}

struct Supervision<'a, R: Robot> {
    s: &'a R::Scenario,
    options: &'a RealtimeOptions,
    bounds: robots::Supervision,
    run: &'a Run,
    procs: &'a mut ProcessSet,
    launch: &'a restart::Launch,
    progress: &'a mut dyn FnMut(&Status),
    start_ns: u64,
    go_ns: Option<u64>,
    /// Set when a stage failed for good: (when, which, why).
    failing: Option<(u64, StageName, String)>,
    /// The stage being restarted.
    recovering: Option<restart::Recovery>,
    outcome: Option<Outcome>,
    /// Per stage: the newest heartbeat of its current process.
    beats: [Option<Heartbeat>; 4],
    at_go: [Option<Heartbeat>; 4],
    /// Per stage: the counts of the processes restarts replaced.
    carried: [StageHealth; 4],
    /// Per stage: when its newest output or heartbeat arrived.
    life_ns: [u64; 4],
    /// Per stage: the sequence number of its newest output.
    out_seq: [u64; 4],
    faults: Vec<Fault>,
    restarts_used: u32,
    /// Time spent recovering: the run's end moves by it.
    outage_ns: u64,
    /// The beacon is to go out with the next event (a hold order, or the end of one).
    beacon_due: bool,
    rows: Vec<Row<R>>,
    command: Option<robots::Command<R>>,
    lines: Option<robots::Lines<R>>,
    last_state: Option<(u64, robots::State<R>)>,
    stats: LatencyStats,
    rejected: u64,
    last_beacon_ns: u64,
    last_node_check_ns: u64,
    last_status: (u64, u64, u64),
    commands_seen: u64,
    frames_seen: u64,
    interrupted: bool,
    /// `trajectory.csv` as the run goes (`None` once writing it failed).
    live: Option<output::LiveTrajectory<R>>,
    /// What each stage got, read when the motion started.
    scheduling: Option<SchedulingReport>,
    hang: hang::HangWatch,
}

impl<'a, R: Robot> Supervision<'a, R> {
    fn new(
        s: &'a R::Scenario,
        options: &'a RealtimeOptions,
        run: &'a Run,
        procs: &'a mut ProcessSet,
        launch: &'a restart::Launch,
        progress: &'a mut dyn FnMut(&Status),
    ) -> Self {
        let start_ns = now_ns();
        let settings = R::settings(s);
        let period_ns = settings.period_ns();
        let capacity = (settings.duration_s / settings.period_s * 1.5) as usize + 1000;
        Self {
            s,
            options,
            bounds: supervision_bounds::<R>(s, options),
            run,
            procs,
            launch,
            progress,
            start_ns,
            go_ns: None,
            failing: None,
            recovering: None,
            outcome: None,
            beats: [None; 4],
            at_go: [None; 4],
            carried: [StageHealth::default(); 4],
            life_ns: [start_ns; 4],
            out_seq: [0; 4],
            faults: Vec::new(),
            restarts_used: 0,
            outage_ns: 0,
            beacon_due: false,
            rows: Vec::with_capacity(capacity),
            command: None,
            lines: None,
            last_state: None,
            stats: LatencyStats::new(period_ns),
            rejected: 0,
            last_beacon_ns: 0,
            last_node_check_ns: start_ns,
            last_status: (start_ns, 0, 0),
            commands_seen: 0,
            frames_seen: 0,
            interrupted: false,
            live: None,
            scheduling: None,
            hang: hang::HangWatch::new(period_ns, supervision_bounds::<R>(s, options).hang_timeout_ns()),
        }
    }

    fn running(&self) -> bool {
        self.go_ns.is_some() && self.failing.is_none()
    }

    /// `stage`'s output or heartbeat arrived now.
    fn alive(&mut self, stage: StageName, sequence: Option<u64>) {
        let i = stage.index();
        self.life_ns[i] = now_ns();
        if let Some(seq) = sequence {
            self.out_seq[i] = self.out_seq[i].max(seq);
        }
    }

    fn on_event(&mut self, beacon: &mut Beacon, event: Event<R>) -> Flow {
        let flow = self.handle(beacon, event);
        if std::mem::take(&mut self.beacon_due) {
            self.send_beacon(beacon, now_ns());
        }
        flow
    }

    fn handle(&mut self, beacon: &mut Beacon, event: Event<R>) -> Flow {
        match event {
            Event::State { sequence, state } => {
                self.alive(StageName::Plant, Some(sequence));
                let now = now_ns();
                self.hang.state(now);
                // a hang is looked for at every state (1 kHz), not only on the tick
                let watching = self.go_ns.is_some() && self.failing.is_none() && self.recovering.is_none();
                if watching && self.watch_hangs(beacon, now) == Some(Flow::Stop) {
                    return Flow::Stop;
                }
                return self.on_state(sequence, state);
            }
            Event::Camera(t) => {
                self.alive(StageName::Camera, Some(t.sequence));
                self.hang.frame(now_ns());
                self.frames_seen += 1;
                if self.running() {
                    self.stats.camera(t);
                }
            }
            Event::Lines { lines, start_ns, end_ns, sequence } => {
                self.alive(StageName::Estimator, Some(sequence));
                self.hang.lines();
                if self.running() {
                    self.stats.lines(R::lines_stamp_ns(&lines), start_ns, end_ns);
                }
                self.lines = Some(lines);
            }
            Event::Command { sequence, command, issued_ns } => {
                self.alive(StageName::Controller, Some(sequence));
                self.commands_seen += 1;
                if self.running() {
                    self.stats.command(sequence, R::command_stamp_ns(&command), issued_ns);
                }
                self.command = Some(command);
            }
            Event::Heartbeat(h) => {
                // a replaced process's last heartbeats are not the stage's
                if let Some(stage) = StageName::of(h.stage).filter(|&st| self.procs.pid(st) == Some(h.pid)) {
                    if h.source_id != processes::SOURCE_ID {
                        let reason = stale_binary(h.pid, h.source_id);
                        return self.fault(beacon, now_ns(), stage, FaultKind::StaleBinary, reason);
                    }
                    self.alive(stage, None);
                    self.beats[stage.index()] = Some(h);
                }
            }
            Event::Rejected { .. } => self.rejected += 1,
            Event::Tick { now_ns } => return self.on_tick(beacon, now_ns),
        }
        Flow::Continue
    }

    fn on_state(&mut self, sequence: u64, state: robots::State<R>) -> Flow {
        if self.last_state.is_some_and(|(seq, _)| sequence <= seq) {
            self.rejected += 1;
            return Flow::Continue;
        }
        self.last_state = Some((sequence, state));
        let stamp_ns = R::state_stamp_ns(&state);
        if self.running() {
            self.stats.state(sequence, stamp_ns);
        }
        if self.go_ns.is_some_and(|go| stamp_ns >= go) {
            if self.rows.len() < self.rows.capacity() {
                self.rows.push(Row { stamp_ns, state, command: self.command, lines: self.lines });
            }
            if let Some((since, stage, _)) = &self.failing {
                let still = R::joints(&state).1.iter().all(|v| v.abs() <= STOPPED_RAD_S);
                if stamp_ns >= *since && still {
                    let after_ms = stamp_ns.saturating_sub(*since) as f64 * 1e-6;
                    return self.fail_done(*stage, PlantStop::Observed { after_ms });
                }
            }
        }
        Flow::Continue
    }

    /// Ends a failed run with what became of the plant.
    fn fail_done(&mut self, stage: StageName, plant: PlantStop) -> Flow {
        let reason = self.failing.take().map_or_else(String::new, |(_, _, r)| r);
        self.outcome = Some(Outcome::Failed { stage, reason, plant });
        Flow::Stop
    }

    /// `stage` failed (`kind`, `reason`): the plant is ordered to hold;
    /// the stage is restarted while restarts are left and none is under
    /// way, else the run fails.
    fn fault(&mut self, beacon: &mut Beacon, now: u64, stage: StageName, kind: FaultKind, reason: String) -> Flow {
        if self.failing.is_some() || self.outcome.is_some() {
            return Flow::Continue;
        }
        let restart = kind.restartable()
            && self.go_ns.is_some()
            && self.recovering.is_none()
            && self.restarts_used < self.bounds.restarts;
        let last_life_ns = self.life_ns[stage.index()];
        // the instant it was seen (the tick began a little before); a hang
        // is dated from when the stage went over its bound and the robot
        // was held, before its silence was confirmed
        let detected_ns = if kind == FaultKind::Hung { now } else { now.max(now_ns()) };
        let fault = Fault {
            stage,
            kind,
            reason: reason.clone(),
            detected_ns,
            last_life_ns,
            restarted: restart,
            recovered_ns: None,
        };
        self.faults.push(fault);
        if restart {
            // the hold order first: the restart waits for the old process's teardown
            let fault = self.faults.len() - 1;
            self.recovering = Some(restart::Recovery { stage, since_ns: now, pid: 0, fault });
            self.send_beacon(beacon, now);
            return self.restart(now, stage);
        }
        let reason = match self.recovering.take() {
            Some(r) if r.stage != stage => format!("{reason}, while the {} was being restarted", r.stage),
            Some(_) => format!("{reason}, after its restart"),
            None => reason,
        };
        // its hold order goes out at the end of this event (`beacon_due`)
        self.fail(now, stage, reason)
    }

    fn fail(&mut self, now: u64, stage: StageName, reason: String) -> Flow {
        if self.failing.is_some() || self.outcome.is_some() {
            return Flow::Continue;
        }
        self.beacon_due = true;
        self.recovering = None;
        self.failing = Some((now, stage, reason));
        if self.go_ns.is_none() {
            return self.fail_done(stage, PlantStop::NeverMoved);
        }
        if stage == StageName::Plant {
            return self.fail_done(stage, PlantStop::PlantDead);
        }
        Flow::Continue
    }

    fn on_tick(&mut self, beacon: &mut Beacon, now: u64) -> Flow {
        if let (Some(live), Some(go)) = (self.live.as_mut(), self.go_ns) {
            if let Err(e) = live.append(self.s, &self.rows, go, now) {
                eprintln!("warning: trajectory.csv is no longer written as the run goes: {e}");
                self.live = None;
            }
        }
        // Ctrl-C reaches the stages too (one process group): their exits are
        // then the interrupt's doing, not failures.
        if processes::os::termination_requested() {
            self.interrupted = true;
            return Flow::Stop;
        }
        if let Some((stage, status)) = self.procs.exited() {
            if let Some((_, failed, _)) = &self.failing {
                if stage == StageName::Plant {
                    let failed = *failed;
                    return self.fail_done(failed, PlantStop::PlantDead);
                }
            }
            let reason = format!("its process exited ({status})");
            if self.fault(beacon, now, stage, FaultKind::Exited, reason) == Flow::Stop {
                return Flow::Stop;
            }
        }
        if self.failing.is_none() {
            let unwell = self.procs.unwell().filter(|(_, c)| self.options.watch_stops || *c != Condition::Stopped);
            if let Some((stage, condition)) = unwell {
                let (kind, reason) = match condition {
                    Condition::Stopped => (FaultKind::Stopped, "its process is stopped (SIGSTOP)"),
                    _ => (FaultKind::Exited, "its process is exiting (killed or crashed)"),
                };
                if self.fault(beacon, now, stage, kind, reason.to_string()) == Flow::Stop {
                    return Flow::Stop;
                }
            }
        }
        if let Some((since, stage, _)) = &self.failing {
            if now.saturating_sub(*since) > self.options.stop_timeout.as_nanos() as u64 {
                let stage = *stage;
                return self.fail_done(stage, PlantStop::NotObserved);
            }
            self.beacon_if_due(beacon, now);
            self.report(now);
            return Flow::Continue;
        }
        if self.recovering.is_some() {
            let flow = self.recovery_tick(now);
            self.beacon_if_due(beacon, now);
            self.report(now);
            return flow;
        }
        match self.go_ns {
            None => {
                let ready = self.beats.map(|b| b.is_some_and(|b| b.cycles > 0));
                if ready.iter().all(|&r| r) {
                    self.go_ns = Some(now);
                    self.scheduling = Some(SchedulingReport::of(STAGES.map(|s| self.procs.pid(s).and_then(policy_of))));
                    self.at_go = self.beats;
                    self.life_ns = [now; 4];
                    self.hang.restarted();
                    self.send_beacon(beacon, now);
                } else if now.saturating_sub(self.start_ns) > self.options.startup_timeout.as_nanos() as u64 {
                    let waiting: Vec<&str> =
                        STAGES.iter().zip(&ready).filter(|(_, r)| !**r).map(|(s, _)| s.as_str()).collect();
                    self.outcome = Some(Outcome::StartupTimeout { waiting: waiting.join(", ") });
                    return Flow::Stop;
                }
            }
            Some(go) => {
                self.beacon_if_due(beacon, now);
                if let Some(flow) = self.check_stages(beacon, now) {
                    return flow;
                }
                if now.saturating_sub(go).saturating_sub(self.outage_ns) as f64 * 1e-9 >= R::settings(self.s).duration_s
                {
                    self.outcome = Some(Outcome::Finished);
                    return Flow::Stop;
                }
            }
        }
        self.report(now);
        Flow::Continue
    }

    /// A running stage silent for the hang timeout, or listed dead.
    fn check_stages(&mut self, beacon: &mut Beacon, now: u64) -> Option<Flow> {
        if let Some(flow) = self.watch_hangs(beacon, now) {
            return Some(flow);
        }
        if now.saturating_sub(self.last_node_check_ns) >= NODE_CHECK_PERIOD_NS {
            self.last_node_check_ns = now;
            if let Ok(dead) = dead_nodes(self.run) {
                if let Some((stage, d)) = dead.iter().find_map(|d| StageName::from_node(&d.name).map(|s| (s, d))) {
                    let reason = format!("iceoryx2 lists its node (pid {}) as dead", d.pid);
                    return Some(self.fault(beacon, now, stage, FaultKind::ListedDead, reason));
                }
            }
        }
        None
    }

    fn beacon_if_due(&mut self, beacon: &mut Beacon, now: u64) {
        if now.saturating_sub(self.last_beacon_ns) >= BEACON_PERIOD_NS {
            self.send_beacon(beacon, now);
        }
    }

    /// The supervisor's heartbeat: it lets the plant move while the run is
    /// running and orders it to hold while a stage has failed or is being
    /// restarted.
    fn send_beacon(&mut self, beacon: &mut Beacon, now: u64) {
        let hold = self.failing.is_some() || self.recovering.is_some() || self.outcome.is_some() || self.hang.suspect();
        // A beacon that cannot be sent only makes the plant hold: safe.
        let _ = beacon.send(now, hold);
        self.last_beacon_ns = now;
    }
}
