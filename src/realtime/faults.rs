//! The faults of a real-time run: what the supervisor saw fail (a stage
//! that exited, was stopped, hung, or that iceoryx2 lists as dead), whether
//! it restarted the stage and when the loop was let move again, and what
//! the robot did meanwhile, measured on the recorded trajectory.

use serde::Serialize;

use super::StageName;

/// How a stage failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// Its process exited (seen by `waitpid` on the supervisor's tick).
    Exited,
    /// Its process is stopped (SIGSTOP; seen in `/proc/<pid>/stat`).
    Stopped,
    /// Neither output nor heartbeat for `supervision.hang_timeout_ms`.
    Hung,
    /// iceoryx2 lists its node as dead.
    ListedDead,
    /// It was built from other sources than the supervisor: a restart
    /// would start the same binary, so it is never restarted.
    StaleBinary,
}

impl FaultKind {
    /// Whether restarting the stage's binary can mend it.
    pub fn restartable(self) -> bool {
        self != Self::StaleBinary
    }
}

/// A fault as the supervisor saw it (ns of the run's clock).
#[derive(Debug, Clone)]
pub(crate) struct Fault {
    pub stage: StageName,
    pub kind: FaultKind,
    pub reason: String,
    pub detected_ns: u64,
    /// When the stage's last output or heartbeat arrived before.
    pub last_life_ns: u64,
    pub restarted: bool,
    /// When the restarted stage reported work and the robot was let move.
    pub recovered_ns: Option<u64>,
}

/// A fault in `summary.json` (`latency.faults`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FaultReport {
    pub stage: String,
    pub kind: FaultKind,
    pub reason: String,
    /// When it was detected, since the motion started (s).
    pub detected_s: f64,
    /// The same on the run's clock (CLOCK_MONOTONIC, ns): what a test that
    /// injected the fault compares its own time with.
    pub detected_ns: u64,
    /// How long the stage had been silent when the fault was detected (ms).
    pub silent_ms: f64,
    pub restarted: bool,
    /// Detection → the restarted stage's first work and the robot let move (ms).
    pub recovery_ms: Option<f64>,
    /// The largest joint's travel (rad) on lines older than
    /// `max_lines_age_ms`, from the stage's last sign of life to its
    /// recovery (or the run's end).
    pub travel_on_stale_lines_rad: f64,
    /// The largest joint's travel (rad) from the detection to the recovery
    /// (or the run's end), while the supervisor held the robot still.
    pub travel_after_detection_rad: f64,
    /// Detection → the first plant state with every joint at rest (ms):
    /// how soon the hold order took (for a fault of the plant itself, which
    /// moves nothing while dead or stopped: its restarted process's first
    /// state); `None` if none came.
    pub held_after_ms: Option<f64>,
}

/// A row of the trajectory as the fault report reads it: `(stamp_ns,
/// joints, stamp of the newest lines' state)`.
pub(crate) type TravelRow = (u64, [f64; robots::MAX_COORDS], Option<u64>);

/// The reports of `faults` over `rows` (the recorded trajectory, in stamp
/// order; `still_ns`: the stamps of its rows with every joint at rest) of a
/// run whose motion started at `go_ns`.
pub(crate) fn reports(
    faults: &[Fault],
    rows: &[TravelRow],
    still_ns: &[u64],
    go_ns: u64,
    max_lines_age_ns: u64,
) -> Vec<FaultReport> {
    let end_ns = rows.last().map_or(0, |r| r.0);
    faults
        .iter()
        .map(|f| {
            let until = f.recovered_ns.unwrap_or(end_ns);
            let window = |from: u64| rows.iter().filter(move |r| r.0 >= from && r.0 <= until).copied();
            FaultReport {
                stage: f.stage.as_str().to_string(),
                kind: f.kind,
                reason: f.reason.clone(),
                detected_s: f.detected_ns.saturating_sub(go_ns) as f64 * 1e-9,
                detected_ns: f.detected_ns,
                silent_ms: f.detected_ns.saturating_sub(f.last_life_ns) as f64 * 1e-6,
                restarted: f.restarted,
                recovery_ms: f.recovered_ns.map(|r| r.saturating_sub(f.detected_ns) as f64 * 1e-6),
                travel_on_stale_lines_rad: travel_on_stale_lines(window(f.last_life_ns), max_lines_age_ns),
                travel_after_detection_rad: travel(window(f.detected_ns)),
                held_after_ms: still_ns
                    .iter()
                    .find(|&&t| t >= f.detected_ns)
                    .map(|t| t.saturating_sub(f.detected_ns) as f64 * 1e-6),
            }
        })
        .collect()
}

/// The largest joint's travel (rad) between consecutive rows whose newest
/// lines measured a state older than `max_age_ns` (or are missing): each
/// row is `(stamp_ns, joints, stamp of the newest lines' state)`, the
/// joints unused beyond the robot's zero.
pub fn travel_on_stale_lines(
    rows: impl Iterator<Item = (u64, [f64; robots::MAX_COORDS], Option<u64>)>,
    max_age_ns: u64,
) -> f64 {
    let mut travel = [0.0; robots::MAX_COORDS];
    let mut previous: Option<[f64; robots::MAX_COORDS]> = None;
    for (stamp_ns, q, lines_ns) in rows {
        let stale = lines_ns.is_none_or(|l| stamp_ns.saturating_sub(l) > max_age_ns);
        if let (true, Some(p)) = (stale, &previous) {
            for (t, (a, b)) in travel.iter_mut().zip(p.iter().zip(&q)) {
                *t += (b - a).abs();
            }
        }
        previous = Some(q);
    }
    travel.into_iter().fold(0.0, f64::max)
}

