#![allow(clippy::needless_range_loop)]
//! Edge and pose accuracy of the rendered measurement over a sweep of
//! configurations: `cargo run --release --example edge_accuracy [cpu|gpu] [samples]`.
use camera::{Backend, RenderConfig, RenderingCamera};
use estimator::{DetectorConfig, Estimator, EstimatorConfig, GreyImage};
use kinematics::stage::PlantState;
use kinematics::{edges_of_cylinder, CameraModel, FiveBar, Intrinsics};
use nalgebra::{Vector2, Vector3};

fn main() {
    let backend = match std::env::args().nth(1).as_deref() {
        Some("cpu") => Backend::Cpu,
        _ => Backend::Gpu,
    };
    let samples: u32 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(4);
    let cam = CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap();
    let robot = FiveBar::thesis();
    let cfg = RenderConfig { backend, samples_per_axis: samples, ..Default::default() };
    let mut camera = RenderingCamera::new(robot, cam, cfg).unwrap();
    println!("{}", camera.renderer().describe());
    let mut img = vec![0u8; camera.frame_len()];
    let verbose = std::env::var("VERBOSE").is_ok();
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
    if let Ok(p) = std::env::var("POINTS") {
        targets = p
            .split(';')
            .map(|xy| {
                let v: Vec<f64> = xy.split(',').map(|t| t.parse().unwrap()).collect();
                (v[0], v[1])
            })
            .collect();
    }
    let (mut off, mut ang, mut width, mut pos) = (vec![], vec![], vec![], vec![]);
    for (x, y) in targets {
        let c = Vector2::new(x, y);
        let q = robot.ik(&c).unwrap();
        let truth_c = robot.distal_lines_b(&q, &c).unwrap().map(|l| l.transformed(&cam.c_from_b));
        camera.capture(&PlantState { stamp_ns: 0, q, qdot: Vector2::zeros() }, &mut img).unwrap();
        let mut est = Estimator::new(
            EstimatorConfig {
                camera: cam,
                leg_radius_m: 0.01,
                leg_length_m: [0.35, 0.35],
                detector: if std::env::var("LOCATOR").is_ok_and(|v| v == "area") {
                    DetectorConfig { locator: estimator::detector::EdgeLocator::Area, ..DetectorConfig::default() }
                } else {
                    DetectorConfig::default()
                },
            },
            truth_c,
        );
        let image = GreyImage::new(&img, 1280, 1024).unwrap();
        let mut trace = estimator::DetectionTrace::default();
        let lines = est.update_from_image(&image, 0, Some(&mut trace));
        for leg in 0..2 {
            let exact = edges_of_cylinder(&truth_c[leg], 0.01)
                .unwrap()
                .map(|n| cam.intrinsics.image_line_from_normal(&n).unwrap());
            let mut dist = [0.0; 2];
            for e in 0..2 {
                let Some(fit) = trace.lines[leg][e] else {
                    println!("  leg {leg} edge {e} not found at ({x},{y})");
                    continue;
                };
                // offset error at the ends of the sampled points, angle error
                let pts: Vec<_> = trace.points[leg][e].iter().filter(|p| p.1).map(|p| p.0).collect();
                let (p0, p1) = (pts[0], pts[pts.len() - 1]);
                for p in [p0, p1] {
                    // distance along the normal between the two lines at p
                    let on = p - Vector2::new(fit.x, fit.y) * (fit.x * p.x + fit.y * p.y + fit.z);
                    off.push((exact[e].x * on.x + exact[e].y * on.y + exact[e].z).abs());
                }
                ang.push((fit.x * exact[e].y - fit.y * exact[e].x).abs().asin().abs() * (p1 - p0).norm());
                let mid = (p0 + p1) / 2.0;
                let on = mid - Vector2::new(fit.x, fit.y) * (fit.x * mid.x + fit.y * mid.y + fit.z);
                dist[e] = exact[e].x * on.x + exact[e].y * on.y + exact[e].z; // >0: fitted edge outside the exact one
                if verbose {
                    let da = {
                        let on = p0 - Vector2::new(fit.x, fit.y) * (fit.x * p0.x + fit.y * p0.y + fit.z);
                        exact[e].x * on.x + exact[e].y * on.y + exact[e].z
                    };
                    let db = {
                        let on = p1 - Vector2::new(fit.x, fit.y) * (fit.x * p1.x + fit.y * p1.y + fit.z);
                        exact[e].x * on.x + exact[e].y * on.y + exact[e].z
                    };
                    println!(
                        "  ({x},{y}) leg {leg} edge {e}: {} pts, offset at start {da:+.4} end {db:+.4} mid {:+.4}",
                        pts.len(),
                        dist[e]
                    );
                }
            }
            width.push(dist[0] + dist[1]);
        }
        if let Some(p) = lines.end_effector_b {
            pos.push((p.xy() - c).norm() * 1e3);
        }
    }
    let stats = |v: &Vec<f64>| {
        let mut s = v.clone();
        s.sort_by(|a, b| a.total_cmp(b));
        (s[s.len() / 2], s[s.len() - 1])
    };
    println!("edge offset error px (median, max): {:?}", stats(&off));
    println!("edge angle error as px over the edge (median, max): {:?}", stats(&ang));
    println!(
        "leg width error px (outward +), per leg: {:?}",
        width.iter().map(|w| (w * 1000.0).round() / 1000.0).collect::<Vec<_>>()
    );
    println!("end-effector error mm: {:?}", pos.iter().map(|w| (w * 1000.0).round() / 1000.0).collect::<Vec<_>>());
}
