//! The laws' interaction matrices against finite differences, the line
//! law's null space against the direction law's, and every law closing the
//! loop from home to poses across the working box with exact lines.

use super::super::model::tests::{box_poses, robot};
use super::*;
use crate::stage::{JointState, Lines};
use kinematics::stage::LegEstimate;
use kinematics::CameraModel;

fn camera() -> CameraModel {
    let s = crate::gough::GoughScenario::parse(
        <crate::gough::Gough as crate::Robot>::DEFAULT_SCENARIO,
        std::path::Path::new("gough.toml"),
    )
    .unwrap();
    s.camera_model().unwrap()
}

/// The pose moved by the twist `τ_c` (of the camera centre, camera axes) for `s` seconds.
fn moved(pose: &Pose, tau_c: &Vector6<f64>, c: &CameraModel, s: f64) -> Pose {
    let r_bc = c.c_from_b.rotation.inverse();
    let (v, w) = (r_bc * tau_c.fixed_rows::<3>(0).into_owned(), r_bc * tau_c.fixed_rows::<3>(3).into_owned());
    let o = c.b_from_c().translation.vector;
    Pose { p: pose.p + (v + w.cross(&(pose.p - o))) * s, r: nalgebra::UnitQuaternion::new(w * s) * pose.r }
}

#[test]
fn the_direction_and_moment_rows_are_the_derivatives_of_the_lines() {
    let (m, c) = (robot(), camera());
    let a_c = m.base_joints_in(&c.c_from_b);
    for pose in box_poses(10, 5) {
        let lines = m.leg_lines(&pose, &c.c_from_b).unwrap();
        let legs = m.ik(&pose).unwrap();
        for k in 0..6 {
            let mut tau = Vector6::zeros();
            tau[k] = 1.0;
            let h = 1e-6;
            let (plus, minus) = (
                m.leg_lines(&moved(&pose, &tau, &c, h), &c.c_from_b).unwrap(),
                m.leg_lines(&moved(&pose, &tau, &c, -h), &c.c_from_b).unwrap(),
            );
            for i in 0..LEGS {
                let b_c = a_c[i] + legs.lengths_m[i] * lines[i].u;
                let l_u = direction_interaction(&lines[i].u, &b_c, legs.lengths_m[i]);
                let du = (plus[i].u - minus[i].u) / (2.0 * h);
                let dh = (plus[i].h - minus[i].h) / (2.0 * h);
                assert!((du - l_u.column(k)).amax() < 1e-8, "u_{i}, τ_{k}: {du} vs {}", l_u.column(k));
                assert!((dh - a_c[i].cross_matrix() * l_u.column(k)).amax() < 1e-8, "h_{i}, τ_{k}");
            }
        }
    }
}

fn observed_legs(
    lines: &[Line; LEGS],
    robot: &Gough,
    pose: &Pose,
    c: &CameraModel,
    which: &[usize],
) -> Vec<ObservedLeg> {
    let (a_c, legs) = (robot.base_joints_in(&c.c_from_b), robot.ik(pose).unwrap());
    which
        .iter()
        .map(|&i| ObservedLeg {
            measured: lines[i],
            desired: lines[i],
            l_u: direction_interaction(&lines[i].u, &(a_c[i] + legs.lengths_m[i] * lines[i].u), legs.lengths_m[i]),
            a_c: a_c[i],
        })
        .collect()
}

#[test]
fn the_line_law_has_the_direction_law_s_null_space() {
    let (m, c) = (robot(), camera());
    for pose in box_poses(5, 9) {
        let lines = m.leg_lines(&pose, &c.c_from_b).unwrap();
        for which in [vec![0, 1, 2, 3, 4, 5], vec![0, 2, 4], vec![1, 2, 3]] {
            let legs = observed_legs(&lines, &m, &pose, &c, &which);
            let (l_dir, _) = stacked(&legs, false, false);
            let (l_line, _) = stacked(&legs, true, false);
            let (s_dir, s_line) = (l_dir.clone().singular_values(), l_line.clone().singular_values());
            let rank = |s: &nalgebra::DVector<f64>| s.iter().filter(|v| **v > 1e-9 * s.max()).count();
            assert_eq!(rank(&s_dir), rank(&s_line), "{which:?}");
            // every motion the direction rows do not see, the moment rows do not either
            let svd = l_dir.svd(false, true);
            let v_t = svd.v_t.unwrap();
            for (k, s) in svd.singular_values.iter().enumerate() {
                if *s < 1e-9 {
                    let null = v_t.row(k).transpose();
                    assert!((&l_line * null).amax() < 1e-9);
                }
            }
        }
    }
}

