//! Golden-image and geometric tests of the rendering camera and the edge
//! detector. Run with `WGPU_BACKEND=gl` and `WGPU_BACKEND=vulkan` in CI (the
//! GPU path picks its backend from the environment).
//!
//! References: `tests/golden/*.png`, rendered by this renderer on Mesa
//! llvmpipe (LLVM 15.0.6, 256 bits) through GL/EGL, 4×4 supersamples.
//! GL and Vulkan (lavapipe) agree with them and with the f64 CPU reference to
//! within the tolerance below: a supersample that lies within ~1e-6 px of a
//! silhouette can land on either side in f32, changing its pixel by
//! contrast/16 (≤ 16 grey levels); that happens to a few dozen pixels, at
//! joints and along edges. A missing or mismatched reference fails unless
//! `UPDATE_GOLDEN=1`; actual and difference images go to `target/golden/`.
#![allow(clippy::needless_range_loop)] // legs and edges are indexed in pairs

use std::path::{Path, PathBuf};

use camera::{cpu, GpuRenderer, Scene, Shading};
use estimator::{DetectorConfig, GreyImage};
use kinematics::{edges_of_cylinder, CameraModel, Intrinsics, Line};
use nalgebra::{Vector2, Vector3};
use robots::fivebar::estimate::{DetectionTrace, Estimator, EstimatorConfig};
use robots::fivebar::model::FiveBar;
use robots::fivebar::scene::{fivebar_scene, FivebarLook};

/// Largest difference allowed at any pixel (one supersample flipping).
const MAX_PIXEL_DIFF: i32 = 16;
/// Largest share of pixels allowed to differ by more than one grey level.
const MAX_DIFFERING_SHARE: f64 = 5e-4;

fn camera_model() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

fn scene_at(c: Vector2<f64>) -> (Scene, [Line; 2]) {
    let robot = FiveBar::thesis();
    let q = robot.ik(&c).unwrap();
    let cam = camera_model();
    let lines = robot.distal_lines_b(&q, &c).unwrap().map(|l| l.transformed(&cam.c_from_b));
    (fivebar_scene(&robot, &q, &c, &cam, &FivebarLook::default(), Shading::default()), lines)
}

