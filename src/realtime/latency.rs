//! Latency accounting of a real-time run from the samples' stamps (all on
//! the one `CLOCK_MONOTONIC` of the machine): per stage, per hop, end to end
//! (plant state stamped → command issued), control period jitter, rates.
//!
//! End to end counts each state once: the first command that carries a new
//! origin stamp (the commands of the following ticks reuse the same lines
//! and are not new information). A pair of stamps in the wrong order is
//! counted as a clock-order violation and not recorded. Histograms have
//! fixed memory; recording allocates nothing.
//!
//! Knows stamps and histograms; nothing of iceoryx2.

use messages::{Histogram, Percentiles};
use processes::recorder::CameraTimes;
use serde::Serialize;

/// Percentiles in µs, as written to JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pct {
    pub count: u64,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

impl Pct {
    pub fn of(h: &Histogram) -> Option<Self> {
        h.percentiles().map(|p: Percentiles| Self {
            count: p.count,
            p50: p.p50_us,
            p90: p.p90_us,
            p99: p.p99_us,
            p999: p.p999_us,
            max: p.max_us,
        })
    }
}

/// A jump of a stream's sequence numbers this large is a restarted sender
/// (a restart jumps by [`super::RESTART_SEQUENCE_GAP`]; the recorder's
/// buffers are far smaller, so no gap of missed samples is this large).
const RESTART_JUMP: u64 = super::RESTART_SEQUENCE_GAP / 2;

/// First and last (sequence, stamp) of a stream: its average rate. A
/// restarted sender starts a new segment (its sequence numbers jump).
#[derive(Debug, Clone, Copy, Default)]
struct Rate {
    first: Option<(u64, u64)>,
    last: Option<(u64, u64)>,
    /// Samples and time of the segments before the current one.
    done: (u64, u64),
}

impl Rate {
    fn record(&mut self, sequence: u64, stamp_ns: u64) {
        if let Some((last, _)) = self.last {
            if sequence <= last {
                return; // a replaced sender's late sample
            }
            if sequence - last > RESTART_JUMP {
                self.restart();
            }
        }
        if self.first.is_none() {
            self.first = Some((sequence, stamp_ns));
        }
        self.last = Some((sequence, stamp_ns));
    }

    /// The sender was replaced: what follows is a new segment.
    fn restart(&mut self) {
        if let (Some((s0, t0)), Some((s1, t1))) = (self.first.take(), self.last.take()) {
            self.done.0 += s1.saturating_sub(s0);
            self.done.1 += t1.saturating_sub(t0);
        }
    }

    fn hz(&self) -> f64 {
        let (mut samples, mut ns) = self.done;
        if let (Some((s0, t0)), Some((s1, t1))) = (self.first, self.last) {
            samples += s1.saturating_sub(s0);
            ns += t1.saturating_sub(t0);
        }
        if samples > 0 && ns > 0 {
            samples as f64 / (ns as f64 * 1e-9)
        } else {
            f64::NAN
        }
    }
}

/// The running statistics of one real-time run.
pub struct LatencyStats {
    period_ns: u64,
    pub end_to_end: Histogram,
    pub plant_to_camera: Histogram,
    pub camera: Histogram,
    pub camera_prepare: Histogram,
    pub camera_shade: Histogram,
    pub camera_to_estimator: Histogram,
    pub estimator: Histogram,
    pub estimator_to_command: Histogram,
    pub control_jitter: Histogram,
    pub clock_order_violations: u64,
    /// Commands the recorder did not see (sequence gaps): not the controller's misses.
    pub commands_unseen: u64,
    /// What the frames held and cost, summed over the run.
    pub readout: FrameCost,
    frames: Rate,
    commands: Rate,
    states: Rate,
    last_camera: Option<CameraTimes>,
    /// (origin stamp, estimate end) of the newest lines.
    last_lines: Option<(u64, u64)>,
    last_counted_origin: Option<u64>,
    last_command: Option<(u64, u64)>,
}

impl LatencyStats {
    pub fn new(period_ns: u64) -> Self {
        Self {
            period_ns,
            end_to_end: Histogram::new(),
            plant_to_camera: Histogram::new(),
            camera: Histogram::new(),
            camera_prepare: Histogram::new(),
            camera_shade: Histogram::new(),
            camera_to_estimator: Histogram::new(),
            estimator: Histogram::new(),
            estimator_to_command: Histogram::new(),
            control_jitter: Histogram::new(),
            clock_order_violations: 0,
            commands_unseen: 0,
            readout: FrameCost::default(),
            frames: Rate::default(),
            commands: Rate::default(),
            states: Rate::default(),
            last_camera: None,
            last_lines: None,
            last_counted_origin: None,
            last_command: None,
        }
    }

