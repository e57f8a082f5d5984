//! A hung stage, seen from its own period: the plant and the controller
//! tick at the control rate, so a few periods without a sample or a
//! heartbeat is a hang; the camera and the estimator work when their input
//! comes, so they hang when an input has waited several frame periods
//! without their output (a camera with no state to draw, or an estimator
//! with no frame to read, is idle, not hung). The frame period is measured
//! as the run goes (the median of the last frame intervals; the bound is
//! never under 10 ms), and each bound is capped by
//! `supervision.hang_timeout_ms` (the only bound until enough frames have
//! come).
//!
//! A stage over its bound is *suspect*: the supervisor holds the robot at
//! once. This machine's own stalls reach tens of ms (a bare 1 ms loop under
//! SCHED_FIFO has gaps of 15–79 ms), so a suspect that shows life again
//! within [`CONFIRM_NS`] more was stalled, not hung: the hold is lifted and
//! the stall counted. Only one still silent then has hung (a fault, dated
//! from when it was first suspected).

use processes::recorder::{Beacon, Flow};
use robots::Robot;

use super::super::StageName;

/// Control periods without output after which the plant or the controller has hung.
pub const LOOP_PERIODS: u64 = 12;
/// Frame periods an input may wait for the camera's or the estimator's output.
pub const FRAME_PERIODS: u64 = 4;
/// How much longer than its bound a suspect stage may stay silent before it
/// has hung (capped by `hang_timeout_ms`).
pub const CONFIRM_NS: u64 = 150_000_000;
/// Frame intervals the period is the median of; it is trusted from a quarter of them.
const INTERVALS: usize = 32;
/// The camera's and the estimator's bound is never below this (ns): a
/// renderer's frame on a shared machine may take several times its median
/// now and then (the five-bar's p99 is twice its p50), and a fast scene's
/// four periods would be a few ms.
pub const FRAME_FLOOR_NS: u64 = 10_000_000;

#[derive(Debug, Clone)]
pub(super) struct HangWatch {
    loop_bound_ns: u64,
    cap_ns: u64,
    /// Since when a state has waited for the camera, a frame for the estimator.
    camera_input_ns: Option<u64>,
    estimator_input_ns: Option<u64>,
    last_frame_ns: Option<u64>,
    intervals: [u64; INTERVALS],
    seen: usize,
    /// The median of `intervals`, updated with each frame (the checks run
    /// at every state: 1 kHz).
    period_ns: Option<u64>,
    /// The stage over its bound: when, and why.
    suspect: Option<(StageName, u64, String)>,
    /// Stalls (suspects that came back) and the longest (ns).
    pub stalls: u64,
    pub longest_stall_ns: u64,
}

/// What the watch says at a check.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Verdict {
    Fine,
    /// A stage went over its bound just now: hold the robot.
    Suspect(StageName),
    /// The suspect showed life again: lift the hold.
    Stalled(StageName),
    /// The suspect stayed silent: it has hung since `since_ns`.
    Hung {
        stage: StageName,
        since_ns: u64,
        reason: String,
    },
}

impl HangWatch {
    /// For a control period of `period_ns` and the scenario's `cap_ns`.
    pub fn new(period_ns: u64, cap_ns: u64) -> Self {
        Self {
            loop_bound_ns: (LOOP_PERIODS * period_ns).min(cap_ns),
            cap_ns,
            camera_input_ns: None,
            estimator_input_ns: None,
            last_frame_ns: None,
            intervals: [0; INTERVALS],
            seen: 0,
            period_ns: None,
            suspect: None,
            stalls: 0,
            longest_stall_ns: 0,
        }
    }

    /// Whether a stage is suspect now (the robot is to be held).
    pub fn suspect(&self) -> bool {
        self.suspect.is_some()
    }

    /// The check at `now`, given when each stage last showed life.
    pub fn check(&mut self, now: u64, life_ns: &[u64; 4]) -> Verdict {
        if let Some((stage, since, reason)) = self.suspect.clone() {
            if life_ns[stage_index(stage)] > since {
                self.suspect = None;
                self.stalls += 1;
                self.longest_stall_ns = self.longest_stall_ns.max(life_ns[stage_index(stage)] - since);
                return Verdict::Stalled(stage);
            }
            let bound = self.bounds()[stage_index(stage)];
            let confirm = CONFIRM_NS.min(self.cap_ns.saturating_sub(bound));
            if now.saturating_sub(since) > confirm {
                self.suspect = None;
                let reason = format!("{reason}, and silent {:.0} ms more", now.saturating_sub(since) as f64 * 1e-6);
                return Verdict::Hung { stage, since_ns: since, reason };
            }
            return Verdict::Fine;
        }
        match self.hung(now, life_ns) {
            Some((stage, reason)) => {
                self.suspect = Some((stage, now, reason));
                Verdict::Suspect(stage)
            }
            None => Verdict::Fine,
        }
    }

