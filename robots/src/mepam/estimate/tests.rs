use std::f64::consts::FRAC_PI_4;

use super::*;
use kinematics::{Intrinsics, NoiseModel};
use nalgebra::Vector6;

/// Thesis 5.6: start pose and the five targets.
const X0: [f64; 6] = [0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0];
const TARGETS: [[f64; 6]; 5] = [
    [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722],
    [0.052, 0.027, 0.174, -0.888, 0.298, 0.554],
    [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013],
    [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806],
    [0.043, 0.059, 0.259, -1.096, -0.448, -1.200],
];

fn pose(v: &[f64; 6]) -> Pose {
    Pose::new(v[0], v[1], v[2], v[3], v[4], v[5])
}

fn cam() -> CameraModel {
    crate::mepam::scene::mepam_default_camera()
}

fn estimator(camera: CameraModel, start: &Pose) -> MepamEstimator {
    MepamEstimator::new(MepamEstimatorConfig::new(camera, Mepam::thesis()), start).unwrap()
}

fn true_lines_c(camera: &CameraModel, p: &Pose) -> [Line; ARMS] {
    Mepam::thesis().leg_lines_of_pose(p).map(|l| l.transformed(&camera.c_from_b))
}

/// The rods' exact edges through a noise model (the exact-edge camera).
fn edges(camera: &CameraModel, p: &Pose, noise: NoiseModel) -> [Option<LegEdges>; ARMS] {
    crate::mepam::scene::mepam_rod_edges(&Mepam::thesis(), p, camera, noise).unwrap()
}

fn path(target: &[f64; 6], steps: usize) -> impl Iterator<Item = Pose> {
    let (x0, xd) = (Vector6::from_row_slice(&X0), Vector6::from_row_slice(target));
    (1..=steps).map(move |s| Pose::from_vector(&(x0 + (xd - x0) * (s as f64 / steps as f64))))
}

#[test]
fn ideal_edges_give_the_true_lines_and_pose_along_every_thesis_path() {
    for x in &TARGETS {
        let mut est = estimator(cam(), &pose(&X0));
        for p in path(x, 50) {
            let out = est.update(&edges(&cam(), &p, NoiseModel::Ideal)).unwrap();
            for (l, t) in out.lines_c.iter().zip(true_lines_c(&cam(), &p).iter()) {
                assert!((l.u - t.u).norm() < 1e-9 && (l.h - t.h).norm() < 1e-9);
            }
            assert_eq!(out.path, FkPath::Newton);
            assert!((out.fk.pose.to_vector() - p.to_vector()).norm() < 1e-8, "{:?}", p.to_vector());
            assert_eq!(est.pose(), &out.fk.pose);
        }
    }
}

#[test]
fn the_assembly_mode_of_the_previous_estimate_is_kept() {
    let model = Mepam::thesis();
    let p = pose(&TARGETS[1]);
    let (arm_points, _) = model.arm_points_of_pose(&p);
    // the partner mode: upright, same arm points, another pose
    let partner = model
        .fk_all(&arm_points)
        .unwrap()
        .into_iter()
        .find(|s| s.normal_up() && (s.pose.to_vector() - p.to_vector()).norm() > 1e-3)
        .unwrap()
        .pose;
    let obs = edges(&cam(), &p, NoiseModel::Ideal);
    for (previous, expected) in [(p, p), (partner, partner)] {
        // previous estimate 2 mm / 0.02 rad off, in its mode; both FK paths
        let near = Pose::from_vector(&(previous.to_vector() + Vector6::new(0.002, -0.002, 0.002, 0.02, -0.02, 0.02)));
        for trust_m in [0.01, 0.0] {
            let mut config = MepamEstimatorConfig::new(cam(), model);
            config.newton_trust_m = trust_m;
            let mut est = MepamEstimator::new(config, &near).unwrap();
            let out = est.update(&obs).unwrap();
            assert!((out.fk.pose.to_vector() - expected.to_vector()).norm() < 1e-8);
            assert_eq!(out.path, if trust_m > 0.0 { FkPath::Newton } else { FkPath::Closest });
        }
    }
}

#[test]
fn a_large_motion_falls_back_to_the_closest_assembly_mode() {
    // from X0 straight to X_d1 in one update: the vertices move by centimetres
    let target = pose(&TARGETS[0]);
    let mut est = estimator(cam(), &pose(&X0));
    let out = est.update(&edges(&cam(), &target, NoiseModel::Ideal)).unwrap();
    assert_eq!(out.path, FkPath::Closest);
    assert!((out.fk.pose.to_vector() - target.to_vector()).norm() < 1e-8);
}

