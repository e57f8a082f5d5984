//! `supervisor bench camera`, for any robot: what the rendered measurement
//! of its scenario costs and how accurate it is, at the poses the robot
//! names ([`Frames::bench_poses`]). Each pose's state comes from the robot's
//! plant, its frames from its camera, its reading from its estimator, and
//! the truth from the camera's exact edges. Medians and tail percentiles,
//! the machine named; never asserted in a test.

use std::fmt::Write as _;
use std::time::Instant;

use camera::{cpu, CameraStage, GpuRenderer, Scene};
use estimator::{EdgePoints, EstimatorStage, FittedEdge, GreyImage};
use kinematics::Intrinsics;
use nalgebra::{Vector2, Vector3};
use plant::PlantStage;
use scenario::RendererName;
use serde::Serialize;

use crate::frame::{position_len, rendering, Frames, LegSizes, Scenes};
use crate::robot::{BuildError, Lines, Robot, State};
use crate::run::MAX_COORDS;
use crate::stage::Vocabulary;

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
    /// Nearest-rank percentiles of the finite samples; `None` for none.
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
    /// Offset of each fitted edge from the exact one at the middle of its span, px.
    pub edge_offset_px: Percentiles,
    /// Displacement the angle error causes at the span's ends, px.
    pub edge_angle_px: Percentiles,
    /// |relative error of the leg's distance to the camera|, %.
    pub leg_depth_error_pct: Percentiles,
    /// End-effector (platform) position error, mm.
    pub end_effector_error_mm: Percentiles,
    /// The end-effector error times sin θ, θ the smallest angle at which two
    /// true leg lines cross, mm: as the lines turn parallel (near a parallel,
    /// type 2, singularity) their intersection's error grows as 1 / sin θ for
    /// the same sub-pixel edges; this is what the same lines would give
    /// crossing at right angles, the camera's share of the error.
    pub end_effector_error_sin_mm: Option<Percentiles>,
    /// The configuration with the largest end-effector error.
    pub worst_end_effector: Option<EndEffectorSample>,
}