    /// A plant state came: the camera has something to draw.
    pub fn state(&mut self, now: u64) {
        self.camera_input_ns.get_or_insert(now);
    }

    /// A frame (or exact edges) came: the camera's output, the estimator's input.
    pub fn frame(&mut self, now: u64) {
        self.camera_input_ns = None;
        self.estimator_input_ns.get_or_insert(now);
        if let Some(last) = self.last_frame_ns.replace(now) {
            self.intervals[self.seen % INTERVALS] = now.saturating_sub(last);
            self.seen += 1;
            let n = self.seen.min(INTERVALS);
            self.period_ns = (n >= INTERVALS / 4).then(|| {
                let mut sorted = self.intervals;
                sorted[..n].sort_unstable();
                sorted[n / 2]
            });
        }
    }

    /// Lines came: the estimator's output.
    pub fn lines(&mut self) {
        self.estimator_input_ns = None;
    }

    /// After a restart: the inputs waiting are the old processes' affair,
    /// and the gap is no frame interval.
    pub fn restarted(&mut self) {
        self.suspect = None;
        self.camera_input_ns = None;
        self.estimator_input_ns = None;
        self.last_frame_ns = None;
    }

    /// The median of the last frame intervals, once there are enough.
    pub fn frame_period_ns(&self) -> Option<u64> {
        self.period_ns
    }

    /// Each stage's bound (ns), `STAGES` order.
    pub fn bounds(&self) -> [u64; 4] {
        let frames =
            self.frame_period_ns().map_or(self.cap_ns, |p| (FRAME_PERIODS * p).max(FRAME_FLOOR_NS).min(self.cap_ns));
        [self.loop_bound_ns, frames, frames, self.loop_bound_ns]
    }

    /// The first stage that has hung at `now`, given when each last showed
    /// life (an output or a heartbeat), with the reason.
    pub fn hung(&self, now: u64, life_ns: &[u64; 4]) -> Option<(StageName, String)> {
        let [loop_bound, frames, ..] = self.bounds();
        let ms = |ns: u64| ns as f64 * 1e-6;
        for (stage, i) in [(StageName::Plant, 0), (StageName::Controller, 3)] {
            let silent = now.saturating_sub(life_ns[i]);
            if silent > loop_bound {
                let why = format!(
                    "neither output nor heartbeat for {:.1} ms (bound {:.1} ms; hung)",
                    ms(silent),
                    ms(loop_bound)
                );
                return Some((stage, why));
            }
        }
        for (stage, waiting, i, what) in [
            (StageName::Camera, self.camera_input_ns, 1, "a state"),
            (StageName::Estimator, self.estimator_input_ns, 2, "a frame"),
        ] {
            let waited = waiting.map_or(0, |t| now.saturating_sub(t));
            let silent = now.saturating_sub(life_ns[i]);
            if waited > frames && silent > frames {
                let period = self.frame_period_ns().map_or(String::from("frame period not measured yet"), |p| {
                    format!("{FRAME_PERIODS} frame periods of {:.1} ms", ms(p))
                });
                let why = format!(
                    "{what} has waited {:.1} ms for its output ({period}: {:.1} ms; hung)",
                    ms(waited),
                    ms(frames)
                );
                return Some((stage, why));
            }
        }
        None
    }
}

impl<R: Robot> super::Supervision<'_, R> {
    /// The hang watch's check: hold the robot for a suspect, lift the hold
    /// for a stall, a fault for a hang; `Some` where the run's flow changes.
    pub(super) fn watch_hangs(&mut self, beacon: &mut Beacon, now: u64) -> Option<Flow> {
        match self.hang.check(now, &self.life_ns) {
            Verdict::Fine => None,
            Verdict::Suspect(_) | Verdict::Stalled(_) => {
                self.send_beacon(beacon, now);
                None
            }
            Verdict::Hung { stage, since_ns, reason } => {
                Some(self.fault(beacon, since_ns, stage, super::FaultKind::Hung, reason))
            }
        }
    }
}