/// Runs `law` on the observed legs from home to `target` with exact lines,
/// the plant a kinematic one (Newton FK from the previous pose).
fn closed_loop(law: Law, observed: [bool; LEGS], target: &Pose, seconds: f64) -> Pose {
    let (m, c) = (robot(), camera());
    let model = Servoed { robot: m, observed };
    let desired = crate::servo::Desired::from_model(&model, &c, target).unwrap();
    let config = crate::servo::ServoConfig { law, lambda_per_s: 5.0, max_joint_speed_rad_s: 0.2, model, camera: c };
    let servo = Controller::new(config, desired).unwrap();
    let (mut pose, dt) = (m.home, 1e-3);
    let mut q = m.ik(&pose).unwrap().lengths_m;
    for k in 0..(seconds / dt) as u64 {
        let lines = m.leg_lines(&pose, &c.c_from_b).unwrap();
        let legs = lines.map(|line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 });
        let state = JointState::new(k, q, Vector6::zeros());
        let step = servo.step(&state, &Lines { state_stamp_ns: k, legs, point_b: None, pose: None }).unwrap();
        q += step.command.qdot * dt;
        pose = m.fk_from(&q, &pose).unwrap();
    }
    pose
}

#[test]
fn every_law_reaches_the_box_s_corners_from_home_with_exact_lines() {
    let corners = [
        [0.06, 0.06, 0.56, 0.14, 0.14, 0.14],
        [-0.06, 0.06, 0.40, -0.14, 0.14, -0.14],
        [0.06, -0.06, 0.40, 0.0, -0.25, 0.0],
        [-0.06, -0.06, 0.56, 0.20, 0.0, 0.0],
        [0.0, 0.0, 0.48, 0.0, 0.0, 0.25],
    ];
    for x in corners {
        let target = Pose::from_array(x);
        for law in [Law::Direction, Law::Line, Law::LineJoint] {
            let end = closed_loop(law, [true; LEGS], &target, 3.0);
            let (e, a) = ((end.p - target.p).norm(), end.orientation_error_rad(&target));
            assert!(e < 1e-6 && a < 1e-5, "{law:?} to {x:?}: {e:.2e} m, {a:.2e} rad");
        }
    }
}

#[test]
fn an_unobserved_leg_is_neither_servoed_on_nor_needed() {
    let (m, c) = (robot(), camera());
    let target = Pose::from_array([0.02, 0.01, 0.47, 0.0, 0.05, 0.0]);
    let observed = [true, false, true, false, true, true];
    let model = Servoed { robot: m, observed };
    let desired = crate::servo::Desired::from_model(&model, &c, &target).unwrap();
    let config =
        crate::servo::ServoConfig { law: Law::Line, lambda_per_s: 5.0, max_joint_speed_rad_s: 0.2, model, camera: c };
    let servo = Controller::new(config, desired).unwrap();
    let lines = m.leg_lines(&m.home, &c.c_from_b).unwrap();
    let mut legs = lines.map(|line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 });
    let state = JointState::new(0, m.ik(&m.home).unwrap().lengths_m, Vector6::zeros());
    let at = |legs| servo.step(&state, &Lines { state_stamp_ns: 0, legs, point_b: None, pose: None });
    let reference = at(legs).unwrap().command.qdot;
    // leg 2 lost, or seen anywhere: the command does not change
    legs[1].valid = false;
    assert_eq!(at(legs).unwrap().command.qdot, reference);
    legs[1] = LegEstimate { line_c: lines[0], valid: true, residual_px: 0.0, points: 0 };
    assert_eq!(at(legs).unwrap().command.qdot, reference);
    // an observed leg lost holds the robot
    legs[2].valid = false;
    assert!(matches!(at(legs), Err(ControlError::LegInvalid { leg: 3 })));
    // and the four legs reach the target
    let end = closed_loop(Law::Line, observed, &target, 3.0);
    assert!((end.p - target.p).norm() < 1e-6 && end.orientation_error_rad(&target) < 1e-5);
}

#[test]
fn the_image_metric_shrinks_only_a_leg_s_tilt_and_depth() {
    let (m, c) = (robot(), camera());
    let line = m.leg_lines(&m.home, &c.c_from_b).unwrap()[2];
    let (w_u, w_h) = depth_weights(&line);
    let n = line.h.normalize();
    let tilt = n.cross(&line.u);
    let w = controller::MOMENT_DEPTH_WEIGHT;
    // the leg's tilt within its interpretation plane and its distance
    // (along n) weigh w; its turn out of the plane (along n), its direction
    // itself and the moment across the plane weigh 1
    assert!(
        (w_u * tilt - w * tilt).norm() < 1e-15
            && (w_u * n - n).norm() < 1e-15
            && (w_u * line.u - line.u).norm() < 1e-15
    );
    assert!((w_h * n - w * n).norm() < 1e-15 && (w_h * tilt - tilt).norm() < 1e-15);
    // a line through the camera centre has no plane to weigh by
    let through = Line { u: line.u, h: Vector3::zeros() };
    assert_eq!(depth_weights(&through), (nalgebra::Matrix3::identity(), nalgebra::Matrix3::identity()));
}
