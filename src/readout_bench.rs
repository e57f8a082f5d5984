//! `supervisor bench readout`: what a rendered frame costs read out whole
//! and in the estimator's windows, on the same scene in the same run: the
//! scenario in lockstep for N ticks, once per readout, the two alternated
//! over rounds (these machines drift within minutes). Per readout, the
//! camera's time a frame (its CPU part and the device's), the estimator's,
//! the pixels listed and the samples shaded, the bytes a frame carries.
//! Medians and tails, the machine named; never asserted in a test.

use std::time::Instant;

use camera::CameraStage;
use controller::ControllerStage;
use plant::PlantStage;
use robots::bench::{machine, Percentiles};
use robots::readout::Readout;
use robots::Robot;
use serde::Serialize;

use crate::lockstep::{SetupError, Stages};

/// One readout's frames.
#[derive(Debug, Clone, Serialize)]
pub struct ReadoutTiming {
    pub readout: &'static str,
    pub frames: usize,
    /// The camera's capture, ms (render and readback).
    pub camera_ms: Percentiles,
    /// Of which the CPU part (the pixel rule, pieces, the list, uploads), ms.
    pub prepare_ms: Percentiles,
    /// The estimator reading the frame, ms.
    pub estimator_ms: Percentiles,
    /// Frames per second the camera alone could give (1 / median capture).
    pub camera_frames_per_s: f64,
    /// Per frame: pixels listed and shaded, the samples they took, and the
    /// frame's bytes the readout holds (windows: their pixels).
    pub pixels_listed: Percentiles,
    pub samples_shaded: Percentiles,
    pub bytes_per_frame: Percentiles,
    /// Windowed frames read again whole (a search reached outside its windows).
    pub read_again: u64,
    /// What a frame costs with nothing to draw (windows that hold no pixel:
    /// the scene, the pixel rule, the pieces, an empty list), ms; windows only.
    pub nothing_to_draw_ms: Option<Percentiles>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ReadoutBench {
    pub machine: String,
    pub scenario: String,
    pub width: u32,
    pub height: u32,
    pub ticks: u64,
    pub rounds: usize,
    pub readouts: Vec<ReadoutTiming>,
}

#[derive(Default)]
struct Collected {
    camera: Vec<f64>,
    prepare: Vec<f64>,
    estimator: Vec<f64>,
    listed: Vec<f64>,
    samples: Vec<f64>,
    bytes: Vec<f64>,
    read_again: u64,
    nothing: Vec<f64>,
}

/// Runs `ticks` lockstep ticks of `s` with `readout`, adding each frame's costs.
fn run_once<R: Robot>(s: &R::Scenario, readout: Readout, ticks: u64, into: &mut Collected) -> Result<(), SetupError> {
    let mut s = s.clone();
    R::camera_mut(&mut s).render.readout = match readout {
        Readout::Full => scenario::ReadoutName::Full,
        Readout::Windows => scenario::ReadoutName::Windows,
    };
    let mut st = Stages::<R>::build(&s)?;
    let k = R::settings(&s).intrinsics;
    let mut empty = kinematics::RowSpans::default();
    empty.build(&kinematics::Windows::default(), k.width_px, k.height_px);
    let mut scratch = vec![0u8; k.width_px as usize * k.height_px as usize];
    let period = R::settings(&s).period_s;
    let period_ns = R::settings(&s).period_ns();
    for k in 0..ticks {
        let state = st.plant.state();
        let again = st.readout.counts.read_again;
        let t0 = Instant::now();
        let Ok(lines) = st.measure(&state) else { break };
        let total = t0.elapsed().as_secs_f64() * 1e3;
        if let Some(t) = st.camera.last_timing() {
            let camera = (t.prepare + t.shade).as_secs_f64() * 1e3;
            into.camera.push(camera);
            into.prepare.push(t.prepare.as_secs_f64() * 1e3);
            into.estimator.push(total - camera);
            into.listed.push(t.listed as f64);
            into.samples.push(t.samples as f64);
            into.bytes.push(st.readout.spans().pixels() as f64);
        }
        into.read_again += st.readout.counts.read_again - again;
        if readout == Readout::Windows {
            // the same state drawn into windows that hold no pixel
            let t = Instant::now();
            if st.camera.capture_windows(&state, &empty, &mut scratch).is_ok() {
                into.nothing.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        let command = st
            .controller
            .step(&state, &lines)
            .map_or_else(|| R::zero_command(R::state_stamp_ns(&state)), |o| o.command);
        if st.plant.step(&command, period, (k + 1) * period_ns).is_err() {
            break;
        }
    }
    Ok(())
}

/// The benchmark: `rounds` rounds, each running the scenario `ticks`
/// ticks read out whole and then in windows.
pub fn readout_bench<R: Robot>(
    s: &R::Scenario,
    ticks: u64,
    rounds: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<ReadoutBench, SetupError> {
    let modes = [(Readout::Full, "full"), (Readout::Windows, "windows")];
    let mut collected: Vec<Collected> = modes.iter().map(|_| Collected::default()).collect();
    for round in 0..rounds {
        for ((mode, name), into) in modes.iter().zip(collected.iter_mut()) {
            progress(&format!("round {} of {rounds}: {name}", round + 1));
            run_once::<R>(s, *mode, ticks, into)?;
        }
    }
    let nan = f64::NAN;
    let p = |v: &[f64]| {
        Percentiles::of(v).unwrap_or(Percentiles { n: 0, p50: nan, p90: nan, p99: nan, p999: nan, max: nan })
    };
    let readouts = modes
        .iter()
        .zip(&collected)
        .map(|((_, name), c)| {
            let camera_ms = p(&c.camera);
            ReadoutTiming {
                readout: name,
                frames: c.camera.len(),
                camera_frames_per_s: 1e3 / camera_ms.p50,
                camera_ms,
                prepare_ms: p(&c.prepare),
                estimator_ms: p(&c.estimator),
                pixels_listed: p(&c.listed),
                samples_shaded: p(&c.samples),
                bytes_per_frame: p(&c.bytes),
                read_again: c.read_again,
                nothing_to_draw_ms: Percentiles::of(&c.nothing),
            }
        })
        .collect();
    let settings = R::settings(s);
    Ok(ReadoutBench {
        machine: machine(),
        scenario: settings.name.to_string(),
        width: settings.intrinsics.width_px,
        height: settings.intrinsics.height_px,
        ticks,
        rounds,
        readouts,
    })
}

/// The benchmark as a table.
pub fn readout_table(b: &ReadoutBench) -> String {
    let mut t = format!(
        "{}: {} × {}, {} ticks × {} rounds a readout, {}\n\n",
        b.scenario, b.width, b.height, b.ticks, b.rounds, b.machine
    );
    t += "| readout | camera p50 / p99 (ms) | of which CPU p50 (ms) | camera frames/s | estimator p50 (ms) | pixels listed p50 | samples p50 | bytes a frame p50 | read again |\n";
    t += "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for r in &b.readouts {
        t += &format!(
            "| {} | {:.2} / {:.2} | {:.2} | {:.0} | {:.3} | {:.0} | {:.0} | {:.0} | {} |\n",
            r.readout,
            r.camera_ms.p50,
            r.camera_ms.p99,
            r.prepare_ms.p50,
            r.camera_frames_per_s,
            r.estimator_ms.p50,
            r.pixels_listed.p50,
            r.samples_shaded.p50,
            r.bytes_per_frame.p50,
            r.read_again
        );
    }
    for r in &b.readouts {
        if let Some(p) = r.nothing_to_draw_ms {
            t += &format!(
                "\nwith nothing to draw (windows that hold no pixel) a frame costs p50 {:.3} ms, p99 {:.3}\n",
                p.p50, p.p99
            );
        }
    }
    t
}
