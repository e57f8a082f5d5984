use std::f64::consts::FRAC_PI_4;

use super::*;
use crate::mepam::law::line_joint_rate;
use kinematics::Intrinsics;
use nalgebra::Vector3;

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

/// The default MEPaM camera (`crate::mepam::scene`): 0.8 m above the centre,
/// looking down, image x along base x.
fn cam() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.0, 0.8),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

/// An oblique camera, so the tests do not rely on the default's symmetry.
fn oblique_cam() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.5, 0.3, 0.9),
        &Vector3::new(0.3, -0.5, 0.0),
        &Vector3::new(-0.5, -0.3, -0.7),
    )
    .unwrap()
}

fn lines_c(model: &Mepam, camera: &CameraModel, p: &Pose) -> [Line; ARMS] {
    model.leg_lines_of_pose(p).map(|l| l.transformed(&camera.c_from_b))
}

fn controller(target: &Pose, lambda_per_s: f64, max_joint_speed_rad_s: f64) -> MepamController {
    controller_with(MepamLaw::Line, target, lambda_per_s, max_joint_speed_rad_s)
}

fn controller_with(law: MepamLaw, target: &Pose, lambda_per_s: f64, max_joint_speed_rad_s: f64) -> MepamController {
    let model = Mepam::thesis();
    let config = MepamControllerConfig { law, lambda_per_s, max_joint_speed_rad_s, model, camera: cam() };
    MepamController::new(config, MepamDesired::from_model(&model, &cam(), target).unwrap()).unwrap()
}

#[test]
fn interaction_matrix_matches_finite_differences_of_the_lines() {
    let model = Mepam::thesis();
    let eps = 1e-6;
    for camera in [cam(), oblique_cam()] {
        for x in std::iter::once(&X0).chain(TARGETS.iter()) {
            let p = pose(x);
            let m = mepam_interaction_matrix(&model, &camera, &p);
            let l = |v: Vector6<f64>| mepam_line_features(&lines_c(&model, &camera, &Pose::from_vector(&v)));
            for k in 0..6 {
                let d = Vector6::from_fn(|r, _| if r == k { eps } else { 0.0 });
                let fd = (l(p.to_vector() + d) - l(p.to_vector() - d)) / (2.0 * eps);
                assert!((fd - m.column(k)).norm() < 1e-8, "pose {x:?}, column {k}: {}", (fd - m.column(k)).norm());
            }
            // along a combined motion too
            let xdot = Vector6::new(0.1, -0.2, 0.05, 0.7, -0.3, 0.4);
            let fd = (l(p.to_vector() + xdot * eps) - l(p.to_vector() - xdot * eps)) / (2.0 * eps);
            assert!((fd - m * xdot).norm() < 1e-8);
            // full rank away from the parallel singularities
            let sv = m.svd(false, false).singular_values;
            assert!(sv.min() > 1e-3 * sv.max(), "rank-deficient at {x:?}: {sv}");
        }
    }
}

#[test]
fn rod_directions_never_change_so_the_direction_law_commands_nothing() {
    let model = Mepam::thesis();
    let camera = oblique_cam();
    let start = lines_c(&model, &camera, &pose(&X0));
    // the direction error u_i × u_di (eq. 4.17) is zero for every target,
    // however far the platform is from it
    for x in &TARGETS {
        let desired = lines_c(&model, &camera, &pose(x));
        for (s, d) in start.iter().zip(desired.iter()) {
            assert!(s.u.cross(&d.u).norm() < 1e-15 && (s.u - d.u).norm() < 1e-15);
        }
    }
    // the direction features' interaction matrix, by finite differences, is
    // zero (rank 0), so N = −[u_d]× M_u is zero and eq. 4.22 commands nothing
    let p = pose(&X0);
    let eps = 1e-6;
    let dirs = |v: Vector6<f64>| {
        let l = lines_c(&model, &camera, &Pose::from_vector(&v));
        SVector::<f64, 9>::from_iterator(l.iter().flat_map(|line| line.u.iter().copied().collect::<Vec<_>>()))
    };
    let mut m_u = SMatrix::<f64, 9, 6>::zeros();
    for k in 0..6 {
        let d = Vector6::from_fn(|r, _| if r == k { eps } else { 0.0 });
        m_u.set_column(k, &((dirs(p.to_vector() + d) - dirs(p.to_vector() - d)) / (2.0 * eps)));
    }
    assert_eq!(m_u.svd(false, false).singular_values.max(), 0.0, "{m_u}");
    let mut n_t = SMatrix::<f64, 9, 6>::zeros();
    for (i, line) in start.iter().enumerate() {
        let block = -kinematics::skew(&line.u) * m_u.fixed_rows::<3>(3 * i);
        n_t.fixed_rows_mut::<3>(3 * i).copy_from(&block);
    }
    assert_eq!(n_t.norm(), 0.0);
    // the line law's direction rows are zero too: only its moment rows see
    // the motion (full rank, previous test)
    assert!(mepam_interaction_matrix(&model, &camera, &p).fixed_rows::<9>(0).norm() == 0.0);
}