/// One configuration's end-effector error and how its leg lines cross.
#[derive(Debug, Clone, Serialize)]
pub struct EndEffectorSample {
    /// The true end-effector position (base frame), m.
    pub c_m: Vec<f64>,
    pub error_mm: f64,
    /// The smallest acute angle between two true leg lines, degrees.
    pub crossing_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CameraBench {
    pub machine: String,
    /// The scenario's name and how its legs are called, for the table.
    pub scenario: String,
    pub legs: Legs,
    pub render: Vec<RenderTiming>,
    pub cpu_reference_frame_ms: Option<Percentiles>,
    /// Reading one frame of the scenario's size: every observed leg's edges
    /// detected and the estimate from them (the estimator stage), µs.
    pub detection_us: Option<Percentiles>,
    pub accuracy: Option<Accuracy>,
    pub notes: Vec<String>,
}

/// The legs a frame shows and the frame's size and supersampling.
#[derive(Debug, Clone, Serialize)]
pub struct Legs {
    pub count: usize,
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub samples_per_axis: u32,
}

impl Legs {
    /// "both legs (4 edges)", "all 3 rods (6 edges)".
    fn phrase(&self) -> String {
        let legs = if self.count == 2 { "both".to_string() } else { format!("all {}", self.count) };
        format!("{legs} {}s ({} edges)", self.name, 2 * self.count)
    }
}

/// A bench pose: the scenario started there and the robot's state.
struct Placed<R: Robot> {
    pose: [f64; MAX_COORDS],
    scenario: R::Scenario,
    state: State<R>,
}

/// Timed frames per backend and size after five untimed ones.
const WARM_UP: usize = 5;
/// Frames the CPU reference renderer draws.
const CPU_FRAMES: usize = 5;
/// Poses the renderers cycle through.
const RENDER_POSES: usize = 16;
/// Timed readings of each pose's frame.
const READINGS: usize = 20;

/// Runs the camera benchmark on `s`: `frames` timed frames per backend and
/// size (640×480 at the scenario's field of view, and the scenario's own).
pub fn camera_bench<R: Frames>(
    s: &R::Scenario,
    frames: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<CameraBench, BuildError> {
    let placed: Vec<Placed<R>> = R::bench_poses(s)
        .into_iter()
        .filter_map(|pose| {
            let scenario = R::start_at(s, &pose);
            let state = R::plant(&scenario).ok()?.state();
            Some(Placed { pose, scenario, state })
        })
        .collect();
    let settings = R::settings(s);
    let k = settings.intrinsics;
    let samples = R::camera_mut(&mut s.clone()).render.samples_per_axis;
    let scenes_camera = R::camera(&rendering::<R>(s, Some(RendererName::Cpu)))?;
    let scenes: Vec<Scene> = placed.iter().filter_map(|p| scenes_camera.scene_at(&p.state).ok()).collect();
    let legs = Legs {
        count: R::Sizes::LEGS,
        name: R::LEG.into(),
        width: k.width_px,
        height: k.height_px,
        samples_per_axis: samples,
    };
    let mut notes = Vec::new();
    let mut render = Vec::new();
    let small = 640.0 / f64::from(k.width_px);
    let sizes = [Intrinsics::centred(640, 480, k.fx * small, k.fy * small), k];
    for backend in ["gl", "vulkan"] {
        for size in sizes.iter().take(if k.width_px == 640 && k.height_px == 480 { 1 } else { 2 }) {
            let (w, h) = (size.width_px, size.height_px);
            match GpuRenderer::with_backends(*size, samples, Some(backend)) {
                Ok(mut g) => {
                    progress(&format!("render {backend} {w}×{h}"));
                    let frame_ms = time_renderer(&mut g, &scenes[..scenes.len().min(RENDER_POSES)], frames);
                    let a = g.adapter();
                    render.push(RenderTiming {
                        backend: backend.into(),
                        adapter: format!("{} ({})", a.name, a.backend),
                        width: w,
                        height: h,
                        samples_per_axis: samples,
                        frame_ms,
                    });
                }
                Err(e) => notes.push(format!("{backend}: {e}")),
            }
        }
    }
    progress(&format!("CPU reference renderer {}×{}", k.width_px, k.height_px));
    let mut buf = vec![0u8; k.width_px as usize * k.height_px as usize];
    let mut cpu_times = Vec::new();
    for scene in scenes.iter().take(CPU_FRAMES) {
        let t = Instant::now();
        if cpu::render(scene, &k, samples, &mut buf).is_ok() {
            cpu_times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let mut detection = Vec::new();
    let mut acc = Samples::default();
    let exact_camera = R::camera(&{
        let mut ideal = s.clone();
        R::set_noise(&mut ideal, scenario::Noise::Ideal);
        ideal
    })?;
    match R::camera(&rendering::<R>(s, None)) {
        Ok(mut camera) => {
            progress(&format!("detection and accuracy sweep {}×{}", k.width_px, k.height_px));
            for p in &placed {
                let Ok(exact) = exact_camera.observe(&p.state) else { continue };
                if camera.capture(&p.state, &mut buf).is_err() {
                    continue;
                }
                let Some(image) = GreyImage::new(&buf, k.width_px, k.height_px) else { continue };
                let build = || R::estimator(&p.scenario);
                let (Ok(mut timed), Ok(mut est), Ok(mut truth)) = (build(), build(), build()) else { continue };
                // the readings straight after the frame, as the loop reads it
                for _ in 0..READINGS {
                    let t = Instant::now();
                    let lines = timed.update_from_image(&image, 0);
                    detection.push(t.elapsed().as_secs_f64() * 1e6);
                    std::hint::black_box(lines);
                }
                let truth = EstimatorStage::update(&mut truth, &exact);
                est.keep_edge_points(true);
                let lines = est.update_from_image(&image, 0);
                acc.add::<R>(&exact, &truth, &lines, est.edge_points(), est.fitted_edges(), &p.pose);
            }
        }
        Err(e) => notes.push(format!("detection and accuracy skipped: {e}")),
    }
    Ok(CameraBench {
        machine: machine(),
        scenario: settings.name.to_string(),
        legs,
        render,
        cpu_reference_frame_ms: Percentiles::of(&cpu_times),
        detection_us: Percentiles::of(&detection),
        accuracy: acc.accuracy(placed.len()),
        notes,
    })
}

fn time_renderer(g: &mut GpuRenderer, scenes: &[Scene], frames: usize) -> Percentiles {
    let (k, mut times) = (*g.intrinsics(), Vec::with_capacity(frames));
    let mut buf = vec![0u8; k.width_px as usize * k.height_px as usize];
    for i in 0..frames + WARM_UP {
        if scenes.is_empty() {
            break;
        }
        let t = Instant::now();
        if g.render_into(&scenes[i % scenes.len()], &mut buf).is_err() {
            break;
        }
        if i >= WARM_UP {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let nan = f64::NAN;
    Percentiles::of(&times).unwrap_or(Percentiles { n: 0, p50: nan, p90: nan, p99: nan, p999: nan, max: nan })
}

/// The accuracy samples of the configurations read so far.
#[derive(Default)]
pub(crate) struct Samples {
    edge_offset_px: Vec<f64>,
    edge_angle_px: Vec<f64>,
    depth_pct: Vec<f64>,
    end_effector: Vec<EndEffectorSample>,
}

impl Samples {
    /// One configuration at `pose`: its exact edges and true lines (the
    /// estimator's from the exact edges), the lines read from its frame and
    /// the edge points and fitted edges they came from.
    pub(crate) fn add<R: Frames>(
        &mut self,
        exact: &crate::robot::Edges<R>,
        truth: &Lines<R>,
        lines: &Lines<R>,
        points: &[[EdgePoints; 2]],
        fitted: &[[FittedEdge; 2]],
        pose: &[f64; MAX_COORDS],
    ) {
        for (leg, edges) in R::Sizes::leg_edges(exact).iter().enumerate() {
            let Some(edges) = edges else { continue };
            for (fit, pts) in fitted.get(leg).into_iter().flatten().zip(points.get(leg).into_iter().flatten()) {
                let Some((mid, ends)) = fit.and_then(|fit| edge_error(&edges.edges_px, &fit, pts)) else { continue };
                self.edge_offset_px.push(mid);
                self.edge_angle_px.push(ends);
            }
        }
        let true_legs = R::Sizes::leg_estimates(truth);
        for (leg, t) in R::Sizes::leg_estimates(lines).iter().zip(true_legs) {
            if leg.valid {
                let d = t.line_c.h.norm();
                self.depth_pct.push(((leg.line_c.h.norm() - d) / d).abs() * 100.0);
            }
        }
        if let Some(p) = R::Sizes::point_b(lines) {
            let n = position_len(R::POSE);
            let directions: Vec<Vector3<f64>> = true_legs.iter().map(|l| l.line_c.u.normalize()).collect();
            self.end_effector.push(EndEffectorSample {
                c_m: pose[..n].to_vec(),
                error_mm: (0..n).map(|i| (p[i] - pose[i]).powi(2)).sum::<f64>().sqrt() * 1e3,
                crossing_deg: smallest_crossing_deg(&directions),
            });
        }
    }

    pub(crate) fn accuracy(&self, configurations: usize) -> Option<Accuracy> {
        let edge_offset_px = Percentiles::of(&self.edge_offset_px)?;
        let e = &self.end_effector;
        let sin = |s: &EndEffectorSample| s.error_mm * s.crossing_deg.to_radians().sin();
        Some(Accuracy {
            configurations,
            edge_offset_px,
            edge_angle_px: Percentiles::of(&self.edge_angle_px).unwrap_or(edge_offset_px),
            leg_depth_error_pct: Percentiles::of(&self.depth_pct).unwrap_or(edge_offset_px),
            end_effector_error_mm: Percentiles::of(&e.iter().map(|s| s.error_mm).collect::<Vec<_>>())
                .unwrap_or(edge_offset_px),
            end_effector_error_sin_mm: Percentiles::of(&e.iter().map(sin).collect::<Vec<_>>()),
            worst_end_effector: e.iter().max_by(|a, b| a.error_mm.total_cmp(&b.error_mm)).cloned(),
        })
    }
}

/// How far a fitted edge lies from the nearer of a leg's two exact edges
/// (pixel lines with unit normals): at the middle of the span of the points
/// the fit kept, and half the difference at its two ends (the angle error
/// as px); `None` where the fit kept no point.
fn edge_error(exact: &[Vector3<f64>; 2], fit: &Vector3<f64>, points: &EdgePoints) -> Option<(f64, f64)> {
    let mut kept = points.iter().filter(|p| p.1).map(|p| p.0);
    let a = kept.next()?;
    let b = kept.next_back().unwrap_or(a);
    let on_fit = |p: Vector2<f64>| p - Vector2::new(fit.x, fit.y) * fit.dot(&Vector3::new(p.x, p.y, 1.0));
    let (a, b) = (on_fit(a), on_fit(b));
    exact
        .iter()
        .map(|l| {
            let dist = |p: Vector2<f64>| l.dot(&Vector3::new(p.x, p.y, 1.0));
            let (da, db) = (dist(a), dist(b));
            (((da + db) / 2.0).abs(), ((da - db) / 2.0).abs())
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

/// The smallest acute angle (degrees) between two of the unit `directions`.
fn smallest_crossing_deg(directions: &[Vector3<f64>]) -> f64 {
    let mut cos = 0.0_f64;
    for (i, a) in directions.iter().enumerate() {
        for b in &directions[i + 1..] {
            cos = cos.max(a.dot(b).abs().min(1.0));
        }
    }
    cos.acos().to_degrees()
}

/// The report as a table.
pub fn camera_table(b: &CameraBench) -> String {
    let mut t = String::new();
    let l = &b.legs;
    let size = format!("{}×{}", l.width, l.height);
    let _ = writeln!(t, "camera benchmark of {} on {}\n", b.scenario, b.machine);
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
            "| CPU reference | f64 | {size} | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
            p.p50, p.p90, p.p99, p.max, p.n
        );
    }
    if let Some(p) = b.detection_us {
        let _ = writeln!(
            t,
            "\ndetection of {} and the estimate, {size}: p50 {:.0} µs, p90 {:.0}, p99 {:.0}, max {:.0} ({} runs)",
            l.phrase(),
            p.p50,
            p.p90,
            p.p99,
            p.max,
            p.n
        );
    }
    if let Some(a) = &b.accuracy {
        let s = l.samples_per_axis;
        let _ = writeln!(t, "\naccuracy over {} configurations ({s}×{s} supersamples, 8-bit):", a.configurations);
        for (name, p) in [
            ("edge offset (px)", a.edge_offset_px),
            ("edge angle, as px at the span's ends", a.edge_angle_px),
            (&format!("{} depth error (%)", l.name), a.leg_depth_error_pct),
            ("end-effector error (mm)", a.end_effector_error_mm),
        ] {
            let _ = writeln!(t, "  {name:<38} p50 {:.4}  p90 {:.4}  p99 {:.4}  max {:.4}", p.p50, p.p90, p.p99, p.max);
        }
        if let Some(p) = a.end_effector_error_sin_mm {
            let name = "  × sin θ (lines crossing at θ)";
            let _ = writeln!(t, "  {name:<38} p50 {:.4}  p90 {:.4}  p99 {:.4}  max {:.4}", p.p50, p.p90, p.p99, p.max);
        }
        if let Some(w) = &a.worst_end_effector {
            let c = w.c_m.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", ");
            let lines = if l.count == 2 { format!("the {} lines", l.name) } else { format!("two {} lines", l.name) };
            let _ = writeln!(
                t,
                "  largest end-effector error {:.3} mm at c = ({c}) m, where {lines} cross at {:.2}° \
                 (the intersection's error grows as 1/sin θ as the lines turn parallel)",
                w.error_mm, w.crossing_deg
            );
        }
    }
    for n in &b.notes {
        let _ = writeln!(t, "note: {n}");
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank_over_the_finite_samples() {
        let v: Vec<f64> = (1..=1000).map(f64::from).chain([f64::NAN, f64::INFINITY]).collect();
        let p = Percentiles::of(&v).unwrap();
        assert_eq!((p.n, p.p50, p.p90, p.p99, p.p999, p.max), (1000, 500.0, 900.0, 990.0, 999.0, 1000.0));
        let one = Percentiles::of(&[3.0]).unwrap();
        assert_eq!((one.p50, one.max), (3.0, 3.0));
        assert!(Percentiles::of(&[f64::NAN]).is_none());
    }

    #[test]
    fn an_edge_is_measured_against_the_nearer_exact_edge() {
        // exact edges x = 10 and x = 30; a fit tilted about x = 10.5 over y ∈ [0, 100]
        let exact = [Vector3::new(1.0, 0.0, -10.0), Vector3::new(-1.0, 0.0, 30.0)];
        let tilt = 0.01_f64;
        let n = Vector2::new(1.0, -tilt).normalize();
        let fit = Vector3::new(n.x, n.y, -n.dot(&Vector2::new(10.5, 50.0)));
        let points: EdgePoints =
            vec![(Vector2::new(9.0, 0.0), true), (Vector2::new(0.0, 50.0), false), (Vector2::new(11.0, 100.0), true)];
        let (mid, ends) = edge_error(&exact, &fit, &points).unwrap();
        assert!((mid - 0.5).abs() < 1e-3, "{mid}");
        assert!((ends - 0.5).abs() < 1e-3, "{ends}");
        // the same fit read against the edges swapped: the same numbers
        assert_eq!(edge_error(&[exact[1], exact[0]], &fit, &points), Some((mid, ends)));
        assert!(edge_error(&exact, &fit, &vec![(Vector2::new(9.0, 0.0), false)]).is_none());
    }

    #[test]
    fn the_crossing_is_the_smallest_angle_between_two_lines() {
        let d = |deg: f64| Vector3::new(deg.to_radians().cos(), deg.to_radians().sin(), 0.0);
        assert!((smallest_crossing_deg(&[d(0.0), d(120.0)]) - 60.0).abs() < 1e-9);
        assert!((smallest_crossing_deg(&[d(0.0), d(100.0), d(-30.0)]) - 30.0).abs() < 1e-9);
        assert!((smallest_crossing_deg(&[d(10.0), -d(10.0)])).abs() < 1e-6);
    }

    #[test]
    fn the_legs_are_named_by_count() {
        let legs = |count, name: &str| Legs { count, name: name.into(), width: 1, height: 1, samples_per_axis: 1 };
        assert_eq!(legs(2, "leg").phrase(), "both legs (4 edges)");
        assert_eq!(legs(3, "rod").phrase(), "all 3 rods (6 edges)");
    }
}
