//! What the supervisor tells while a run goes: the live status line and
//! each stage's counts since the motion started, over every process the
//! stage had.

use messages::Heartbeat;
use robots::Robot;

use super::super::latency::{HealthByStage, StageHealth};
use super::super::{Phase, StageName, Status};
use super::Supervision;

impl<R: Robot> Supervision<'_, R> {
    /// Calls the status callback once per status period.
    pub(super) fn report(&mut self, now: u64) {
        let (t0, commands0, frames0) = self.last_status;
        let dt = now.saturating_sub(t0) as f64 * 1e-9;
        if dt < self.options.status_period.as_secs_f64() {
            return;
        }
        let ready = self.beats.iter().filter(|b| b.is_some_and(|b| b.cycles > 0)).count();
        let phase = match (self.go_ns, &self.failing, &self.recovering) {
            (None, None, _) => Phase::Starting { ready },
            (_, Some(_), _) => Phase::Stopping,
            (Some(_), None, Some(r)) => Phase::Recovering { stage: r.stage },
            (Some(_), None, None) => Phase::Running,
        };
        let error_m = self.last_state.map_or(f64::NAN, |(_, st)| R::truth(self.s, &st).error_m);
        let status = Status {
            phase,
            t_s: self.go_ns.map_or(0.0, |go| now.saturating_sub(go) as f64 * 1e-9),
            duration_s: R::settings(self.s).duration_s + self.outage_ns as f64 * 1e-9,
            error_m,
            control_rate_hz: (self.commands_seen - commands0) as f64 / dt,
            frame_rate_hz: (self.frames_seen - frames0) as f64 / dt,
            e2e_p50_us: self.stats.end_to_end.quantile_ns(0.5).map(|n| n as f64 * 1e-3),
            e2e_p99_us: self.stats.end_to_end.quantile_ns(0.99).map(|n| n as f64 * 1e-3),
            rejected: self.rejected + self.beats.iter().flatten().map(|b| b.rejected_samples).sum::<u64>(),
            pids: super::super::STAGES.map(|stage| self.procs.pid(stage)),
        };
        self.last_status = (now, self.commands_seen, self.frames_seen);
        (self.progress)(&status);
    }

    /// One stage's counts since the motion started, over every process it had.
    pub(super) fn stage_health(&self, stage: StageName) -> StageHealth {
        let i = stage.index();
        let carried = self.carried[i];
        let (Some(b), base) = (self.beats[i], self.at_go[i]) else { return carried };
        let base = |f: fn(&Heartbeat) -> u64| base.as_ref().map_or(0, f);
        StageHealth {
            cycles: carried.cycles + b.cycles.saturating_sub(base(|h| h.cycles)),
            missed_deadlines: carried.missed_deadlines
                + b.missed_deadlines.saturating_sub(base(|h| h.missed_deadlines)),
            rejected_samples: carried.rejected_samples
                + b.rejected_samples.saturating_sub(base(|h| h.rejected_samples)),
            held_ticks: carried.held_ticks + b.held_ticks.saturating_sub(base(|h| h.held_ticks)),
            max_work_us: carried.max_work_us.max(b.max_work_ns as f64 * 1e-3),
        }
    }

    /// Each stage's counts since the motion started.
    pub(super) fn health(&self) -> HealthByStage {
        HealthByStage {
            plant: self.stage_health(StageName::Plant),
            camera: self.stage_health(StageName::Camera),
            estimator: self.stage_health(StageName::Estimator),
            controller: self.stage_health(StageName::Controller),
        }
    }
}
