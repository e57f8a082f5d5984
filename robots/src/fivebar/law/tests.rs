use super::*;
use crate::stage::{JointState, Lines};
use kinematics::stage::LegEstimate;
use kinematics::{CameraModel, Intrinsics};
use nalgebra::SVector;

/// The thesis's camera, looking down at the five-bar.
pub(crate) fn cam() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

fn lines_at(c: &Vector2<f64>) -> [Line; 2] {
    let m = FiveBar::thesis();
    let q = m.ik(c).unwrap();
    m.distal_lines_b(&q, c).unwrap().map(|l| l.transformed(&cam().c_from_b))
}

fn leg_lines(lines: [Line; 2]) -> Lines<2> {
    let est = |line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 };
    Lines { state_stamp_ns: 5, legs: [est(lines[0]), est(lines[1])], point_b: None, pose: None }
}

fn controller(law: Law, target: Vector2<f64>) -> Controller {
    let model = FiveBar::thesis();
    let config = ControllerConfig { law, lambda_per_s: 5.0, max_joint_speed_rad_s: 2.0, model, camera: cam() };
    Controller::new(config, Desired::from_model(&model, &cam(), &target).unwrap()).unwrap()
}

#[test]
fn p_matches_finite_differences_of_the_intersection() {
    let l = line_features(&lines_at(&Vector2::new(0.036, 0.082)));
    let (_, p) = line_jacobian_p(&l).unwrap();
    let eps = 1e-7;
    for k in 0..12 {
        let mut d = SVector::<f64, 12>::zeros();
        d[k] = eps;
        let fd = -(intersection_point(&(l + d)).unwrap() - intersection_point(&(l - d)).unwrap()) / (2.0 * eps);
        assert!((fd - p.column(k)).norm() < 1e-6, "column {k}");
    }
}

#[test]
fn p_satisfies_eq_4_32_along_true_motions() {
    // I τ + P l̇ = 0 when the lines move because the end effector moves.
    let c = Vector2::new(-0.05, 0.08);
    let tau_b = Vector2::new(0.3, -0.2);
    let dt = 1e-6;
    let l_plus = line_features(&lines_at(&(c + tau_b * dt)));
    let l_minus = line_features(&lines_at(&(c - tau_b * dt)));
    let l_dot = (l_plus - l_minus) / (2.0 * dt);
    let (_, p) = line_jacobian_p(&line_features(&lines_at(&c))).unwrap();
    let tau_c = cam().c_from_b.rotation * Vector3::new(tau_b.x, tau_b.y, 0.0);
    assert!((tau_c + p * l_dot).norm() < 1e-6, "{}", tau_c + p * l_dot);
}

#[test]
fn direction_interaction_predicts_the_feature_error_rate() {
    // ė = Nᵀ τ (camera frame) along a true motion.
    let target = Vector2::new(0.036, 0.082);
    let c = Vector2::new(0.0, 0.15);
    let model = FiveBar::thesis();
    let q = model.ik(&c).unwrap();
    let desired = lines_at(&target);
    let law = |c: &Vector2<f64>| {
        let q = model.ik(c).unwrap();
        DirectionLaw::new(
            &lines_at(c),
            &desired,
            &model.direction_interaction_b(&q, c).unwrap(),
            &cam().c_from_b.rotation,
        )
    };
    let tau_b = Vector2::new(-0.1, 0.25);
    let dt = 1e-6;
    let e_dot = (law(&(c + tau_b * dt)).error - law(&(c - tau_b * dt)).error) / (2.0 * dt);
    let tau_c = cam().c_from_b.rotation * Vector3::new(tau_b.x, tau_b.y, 0.0);
    let here = DirectionLaw::new(
        &lines_at(&c),
        &desired,
        &model.direction_interaction_b(&q, &c).unwrap(),
        &cam().c_from_b.rotation,
    );
    assert!((e_dot - here.n_t * tau_c).norm() < 1e-6);
}