#[test]
fn at_the_target_the_law_commands_zero() {
    for x in &TARGETS {
        let target = pose(x);
        let out = controller(&target, 10.0, 10.0).step(&target, &lines_c(&Mepam::thesis(), &cam(), &target)).unwrap();
        assert!(out.qdot_rad_s.norm() < 1e-12 && out.feature_error < 1e-15 && !out.saturated, "{x:?}");
    }
}

#[test]
fn from_x0_the_command_decreases_the_error_to_first_order() {
    let model = Mepam::thesis();
    let start = pose(&X0);
    let lambda = 10.0;
    for x in &TARGETS {
        let target = pose(x);
        let c = controller(&target, lambda, 1e9);
        let out = c.step(&start, &lines_c(&model, &cam(), &start)).unwrap();
        let e2 = |p: &Pose| {
            (mepam_line_features(&lines_c(&model, &cam(), p)) - mepam_line_features(&c.desired().lines_c))
                .norm_squared()
        };
        // d|e|²/dt along the commanded pose rate, by finite differences
        let dt = 1e-7;
        let rate = (e2(&Pose::from_vector(&(start.to_vector() + out.pose_rate * dt)))
            - e2(&Pose::from_vector(&(start.to_vector() - out.pose_rate * dt))))
            / (2.0 * dt);
        // = −2λ |Mᵀ Mᵀ⁺ e|² (module docs): negative
        let m = mepam_interaction_matrix(&model, &cam(), &start);
        let projected = m * out.pose_rate / (-lambda);
        assert!(rate < 0.0 && (rate + 2.0 * lambda * projected.norm_squared()).abs() < 1e-6 * rate.abs(), "{x:?}");
        // and the pose rate points towards the target
        let towards = target.to_vector() - start.to_vector();
        let cos = out.pose_rate.normalize().dot(&towards.normalize());
        assert!(cos > 0.9, "{x:?}: cos = {cos}");
        // the joints move as the model says
        let j = model.inverse_jacobian(&start).unwrap();
        assert!((out.qdot_rad_s - j * out.pose_rate).norm() < 1e-9 * out.qdot_rad_s.norm());
    }
}

/// Joint-speed bound of the closed-loop tests: the five-bar scenario's 2 rad/s
/// (with λ = 10 the first commands reach 7–18 rad/s, so the runs start
/// saturated).
const MAX_SPEED_RAD_S: f64 = 2.0;

/// Closed loop on the model: Euler on `q`, the pose from the forward
/// kinematics (Newton from the previous pose), ideal lines, the pose estimate
/// equal to the true pose. Returns the final pose, the feature errors and
/// the number of saturated ticks.
fn closed_loop(target: &Pose, lambda: f64, max_speed: f64, period_s: f64, duration_s: f64) -> (Pose, Vec<f64>, usize) {
    let model = Mepam::thesis();
    let c = controller(target, lambda, max_speed);
    let mut p = pose(&X0);
    let mut q = model.ik(&p).unwrap();
    let mut errors = Vec::new();
    let mut saturated = 0;
    let ticks = (duration_s / period_s).round() as usize;
    for _ in 0..ticks {
        let out = c.step(&p, &lines_c(&model, &cam(), &p)).unwrap();
        errors.push(out.feature_error);
        saturated += usize::from(out.saturated);
        q += out.qdot_rad_s * period_s;
        p = model.fk_newton(&model.arm_points(&q).unwrap(), &p).unwrap().pose;
    }
    errors.push(c.step(&p, &lines_c(&model, &cam(), &p)).unwrap().feature_error);
    (p, errors, saturated)
}

