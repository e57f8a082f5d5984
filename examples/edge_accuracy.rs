//! Edge and pose accuracy of the rendered measurement over a sweep of
//! configurations, and the detection time, for each edge locator on the same
//! frames: `cargo run --release --example edge_accuracy [cpu|gpu] [samples]`.
//!
//! Environment: `POINTS="x,y;x,y"` (end-effector positions, m) replaces the
//! default list, `SWEEP=n` the first `n` configurations of `supervisor bench
//! camera`; `LOCATORS=pixel,area,level` picks the locators (default all
//! three); `VERBOSE=1` prints every edge; `REPS=n` timed detections per frame
//! and locator (default 50); `STEP=px` the spacing of the samples along the
//! edge (default the detector's); `FRAMES=dir` keeps the rendered frames there and
//! reuses them (a frame is rendered once per backend, supersampling and point).
//!
//! Per locator: the offset of each fitted edge from the analytic limb at the
//! middle of its span and its angle error as the displacement at the span's
//! ends (px, as `supervisor bench camera`), each leg's width error (px,
//! outward +) and depth error (%), the end-effector error (mm), and the time of
//! `Estimator::detect` (both legs, 4 edges), median and p99 (µs).
use std::time::Instant;

use camera::{Backend, Camera, CameraStage, RenderConfig};
use estimator::{DetectorConfig, EdgeLocator, GreyImage};
use kinematics::{edges_of_cylinder, CameraModel, Intrinsics};
use nalgebra::{Vector2, Vector3};
use robots::fivebar::build::Body;
use robots::fivebar::estimate::{DetectionTrace, Estimator, EstimatorConfig};
use robots::fivebar::model::FiveBar;
use robots::fivebar::scene::FivebarLook;
use robots::stage::JointState;

#[derive(Default)]
struct Stats {
    offset: Vec<f64>,
    angle: Vec<f64>,
    width: Vec<f64>,
    depth_pct: Vec<f64>,
    ee_mm: Vec<f64>,
    time_us: Vec<f64>,
    missing: usize,
}

fn pct(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1]
}