/// The largest joint's travel (rad) over consecutive rows.
fn travel(rows: impl Iterator<Item = TravelRow>) -> f64 {
    let mut total = [0.0; robots::MAX_COORDS];
    let mut previous: Option<[f64; robots::MAX_COORDS]> = None;
    for (_, q, _) in rows {
        if let Some(p) = previous {
            for (t, (a, b)) in total.iter_mut().zip(p.iter().zip(&q)) {
                *t += (b - a).abs();
            }
        }
        previous = Some(q);
    }
    total.into_iter().fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn travel_counts_only_the_motion_on_stale_lines() {
        let ms = 1_000_000u64;
        // a row per ms; lines of the state at 0 ms until 10 ms, then none fresher:
        // with a 4 ms bound rows 5..=10 are stale (age > 4 ms); each row moves
        // joint 2 by 0.01 rad and joint 1 by −0.002
        let q = |v: &[f64]| {
            let mut out = [0.0; robots::MAX_COORDS];
            out[..v.len()].copy_from_slice(v);
            out
        };
        let rows = (0..=10u64).map(|k| (k * ms, q(&[-0.002 * k as f64, 0.01 * k as f64]), Some(0)));
        let t = travel_on_stale_lines(rows, 4 * ms);
        assert!((t - 0.06).abs() < 1e-12, "{t}");
        // lines that follow the state: nothing stale
        let rows = (0..=10u64).map(|k| (k * ms, q(&[0.01 * k as f64]), Some(k.saturating_sub(1) * ms)));
        assert_eq!(travel_on_stale_lines(rows, 4 * ms), 0.0);
        // no lines at all: every step counts
        let rows = (0..=3u64).map(|k| (k * ms, q(&[0.5 * k as f64]), None));
        assert!((travel_on_stale_lines(rows, 4 * ms) - 1.5).abs() < 1e-12);
    }

    fn row(t_ms: u64, q0: f64, lines_ms: Option<u64>) -> TravelRow {
        let mut q = [0.0; robots::MAX_COORDS];
        q[0] = q0;
        (t_ms * MS, q, lines_ms.map(|l| l * MS))
    }

    #[test]
    fn a_report_measures_the_motion_in_the_fault_s_window_only() {
        // moving 1 mrad/ms throughout; lines fresh until 10 ms, stale after;
        // the stage's last sign of life at 10 ms, detected at 12, back at 20
        let rows: Vec<TravelRow> =
            (0..30).map(|t| row(t, t as f64 * 1e-3, Some(if t <= 10 { t } else { 10 }))).collect();
        let fault = Fault {
            stage: StageName::Camera,
            kind: FaultKind::Exited,
            reason: "its process exited".into(),
            detected_ns: 12 * MS,
            last_life_ns: 10 * MS,
            restarted: true,
            recovered_ns: Some(20 * MS),
        };
        let r = &reports(&[fault], &rows, &[11 * MS, 21 * MS, 22 * MS], 2 * MS, 5 * MS)[0];
        assert_eq!(r.held_after_ms, Some(9.0), "the first still row after the detection");
        assert_eq!((r.stage.as_str(), r.kind, r.restarted), ("camera", FaultKind::Exited, true));
        assert!((r.detected_s - 0.010).abs() < 1e-12 && (r.silent_ms - 2.0).abs() < 1e-9);
        assert_eq!(r.recovery_ms, Some(8.0));
        // the steps into 16..=20 ms (lines of 10 ms older than 5 ms): 5
        assert!((r.travel_on_stale_lines_rad - 5e-3).abs() < 1e-12, "{}", r.travel_on_stale_lines_rad);
        // 12 → 20 ms: 8 steps
        assert!((r.travel_after_detection_rad - 8e-3).abs() < 1e-12, "{}", r.travel_after_detection_rad);
    }

    #[test]
    fn an_unrecovered_fault_is_measured_to_the_end_and_a_still_robot_travels_nothing() {
        let rows: Vec<TravelRow> = (0..10).map(|t| row(t, 0.5, Some(0))).collect();
        let fault = Fault {
            stage: StageName::Plant,
            kind: FaultKind::Stopped,
            reason: String::new(),
            detected_ns: 3 * MS,
            last_life_ns: 3 * MS,
            restarted: false,
            recovered_ns: None,
        };
        let r = &reports(&[fault], &rows, &[], 0, 5 * MS)[0];
        assert_eq!(r.held_after_ms, None);
        assert_eq!((r.recovery_ms, r.travel_on_stale_lines_rad, r.travel_after_detection_rad), (None, 0.0, 0.0));
        assert!(!FaultKind::StaleBinary.restartable() && FaultKind::Hung.restartable());
    }
}