fn pose_errors(p: &Pose, target: &Pose) -> (f64, f64) {
    ((p.position_m - target.position_m).norm(), (p.rpy_rad - target.rpy_rad).norm())
}

#[test]
fn closed_loop_with_lambda_10_reaches_every_thesis_target() {
    for (k, x) in TARGETS.iter().enumerate() {
        let target = pose(x);
        let (p, errors, saturated) = closed_loop(&target, 10.0, MAX_SPEED_RAD_S, 1e-3, 3.0);
        let (pos, ang) = pose_errors(&p, &target);
        let e_final = errors[errors.len() - 1];
        println!(
            "X_d{}: λ = 10: |Δp| = {pos:.3e} m, |Δφ| = {ang:.3e} rad, |e| = {e_final:.3e}, {saturated} saturated ticks",
            k + 1
        );
        assert!(saturated > 0, "X_d{}: the run should start saturated", k + 1);
        assert!(pos <= 1e-6 && ang <= 1e-5, "X_d{}: {pos:.3e} m, {ang:.3e} rad", k + 1);
    }
}

#[test]
fn closed_loop_with_lambda_1_decreases_the_error_monotonically() {
    for (k, x) in TARGETS.iter().enumerate() {
        let target = pose(x);
        let (p, errors, _) = closed_loop(&target, 1.0, MAX_SPEED_RAD_S, 1e-3, 3.0);
        let (pos, ang) = pose_errors(&p, &target);
        println!(
            "X_d{}: λ = 1: |Δp| = {pos:.3e} m, |Δφ| = {ang:.3e} rad, |e|: {:.3e} → {:.3e}",
            k + 1,
            errors[0],
            errors[errors.len() - 1]
        );
        for w in errors.windows(2) {
            assert!(w[1] < w[0], "X_d{}: feature error grew {} → {}", k + 1, w[0], w[1]);
        }
        // ė ≈ −λ e: after 3 s the error is about e^−3 of the initial one
        let ratio = errors[errors.len() - 1] / errors[0];
        assert!(ratio > 0.3 * (-3.0f64).exp() && ratio < 3.0 * (-3.0f64).exp(), "X_d{}: ratio {ratio}", k + 1);
    }
}

#[test]
fn saturation_keeps_the_direction_of_qdot() {
    let (q, sat) = controller::saturate(Vector6::new(4.0, -1.0, 0.5, 0.0, -8.0, 2.0), 2.0);
    assert!(sat);
    assert_eq!(q, Vector6::new(1.0, -0.25, 0.125, 0.0, -2.0, 0.5));
    let (q, sat) = controller::saturate(Vector6::new(1.0, -1.5, 0.0, 0.0, 0.0, 2.0), 2.0);
    assert!(!sat && q == Vector6::new(1.0, -1.5, 0.0, 0.0, 0.0, 2.0));
    // a saturated command in closed loop keeps every joint within the bound
    let target = pose(&TARGETS[4]);
    let start = pose(&X0);
    let out = controller(&target, 10.0, 0.5).step(&start, &lines_c(&Mepam::thesis(), &cam(), &start)).unwrap();
    assert!(out.saturated && (out.qdot_rad_s.amax() - 0.5).abs() < 1e-12);
    let unsat = Mepam::thesis().inverse_jacobian(&start).unwrap() * out.pose_rate;
    assert!((out.qdot_rad_s.normalize() - unsat.normalize()).norm() < 1e-12);
}

