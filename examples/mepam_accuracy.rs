//! Static accuracy of MEPaM's rendered measurement: at X0 and the five
//! thesis targets, render the true robot, detect the rods' edges around the
//! model's prediction, estimate the pose, and print the edge, width and pose
//! errors. `cargo run --release --example mepam_accuracy [cpu|gpu] [samples] [clearance_px] [camera_height_m]`.
use std::f64::consts::FRAC_PI_4;

use camera::{Backend, Camera, CameraStage, RenderConfig};
use estimator::GreyImage;
use kinematics::edges_of_cylinder;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robots::mepam::build::Body;
use robots::mepam::detect::{MepamDetectorConfig, MepamRodDetector};
use robots::mepam::estimate::{MepamEstimator, MepamEstimatorConfig};
use robots::mepam::model::{Mepam, Pose};
use robots::mepam::scene::mepam_default_camera;
use robots::mepam::scene::{mepam_dome_shading, MepamLook};
use robots::stage::JointState;

const POSES: [(&str, [f64; 6]); 6] = [
    ("X0", [0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0]),
    ("X_d1", [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722]),
    ("X_d2", [0.052, 0.027, 0.174, -0.888, 0.298, 0.554]),
    ("X_d3", [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013]),
    ("X_d4", [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806]),
    ("X_d5", [0.043, 0.059, 0.259, -1.096, -0.448, -1.200]),
];

fn main() {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let arg = |i: usize| std::env::args().nth(i);
    let backend = if arg(1).as_deref() == Some("cpu") { Backend::Cpu } else { Backend::Gpu };
    let samples: u32 = arg(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let clearance_px: f64 = arg(3).and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let mut cam = mepam_default_camera();
    let h = arg(4).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.8);
    let yaw_deg = arg(5).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0);
    let b_from_c = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, h),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    cam.c_from_b = b_from_c.inverse();
    let robot = Mepam::thesis();
    let mut cfg =
        RenderConfig { backend, samples_per_axis: samples, shading: mepam_dome_shading(), ..Default::default() };
    if let Some(d) = arg(7).and_then(|s| s.parse::<f64>().ok()) {
        // diffuse share of the light (ambient + diffuse kept at 0.9)
        cfg.shading.diffuse = d;
        cfg.shading.ambient = 0.9 - d;
    }
    let mut camera = Camera::rendered(Body { robot, look: MepamLook::default() }, cam, cfg).unwrap();
    println!(
        "{} · {samples}×{samples} · clearance {clearance_px} px · camera {h} m, yaw {yaw_deg}°",
        camera.describe()
    );
    let k = cam.intrinsics;
    let mut frame = vec![0u8; camera.frame_len().unwrap_or(0)];
    let at = |pose: &robots::mepam::model::Pose| JointState {
        true_pose: Some(pose.to_array()),
        ..JointState::new(0, nalgebra::Vector6::zeros(), nalgebra::Vector6::zeros())
    };
    let mut det_cfg = MepamDetectorConfig { clearance_px, ..Default::default() };
    if arg(6).as_deref() == Some("level") {
        det_cfg.detector.locator = estimator::EdgeLocator::LevelCrossing;
    }
    if let Some(n) = arg(8).and_then(|s| s.parse::<u32>().ok()) {
        let p = Pose::new(0.0, 0.0, 0.18, -FRAC_PI_4, 0.0, 0.0);
        let t = std::time::Instant::now();
        for _ in 0..n {
            camera.capture(&at(&p), &mut frame).unwrap();
        }
        println!("capture: {:.1} ms/frame", t.elapsed().as_secs_f64() * 1e3 / f64::from(n));
    }
    for (name, x) in POSES {
        let p = Pose::new(x[0], x[1], x[2], x[3], x[4], x[5]);
        camera.capture(&at(&p), &mut frame).unwrap();
        let image = GreyImage::new(&frame, k.width_px, k.height_px).unwrap();
        let mut est = MepamEstimator::new(MepamEstimatorConfig::new(cam, robot), &p).unwrap();
        let mut det = MepamRodDetector::new(det_cfg);
        let truth_c = est.model_lines_c(&p);
        let mut line = String::new();
        let mut result = None;
        for _ in 0..3 {
            let edges = det.detect(&image, &est, None);
            for (rod, e) in edges.iter().enumerate() {
                let Some(e) = e else { continue };
                let exact =
                    edges_of_cylinder(&truth_c[rod], 0.006).unwrap().map(|n| k.image_line_from_normal(&n).unwrap());
                // offset of each fitted edge from the exact one at the rod's middle (px, + outwards)
                let mid = k.project(&truth_c[rod].closest_point_to_origin()).unwrap();
                let off = |j: usize| {
                    let f = e.edges_px[j];
                    let foot = mid - nalgebra::Vector2::new(exact[j].x, exact[j].y) * exact[j].dot(&mid.push(1.0));
                    f.dot(&foot.push(1.0))
                };
                line = format!(
                    "{line} rod{}: {:+.4} {:+.4} (w {:+.4}) {}pts;",
                    rod + 1,
                    off(0),
                    off(1),
                    off(0) + off(1),
                    e.points
                );
            }
            result = Some(est.update(&edges));
            line.push_str(" |");
        }
        match result.unwrap() {
            Ok(r) => {
                let dp = (r.fk.pose.position_m - p.position_m).norm();
                let dr = (p.rotation().inverse() * r.fk.pose.rotation()).angle();
                // where the line-based law settles: Mᵀ⁺ e = 0, δX = −Mᵀ⁺ (l_meas − l_true)
                let m_t = robots::mepam::law::mepam_interaction_matrix(&robot, &cam, &p);
                let b = robots::mepam::law::mepam_line_features(&r.lines_c)
                    - robots::mepam::law::mepam_line_features(&truth_c);
                let dx = -m_t.pseudo_inverse(1e-12).unwrap() * b;
                let settled = Pose::from_vector(&(p.to_vector() + dx));
                let sp = (settled.position_m - p.position_m).norm();
                let sr = (p.rotation().inverse() * settled.rotation()).angle();
                println!(
                    "{name}: position {:.4} mm, orientation {:.4} mrad, {:?}; law settles {:.4} mm {:.4} mrad",
                    dp * 1e3,
                    dr * 1e3,
                    r.path,
                    sp * 1e3,
                    sr * 1e3
                );
            }
            Err(e) => println!("{name}: {e}"),
        }
        println!("   {line}");
    }
}