#[test]
fn line_law_is_to_first_order_a_pose_servo_on_the_intersection() {
    // M_lᵀ⁺ = −P for full-row-rank P, so τ = M_lᵀ⁺(−λe) ≈ −λ (g(l) − g(l_d)).
    let lambda = 5.0;
    let desired = lines_at(&Vector2::new(0.092, 0.070));
    let g_d = intersection_point(&line_features(&desired)).unwrap();
    let mut last_ratio = f64::INFINITY;
    for step in [1e-2, 1e-3, 1e-4] {
        let c = Vector2::new(0.092 + step, 0.070 - 0.5 * step);
        let measured = lines_at(&c);
        let law = LineLaw::new(&measured, &desired).unwrap();
        let tau = law.twist(lambda).unwrap();
        let servo = -lambda * (intersection_point(&line_features(&measured)).unwrap() - g_d);
        let ratio = (tau - servo).norm() / servo.norm();
        // the mismatch is second order: relative error shrinks with the step
        assert!(ratio < 10.0 * step, "relative mismatch {ratio} at step {step}");
        assert!(ratio < last_ratio);
        last_ratio = ratio;
        let m_pinv = laws_pinv_for_test(&law);
        assert!((m_pinv + law.p).norm() < 1e-9 * law.p.norm());
    }
}

fn laws_pinv_for_test(law: &LineLaw) -> nalgebra::SMatrix<f64, 3, 12> {
    law.m_t.svd(true, true).pseudo_inverse(1e-14).unwrap()
}

#[test]
fn both_laws_command_towards_the_target() {
    let start = Vector2::new(0.0, 0.196);
    let target = Vector2::new(0.036, 0.082);
    let model = FiveBar::thesis();
    let q = model.ik(&start).unwrap();
    let state = JointState::new(5, q, Vector2::zeros());
    for law in Law::ALL {
        let out = controller(law, target).step(&state, &leg_lines(lines_at(&start))).unwrap();
        assert_eq!(out.command.state_stamp_ns, 5);
        assert!(out.command.qdot.amax() <= 2.0 + 1e-12);
        // the resulting end-effector velocity points roughly at the target
        let j = model.inverse_jacobian(&q, &start).unwrap();
        let v = j.try_inverse().unwrap() * out.command.qdot;
        let cos = v.normalize().dot(&(target - start).normalize());
        assert!(cos > 0.7, "{law:?}: cos = {cos}");
        assert!(out.feature_error > 0.0);
    }
}

#[test]
fn at_the_target_both_laws_command_nothing() {
    let target = Vector2::new(-0.172, 0.030);
    let q = FiveBar::thesis().ik(&target).unwrap();
    let state = JointState::new(0, q, Vector2::zeros());
    for law in Law::ALL {
        let out = controller(law, target).step(&state, &leg_lines(lines_at(&target))).unwrap();
        assert!(out.command.qdot.norm() < 1e-9 && out.feature_error < 1e-12, "{law:?}");
    }
}

/// The model's distal lines at the joints `q` (FK in the model's assembly
/// mode), camera frame.
fn lines_at_joints(q: &Vector2<f64>) -> [Line; 2] {
    let m = FiveBar::thesis();
    m.distal_lines_b(q, &m.fk(q).unwrap()).unwrap().map(|l| l.transformed(&cam().c_from_b))
}

/// An oblique camera, so that no test relies on the default's symmetry.
fn oblique_cam() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.3, -0.2, 0.8),
        &Vector3::new(0.8, 0.3, 0.1),
        &Vector3::new(-0.3, 0.25, -0.8),
    )
    .unwrap()
}

#[test]
fn joint_line_interaction_matches_finite_differences_of_the_lines_in_the_joints() {
    let m = FiveBar::thesis();
    let h = 1e-6;
    for camera in [cam(), oblique_cam()] {
        for c in [
            Vector2::new(0.0, 0.196),
            Vector2::new(-0.172, 0.030),
            Vector2::new(0.193, 0.013),
            Vector2::new(0.104, 0.036),
        ] {
            let q = m.ik(&c).unwrap();
            let l = |q: Vector2<f64>| {
                let lines = m.distal_lines_b(&q, &m.fk(&q).unwrap()).unwrap();
                line_features(&lines.map(|l| l.transformed(&camera.c_from_b)))
            };
            let l_q = joint_line_interaction(&m, &q, &c, &camera.c_from_b).unwrap();
            for dq in [Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0), Vector2::new(0.6, -0.8)] {
                let fd = (l(q + dq * h) - l(q - dq * h)) / (2.0 * h);
                let err = (fd - l_q * dq).norm();
                assert!(err < 1e-7 * (1.0 + fd.norm()), "C = {c:?}, dq = {dq:?}: {err:e}");
            }
        }
    }
}