    /// `later − earlier` into `h`, or a violation.
    fn span(h: &mut Histogram, violations: &mut u64, earlier: u64, later: u64) {
        match later.checked_sub(earlier) {
            Some(d) => h.record_ns(d),
            None => *violations += 1,
        }
    }

    pub fn state(&mut self, sequence: u64, stamp_ns: u64) {
        self.states.record(sequence, stamp_ns);
    }

    pub fn camera(&mut self, t: CameraTimes) {
        if self.last_camera.is_some_and(|l| t.sequence <= l.sequence) {
            return;
        }
        let v = &mut self.clock_order_violations;
        Self::span(&mut self.plant_to_camera, v, t.state_stamp_ns, t.start_ns);
        Self::span(&mut self.camera, v, t.start_ns, t.end_ns);
        if let Some(shade) = t.shade_start_ns {
            Self::span(&mut self.camera_prepare, v, t.start_ns, shade);
            Self::span(&mut self.camera_shade, v, shade, t.end_ns);
        }
        if t.pixels_held > 0 {
            let r = &mut self.readout;
            r.frames += 1;
            r.windowed += u64::from(t.windowed);
            r.pixels_listed += t.pixels_listed;
            r.samples_shaded += t.samples_shaded;
            r.pixels_held += t.pixels_held;
        }
        self.frames.record(t.sequence, t.end_ns);
        self.last_camera = Some(t);
    }

    pub fn lines(&mut self, origin_ns: u64, start_ns: u64, end_ns: u64) {
        let v = &mut self.clock_order_violations;
        if let Some(c) = self.last_camera.filter(|c| c.state_stamp_ns == origin_ns) {
            Self::span(&mut self.camera_to_estimator, v, c.end_ns, start_ns);
        }
        Self::span(&mut self.estimator, v, start_ns, end_ns);
        self.last_lines = Some((origin_ns, end_ns));
    }

    pub fn command(&mut self, sequence: u64, origin_ns: u64, issued_ns: u64) {
        if let Some((seq, issued)) = self.last_command {
            if sequence == seq + 1 {
                let d = issued_ns.abs_diff(issued);
                self.control_jitter.record_ns(d.abs_diff(self.period_ns));
            } else if sequence > seq + 1 && sequence - seq <= RESTART_JUMP {
                self.commands_unseen += sequence - seq - 1;
            }
        }
        self.last_command = Some((sequence, issued_ns));
        self.commands.record(sequence, issued_ns);
        // A command from a zero-velocity fallback carries a stamp but may not
        // come from lines: count only those whose origin the lines carried.
        let fresh = self.last_counted_origin.is_none_or(|o| origin_ns > o);
        if let Some((lines_origin, lines_end)) = self.last_lines.filter(|l| fresh && l.0 == origin_ns) {
            let v = &mut self.clock_order_violations;
            Self::span(&mut self.end_to_end, v, lines_origin, issued_ns);
            Self::span(&mut self.estimator_to_command, v, lines_end, issued_ns);
            self.last_counted_origin = Some(origin_ns);
        }
    }

    pub fn frame_rate_hz(&self) -> f64 {
        self.frames.hz()
    }

    pub fn control_rate_hz(&self) -> f64 {
        self.commands.hz()
    }

    pub fn state_rate_hz(&self) -> f64 {
        self.states.hz()
    }
}

/// What a run's rendered frames held and cost (sums; `per_frame` the means).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct FrameCost {
    pub frames: u64,
    /// Frames read out in windows (the rest whole).
    pub windowed: u64,
    pub pixels_listed: u64,
    pub samples_shaded: u64,
    /// Pixels the frames held (bytes: one a pixel).
    pub pixels_held: u64,
}

impl FrameCost {
    /// Per frame: pixels listed, samples shaded, bytes held (means).
    pub fn per_frame(&self) -> Option<(f64, f64, f64)> {
        (self.frames > 0).then(|| {
            let n = self.frames as f64;
            (self.pixels_listed as f64 / n, self.samples_shaded as f64 / n, self.pixels_held as f64 / n)
        })
    }
}

