//! `bench latency`: a scene (the first robot's default unless one is given)
//! through the process set for N seconds,
//! the same pipeline in lockstep in one process (the stage calls timed:
//! plant state → camera measure → controller step → command), and a raw
//! iceoryx2 one-hop ping-pong with the loop's payloads (64 B, one image) on
//! the same CPUs; `latency.json` and a table.
//!
//! Placement: the default is the scheduler's choice ([`Placement::Free`]),
//! with the plant, the estimator and the controller under SCHED_FIFO where
//! allowed. Measured here (2 vCPUs, llvmpipe, 10 s each): free, state →
//! command p50 10.4 ms, 107 frames/s, control jitter p99 47 µs; all four on
//! CPU 0, p50 16.4 ms, 63 frames/s, jitter p99 95 µs. A wake-up on another
//! CPU costs some 30–40 µs more in this kind of VM (the raw hops show it),
//! which is nothing next to a frame that llvmpipe renders on both CPUs in
//! half the time it takes on one. [`BenchOptions::placement`] picks another.

use std::path::Path;
use std::time::{Duration, Instant};

use camera::CameraStage;
use controller::ControllerStage;
use messages::pingpong::{ping, PingConfig, PingPongPayload, Ponger};
use messages::{Histogram, Run, RunName};
use plant::PlantStage;
use robots::{write_json, BuildError, Robot};
use serde::Serialize;

use super::latency::{Pct, StageLatencies};
use super::{run_realtime_with, Placement, RealtimeError, RealtimeOptions, Status};
use crate::lockstep::Stages;

/// What the benchmark runs.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    pub placement: Placement,
    /// Measurement noise (default: the scene's own, `rendered`).
    pub noise: Option<scenario::Noise>,
    /// Round trips of each raw ping-pong.
    pub pingpong_rounds: usize,
    /// Most lockstep ticks timed, exact edges and rendered (a rendered tick costs a frame).
    pub lockstep_ticks: usize,
    pub lockstep_rendered_ticks: usize,
    pub realtime: RealtimeOptions,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            placement: Placement::Free,
            noise: None,
            pingpong_rounds: 5_000,
            lockstep_ticks: 1_000,
            lockstep_rendered_ticks: 150,
            realtime: RealtimeOptions::default(),
        }
    }
}

/// Lockstep stage calls (µs).
#[derive(Debug, Clone, Serialize)]
pub struct LockstepStages {
    pub camera_measure: Option<Pct>,
    pub controller_step: Option<Pct>,
}

/// `latency.json`.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyReport {
    pub scenario: String,
    pub noise: String,
    pub camera: String,
    pub seconds: f64,
    pub placement: String,
    pub cpus_online: usize,
    pub end_to_end_us: Option<Pct>,
    pub control_period_jitter_us: Option<Pct>,
    pub ipc_hop_us: Option<Pct>,
    pub raw_iceoryx2_hop_us: Option<Pct>,
    pub raw_iceoryx2_image_hop_us: Option<Pct>,
    pub lockstep_end_to_end_us: Option<Pct>,
    pub stages: StageLatencies,
    pub lockstep_stages: LockstepStages,
    pub frame_rate_hz: f64,
    /// What the rendered frames held and cost: frames read out in windows,
    /// pixels listed, samples shaded and bytes held.
    pub frames: super::latency::FrameCost,
    pub control_rate_hz: f64,
    pub missed_deadlines: u64,
    pub image_width: u32,
    pub image_height: u32,
    pub final_error_m: f64,
    pub converged: bool,
}

/// [`bench_latency_with`] with the default options (free placement, the scene's own camera).
pub fn bench_latency<R: Robot>(s: R::Scenario, seconds: f64, out: &Path) -> Result<LatencyReport, RealtimeError> {
    bench_latency_with::<R>(s, seconds, out, &BenchOptions::default(), |_| {})
}