/// An ideal closed loop: the exact model lines at the joints, `q += q̇ dt`.
fn simulate_joints(law: Law, start: &Vector2<f64>, target: &Vector2<f64>, seconds: f64) -> Vector2<f64> {
    let m = FiveBar::thesis();
    let ctrl = controller(law, *target);
    let mut q = m.ik(start).unwrap();
    for _ in 0..(seconds / 1e-3).round() as usize {
        let state = JointState::new(5, q, Vector2::zeros());
        let Ok(out) = ctrl.step(&state, &leg_lines(lines_at_joints(&q))) else { break };
        q += out.command.qdot * 1e-3;
    }
    m.fk(&q).unwrap()
}

#[test]
fn line_joint_reaches_every_thesis_target_from_c0_where_the_line_law_may_stall() {
    let c0 = Vector2::new(0.0, 0.196);
    let targets = [[-0.172, 0.030], [-0.050, 0.080], [0.036, 0.082], [0.092, 0.070], [0.193, 0.013], [0.104, 0.036]];
    for t in targets.map(|t| Vector2::new(t[0], t[1])) {
        let end = simulate_joints(Law::LineJoint, &c0, &t, 3.0);
        assert!((end - t).norm() <= 1e-6, "target {t:?}: {:e} m", (end - t).norm());
    }
    // A far target where eq. 4.36 stops about 0.1 m short with e ≠ 0 (the
    // in-plane part of its twist vanishes) while line-joint arrives.
    let far = Vector2::new(-0.21, 0.16);
    let line_end = simulate_joints(Law::Line, &c0, &far, 6.0);
    let joint_end = simulate_joints(Law::LineJoint, &c0, &far, 6.0);
    println!("far target: line {:.3e} m, line-joint {:.3e} m", (line_end - far).norm(), (joint_end - far).norm());
    assert!((joint_end - far).norm() <= 1e-6, "line-joint: {:e} m", (joint_end - far).norm());
    // measured: eq. 4.36 ends 0.17 m away
    assert!((line_end - far).norm() > 0.05, "line: {:e} m", (line_end - far).norm());
}

#[test]
fn line_joint_sub_goals_lead_out_of_the_feature_errors_local_minimum() {
    // Just below A1 and A2, next to the holes of the workspace: servoing on
    // the target's own lines from C0 heads round the other side of the base
    // and settles 0.37–0.49 m away, where both legs' directions match the
    // target's (measured); the sub-goals along the joint-space segment lead
    // straight there.
    let c0 = Vector2::new(0.0, 0.196);
    for t in [[-0.2622375, -0.0587375], [-0.28096875, -0.0587375], [0.24350625, -0.0587375]] {
        let t = Vector2::new(t[0], t[1]);
        let end = simulate_joints(Law::LineJoint, &c0, &t, 3.0);
        assert!((end - t).norm() <= 1e-6, "target {t:?}: {:e} m", (end - t).norm());
    }
    let t = Vector2::new(-0.2622375, -0.0587375);
    let m = FiveBar::thesis();
    let mut ctrl = controller(Law::LineJoint, t);
    let lines = ctrl.desired().lines_c;
    ctrl = Controller::new(*ctrl.config(), Desired { lines_c: lines, joints: None }).unwrap();
    let mut q = m.ik(&c0).unwrap();
    for _ in 0..3000 {
        let state = JointState::new(5, q, Vector2::zeros());
        q += ctrl.step(&state, &leg_lines(lines_at_joints(&q))).unwrap().command.qdot * 1e-3;
    }
    let stuck = (m.fk(&q).unwrap() - t).norm();
    assert!(stuck > 0.3, "on the target's lines alone: {stuck:e} m");
}

#[test]
fn line_joint_decreases_the_feature_error_to_first_order() {
    // L_q is the true derivative of the lines, so with q̇ = −λ L_q⁺ e the
    // error's rate is −λ L_q L_q⁺ e and d|e|²/dt = −2λ |L_q L_q⁺ e|² ≤ 0.
    let m = FiveBar::thesis();
    let target = Vector2::new(0.036, 0.082);
    let ctrl = controller(Law::LineJoint, target);
    let desired = line_features(&ctrl.desired().lines_c);
    let q = m.ik(&Vector2::new(0.0, 0.196)).unwrap();
    let state = JointState::new(5, q, Vector2::zeros());
    let out = ctrl.step(&state, &leg_lines(lines_at_joints(&q))).unwrap();
    let h = 1e-6;
    let e = |q: Vector2<f64>| (line_features(&lines_at_joints(&q)) - desired).norm_squared();
    let rate = (e(q + out.command.qdot * h) - e(q - out.command.qdot * h)) / (2.0 * h);
    assert!(rate < 0.0, "d|e|²/dt = {rate}");
}