fn stage_index(stage: StageName) -> usize {
    match stage {
        StageName::Plant => 0,
        StageName::Camera => 1,
        StageName::Estimator => 2,
        StageName::Controller => 3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// A camera at `frame_ms` a frame for a while, the estimator 0.2 ms behind it.
    fn running(frame_ms: u64) -> (HangWatch, u64, [u64; 4]) {
        let mut w = HangWatch::new(MS, 1000 * MS);
        let mut t = 0;
        for _ in 0..40 {
            for _ in 0..frame_ms {
                t += MS;
                w.state(t);
            }
            w.frame(t);
            w.lines();
        }
        (w, t, [t; 4])
    }

    #[test]
    fn the_bounds_follow_the_control_and_the_frame_periods() {
        let fresh = HangWatch::new(MS, 1000 * MS);
        assert_eq!(fresh.bounds(), [12 * MS, 1000 * MS, 1000 * MS, 12 * MS], "before frames: the cap");
        let (w, ..) = running(4);
        assert_eq!(w.frame_period_ns(), Some(4 * MS));
        assert_eq!(w.bounds(), [12 * MS, 16 * MS, 16 * MS, 12 * MS]);
        // fast frames: the floor
        assert_eq!(running(1).0.bounds(), [12 * MS, 10 * MS, 10 * MS, 12 * MS]);
        // the cap bounds every one
        assert_eq!(HangWatch::new(MS, 3 * MS).bounds(), [3 * MS; 4]);
    }

    #[test]
    fn a_silent_loop_stage_and_a_camera_that_keeps_a_state_waiting_are_hung() {
        let (mut w, t, mut life) = running(4);
        assert_eq!(w.hung(t + 12 * MS, &life), None, "twelve quiet ticks: not yet");
        assert_eq!(w.hung(t + 13 * MS, &life).map(|h| h.0), Some(StageName::Plant));
        // the plant and controller alive; a state waits for the camera
        w.state(t + MS);
        for k in 1..=25 {
            life[0] = t + k * MS;
            life[3] = t + k * MS;
        }
        assert_eq!(w.hung(t + 17 * MS, &life), None, "16 ms: not over 4 frame periods");
        let (stage, why) = w.hung(t + 18 * MS, &life).expect("hung");
        assert_eq!(stage, StageName::Camera, "{why}");
        assert!(why.contains("4 frame periods of 4.0 ms"), "{why}");
    }

    #[test]
    fn an_idle_camera_or_estimator_is_not_hung() {
        let (w, t, mut life) = running(4);
        // no state since the last frame (the plant restarting): the camera is idle
        life[0] = t + 100 * MS;
        life[3] = t + 100 * MS;
        assert_eq!(w.hung(t + 100 * MS, &life), None);
        // a frame waits for the estimator
        let mut w = w;
        w.frame(t + 101 * MS);
        let stage = w.hung(t + 118 * MS, &[t + 118 * MS, t + 101 * MS, t, t + 118 * MS]).map(|h| h.0);
        assert_eq!(stage, Some(StageName::Estimator));
        // after a restart nothing waits
        w.restarted();
        assert_eq!(w.hung(t + 118 * MS, &[t + 118 * MS, t, t, t + 118 * MS]), None);
    }

    #[test]
    fn a_suspect_that_comes_back_was_stalled_one_that_does_not_has_hung() {
        let (mut w, t, mut life) = running(4);
        assert_eq!(w.check(t + 5 * MS, &life), Verdict::Fine);
        assert_eq!(w.check(t + 13 * MS, &life), Verdict::Suspect(StageName::Plant));
        assert!(w.suspect());
        assert_eq!(w.check(t + 50 * MS, &life), Verdict::Fine, "held, waiting");
        // it comes back 60 ms later: a stall
        life = [t + 60 * MS; 4];
        assert_eq!(w.check(t + 61 * MS, &life), Verdict::Stalled(StageName::Plant));
        assert!(!w.suspect() && w.stalls == 1 && w.longest_stall_ns == 47 * MS);
        // silent past the confirmation: hung, dated from the suspicion
        assert_eq!(w.check(t + 73 * MS, &life), Verdict::Suspect(StageName::Plant));
        assert_eq!(w.check(t + 73 * MS + CONFIRM_NS, &life), Verdict::Fine);
        match w.check(t + 74 * MS + CONFIRM_NS, &life) {
            Verdict::Hung { stage, since_ns, reason } => {
                assert_eq!((stage, since_ns), (StageName::Plant, t + 73 * MS));
                assert!(reason.contains("hung"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        // a cap below bound + confirmation: hung at the cap
        let mut w = HangWatch::new(MS, 20 * MS);
        let life = [0; 4];
        assert_eq!(w.check(13 * MS, &life), Verdict::Suspect(StageName::Plant));
        assert!(matches!(w.check(13 * MS + 9 * MS, &life), Verdict::Hung { .. }));
    }
}