#[test]
fn swapped_edges_are_oriented_by_the_prediction() {
    let p = pose(&X0);
    let mut obs = edges(&cam(), &p, NoiseModel::Ideal);
    if let Some(e) = obs[1].as_mut() {
        e.edges_px.swap(0, 1);
    }
    let mut est = estimator(cam(), &p);
    let out = est.update(&obs).unwrap();
    assert!((out.lines_c[1].u - true_lines_c(&cam(), &p)[1].u).norm() < 1e-9);
}

#[test]
fn a_missing_or_broken_rod_is_an_error_and_nothing_is_guessed() {
    let start = pose(&X0);
    let p = Pose::from_vector(&(start.to_vector() + Vector6::new(0.002, 0.0, 0.001, 0.01, 0.0, 0.0)));
    let mut est = estimator(cam(), &start);
    let before = (*est.pose(), *est.prediction());
    let mut obs = edges(&cam(), &p, NoiseModel::Ideal);
    obs[1] = None;
    assert_eq!(est.update(&obs), Err(MepamEstimateError::RodMissing { rod: 2 }));
    obs[1] = Some(LegEdges { edges_px: [Vector3::new(f64::NAN, 0.0, 1.0); 2], residual_px: 0.0, points: 0 });
    assert!(matches!(est.update(&obs), Err(MepamEstimateError::RodEdges { rod: 2, .. })));
    // both edges the same line: no axis
    let e = edges(&cam(), &p, NoiseModel::Ideal)[2].unwrap();
    obs = edges(&cam(), &p, NoiseModel::Ideal);
    obs[2] = Some(LegEdges { edges_px: [e.edges_px[0]; 2], ..e });
    assert!(matches!(est.update(&obs), Err(MepamEstimateError::RodEdges { rod: 3, .. })));
    let mut lines = true_lines_c(&cam(), &p);
    lines[0].h.z = f64::INFINITY;
    assert!(matches!(est.update_from_lines(&lines), Err(MepamEstimateError::RodEdges { rod: 1, .. })));
    assert_eq!((*est.pose(), *est.prediction()), before);
    // and a good observation afterwards is estimated
    let out = est.update(&edges(&cam(), &p, NoiseModel::Ideal)).unwrap();
    assert!((out.fk.pose.to_vector() - p.to_vector()).norm() < 1e-8);
}

#[test]
fn a_rod_nearly_parallel_to_its_plane_is_an_error() {
    let p = pose(&X0);
    let mut est = estimator(cam(), &p);
    let mut lines_b = Mepam::thesis().leg_lines_of_pose(&p);
    // turn rod 3 into its plane: direction x_3, through the same point
    let arm = &Mepam::thesis().geometry.arms[2];
    let point = lines_b[2].closest_point_to_origin();
    lines_b[2] = Line::from_point_direction(&point, &(arm.x_axis_b() + arm.normal_b() * 1e-4)).unwrap();
    let lines_c = lines_b.map(|l| l.transformed(&cam().c_from_b));
    assert!(matches!(est.update_from_lines(&lines_c), Err(MepamEstimateError::RodParallelToPlane { rod: 3, .. })));
}

#[test]
fn a_rod_seen_end_on_is_an_error() {
    // a camera 0.5 m beyond rod 1's start, 5 cm above its axis, looking along it
    let p = pose(&X0);
    let b1 = Mepam::thesis().vertices_b(&p)[0];
    let camera = CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.665, b1.y, b1.z + 0.05),
        &Vector3::y(),
        &Vector3::new(-1.0, 0.0, -0.1),
    )
    .unwrap();
    let mut est = estimator(camera, &p);
    match est.update_from_lines(&true_lines_c(&camera, &p)) {
        Err(MepamEstimateError::RodEndOn { rod: 1, angle_deg, min_deg }) => {
            assert!(angle_deg < 6.0 && min_deg == 10.0, "{angle_deg}");
        }
        other => panic!("expected RodEndOn for rod 1, got {other:?}"),
    }
}

#[test]
fn thesis_rounding_noise_moves_the_arm_points_by_centimetres_in_depth() {
    // Depth from a 20–25 px wide rod: the rounding's sub-pixel width errors
    // move the arm points by up to ~2.5 cm (module docs), so the pose is off
    // by ~1 cm and tenths of a radian; never an error, thanks to the
    // least-squares fallback.
    let model = Mepam::thesis();
    for x in std::iter::once(&X0).chain(TARGETS.iter()) {
        let p = pose(x);
        let mut est = estimator(cam(), &p);
        let out = est.update(&edges(&cam(), &p, NoiseModel::ThesisRounding)).unwrap();
        let (truth, _) = model.arm_points_of_pose(&p);
        let worst_arm_m = (0..ARMS).map(|i| (out.arm_points_m[i] - truth[i]).norm()).fold(0.0, f64::max);
        let dp = (out.fk.pose.position_m - p.position_m).norm();
        let da = (out.fk.pose.rpy_rad - p.rpy_rad).norm();
        println!(
            "{x:?}: thesis-rounding: arm points ≤ {worst_arm_m:.3e} m, |Δp| = {dp:.3e} m, |Δφ| = {da:.3e} rad, {:?}",
            out.path
        );
        assert!(worst_arm_m > 1e-5 && worst_arm_m < 0.03, "{x:?}: {worst_arm_m} m");
        assert!(dp < 0.02 && da < 0.7, "{x:?}: {dp} m, {da} rad");
    }
}