fn main() {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let backend = match std::env::args().nth(1).as_deref() {
        Some("cpu") => Backend::Cpu,
        _ => Backend::Gpu,
    };
    let samples: u32 = std::env::args().nth(2).map(|s| s.parse().expect("samples per axis")).unwrap_or(4);
    let cam = CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap();
    let robot = FiveBar::thesis();
    let cfg = RenderConfig { backend, samples_per_axis: samples, ..Default::default() };
    let mut camera = Camera::rendered(Body { robot, look: FivebarLook::default() }, cam, cfg).unwrap();
    println!("{}", camera.describe());
    let mut img = vec![0u8; camera.frame_len().unwrap_or(0)];
    let verbose = std::env::var("VERBOSE").is_ok();
    let reps: usize = std::env::var("REPS").map(|s| s.parse().expect("REPS")).unwrap_or(50);
    let frames_dir = std::env::var("FRAMES").ok();
    let step_px: f64 =
        std::env::var("STEP").map(|s| s.parse().expect("STEP (px)")).unwrap_or(DetectorConfig::default().step_px);
    let mut targets = vec![
        (0.0, 0.196),
        (-0.172, 0.030),
        (-0.05, 0.08),
        (0.036, 0.082),
        (0.092, 0.07),
        (0.193, 0.013),
        (0.104, 0.036),
        (0.1, 0.25),
        (-0.15, 0.2),
    ];
    if let Ok(n) = std::env::var("SWEEP") {
        // the configurations of `supervisor bench camera` (`src/bench.rs`)
        let count: usize = n.parse().expect("SWEEP: a count");
        targets.clear();
        let mut k = 0u32;
        while targets.len() < count && k < 10_000 {
            let (fx, fy) = ((f64::from(k) * 0.618_034).fract(), (f64::from(k) * 0.414_214).fract());
            let c = Vector2::new(-0.2 + 0.4 * fx, 0.3 * fy);
            k += 1;
            let Ok(q) = robot.ik(&c) else { continue };
            if robot.fk(&q).is_ok_and(|b| (b - c).norm() < 1e-9) && robot.inverse_jacobian(&q, &c).is_ok() {
                targets.push((c.x, c.y));
            }
        }
    }
    if let Ok(p) = std::env::var("POINTS") {
        targets = p
            .split(';')
            .map(|xy| {
                let v: Vec<f64> = xy.split(',').map(|t| t.trim().parse().expect("POINTS: x,y;x,y")).collect();
                (v[0], v[1])
            })
            .collect();
    }
    let locators: Vec<(&str, EdgeLocator)> = std::env::var("LOCATORS")
        .unwrap_or_else(|_| "pixel,area,level".into())
        .split(',')
        .map(|name| match name {
            "pixel" => ("pixel", EdgeLocator::PixelArea),
            "area" => ("area", EdgeLocator::Area),
            "level" => ("level", EdgeLocator::LevelCrossing),
            other => panic!("unknown locator {other} (pixel, area, level)"),
        })
        .collect();
    let mut stats: Vec<Stats> = locators.iter().map(|_| Stats::default()).collect();
    let tag = if backend == Backend::Cpu { "cpu" } else { "gpu" };
    for (x, y) in targets {
        let c = Vector2::new(x, y);
        let q = robot.ik(&c).unwrap();
        let truth_c = robot.distal_lines_b(&q, &c).unwrap().map(|l| l.transformed(&cam.c_from_b));
        let cached = frames_dir.as_ref().map(|d| format!("{d}/{tag}{samples}_{x}_{y}.raw"));
        match cached.as_ref().and_then(|f| std::fs::read(f).ok()) {
            Some(frame) if frame.len() == img.len() => img.copy_from_slice(&frame),
            _ => {
                camera.capture(&JointState::new(0, q, Vector2::zeros()), &mut img).unwrap();
                if let Some(f) = &cached {
                    std::fs::write(f, &img).unwrap();
                }
            }
        }
        let image = GreyImage::new(&img, 1280, 1024).unwrap();
        let exact: Vec<[Vector3<f64>; 2]> = (0..2)
            .map(|leg| {
                edges_of_cylinder(&truth_c[leg], 0.01)
                    .unwrap()
                    .map(|n| cam.intrinsics.image_line_from_normal(&n).unwrap())
            })
            .collect();
        let mut ests: Vec<Estimator> = locators
            .iter()
            .map(|(_, locator)| {
                let detector = DetectorConfig { locator: *locator, step_px, ..DetectorConfig::default() };
                Estimator::new(
                    EstimatorConfig { camera: cam, leg_radius_m: 0.01, leg_length_m: [0.35, 0.35], detector },
                    truth_c,
                )
            })
            .collect();
        // timing, the locators interleaved; every detection starts from the truth
        for _ in 0..reps {
            for (est, st) in ests.iter_mut().zip(stats.iter_mut()) {
                let t = Instant::now();
                let obs = est.detect(&image, 0, &mut None);
                st.time_us.push(t.elapsed().as_secs_f64() * 1e6);
                std::hint::black_box(obs);
            }
        }
        for ((est, st), (name, _)) in ests.iter_mut().zip(stats.iter_mut()).zip(&locators) {
            let mut trace = DetectionTrace::default();
            let lines = est.update_from_image(&image, 0, Some(&mut trace));
            for leg in 0..2 {
                let mut dist = [f64::NAN; 2];
                for e in 0..2 {
                    let Some(fit) = trace.lines[leg][e] else {
                        println!("  {name}: leg {leg} edge {e} not found at ({x},{y})");
                        st.missing += 1;
                        continue;
                    };
                    let pts: Vec<_> = trace.points[leg][e].iter().filter(|p| p.1).map(|p| p.0).collect();
                    let (p0, p1) = (pts[0], pts[pts.len() - 1]);
                    // signed distance (>0: outside) of the fitted line from the exact one at p
                    let off = |p: Vector2<f64>| {
                        let on = p - Vector2::new(fit.x, fit.y) * (fit.x * p.x + fit.y * p.y + fit.z);
                        exact[leg][e].x * on.x + exact[leg][e].y * on.y + exact[leg][e].z
                    };
                    let (da, db) = (off(p0), off(p1));
                    dist[e] = (da + db) / 2.0;
                    st.offset.push(dist[e].abs());
                    st.angle.push(((da - db) / 2.0).abs());
                    if verbose {
                        println!(
                            "  {name:5} ({x},{y}) leg {leg} edge {e}: {} pts, offset at start {da:+.4} end {db:+.4} mid {:+.4}",
                            pts.len(),
                            dist[e]
                        );
                    }
                }
                st.width.push(dist[0] + dist[1]);
                if lines.legs[leg].valid {
                    let (d, d0) = (lines.legs[leg].line_c.h.norm(), truth_c[leg].h.norm());
                    st.depth_pct.push((d - d0).abs() / d0 * 100.0);
                }
            }
            let ee = lines.point_b.map_or(f64::NAN, |p| (p.xy() - c).norm() * 1e3);
            st.ee_mm.push(ee);
            if verbose {
                println!("  {name:5} ({x},{y}) end-effector error {ee:.3} mm");
            }
        }
    }
    for ((name, _), st) in locators.iter().zip(&stats) {
        println!("locator {name}:");
        println!("  edge offset px (median, max): {:.4}, {:.4}", pct(&st.offset, 0.5), pct(&st.offset, 1.0));
        println!(
            "  edge angle px at the span's ends (median, max): {:.4}, {:.4}",
            pct(&st.angle, 0.5),
            pct(&st.angle, 1.0)
        );
        println!(
            "  leg width error px (outward +), per leg: {:?}",
            st.width.iter().map(|w| (w * 1e4).round() / 1e4).collect::<Vec<_>>()
        );
        println!("  leg depth error % (median, max): {:.4}, {:.4}", pct(&st.depth_pct, 0.5), pct(&st.depth_pct, 1.0));
        println!(
            "  end-effector error mm: {:?} (max {:.3})",
            st.ee_mm.iter().map(|w| (w * 1e3).round() / 1e3).collect::<Vec<_>>(),
            pct(&st.ee_mm, 1.0)
        );
        println!(
            "  detection of both legs µs (median, p99): {:.1}, {:.1} ({} runs){}",
            pct(&st.time_us, 0.5),
            pct(&st.time_us, 0.99),
            st.time_us.len(),
            if st.missing > 0 { format!(", {} edges not found", st.missing) } else { String::new() }
        );
    }
}