/// Per stage and per hop (µs).
#[derive(Debug, Clone, Serialize)]
pub struct StageLatencies {
    /// State stamped by the plant → the camera starts on it (hop + waiting for a free camera).
    pub plant_to_camera: Option<Pct>,
    /// Camera work: render + read-back into shared memory, or the exact edges.
    pub camera: Option<Pct>,
    /// Its CPU part (the loan, the scene, the pixel rule, pieces and list,
    /// the uploads) and its shading (llvmpipe's work on the list, the
    /// read-back, the scatter), for a renderer that splits its time.
    pub camera_prepare: Option<Pct>,
    pub camera_shade: Option<Pct>,
    /// Camera done → estimator starts (one iceoryx2 hop with a WaitSet wake-up).
    pub camera_to_estimator: Option<Pct>,
    /// Estimator work: edge detection and line fit, or lines from exact edges.
    pub estimator: Option<Pct>,
    /// Estimate done → the controller issues a command from it (hop + waiting for the 1 kHz tick + law).
    pub estimator_to_command: Option<Pct>,
}

/// What each stage reported in its last heartbeat (counts since the motion started).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageHealth {
    pub cycles: u64,
    pub missed_deadlines: u64,
    pub rejected_samples: u64,
    /// Ticks held still for want of a fresh input (the controller's lines
    /// or state, the plant's command: `[supervision]`).
    pub held_ticks: u64,
    /// Longest work cycle in the last heartbeat period (µs).
    pub max_work_us: f64,
}

/// [`StageHealth`] of each stage.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct HealthByStage {
    pub plant: StageHealth,
    pub camera: StageHealth,
    pub estimator: StageHealth,
    pub controller: StageHealth,
}

/// What the loop's age bounds (`[supervision]`) did in a run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct FreshnessReport {
    pub max_lines_age_ms: f64,
    pub max_state_age_ms: f64,
    pub command_timeout_ms: f64,
    /// Ticks the controller held still for want of fresh lines or state.
    pub controller_held_ticks: u64,
    /// Ticks the plant held still for want of a fresh command.
    pub plant_held_ticks: u64,
    /// The largest joint's travel (rad) while the newest lines the
    /// supervisor had were of a state older than `max_lines_age_ms`: motion
    /// without a fresh measurement.
    pub travel_on_stale_lines_rad: f64,
    /// A stage silent this long has hung (ms): the cap of each stage's bound.
    pub hang_timeout_ms: f64,
    /// Stages that went over their hang bound and came back (the robot
    /// held meanwhile), and the longest such silence (ms).
    pub stalls: u64,
    pub longest_stall_ms: f64,
    /// Restarts the run allowed, and those it used.
    pub restarts_allowed: u32,
    pub restarts_used: u32,
}

impl FreshnessReport {
    pub fn new(
        bounds: &robots::Supervision,
        health: &HealthByStage,
        travel_on_stale_lines_rad: f64,
        restarts_used: u32,
    ) -> Self {
        Self {
            max_lines_age_ms: bounds.max_lines_age_s * 1e3,
            max_state_age_ms: bounds.max_state_age_s * 1e3,
            command_timeout_ms: bounds.command_timeout_s * 1e3,
            controller_held_ticks: health.controller.held_ticks,
            plant_held_ticks: health.plant.held_ticks,
            travel_on_stale_lines_rad,
            hang_timeout_ms: bounds.hang_timeout_s * 1e3,
            stalls: 0,
            longest_stall_ms: 0.0,
            restarts_allowed: bounds.restarts,
            restarts_used,
        }
    }
}

/// The `latency` section of a real-time `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct LatencySection {
    pub placement: String,
    /// The policy each stage got (read back from the kernel when the
    /// motion started), and how to get SCHED_FIFO where the loop had not.
    pub scheduling: Option<super::SchedulingReport>,
    pub end_to_end_us: Option<Pct>,
    pub control_period_jitter_us: Option<Pct>,
    /// = `stages.camera_to_estimator`: the one hop whose receiver is always idle.
    pub ipc_hop_us: Option<Pct>,
    pub stages: StageLatencies,
    pub missed_deadlines: u64,
    pub frame_rate_hz: f64,
    /// What the rendered frames held and cost (none without frames).
    pub frames: FrameCost,
    pub control_rate_hz: f64,
    pub state_rate_hz: f64,
    pub health: HealthByStage,
    /// Samples the supervisor rejected (failed decoding).
    pub rejected_by_supervisor: u64,
    pub clock_order_violations: u64,
    pub commands_unseen_by_supervisor: u64,
    pub supervision: FreshnessReport,
    /// Every fault the supervisor saw, in order.
    pub faults: Vec<super::faults::FaultReport>,
}

