//! `supervisor bench camera`: what the rendered measurement costs and how
//! accurate it is. Medians and tail percentiles, the machine named; never
//! asserted in a test.

use std::fmt::Write as _;
use std::time::Instant;

use super::estimate::{DetectionTrace, Estimator, EstimatorConfig};
use super::scene::{fivebar_scene, FivebarLook};
use crate::fivebar::model::FiveBar;
use camera::{cpu, GpuRenderer, Shading};
use estimator::{DetectorConfig, GreyImage};
use kinematics::{edges_of_cylinder, CameraModel, Intrinsics, Line};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// Percentiles of a sample set (same unit as the samples).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Percentiles {
    pub n: usize,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

impl Percentiles {
    /// Nearest-rank percentiles; `None` for an empty set.
    pub fn of(samples: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let at = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Self { n: v.len(), p50: at(0.5), p90: at(0.9), p99: at(0.99), p999: at(0.999), max: v[v.len() - 1] })
    }
}

/// The machine, in words (CPU model and count).
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{model}, {cpus} CPUs")
}

#[derive(Debug, Clone, Serialize)]
pub struct RenderTiming {
    pub backend: String,
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub samples_per_axis: u32,
    /// Render + readback into the caller's buffer, ms.
    pub frame_ms: Percentiles,
}

#[derive(Debug, Clone, Serialize)]
pub struct Accuracy {
    pub configurations: usize,
    /// Offset of each fitted edge from the analytic limb at the middle of its span, px.
    pub edge_offset_px: Percentiles,
    /// Displacement the angle error causes at the span's ends, px.
    pub edge_angle_px: Percentiles,
    /// |relative error of the leg's distance to the camera|, %.
    pub leg_depth_error_pct: Percentiles,
    /// End-effector position error (intersection of the lines), mm.
    pub end_effector_error_mm: Percentiles,
    /// The end-effector error times sin θ, θ the angle at which the true
    /// distal lines cross, mm: near the parallel (type 2) singularity the
    /// intersection's error grows as 1 / sin θ for the same sub-pixel
    /// edges; this is what the same lines would give crossing at right
    /// angles, the camera's share of the error.
    pub end_effector_error_sin_mm: Option<Percentiles>,
    /// The configuration with the largest end-effector error.
    pub worst_end_effector: Option<EndEffectorSample>,
}

/// One configuration's end-effector error and how its distal lines cross.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct EndEffectorSample {
    /// The true end-effector position (base frame), m.
    pub c_m: [f64; 2],
    pub error_mm: f64,
    /// The acute angle between the two true distal lines, degrees.
    pub crossing_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CameraBench {
    pub machine: String,
    pub render: Vec<RenderTiming>,
    pub cpu_reference_frame_ms: Option<Percentiles>,
    /// Detection of both legs (4 edges) in a 1280×1024 frame, µs.
    pub detection_us: Option<Percentiles>,
    pub accuracy: Option<Accuracy>,
    pub notes: Vec<String>,
}