/// Runs the three measurements on scenario `s` (its duration set to
/// `seconds`) and writes `out/latency.json` (the real-time run's own files
/// go to `out/realtime/`).
pub fn bench_latency_with<R: Robot>(
    mut s: R::Scenario,
    seconds: f64,
    out: &Path,
    options: &BenchOptions,
    progress: impl FnMut(&Status),
) -> Result<LatencyReport, RealtimeError> {
    robots::output::create_dir(out)?;
    if let Some(noise) = options.noise {
        R::set_noise(&mut s, noise);
    }
    R::set_duration(&mut s, seconds);
    R::validate(&s)?;
    let settings = R::settings(&s);

    let rendered = settings.noise == kinematics::NoiseModel::Rendered;
    let ticks = if rendered { options.lockstep_rendered_ticks } else { options.lockstep_ticks };
    let (lockstep, lockstep_stages, camera) = time_lockstep::<R>(&s, ticks)?;
    let rt_options = RealtimeOptions { placement: options.placement, ..options.realtime.clone() };
    let rt = run_realtime_with::<R>(&s, &out.join("realtime"), &rt_options, progress)?;
    let (ping_cpu, pong_cpu) = match options.placement {
        Placement::Free => (None, None),
        Placement::SameCpu(c) => (Some(c), Some(c)),
        Placement::PerStage([_, camera, estimator, _]) => (Some(camera), Some(estimator)),
    };
    let k = settings.intrinsics;
    let hop = |payload| raw_hop(payload, options.pingpong_rounds, ping_cpu, pong_cpu);
    let raw_command = hop(PingPongPayload::Command)?;
    let raw_image = hop(PingPongPayload::Image { width: k.width_px, height: k.height_px })?;

    let l = &rt.latency;
    let report = LatencyReport {
        scenario: settings.name.to_string(),
        noise: settings.noise.name().to_string(),
        camera,
        seconds,
        placement: rt.latency.placement.clone(),
        cpus_online: std::thread::available_parallelism().map_or(0, |n| n.get()),
        end_to_end_us: l.end_to_end_us,
        control_period_jitter_us: l.control_period_jitter_us,
        ipc_hop_us: l.ipc_hop_us,
        raw_iceoryx2_hop_us: raw_command,
        raw_iceoryx2_image_hop_us: raw_image,
        lockstep_end_to_end_us: lockstep,
        stages: l.stages.clone(),
        lockstep_stages,
        frame_rate_hz: l.frame_rate_hz,
        frames: l.frames,
        control_rate_hz: l.control_rate_hz,
        missed_deadlines: l.missed_deadlines,
        image_width: k.width_px,
        image_height: k.height_px,
        final_error_m: R::final_error_m(&rt.summary),
        converged: R::converged(&rt.summary),
    };
    write_json(&out.join("latency.json"), &report)?;
    Ok(report)
}

/// The lockstep loop's stage calls, timed per tick: end to end, camera, controller.
fn time_lockstep<R: Robot>(
    s: &R::Scenario,
    max_ticks: usize,
) -> Result<(Option<Pct>, LockstepStages, String), RealtimeError> {
    let setup = |e: crate::lockstep::SetupError| BuildError::Stage { what: "lockstep stages", message: e.to_string() };
    let mut st = Stages::<R>::build(s).map_err(setup)?;
    let (mut e2e, mut cam, mut ctl) = (Histogram::new(), Histogram::new(), Histogram::new());
    let settings = R::settings(s);
    let (period_s, period_ns) = (settings.period_s, settings.period_ns());
    let ticks = (settings.ticks() as usize).min(max_ticks);
    for k in 0..ticks as u64 {
        let t0 = Instant::now();
        let state = st.plant.state();
        let Ok(lines) = st.measure(&state) else { break };
        let t1 = Instant::now();
        let command = st.controller.step(&state, &lines).map(|o| o.command);
        let t2 = Instant::now();
        e2e.record(t2 - t0);
        cam.record(t1 - t0);
        ctl.record(t2 - t1);
        let command = command.unwrap_or_else(|| R::zero_command(R::state_stamp_ns(&state)));
        if st.plant.step(&command, period_s, (k + 1) * period_ns).is_err() {
            break;
        }
    }
    let stages = LockstepStages { camera_measure: Pct::of(&cam), controller_step: Pct::of(&ctl) };
    Ok((Pct::of(&e2e), stages, st.camera.describe()))
}

