use std::f64::consts::FRAC_PI_4;

use super::*;
use camera::scene::intersect;
use nalgebra::{Vector2, Vector6};

/// Thesis 5.6: start pose and the five targets.
const X0: [f64; 6] = [0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0];
const TARGETS: [[f64; 6]; 5] = [
    [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722],
    [0.052, 0.027, 0.174, -0.888, 0.298, 0.554],
    [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013],
    [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806],
    [0.043, 0.059, 0.259, -1.096, -0.448, -1.200],
];

/// Straight-line interpolations of the pose vector X0 → X_di, `steps` each.
fn paths(steps: usize) -> Vec<(usize, Pose)> {
    let x0 = Vector6::from_row_slice(&X0);
    let mut out = Vec::new();
    for (k, t) in TARGETS.iter().enumerate() {
        let xd = Vector6::from_row_slice(t);
        for s in 0..=steps {
            out.push((k + 1, Pose::from_vector(&(x0 + (xd - x0) * (s as f64 / steps as f64)))));
        }
    }
    out
}

/// Index of the first cylinder the ray through `pixel` hits.
fn first_hit(scene: &Scene, k: &Intrinsics, pixel: &Vector2<f64>) -> Option<usize> {
    let d = k.ray(pixel);
    let mut best: Option<(f64, usize)> = None;
    for (i, c) in scene.cylinders().iter().enumerate() {
        if let Some((t, _)) = intersect(&d, c) {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, i));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// How well each of a rod's two predicted edges can be seen in the middle
/// 80 % of the rod (161 samples along the axis, each moved onto the edge).
#[derive(Debug, Clone, Copy)]
struct EdgeVisibility {
    /// Fraction of samples where the edge is clean: 1 px inside it this rod
    /// is the first cylinder hit, 1 px outside it nothing is.
    clean: f64,
    /// Distance between the first and the last clean sample, as a fraction
    /// of the middle part: the lever arm a line fit has.
    span: f64,
}

fn edge_visibility(robot: &Mepam, camera: &CameraModel, pose: &Pose, rod: usize) -> [EdgeVisibility; 2] {
    const SAMPLES: usize = 161;
    let scene = mepam_scene(robot, pose, camera, &MepamLook::default(), Shading::default()).unwrap();
    let k = &camera.intrinsics;
    let line_c = robot.leg_lines_of_pose(pose)[rod].transformed(&camera.c_from_b);
    let normals = edges_of_cylinder(&line_c, robot.geometry.rod_radius_m).unwrap();
    let cyl = scene.cylinders()[rod];
    normals.map(|n| {
        let edge = k.image_line_from_normal(&n).unwrap();
        let normal_px = Vector2::new(edge.x, edge.y);
        let (mut clean, mut first, mut last) = (0usize, None, 0.0);
        for s in 0..SAMPLES {
            let t = 0.1 + 0.8 * s as f64 / (SAMPLES - 1) as f64;
            let axis_px = k.project(&(cyl.p0 + (cyl.p1 - cyl.p0) * t)).unwrap();
            // the foot of the axis point on the edge (the rod is on its negative side)
            let on_edge = axis_px - normal_px * edge.dot(&Vector3::new(axis_px.x, axis_px.y, 1.0));
            let inside = first_hit(&scene, k, &(on_edge - normal_px)) == Some(rod);
            let outside = first_hit(&scene, k, &(on_edge + normal_px)).is_none();
            if inside && outside {
                clean += 1;
                first.get_or_insert(t);
                last = t;
            }
        }
        EdgeVisibility { clean: clean as f64 / SAMPLES as f64, span: first.map_or(0.0, |f| (last - f) / 0.8) }
    })
}

#[test]
fn the_scene_has_rods_then_links_then_platform_edges() {
    let robot = Mepam::thesis();
    let camera = mepam_default_camera();
    let p = Pose::new(X0[0], X0[1], X0[2], X0[3], X0[4], X0[5]);
    let look = MepamLook::default();
    let scene = mepam_scene(&robot, &p, &camera, &look, Shading::default()).unwrap();
    let c = scene.cylinders();
    assert_eq!(c.len(), MEPAM_CYLINDERS);
    let to_c = |v: &Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(*v)).coords;
    let ik = robot.ik_full(&p).unwrap();
    for (i, (start, end)) in robot.rod_segments_b(&ik.arm_points_m).iter().enumerate() {
        assert!((c[i].p0 - to_c(start)).norm() < 1e-12 && (c[i].p1 - to_c(end)).norm() < 1e-12);
        assert!(((c[i].p1 - c[i].p0).norm() - robot.geometry.rod_length_m).abs() < 1e-12);
        assert_eq!(c[i].radius_m, 0.006);
        // the arm's second link ends where the rod starts; the first starts at the sun
        let link_b = c[MEPAM_FIRST_LINK + 2 * i + 1];
        assert!((link_b.p1 - c[i].p0).norm() < 1e-12 && link_b.radius_m == look.link_radius_m);
        let sun = robot.geometry.arms[i].point_b(&robot.geometry.arms[i].sun_m, 0.0);
        assert!((c[MEPAM_FIRST_LINK + 2 * i].p0 - to_c(&sun)).norm() < 1e-12);
        // platform edge B_i B_(i+1)
        let e = c[MEPAM_FIRST_PLATFORM_EDGE + i];
        assert!((e.p0 - to_c(&ik.vertices_b[i])).norm() < 1e-12);
        assert!((e.p1 - to_c(&ik.vertices_b[(i + 1) % ARMS])).norm() < 1e-12);
        assert!(((e.p1 - e.p0).norm() - 0.075).abs() < 1e-6);
    }
    // an unreachable or NaN pose is an error, not a scene
    assert!(mepam_scene(&robot, &Pose::new(0.0, 0.0, 0.9, 0.0, 0.0, 0.0), &camera, &look, Shading::default()).is_err());
    assert!(
        mepam_scene(&robot, &Pose::new(f64::NAN, 0.0, 0.2, 0.0, 0.0, 0.0), &camera, &look, Shading::default()).is_err()
    );
}