fn default_camera(w: u32, h: u32) -> CameraModel {
    // same field of view at every size: f scales with the width
    let f = 1000.0 * f64::from(w) / 1280.0;
    CameraModel::from_axes(
        Intrinsics::centred(w, h, f, f),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .expect("fixed camera axes are valid")
}

/// Configurations over the workspace in the thesis's working and assembly modes.
fn sweep(robot: &FiveBar, count: usize) -> Vec<(Vector2<f64>, Vector2<f64>)> {
    let mut out = Vec::new();
    let mut k = 0u32;
    while out.len() < count && k < 10_000 {
        // a deterministic low-discrepancy walk over x ∈ [−0.2, 0.2], y ∈ [0.0, 0.3]
        let (fx, fy) = ((f64::from(k) * 0.618_034).fract(), (f64::from(k) * 0.414_214).fract());
        let c = Vector2::new(-0.2 + 0.4 * fx, 0.3 * fy);
        k += 1;
        let Ok(q) = robot.ik(&c) else { continue };
        if robot.fk(&q).is_ok_and(|b| (b - c).norm() < 1e-9) && robot.inverse_jacobian(&q, &c).is_ok() {
            out.push((c, q));
        }
    }
    out
}

fn time_renderer(g: &mut GpuRenderer, robot: &FiveBar, cam: &CameraModel, frames: usize) -> Percentiles {
    let configs = sweep(robot, 16);
    let mut buf = vec![0u8; cam.intrinsics.width_px as usize * cam.intrinsics.height_px as usize];
    let mut times = Vec::with_capacity(frames);
    for i in 0..frames + 5 {
        let (c, q) = configs[i % configs.len()];
        let scene = fivebar_scene(robot, &q, &c, cam, &FivebarLook::default(), Shading::default());
        let t = Instant::now();
        if g.render_into(&scene, &mut buf).is_err() {
            break;
        }
        if i >= 5 {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    Percentiles::of(&times).unwrap_or(Percentiles {
        n: 0,
        p50: f64::NAN,
        p90: f64::NAN,
        p99: f64::NAN,
        p999: f64::NAN,
        max: f64::NAN,
    })
}

/// Run the camera benchmark: `frames` timed frames per backend and size.
pub fn camera_bench(frames: usize, progress: &mut dyn FnMut(&str)) -> CameraBench {
    let robot = FiveBar::thesis();
    let mut notes = Vec::new();
    let mut render = Vec::new();
    for backend in ["gl", "vulkan"] {
        for (w, h) in [(640, 480), (1280, 1024)] {
            let cam = default_camera(w, h);
            match GpuRenderer::with_backends(cam.intrinsics, 4, Some(backend)) {
                Ok(mut g) => {
                    progress(&format!("render {backend} {w}×{h}"));
                    let frame_ms = time_renderer(&mut g, &robot, &cam, frames);
                    let a = g.adapter();
                    render.push(RenderTiming {
                        backend: backend.into(),
                        adapter: format!("{} ({})", a.name, a.backend),
                        width: w,
                        height: h,
                        samples_per_axis: 4,
                        frame_ms,
                    });
                }
                Err(e) => notes.push(format!("{backend}: {e}")),
            }
        }
    }
    // CPU reference, a few frames
    progress("CPU reference renderer 1280×1024");
    let cam = default_camera(1280, 1024);
    let configs = sweep(&robot, 40);
    let mut buf = vec![0u8; 1280 * 1024];
    let mut cpu_times = Vec::new();
    for (c, q) in configs.iter().take(5) {
        let scene = fivebar_scene(&robot, q, c, &cam, &FivebarLook::default(), Shading::default());
        let t = Instant::now();
        if cpu::render(&scene, &cam.intrinsics, 4, &mut buf).is_ok() {
            cpu_times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    // detection and accuracy on GPU frames (any backend)
    let mut detection = Vec::new();
    let mut acc = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    match GpuRenderer::new(cam.intrinsics, 4) {
        Ok(mut g) => {
            progress("detection and accuracy sweep 1280×1024");
            for (c, q) in &configs {
                let truth: [Line; 2] = match robot.distal_lines_b(q, c) {
                    Ok(l) => l.map(|l| l.transformed(&cam.c_from_b)),
                    Err(_) => continue,
                };
                let scene = fivebar_scene(&robot, q, c, &cam, &FivebarLook::default(), Shading::default());
                if g.render_into(&scene, &mut buf).is_err() {
                    continue;
                }
                let Some(image) = GreyImage::new(&buf, 1280, 1024) else { continue };
                let cfg = EstimatorConfig {
                    camera: cam,
                    leg_radius_m: 0.01,
                    leg_length_m: [0.35, 0.35],
                    detector: DetectorConfig::default(),
                };
                let mut est = Estimator::new(cfg, truth);
                for _ in 0..20 {
                    let t = Instant::now();
                    let obs = est.detect(&image, 0, &mut None);
                    detection.push(t.elapsed().as_secs_f64() * 1e6);
                    std::hint::black_box(obs);
                }
                let mut trace = DetectionTrace::default();
                let lines = est.update_from_image(&image, 0, Some(&mut trace));
                accumulate(&mut acc, &cam, &truth, &trace, &lines, c);
            }
        }
        Err(e) => notes.push(format!("detection and accuracy skipped: {e}")),
    }
    let accuracy = Percentiles::of(&acc.0).map(|edge_offset_px| Accuracy {
        configurations: configs.len(),
        edge_offset_px,
        edge_angle_px: Percentiles::of(&acc.1).unwrap_or(edge_offset_px),
        leg_depth_error_pct: Percentiles::of(&acc.2).unwrap_or(edge_offset_px),
        end_effector_error_mm: Percentiles::of(&acc.3.iter().map(|e| e.error_mm).collect::<Vec<_>>())
            .unwrap_or(edge_offset_px),
        end_effector_error_sin_mm: Percentiles::of(
            &acc.3.iter().map(|e| e.error_mm * e.crossing_deg.to_radians().sin()).collect::<Vec<_>>(),
        ),
        worst_end_effector: acc.3.iter().copied().max_by(|a, b| a.error_mm.total_cmp(&b.error_mm)),
    });
    CameraBench {
        machine: machine(),
        render,
        cpu_reference_frame_ms: Percentiles::of(&cpu_times),
        detection_us: Percentiles::of(&detection),
        accuracy,
        notes,
    }
}

type AccuracySamples = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<EndEffectorSample>);

fn accumulate(
    acc: &mut AccuracySamples,
    cam: &CameraModel,
    truth: &[Line; 2],
    trace: &DetectionTrace,
    lines: &crate::stage::Lines<2>,
    c: &Vector2<f64>,
) {
    for (leg, t) in truth.iter().enumerate() {
        let Ok(normals) = edges_of_cylinder(t, 0.01) else { continue };
        for (e, n) in normals.iter().enumerate() {
            let (Ok(exact), Some(fit)) = (cam.intrinsics.image_line_from_normal(n), trace.lines[leg][e]) else {
                continue;
            };
            let kept: Vec<Vector2<f64>> = trace.points[leg][e].iter().filter(|p| p.1).map(|p| p.0).collect();
            let (Some(a), Some(b)) = (kept.first(), kept.last()) else { continue };
            let on_fit = |p: &Vector2<f64>| p - Vector2::new(fit.x, fit.y) * fit.dot(&Vector3::new(p.x, p.y, 1.0));
            let dist = |p: Vector2<f64>| exact.dot(&Vector3::new(p.x, p.y, 1.0));
            let (da, db) = (dist(on_fit(a)), dist(on_fit(b)));
            acc.0.push(((da + db) / 2.0).abs());
            acc.1.push(((da - db) / 2.0).abs());
        }
        if lines.legs[leg].valid {
            let d_est = lines.legs[leg].line_c.h.norm();
            acc.2.push(((d_est - t.h.norm()) / t.h.norm()).abs() * 100.0);
        }
    }
    if let Some(p) = lines.point_b {
        let cos = truth[0].u.normalize().dot(&truth[1].u.normalize()).abs().min(1.0);
        acc.3.push(EndEffectorSample {
            c_m: [c.x, c.y],
            error_mm: (p.xy() - c).norm() * 1e3,
            crossing_deg: cos.acos().to_degrees(),
        });
    }
}

/// The report as a table.
pub fn camera_table(b: &CameraBench) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "camera benchmark on {}\n", b.machine);
    let _ = writeln!(t, "| render + readback | adapter | size | p50 (ms) | p90 | p99 | max | frames |");
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|");
    for r in &b.render {
        let p = r.frame_ms;
        let _ = writeln!(
            t,
            "| {} {}×{} supersamples | {} | {}×{} | {:.2} | {:.2} | {:.2} | {:.2} | {} |",
            r.backend,
            r.samples_per_axis,
            r.samples_per_axis,
            r.adapter,
            r.width,
            r.height,
            p.p50,
            p.p90,
            p.p99,
            p.max,
            p.n
        );
    }
    if let Some(p) = b.cpu_reference_frame_ms {
        let _ = writeln!(
            t,
            "| CPU reference | f64 | 1280×1024 | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
            p.p50, p.p90, p.p99, p.max, p.n
        );
    }
    if let Some(p) = b.detection_us {
        let _ = writeln!(
            t,
            "\ndetection of both legs (4 edges), 1280×1024: p50 {:.0} µs, p90 {:.0}, p99 {:.0}, max {:.0} ({} runs)",
            p.p50, p.p90, p.p99, p.max, p.n
        );
    }
    if let Some(a) = &b.accuracy {
        let _ = writeln!(t, "\naccuracy over {} configurations (4×4 supersamples, 8-bit):", a.configurations);
        for (name, p) in [
            ("edge offset (px)", a.edge_offset_px),
            ("edge angle, as px at the span's ends", a.edge_angle_px),
            ("leg depth error (%)", a.leg_depth_error_pct),
            ("end-effector error (mm)", a.end_effector_error_mm),
        ] {
            let _ = writeln!(t, "  {name:<38} p50 {:.4}  p90 {:.4}  p99 {:.4}  max {:.4}", p.p50, p.p90, p.p99, p.max);
        }
        if let Some(p) = a.end_effector_error_sin_mm {
            let name = "  × sin θ (lines crossing at θ)";
            let _ = writeln!(t, "  {name:<38} p50 {:.4}  p90 {:.4}  p99 {:.4}  max {:.4}", p.p50, p.p90, p.p99, p.max);
        }
        if let Some(w) = a.worst_end_effector {
            let _ = writeln!(
                t,
                "  largest end-effector error {:.3} mm at c = ({:.4}, {:.4}) m, where the distal lines cross at {:.2}° \
                 (the intersection's error grows as 1/sin θ near the parallel singularity)",
                w.error_mm, w.c_m[0], w.c_m[1], w.crossing_deg
            );
        }
    }
    for n in &b.notes {
        let _ = writeln!(t, "note: {n}");
    }
    t
}