fn gpu() -> GpuRenderer {
    match GpuRenderer::new(camera_model().intrinsics, 4) {
        Ok(g) => g,
        Err(e) => panic!("the GPU renderer is required for these tests: {e}"),
    }
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Saves a frame `width` pixels wide.
fn save(path: &Path, pixels: &[u8], width: u32) {
    let height = pixels.len() as u32 / width;
    image::GrayImage::from_raw(width, height, pixels.to_vec()).unwrap().save(path).unwrap();
}

/// `(max |diff|, share of pixels differing by more than 1)`, and the diff image.
fn compare(a: &[u8], b: &[u8]) -> (i32, f64, Vec<u8>) {
    let diff: Vec<i32> = a.iter().zip(b).map(|(x, y)| i32::from(*x) - i32::from(*y)).collect();
    let max = diff.iter().map(|d| d.abs()).max().unwrap_or(0);
    let share = diff.iter().filter(|d| d.abs() > 1).count() as f64 / diff.len() as f64;
    let img = diff.iter().map(|d| (128 + 8 * d).clamp(0, 255) as u8).collect();
    (max, share, img)
}

fn check_golden(name: &str, actual: &[u8], width: u32) {
    let reference = golden_dir().join(format!("{name}.png"));
    save(&out_dir().join(format!("{name}-actual.png")), actual, width);
    let update = std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1");
    match image::open(&reference) {
        Ok(img) => {
            let expected = img.to_luma8().into_raw();
            assert!(
                expected.len() == actual.len() && img.width() == width,
                "{name}: reference has another size ({}×{})",
                img.width(),
                img.height()
            );
            let (max, share, diff) = compare(actual, &expected);
            save(&out_dir().join(format!("{name}-diff.png")), &diff, width);
            if update && (max > 0) {
                save(&reference, actual, width);
                return;
            }
            assert!(
                max <= MAX_PIXEL_DIFF && share <= MAX_DIFFERING_SHARE,
                "{name}: max |diff| {max}, {:.4}% of pixels differ by > 1 (see target/golden/{name}-diff.png)",
                share * 100.0
            );
        }
        Err(e) => {
            if update {
                save(&reference, actual, width);
            } else {
                panic!(
                    "{name}: reference {} missing or unreadable ({e}); run with UPDATE_GOLDEN=1 to create it",
                    reference.display()
                );
            }
        }
    }
}

#[test]
fn rendered_frames_match_the_golden_references() {
    let mut g = gpu();
    let mut frame = vec![0u8; 1280 * 1024];
    for (name, c) in [("fivebar-c0", Vector2::new(0.0, 0.196)), ("fivebar-cd3", Vector2::new(0.036, 0.082))] {
        let (scene, _) = scene_at(c);
        g.render_into(&scene, &mut frame).unwrap();
        check_golden(name, &frame, 1280);
    }
}

/// Rendering over a buffer the caller filled with the background (the
/// camera process's loan) gives the same frame as rendering into any
/// buffer, here one full of another frame and of noise; a buffer of the
/// wrong size is refused and left as it was.
#[test]
fn rendering_over_the_background_gives_the_same_frame() {
    let mut g = gpu();
    let (scene, _) = scene_at(Vector2::new(0.036, 0.082));
    let mut into: Vec<u8> = (0..1280 * 1024).map(|i: usize| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    g.render_into(&scene, &mut into).unwrap();
    let mut over = vec![scene.shading.background_grey(); 1280 * 1024];
    g.render_over_background(&scene, &mut over).unwrap();
    assert!(into == over, "render_over_background differs from render_into");
    assert!(over.iter().filter(|&&p| p != scene.shading.background_grey()).count() > 10_000, "legs drawn");
    let mut short = vec![7u8; 1280 * 1024 - 1];
    assert!(g.render_into(&scene, &mut short).is_err());
    assert!(g.render_over_background(&scene, &mut short).is_err());
    assert!(short.iter().all(|&p| p == 7), "a refused buffer is left alone");
}

#[test]
fn gpu_frames_match_the_cpu_reference() {
    let mut g = gpu();
    let (mut a, mut b) = (vec![0u8; 1280 * 1024], vec![0u8; 1280 * 1024]);
    for c in [Vector2::new(0.0, 0.196), Vector2::new(-0.172, 0.030), Vector2::new(0.104, 0.036)] {
        let (scene, _) = scene_at(c);
        g.render_into(&scene, &mut a).unwrap();
        cpu::render(&scene, &camera_model().intrinsics, 4, &mut b).unwrap();
        let (max, share, _) = compare(&a, &b);
        assert!(max <= MAX_PIXEL_DIFF && share <= MAX_DIFFERING_SHARE, "at {c}: max {max}, share {share}");
    }
}

/// With exact coverage of the single-limb pixels, the GPU (f32) and the
/// f64 CPU reference draw the same frames (the same tolerance), the frames
/// differ from the supersampled ones on the rims only, and the fitted
/// edges lie as near the true limbs.
#[test]
fn exact_coverage_frames_match_the_cpu_reference_and_their_edges_the_geometry() {
    let mut g = gpu();
    g.set_coverage(camera::Coverage::Exact);
    let mut sampled = gpu();
    let k = camera_model().intrinsics;
    let (mut a, mut b, mut c) = (vec![0u8; 1280 * 1024], vec![0u8; 1280 * 1024], vec![0u8; 1280 * 1024]);
    let (mut worst_exact, mut worst_sampled) = (0.0f64, 0.0f64);
    for p in
        [Vector2::new(0.0, 0.196), Vector2::new(-0.172, 0.030), Vector2::new(0.036, 0.082), Vector2::new(0.1, 0.25)]
    {
        let (scene, truth) = scene_at(p);
        g.render_into(&scene, &mut a).unwrap();
        cpu::render_with(&scene, &k, 4, camera::Coverage::Exact, &mut b).unwrap();
        let (max, share, _) = compare(&a, &b);
        assert!(max <= MAX_PIXEL_DIFF && share <= MAX_DIFFERING_SHARE, "at {p}: max {max}, share {share}");
        sampled.render_into(&scene, &mut c).unwrap();
        let changed = a.iter().zip(&c).filter(|(x, y)| x != y).count();
        assert!(changed > 500 && changed < 20_000, "at {p}: {changed} pixels differ from 4 × 4");
        for (offset, angle) in edge_errors(&a, &truth) {
            worst_exact = worst_exact.max(offset.max(angle));
        }
        for (offset, angle) in edge_errors(&c, &truth) {
            worst_sampled = worst_sampled.max(offset.max(angle));
        }
    }
    // both sit at the locator's own floor (the shading's curvature at a
    // limb): measured 0.0065 px exact, 0.0061 px 4 × 4
    eprintln!("edges: exact coverage within {worst_exact:.4} px, 4 × 4 within {worst_sampled:.4} px");
    assert!(worst_exact <= 0.01 && worst_sampled <= 0.01, "exact {worst_exact} px, 4 × 4 {worst_sampled} px");
}

/// Offset (at the middle of the fitted span) and angle error (as the
/// displacement it causes at the span's ends) of each fitted edge against the
/// analytic projection of the cylinder's limbs, in px.
fn edge_errors(frame: &[u8], truth: &[Line; 2]) -> Vec<(f64, f64)> {
    let cam = camera_model();
    let cfg = EstimatorConfig {
        camera: cam,
        leg_radius_m: 0.01,
        leg_length_m: [0.35, 0.35],
        detector: DetectorConfig::default(),
    };
    let mut est = Estimator::new(cfg, *truth);
    let mut trace = DetectionTrace::default();
    let lines = est.update_from_image(&GreyImage::new(frame, 1280, 1024).unwrap(), 0, Some(&mut trace));
    assert!(lines.all_valid());
    let mut out = vec![];
    for leg in 0..2 {
        let exact =
            edges_of_cylinder(&truth[leg], 0.01).unwrap().map(|n| cam.intrinsics.image_line_from_normal(&n).unwrap());
        for e in 0..2 {
            let fit = trace.lines[leg][e].unwrap();
            let kept: Vec<Vector2<f64>> = trace.points[leg][e].iter().filter(|p| p.1).map(|p| p.0).collect();
            let (a, b) = (kept[0], kept[kept.len() - 1]);
            let on_fit = |p: Vector2<f64>| p - Vector2::new(fit.x, fit.y) * fit.dot(&Vector3::new(p.x, p.y, 1.0));
            let dist = |p: Vector2<f64>| exact[e].dot(&Vector3::new(p.x, p.y, 1.0));
            let (da, db) = (dist(on_fit(a)), dist(on_fit(b)));
            out.push((((da + db) / 2.0).abs(), ((da - db) / 2.0).abs()));
        }
    }
    out
}

#[test]
fn rendered_edges_lie_where_geometry_says() {
    let mut g = gpu();
    let mut frame = vec![0u8; 1280 * 1024];
    let configs = [
        (0.0, 0.196),
        (-0.172, 0.030),
        (-0.05, 0.08),
        (0.036, 0.082),
        (0.092, 0.07),
        (0.193, 0.013),
        (0.104, 0.036),
        (0.1, 0.25),
    ];
    let mut worst = (0.0f64, 0.0f64);
    for (x, y) in configs {
        let (scene, truth) = scene_at(Vector2::new(x, y));
        g.render_into(&scene, &mut frame).unwrap();
        for (offset, angle) in edge_errors(&frame, &truth) {
            assert!(offset <= 0.05, "offset error {offset:.4} px at ({x}, {y})");
            assert!(angle <= 0.05, "angle error {angle:.4} px at ({x}, {y})");
            worst = (worst.0.max(offset), worst.1.max(angle));
        }
    }
    eprintln!("worst offset error {:.4} px, worst angle error {:.4} px", worst.0, worst.1);
}

#[test]
fn point_sampling_is_much_less_accurate_than_area_sampling() {
    // the quantisation floor of point sampling shows in the edge fit
    let mut point = GpuRenderer::new(camera_model().intrinsics, 1).unwrap();
    let mut area = gpu();
    let (scene, truth) = scene_at(Vector2::new(0.036, 0.082));
    let (mut a, mut b) = (vec![0u8; 1280 * 1024], vec![0u8; 1280 * 1024]);
    point.render_into(&scene, &mut a).unwrap();
    area.render_into(&scene, &mut b).unwrap();
    let residual = |frame: &[u8]| {
        let cfg = EstimatorConfig {
            camera: camera_model(),
            leg_radius_m: 0.01,
            leg_length_m: [0.35, 0.35],
            detector: DetectorConfig::default(),
        };
        let lines = Estimator::new(cfg, truth).update_from_image(&GreyImage::new(frame, 1280, 1024).unwrap(), 0, None);
        lines.legs.iter().map(|l| l.residual_px).fold(0.0, f64::max)
    };
    let (rp, ra) = (residual(&a), residual(&b));
    assert!(rp > 2.0 * ra, "point sampling residual {rp:.3} px vs area sampling {ra:.3} px");
}

/// The Delta's default scene (`scenarios/delta.toml`): its calibrated
/// camera, the true robot with its platform at `p`, the forearms' lines.
mod delta {
    use super::*;
    use robots::delta::estimate::{DetectionTrace, Estimator, EstimatorConfig};
    use robots::delta::model::Delta;
    use robots::delta::scene::{delta_dome_shading, delta_scene, DeltaLook};
    use robots::Robot;

    pub fn camera() -> CameraModel {
        let s = robots::delta::Delta::parse(robots::delta::Delta::DEFAULT_SCENARIO, Path::new("delta.toml")).unwrap();
        s.camera_model().unwrap()
    }

    pub fn scene_at(p: Vector3<f64>) -> (Scene, [Line; 3]) {
        let robot = Delta::default_delta();
        let theta = robot.ik(&p).unwrap();
        let cam = camera();
        let lines = robot.forearm_lines_c(&p, &theta, &cam.c_from_b).unwrap();
        (delta_scene(&robot, &p, &theta, &cam, &DeltaLook::default(), delta_dome_shading()).unwrap(), lines)
    }

    /// Offset and angle error (px, as in `edge_errors`) of each fitted
    /// forearm edge, and the platform point's error (m).
    pub fn errors(frame: &[u8], p: Vector3<f64>, truth: &[Line; 3]) -> (Vec<(f64, f64)>, f64) {
        let cam = camera();
        let cfg = EstimatorConfig::new(cam, Delta::default_delta());
        let mut est = Estimator::new(cfg, p).unwrap();
        let mut trace = DetectionTrace::default();
        let k = cam.intrinsics;
        let lines =
            est.update_from_image(&GreyImage::new(frame, k.width_px, k.height_px).unwrap(), 0, Some(&mut trace));
        assert!(lines.all_valid(), "every forearm found at {p:?}");
        let mut out = vec![];
        for (leg, line) in truth.iter().enumerate() {
            let exact =
                edges_of_cylinder(line, 0.008).unwrap().map(|n| cam.intrinsics.image_line_from_normal(&n).unwrap());
            // the fitted pair may come in either order
            for fit in trace.lines[leg].iter().map(|f| f.unwrap()) {
                let e = if (fit - exact[0]).norm().min((fit + exact[0]).norm())
                    < (fit - exact[1]).norm().min((fit + exact[1]).norm())
                {
                    exact[0]
                } else {
                    exact[1]
                };
                let e = if e.dot(&fit) < 0.0 { -e } else { e };
                let kept: Vec<Vector2<f64>> = trace.points[leg].iter().flatten().filter(|p| p.1).map(|p| p.0).collect();
                let on_fit = |q: Vector2<f64>| q - Vector2::new(fit.x, fit.y) * fit.dot(&Vector3::new(q.x, q.y, 1.0));
                let dist = |q: Vector2<f64>| e.dot(&Vector3::new(q.x, q.y, 1.0));
                let (a, b) = (kept[0], kept[kept.len() - 1]);
                let (da, db) = (dist(on_fit(a)), dist(on_fit(b)));
                out.push((((da + db) / 2.0).abs(), ((da - db) / 2.0).abs()));
            }
        }
        (out, (lines.point_b.unwrap() - p).norm())
    }
}

#[test]
fn the_delta_frame_at_p0_matches_its_golden_reference() {
    let k = delta::camera().intrinsics;
    let mut g = GpuRenderer::new(k, 4).unwrap();
    let mut frame = vec![0u8; (k.width_px * k.height_px) as usize];
    let (scene, _) = delta::scene_at(Vector3::new(0.0, 0.0, -0.60));
    g.render_into(&scene, &mut frame).unwrap();
    check_golden("delta-p0", &frame, k.width_px);
}

/// Over the working box (its corners, the start, the experiment's targets)
/// every forearm's fitted edges lie on the geometric ones, and the
/// estimator's platform point is within a quarter of a millimetre (0.03–0.04
/// mm RMS about a point, `examples/delta_accuracy.rs`).
#[test]
fn delta_rendered_edges_and_platform_lie_where_geometry_says() {
    let k = delta::camera().intrinsics;
    let mut g = GpuRenderer::new(k, 8).unwrap();
    let mut frame = vec![0u8; (k.width_px * k.height_px) as usize];
    // the start, the experiment's targets, the box's corners
    let mut points: Vec<Vector3<f64>> = [
        [0.0, 0.0, -0.60],
        [0.12, 0.10, -0.52],
        [-0.15, 0.08, -0.72],
        [0.06, -0.15, -0.80],
        [-0.12, -0.12, -0.58],
        [0.0, 0.0, -0.50],
    ]
    .into_iter()
    .map(Vector3::from)
    .collect();
    for x in [-0.2, 0.2] {
        for y in [-0.2, 0.2] {
            for z in [-0.85, -0.45] {
                points.push(Vector3::new(x, y, z));
            }
        }
    }
    let (mut worst_edge, mut worst_p) = (0.0f64, 0.0f64);
    for p in points {
        let (scene, truth) = delta::scene_at(p);
        g.render_into(&scene, &mut frame).unwrap();
        let (edges, p_err) = delta::errors(&frame, p, &truth);
        for (offset, angle) in edges {
            assert!(offset <= 0.05 && angle <= 0.05, "edge error {offset:.4} / {angle:.4} px at {p:?}");
            worst_edge = worst_edge.max(offset.max(angle));
        }
        eprintln!("Delta at {p:?}: platform error {:.3} mm", p_err * 1e3);
        assert!(p_err <= 0.25e-3, "platform error {:.3} mm at {p:?}", p_err * 1e3);
        worst_p = worst_p.max(p_err);
    }
    eprintln!("Delta: worst edge error {worst_edge:.4} px, worst platform error {:.3} mm", worst_p * 1e3);
}

/// The default scene's frame at home, and what the estimator reads of it:
/// every leg found, the pose within 20 µm and 0.2 mrad (it reads 5 µm and
/// 58 µrad at home, 3 µm and 8 µrad at the other pose; with the lines'
/// depth weighed fully, as `B × u − h`, 110 µm and 1.1 mrad).
#[test]
fn the_gough_frame_at_home_matches_its_golden_reference_and_gives_the_pose() {
    use robots::Robot;
    let s = robots::gough::Gough::parse(robots::gough::Gough::DEFAULT_SCENARIO, Path::new("gough.toml")).unwrap();
    let cam = s.camera_model().unwrap();
    let k = cam.intrinsics;
    let mut g = GpuRenderer::new(k, s.camera.render.samples_per_axis).unwrap();
    let mut frame = vec![0u8; (k.width_px * k.height_px) as usize];
    for (x, golden) in [([0.0, 0.0, 0.45, 0.0, 0.0, 0.0], true), ([0.05, -0.04, 0.52, 0.1, -0.12, 0.15], false)] {
        let pose = robots::gough::model::Pose::from_array(x);
        let scene = robots::gough::scene::scene(
            &robots::gough::build::body(&s).robot,
            &pose,
            &cam,
            &robots::gough::build::body(&s).look,
            robots::gough::scene::dome_shading(),
        )
        .unwrap();
        g.render_into(&scene, &mut frame).unwrap();
        if golden {
            check_golden("gough-home", &frame, k.width_px);
        }
        let mut at = s.clone();
        at.set_start(x);
        let mut est = robots::gough::build::estimator(&at).unwrap();
        let lines = est.update_from_image(&GreyImage::new(&frame, k.width_px, k.height_px).unwrap(), 0, None);
        assert!(lines.all_valid(), "{x:?}");
        let found = robots::gough::model::Pose::from_array(lines.pose.expect("a pose"));
        let (e, a) = ((found.p - pose.p).norm(), found.orientation_error_rad(&pose));
        eprintln!("{x:?}: {e:.3e} m, {a:.3e} rad");
        assert!(e < 2e-5 && a < 2e-4, "{x:?}: {e:.3e} m, {a:.3e} rad");
    }
}