#[test]
fn bad_lines_poses_and_config_are_errors() {
    let model = Mepam::thesis();
    let target = pose(&TARGETS[0]);
    let c = controller(&target, 10.0, 10.0);
    let mut lines = lines_c(&model, &cam(), &target);
    lines[2].h.y = f64::NAN;
    assert!(matches!(c.step(&target, &lines), Err(ControlError::LegInvalid { leg: 3 })));
    let lines = lines_c(&model, &cam(), &target);
    let nan_pose = Pose::new(0.0, f64::NAN, 0.2, 0.0, 0.0, 0.0);
    assert!(matches!(c.step(&nan_pose, &lines), Err(ControlError::Model(GeometryError::NotFinite { .. }))));
    // a pose estimate the model cannot reach
    let far = Pose::new(0.0, 0.0, 0.9, 0.0, 0.0, 0.0);
    assert!(matches!(c.step(&far, &lines), Err(ControlError::Model(GeometryError::ArmOutOfReach { .. }))));
    let mut cfg = *c.config();
    cfg.lambda_per_s = f64::NAN;
    assert!(matches!(MepamController::new(cfg, *c.desired()), Err(ControlError::Config { what: "lambda_per_s", .. })));
    cfg.lambda_per_s = 1.0;
    cfg.max_joint_speed_rad_s = 0.0;
    assert!(matches!(MepamController::new(cfg, *c.desired()), Err(ControlError::Config { .. })));
    assert!(MepamDesired::from_model(&model, &cam(), &far).is_err());
    assert!(MepamDesired::from_lines(lines).is_some());
    let mut bad = lines;
    bad[0].u.x = f64::INFINITY;
    assert!(MepamDesired::from_lines(bad).is_none());
}

#[test]
fn line_joint_interaction_matches_finite_differences_in_the_joints_and_commands_what_the_line_law_does() {
    let model = Mepam::thesis();
    let eps = 1e-7;
    for x in std::iter::once(&X0).chain(TARGETS.iter()) {
        let p = pose(x);
        let j = model.inverse_jacobian(&p).unwrap().try_inverse().unwrap();
        let l_q = mepam_interaction_matrix(&model, &cam(), &p) * j;
        // a small joint motion moves the pose by J dq (to first order): the
        // lines move by L_q dq
        let dq = Vector6::new(0.3, -0.2, 0.1, 0.4, -0.5, 0.2);
        let l = |v: Vector6<f64>| mepam_line_features(&lines_c(&model, &cam(), &Pose::from_vector(&v)));
        let fd = (l(p.to_vector() + j * dq * eps) - l(p.to_vector() - j * dq * eps)) / (2.0 * eps);
        assert!((fd - l_q * dq).norm() < 1e-7 * (1.0 + fd.norm()), "pose {x:?}");
    }
    // from X0 towards each target, with W = I, both laws command the same
    // joint rates; with the default metric line-joint still decreases |e|
    let start = pose(&X0);
    let j = model.inverse_jacobian(&start).unwrap().try_inverse().unwrap();
    for t in &TARGETS {
        let target = pose(t);
        let measured = lines_c(&model, &cam(), &start);
        let a = controller_with(MepamLaw::Line, &target, 1.0, 100.0).step(&start, &measured).unwrap();
        let desired = MepamDesired::from_model(&model, &cam(), &target).unwrap();
        let law = MepamLineLaw::new(&measured, &desired.lines_c, mepam_interaction_matrix(&model, &cam(), &start));
        let b = line_joint_rate(&law, &j, &desired.lines_c, 1.0, 1.0).unwrap();
        assert!((a.qdot_rad_s - b).norm() < 1e-9 * a.qdot_rad_s.norm(), "target {t:?}");
        assert!(a.qdot_rad_s.norm() > 1e-3);
        let c = controller_with(MepamLaw::LineJoint, &target, 1.0, 100.0).step(&start, &measured).unwrap();
        let e = |q: Vector6<f64>| {
            let p = Pose::from_vector(&(start.to_vector() + j * q));
            (mepam_line_features(&lines_c(&model, &cam(), &p)) - mepam_line_features(&desired.lines_c)).norm()
        };
        let h = 1e-6;
        assert!(e(c.qdot_rad_s * h) < e(Vector6::zeros()), "target {t:?}: line-joint does not decrease |e|");
    }
}