#[test]
fn the_default_camera_is_0_8_m_above_the_centre_looking_down() {
    let camera = mepam_default_camera();
    assert!((camera.centre_b() - Vector3::new(0.0, 0.0, 0.8)).norm() < 1e-15);
    let r = camera.c_from_b.rotation;
    let yaw = MEPAM_CAMERA_YAW_DEG.to_radians();
    assert!((r * Vector3::new(yaw.cos(), yaw.sin(), 0.0) - Vector3::x()).norm() < 1e-15);
    assert!((r * Vector3::z() + Vector3::z()).norm() < 1e-15);
    // no rod along the pixel rows, the columns or a diagonal (the rods keep
    // their image direction: they stay parallel to the image plane)
    for i in 0..ARMS {
        let u_c = r * Mepam::thesis().geometry.arms[i].normal_b();
        assert!(u_c.z.abs() < 1e-15);
        let deg = u_c.y.atan2(u_c.x).to_degrees().rem_euclid(45.0);
        assert!(deg.min(45.0 - deg) >= 7.5 - 1e-9, "rod {} at {deg}° from a row, column or diagonal", i + 1);
    }
    // the base origin is at the principal point
    let p = camera.project_b(&Vector3::zeros()).unwrap();
    assert!((p - Vector2::new(639.5, 511.5)).norm() < 1e-9);
    let k = camera.intrinsics;
    assert!(k.width_px == 1280 && k.height_px == 1024 && k.fx == 1000.0 && k.fy == 1000.0);
}

#[test]
fn the_default_camera_sees_every_rod_well_along_the_thesis_paths() {
    let robot = Mepam::thesis();
    let camera = mepam_default_camera();
    let k = &camera.intrinsics;
    let (mut min_len, mut max_len, mut min_margin, mut min_angle) = (f64::INFINITY, 0.0_f64, f64::INFINITY, 90.0_f64);
    let (mut min_clean, mut min_span) = (1.0_f64, 1.0_f64);
    for (target, p) in paths(50) {
        let scene = mepam_scene(&robot, &p, &camera, &MepamLook::default(), Shading::default()).unwrap();
        for rod in 0..ARMS {
            let c = scene.cylinders()[rod];
            let (a, b) = (k.project(&c.p0).unwrap(), k.project(&c.p1).unwrap());
            // the whole rod inside the image, far from its border
            for q in [a, b] {
                let margin =
                    q.x.min(q.y).min(f64::from(k.width_px) - 0.5 - q.x).min(f64::from(k.height_px) - 0.5 - q.y);
                min_margin = min_margin.min(margin);
            }
            min_len = min_len.min((a - b).norm());
            max_len = max_len.max((a - b).norm());
            // never end-on: the angle between the rod and the viewing rays
            // to its ends and middle
            let u = (c.p1 - c.p0).normalize();
            for t in [0.0, 0.5, 1.0] {
                let ray = (c.p0 + (c.p1 - c.p0) * t).normalize();
                min_angle = min_angle.min(ray.dot(&u).abs().acos().to_degrees());
            }
            for v in edge_visibility(&robot, &camera, &p, rod) {
                assert!(v.clean >= 0.5 && v.span >= 0.8, "X0 → X_d{target}, rod {}: {v:?}", rod + 1);
                min_clean = min_clean.min(v.clean);
                min_span = min_span.min(v.span);
            }
        }
    }
    println!(
        "rods {min_len:.0}–{max_len:.0} px long, ≥ {min_margin:.0} px inside the image, ≥ {min_angle:.1}° from the \
         viewing rays; edges clean on ≥ {:.0} % of the middle part, spanning ≥ {:.0} % of it",
        100.0 * min_clean,
        100.0 * min_span
    );
    assert!(min_margin >= 100.0 && min_len >= 150.0 && min_angle >= 20.0);
}

#[test]
fn exact_rod_edges_give_back_the_rods() {
    let robot = Mepam::thesis();
    let camera = mepam_default_camera();
    for (_, p) in paths(5) {
        let edges = mepam_rod_edges(&robot, &p, &camera, NoiseModel::Ideal).unwrap();
        for (e, line_b) in edges.iter().zip(robot.leg_lines_of_pose(&p).iter()) {
            let e = e.expect("every rod is in view");
            let k = &camera.intrinsics;
            let n1 = k.normal_from_image_line(&e.edges_px[0]).unwrap();
            let n2 = k.normal_from_image_line(&e.edges_px[1]).unwrap();
            let axis = kinematics::axis_from_edges(&n1, &n2, robot.geometry.rod_radius_m).unwrap();
            let truth = line_b.transformed(&camera.c_from_b);
            assert!((axis.u - truth.u).norm() < 1e-9 && (axis.h - truth.h).norm() < 1e-9);
        }
        assert!(mepam_rod_edges(&robot, &p, &camera, NoiseModel::ThesisRounding).unwrap().iter().all(Option::is_some));
    }
    let p = Pose::new(X0[0], X0[1], X0[2], X0[3], X0[4], X0[5]);
    assert!(matches!(
        mepam_rod_edges(&robot, &p, &camera, NoiseModel::Rendered),
        Err(CameraError::NeedsRenderer("rendered"))
    ));
    let nan = Pose::new(0.0, f64::NAN, 0.2, 0.0, 0.0, 0.0);
    assert!(matches!(mepam_rod_edges(&robot, &nan, &camera, NoiseModel::Ideal), Err(CameraError::Robot(_))));
}
