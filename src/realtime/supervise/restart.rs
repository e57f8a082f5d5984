//! Starting a stage's process, and starting it again after a fault.
//!
//! A restart, while the plant is ordered to hold: the old process is killed
//! (it may be stopped or hung) and reaped, iceoryx2's resources of its dead
//! node are removed (its ports' places in the services are then free), and
//! the stage's binary starts again with its output's sequence numbers past
//! the old one's, so that every receiver takes its samples as new. A
//! restarted plant starts at the newest state the supervisor received (as
//! a real robot's driver reads its encoders); a restarted estimator takes
//! up tracking from the newest lines. The stage has recovered once its
//! heartbeat reports work; the robot is then let move again and the run's
//! end moves by the time the recovery took.

use std::path::{Path, PathBuf};

use robots::Robot;

use super::super::spawn::{cpus, log_path, ProcessSet, Scheduling};
use super::super::{RealtimeError, RealtimeOptions, StageName, RESTART_SEQUENCE_GAP};
use super::{Flow, Supervision};

/// What starts each stage: its binary, the common arguments, its
/// scheduling, its log.
pub(super) struct Launch {
    binaries: [PathBuf; 4],
    args: Vec<String>,
    how: [Scheduling; 4],
    out: PathBuf,
}

impl Launch {
    pub fn new(binaries: &[PathBuf; 4], args: Vec<String>, options: &RealtimeOptions, out: &Path) -> Self {
        let cpus = cpus(&options.placement);
        let how = super::super::STAGES.map(|stage| {
            // the loop's own stages; the camera (a renderer that may fill every CPU) is not
            let in_loop = stage != StageName::Camera;
            Scheduling {
                cpu: cpus[stage.index()],
                fifo: options.fifo_priority.filter(|_| in_loop),
                idle: !in_loop && options.camera_idle,
                nice: if stage == StageName::Camera { options.camera_nice } else { 0 },
            }
        });
        Self { binaries: binaries.clone(), args, how, out: out.to_path_buf() }
    }

    /// Starts `stage`'s process with the common arguments and `extra`.
    pub fn start(&self, procs: &mut ProcessSet, stage: StageName, extra: &[String]) -> Result<u32, RealtimeError> {
        let i = stage.index();
        let mut args = self.args.clone();
        args.extend_from_slice(extra);
        procs.spawn(stage, &self.binaries[i], &args, self.how[i], &log_path(&self.out, stage))
    }

    /// Where a restarted stage's starting point is written.
    fn resume_path(&self, stage: StageName) -> PathBuf {
        self.out.join(format!("{}-resume.bin", stage.as_str()))
    }
}

/// A stage being restarted.
#[derive(Debug, Clone, Copy)]
pub(super) struct Recovery {
    pub stage: StageName,
    pub since_ns: u64,
    pub pid: u32,
    /// Its fault in the run's list.
    pub fault: usize,
}

impl<R: Robot> Supervision<'_, R> {
    /// Restarts `stage`, which failed at `now` (its fault is the last one,
    /// `recovering` names it).
    pub(super) fn restart(&mut self, now: u64, stage: StageName) -> Flow {
        let i = stage.index();
        self.restarts_used += 1;
        self.procs.kill(stage);
        self.carried[i] = self.stage_health(stage);
        (self.beats[i], self.at_go[i]) = (None, None);
        if let Err(e) = self.run.remove_dead_nodes() {
            return self.fail(now, stage, format!("its node could not be cleaned up for a restart: {e}"));
        }
        let mut extra = vec!["--first-sequence".to_string(), (self.out_seq[i] + RESTART_SEQUENCE_GAP).to_string()];
        match self.resume_point(stage) {
            Ok(Some(path)) => extra.extend(["--resume".to_string(), path.display().to_string()]),
            Ok(None) => {}
            Err(reason) => return self.fail(now, stage, reason),
        }
        match self.launch.start(self.procs, stage, &extra) {
            Ok(pid) => {
                if let Some(r) = self.recovering.as_mut() {
                    r.pid = pid;
                }
                Flow::Continue
            }
            Err(e) => self.fail(now, stage, format!("its restart failed: {e}")),
        }
    }

    /// The file a restarted plant or estimator starts from: the newest
    /// state or lines received, as their wire bytes.
    fn resume_point(&self, stage: StageName) -> Result<Option<PathBuf>, String> {
        let bytes = match stage {
            StageName::Plant => {
                self.last_state.map(|(seq, st)| messages::to_bytes(&R::encode_state(&st, seq)).to_vec())
            }
            StageName::Estimator => self.lines.map(|l| {
                let seq = self.out_seq[StageName::Estimator.index()];
                messages::to_bytes(&R::encode_lines(&l, seq, 0, 0)).to_vec()
            }),
            StageName::Camera | StageName::Controller => None,
        };
        let Some(bytes) = bytes else { return Ok(None) };
        let path = self.launch.resume_path(stage);
        std::fs::write(&path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(Some(path))
    }

    /// While a stage is being restarted: recovered once the new process
    /// reports work; failed when it does not within the start-up timeout.
    pub(super) fn recovery_tick(&mut self, now: u64) -> Flow {
        let Some(r) = self.recovering else { return Flow::Continue };
        let working = self.beats[r.stage.index()].is_some_and(|b| b.pid == r.pid && b.cycles > 0);
        if working {
            self.recovering = None;
            // read at its start: no longer needed
            let _ = std::fs::remove_file(self.launch.resume_path(r.stage));
            if let Some(f) = self.faults.get_mut(r.fault) {
                f.recovered_ns = Some(now);
            }
            self.outage_ns += now.saturating_sub(r.since_ns);
            // silence counts again from now: the others waited on this one
            self.life_ns = [now; 4];
            self.hang.restarted();
            self.beacon_due = true; // the next beacon lets the plant move
            return Flow::Continue;
        }
        let waited = now.saturating_sub(r.since_ns);
        if waited > self.options.startup_timeout.as_nanos() as u64 {
            let reason = format!("it did not report work within {:.0} s of its restart", waited as f64 * 1e-9);
            return self.fail(now, r.stage, reason);
        }
        Flow::Continue
    }
}