#[test]
fn without_an_assembly_the_least_squares_pose_is_reported_or_an_error() {
    let model = Mepam::thesis();
    let p = pose(&TARGETS[4]);
    let lines_b = model.leg_lines_of_pose(&p);
    // lift rod 1 by 5 cm: its vertex would be farther from the others than d3
    let lifted = Line {
        u: lines_b[0].u,
        h: (lines_b[0].closest_point_to_origin() + Vector3::new(0.0, 0.0, 0.05)).cross(&lines_b[0].u),
    };
    let lines_c = [lifted, lines_b[1], lines_b[2]].map(|l| l.transformed(&cam().c_from_b));
    let mut est = estimator(cam(), &p);
    let out = est.update_from_lines(&lines_c).unwrap();
    assert_eq!(out.path, FkPath::LeastSquares);
    assert!(out.arm_point_residual_m > 1e-3 && out.arm_point_residual_m < 0.05, "{}", out.arm_point_residual_m);
    // and the compromise is near the truth, in its assembly mode
    assert!((out.fk.pose.position_m - p.position_m).norm() < 0.05);
    let mut config = MepamEstimatorConfig::new(cam(), model);
    config.on_no_assembly = NoAssembly::Fail;
    let mut est = MepamEstimator::new(config, &p).unwrap();
    assert!(matches!(
        est.update_from_lines(&lines_c),
        Err(MepamEstimateError::Assembly { source: GeometryError::NoAssemblyMode { .. } })
    ));
}

#[test]
fn the_least_squares_pose_is_the_forward_kinematics_where_an_assembly_exists() {
    let model = Mepam::thesis();
    for x in &TARGETS {
        let p = pose(x);
        let (arm_points, _) = model.arm_points_of_pose(&p);
        let guess = Pose::from_vector(&(p.to_vector() + Vector6::new(0.01, -0.01, 0.01, 0.1, -0.1, 0.1)));
        let ls = least_squares_pose(&model, &arm_points, &guess).unwrap();
        assert!((ls.to_vector() - p.to_vector()).norm() < 1e-9, "{x:?}");
    }
    let nan = [nalgebra::Vector2::new(f64::NAN, 0.0); ARMS];
    assert!(least_squares_pose(&model, &nan, &pose(&X0)).is_err());
}

#[test]
fn bad_configuration_and_start_are_errors() {
    let mut config = MepamEstimatorConfig::new(cam(), Mepam::thesis());
    config.min_view_angle_rad = f64::NAN;
    assert!(matches!(config.validate(), Err(MepamEstimateError::Config { what: "min_view_angle_rad", .. })));
    config = MepamEstimatorConfig::new(cam(), Mepam::thesis());
    config.model.geometry.rod_radius_m = 0.0;
    assert!(matches!(MepamEstimator::new(config, &pose(&X0)), Err(MepamEstimateError::Config { .. })));
    config = MepamEstimatorConfig::new(cam(), Mepam::thesis());
    config.newton_trust_m = -1.0;
    assert!(config.validate().is_err());
    let nan = Pose::new(f64::NAN, 0.0, 0.2, 0.0, 0.0, 0.0);
    let good = MepamEstimatorConfig::new(cam(), Mepam::thesis());
    assert!(matches!(MepamEstimator::new(good, &nan), Err(MepamEstimateError::Assembly { .. })));
}

#[test]
fn resume_takes_a_published_estimate_s_lines_and_pose() {
    let (start, there) = (pose(&X0), pose(&TARGETS[0]));
    let mut est = estimator(cam(), &start);
    let mut lines = true_lines_c(&cam(), &there);
    lines[2].u.x = f64::NAN; // a rod whose line is no line is left as predicted
    est.resume(&lines, Some(&there));
    let expected_third = true_lines_c(&cam(), &start)[2];
    for (i, (p, l)) in est.prediction().iter().zip(&lines).enumerate() {
        assert_eq!(p, if i == 2 { &expected_third } else { l }, "rod {}", i + 1);
    }
    // from there, the exact edges of there give back its pose at once
    let out = est.update(&edges(&cam(), &there, NoiseModel::Ideal)).unwrap();
    assert!((out.fk.pose.position_m - there.position_m).norm() < 1e-9, "{:?}", out.fk.pose);
}