/// One-hop latency (half of each round trip) of `payload` between two threads on the given CPUs.
fn raw_hop(
    payload: PingPongPayload,
    rounds: usize,
    ping_cpu: Option<u32>,
    pong_cpu: Option<u32>,
) -> Result<Option<Pct>, RealtimeError> {
    let run = Run::new(RunName::unique("bench")?)?;
    let failed = |what: &str, e: &dyn std::fmt::Display| BuildError::Stage {
        what: "raw ping-pong",
        message: format!("{what}: {e}"),
    };
    // iceoryx2 ports stay on the thread that made them: the ponger opens its
    // end on its own thread and says so before the pinger starts.
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let pong_run = run.clone();
    let pong = processes::os::spawn_pinned(pong_cpu, move || {
        let ponger = Ponger::open(&pong_run, payload).map_err(|e| e.to_string());
        let _ = ready_tx.send(());
        ponger?.run(Duration::from_secs(20)).map_err(|e| e.to_string())
    })
    .map_err(|e| failed("ponger thread", &e))?;
    let _ = ready_rx.recv();
    let config = PingConfig::new(payload, rounds);
    let ping_run = run.clone();
    let pinger = processes::os::spawn_pinned(ping_cpu, move || ping(&ping_run, &config).map_err(|e| e.to_string()))
        .map_err(|e| failed("pinger thread", &e))?;
    let report = pinger.join().unwrap_or_else(|| Err("the pinger panicked".into()));
    let echoed = pong.join().unwrap_or_else(|| Err("the ponger panicked".into()));
    let teardown = run.teardown();
    let report = report.map_err(|e| failed("ping", &e))?;
    echoed.map_err(|e| failed("pong", &e))?;
    teardown?;
    let mut h = Histogram::new();
    for rtt in &report.round_trip_us {
        h.record_ns((rtt * 1e3 / 2.0).round() as u64);
    }
    Ok(Pct::of(&h))
}

impl std::fmt::Display for LatencyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "latency, {} s of {} ({} noise, {}); {}",
            self.seconds, self.scenario, self.noise, self.camera, self.placement
        )?;
        writeln!(f, "{:<44} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9}", "(µs)", "n", "p50", "p90", "p99", "p99.9", "max")?;
        let mut row = |name: &str, p: &Option<Pct>| match p {
            Some(p) => writeln!(
                f,
                "{name:<44} {:>7} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
                p.count, p.p50, p.p90, p.p99, p.p999, p.max
            ),
            None => writeln!(f, "{name:<44} {:>7}", "-"),
        };
        row("end to end: state → command (processes)", &self.end_to_end_us)?;
        row("  plant → camera start", &self.stages.plant_to_camera)?;
        row("  camera work", &self.stages.camera)?;
        if self.stages.camera_prepare.is_some() {
            row("    prepare (scene, pixel list; CPU)", &self.stages.camera_prepare)?;
            row("    shade + read back (llvmpipe)", &self.stages.camera_shade)?;
        }
        row("  camera → estimator (ipc hop)", &self.stages.camera_to_estimator)?;
        row("  estimator work", &self.stages.estimator)?;
        row("  estimator → command (hop + tick + law)", &self.stages.estimator_to_command)?;
        row("control period jitter", &self.control_period_jitter_us)?;
        row("raw iceoryx2 hop, 64 B", &self.raw_iceoryx2_hop_us)?;
        row(
            &format!("raw iceoryx2 hop, {}×{} image", self.image_width, self.image_height),
            &self.raw_iceoryx2_image_hop_us,
        )?;
        row("lockstep end to end (one process)", &self.lockstep_end_to_end_us)?;
        row("  lockstep camera.measure", &self.lockstep_stages.camera_measure)?;
        row("  lockstep controller.step", &self.lockstep_stages.controller_step)?;
        if let Some((listed, samples, bytes)) = self.frames.per_frame() {
            writeln!(
                f,
                "frames read out in windows {} of {} · per frame {listed:.0} pixels listed, {samples:.0} samples shaded, \
                 {bytes:.0} bytes held",
                self.frames.windowed, self.frames.frames
            )?;
        }
        write!(
            f,
            "frames {:.1} Hz · control {:.1} Hz · missed deadlines {} · {}×{} · final error {:.2e} m ({}) · {} CPUs",
            self.frame_rate_hz,
            self.control_rate_hz,
            self.missed_deadlines,
            self.image_width,
            self.image_height,
            self.final_error_m,
            if self.converged { "converged" } else { "not converged" },
            self.cpus_online
        )
    }
}