impl LatencySection {
    pub fn new(
        stats: &LatencyStats,
        placement: String,
        health: HealthByStage,
        rejected: u64,
        supervision: FreshnessReport,
        faults: Vec<super::faults::FaultReport>,
    ) -> Self {
        let stages = StageLatencies {
            plant_to_camera: Pct::of(&stats.plant_to_camera),
            camera: Pct::of(&stats.camera),
            camera_prepare: Pct::of(&stats.camera_prepare),
            camera_shade: Pct::of(&stats.camera_shade),
            camera_to_estimator: Pct::of(&stats.camera_to_estimator),
            estimator: Pct::of(&stats.estimator),
            estimator_to_command: Pct::of(&stats.estimator_to_command),
        };
        Self {
            placement,
            scheduling: None,
            end_to_end_us: Pct::of(&stats.end_to_end),
            control_period_jitter_us: Pct::of(&stats.control_jitter),
            ipc_hop_us: stages.camera_to_estimator,
            stages,
            missed_deadlines: [health.plant, health.camera, health.estimator, health.controller]
                .iter()
                .map(|h| h.missed_deadlines)
                .sum(),
            frame_rate_hz: stats.frame_rate_hz(),
            frames: stats.readout,
            control_rate_hz: stats.control_rate_hz(),
            state_rate_hz: stats.state_rate_hz(),
            health,
            rejected_by_supervisor: rejected,
            clock_order_violations: stats.clock_order_violations,
            commands_unseen_by_supervisor: stats.commands_unseen,
            supervision,
            faults,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(sequence: u64, origin: u64, start: u64, end: u64) -> CameraTimes {
        CameraTimes {
            sequence,
            state_stamp_ns: origin,
            start_ns: start,
            end_ns: end,
            shade_start_ns: None,
            samples_shaded: 0,
            pixels_listed: 0,
            pixels_held: 0,
            windowed: false,
        }
    }

    #[test]
    fn a_split_frame_counts_its_two_parts() {
        let mut s = LatencyStats::new(1_000_000);
        s.camera(camera(0, 1_000, 1_050, 1_060));
        assert_eq!((s.camera_prepare.count(), s.camera_shade.count()), (0, 0), "no split, no parts");
        s.camera(CameraTimes { shade_start_ns: Some(2_030), ..camera(1, 2_000, 2_010, 2_100) });
        assert_eq!(s.camera_prepare.max_ns(), Some(20));
        assert_eq!(s.camera_shade.max_ns(), Some(70));
        assert_eq!(s.camera.count(), 2);
    }

    #[test]
    fn each_origin_counts_once_end_to_end_with_its_hops() {
        let mut s = LatencyStats::new(1_000_000);
        s.camera(camera(0, 1_000, 1_050, 1_060));
        s.lines(1_000, 1_080, 1_090);
        s.command(0, 1_000, 1_400); // the first command from these lines
        s.command(1, 1_000, 1_001_400); // the next tick reuses them: not counted again
        assert_eq!(s.end_to_end.count(), 1);
        assert_eq!(s.end_to_end.max_ns(), Some(400));
        assert_eq!(s.plant_to_camera.max_ns(), Some(50));
        assert_eq!(s.camera_to_estimator.max_ns(), Some(20));
        assert_eq!(s.estimator_to_command.max_ns(), Some(310));
        assert_eq!(s.control_jitter.max_ns(), Some(0));
    }

    #[test]
    fn stamps_out_of_order_are_counted_not_recorded() {
        let mut s = LatencyStats::new(1_000_000);
        s.camera(camera(0, 5_000, 4_000, 4_500)); // started before its state existed
        assert_eq!((s.plant_to_camera.count(), s.clock_order_violations), (0, 1));
        s.camera(camera(0, 5_000, 6_000, 6_500)); // not a new frame
        assert_eq!(s.camera.count(), 1);
    }

    #[test]
    fn sequence_gaps_are_unseen_commands_not_jitter() {
        let mut s = LatencyStats::new(1_000_000);
        s.command(0, 0, 10_000_000);
        s.command(3, 0, 13_000_000);
        s.command(4, 0, 14_000_250);
        assert_eq!(s.commands_unseen, 2);
        assert_eq!((s.control_jitter.count(), s.control_jitter.max_ns()), (1, Some(250)));
    }

    #[test]
    fn a_restarted_sender_s_jump_is_neither_unseen_commands_nor_rate() {
        let ms = 1_000_000u64;
        let mut s = LatencyStats::new(ms);
        // 1 kHz for 100 ms, a 500 ms outage, a restart past the gap, 1 kHz for 100 ms
        for k in 0..=100 {
            s.command(k, 0, k * ms);
        }
        let restart = 100 + super::super::RESTART_SEQUENCE_GAP;
        s.command(99, 0, 600 * ms); // the old process's late sample: ignored by the rate
        for k in 0..=100 {
            s.command(restart + k, 0, (600 + k) * ms);
        }
        assert_eq!(s.commands_unseen, 0);
        assert!((s.control_rate_hz() - 1000.0).abs() < 1e-9, "{}", s.control_rate_hz());
    }
}
