//! How far from p0 the line law reaches in the default scene, and why
//! (`docs/delta.md`, "The line law's reach"). The numbers print with
//! `cargo test --release -p robots --lib delta::law::tests_reach -- --nocapture`.
//!
//! `τ_c = −λ ∂g/∂l(l) (l − l_d)` with `∂g/∂l · L = I` at every pose: the
//! closed loop is `ė = −λ e` to first order everywhere, no slow mode. Far from
//! the target the step is `τ_c = −λ A R (p − p_d)` with the secant matrix
//! `A = ∂g/∂l(l(p)) ∫₀¹ L(p_d + s (p − p_d)) ds` (exact: `l(p) − l(p_d)` is
//! that integral times `R (p − p_d)`). An eigenvalue of `A` at or below 0
//! points the first step away from the target.

use super::*;
use crate::delta::model::laws::{line_features, platform_point_jacobian, LineFeatures, LineInteraction};
use crate::delta::model::start_position_m;
use crate::delta::schema::DeltaScenario;
use crate::stage::{JointState, Lines};
use crate::Robot;
use kinematics::stage::LegEstimate;
use kinematics::CameraModel;

const LAMBDA: f64 = 5.0;

/// The default scene's model and calibrated camera.
fn scene() -> (Delta, CameraModel) {
    let s = DeltaScenario::parse(crate::delta::Delta::DEFAULT_SCENARIO, std::path::Path::new("delta.toml")).unwrap();
    (s.model_robot(), s.camera_model().unwrap())
}

/// The same camera with the lines written in the base frame (origin at the
/// base centre, not at the camera).
fn base_frame(cam: &CameraModel) -> CameraModel {
    CameraModel { c_from_b: Isometry3::identity(), ..*cam }
}

fn features(m: &Delta, cam: &CameraModel, p: &Vector3<f64>) -> LineFeatures {
    line_features(&m.forearm_lines_c(p, &m.ik(p).unwrap(), &cam.c_from_b).unwrap())
}

fn point_jacobian(m: &Delta, cam: &CameraModel, p: &Vector3<f64>) -> SMatrix<f64, 3, 18> {
    platform_point_jacobian(&features(m, cam, p), &m.platform_offsets_c(&cam.c_from_b.rotation)).unwrap().1
}

/// The secant closed-loop matrix `A` at `p` for the target `p_d` (module docs).
fn secant(m: &Delta, cam: &CameraModel, p: &Vector3<f64>, p_d: &Vector3<f64>) -> Matrix3<f64> {
    let n = 400;
    let mut mean_l = LineInteraction::zeros();
    for k in 0..n {
        let q = p_d + (p - p_d) * ((f64::from(k) + 0.5) / f64::from(n));
        mean_l += m.line_interaction_c(&q, &m.ik(&q).unwrap(), &cam.c_from_b).unwrap() / f64::from(n);
    }
    point_jacobian(m, cam, p) * mean_l
}

/// The smallest real part of a matrix's eigenvalues.
fn slowest(a: &Matrix3<f64>) -> f64 {
    a.complex_eigenvalues().iter().map(|z| z.re).fold(f64::INFINITY, f64::min)
}

/// The line law from p0 on the ideal model plant (`θ += θ̇ dt`, exact
/// lines), 1 kHz, 2 rad/s saturation, 3 s: the platform points and `|e|`.
fn run(m: &Delta, cam: &CameraModel, p_d: &Vector3<f64>) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let config =
        ControllerConfig { law: Law::Line, lambda_per_s: LAMBDA, max_joint_speed_rad_s: 2.0, model: *m, camera: *cam };
    let ctrl = Controller::new(config, Desired::from_model(m, cam, p_d).unwrap()).unwrap();
    let mut theta = m.ik(&start_position_m()).unwrap();
    let (mut points, mut errors) = (vec![], vec![]);
    for _ in 0..3000 {
        let p = m.fk(&theta, AssemblyMode::Below).unwrap();
        let est = |line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 };
        let lines = m.forearm_lines_c(&p, &theta, &cam.c_from_b).unwrap().map(est);
        let lines = Lines { state_stamp_ns: 5, legs: lines, point_b: None, pose: None };
        let out = ctrl.step(&JointState::new(5, theta, Vector3::zeros()), &lines).unwrap();
        points.push(p);
        errors.push(out.feature_error);
        theta += out.command.qdot * 1e-3;
    }
    (points, errors)
}

/// The default target, and two beyond `x = 0.2 m` where the map's line law
/// is still `moving` after 3 s.
fn targets() -> [Vector3<f64>; 3] {
    [Vector3::new(0.10, -0.05, -0.70), Vector3::new(0.30, 0.0, -0.60), Vector3::new(0.30, 0.0, -0.80)]
}

#[test]
fn the_closed_loop_matrix_is_the_identity_at_every_target() {
    let (m, cam) = scene();
    for p_d in targets() {
        let local =
            point_jacobian(&m, &cam, &p_d) * m.line_interaction_c(&p_d, &m.ik(&p_d).unwrap(), &cam.c_from_b).unwrap();
        let off = (local - Matrix3::identity()).amax();
        println!("target {:?}: |∂g/∂l · L − I| = {off:.1e}", p_d.as_slice());
        assert!(off < 1e-12, "{off:e}");
    }
}

#[test]
fn far_targets_have_a_secant_eigenvalue_below_zero_from_p0() {
    let (m, cam) = scene();
    let p0 = start_position_m();
    let mut slow = vec![];
    for p_d in targets() {
        let (a, a_base) = (secant(&m, &cam, &p0, &p_d), secant(&m, &base_frame(&cam), &p0, &p_d));
        let step = point_jacobian(&m, &cam, &p0) * (features(&m, &cam, &p_d) - features(&m, &cam, &p0));
        let towards = cam.c_from_b.rotation * (p_d - p0);
        let cos = step.dot(&towards) / (step.norm() * towards.norm());
        println!(
            "target {:?}: slowest eigenvalue of A {:+.3} (base-frame lines {:+.3}); first step at cos {cos:+.3} to the target",
            p_d.as_slice(),
            slowest(&a),
            slowest(&a_base)
        );
        // measured: 0.581 (0.798), −0.110 (0.625), −0.188 (0.415)
        assert!(slowest(&a_base) > 0.4);
        slow.push(slowest(&a));
    }
    assert!(slow[0] > 0.5 && slow[1] < 0.0 && slow[2] < 0.0, "{slow:?}");
    // how far from p0 the lines are: the camera's origin is ~1.3 m away
    for (what, c) in [("camera", cam), ("base", base_frame(&cam))] {
        let l0 = features(&m, &c, &p0);
        let h: Vec<String> = (0..ARMS).map(|i| format!("{:.3}", l0.fixed_rows::<3>(3 * (ARMS + i)).norm())).collect();
        println!("{what} frame: the forearms' distances |h_i| from the origin at p0 {} m", h.join(", "));
    }
}

#[test]
fn the_line_law_converges_at_lambda_near_and_runs_away_beyond_x_0_25() {
    let (m, cam) = scene();
    for (k, p_d) in targets().iter().enumerate() {
        let (points, errors) = run(&m, &cam, p_d);
        let end = points.last().unwrap();
        let rate = (errors[errors.len() - 1001] / errors[errors.len() - 1]).ln();
        let (base, _) = run(&m, &base_frame(&cam), p_d);
        let base_end = (base.last().unwrap() - p_d).norm();
        println!(
            "target {:?}: after 3 s at {:?}, {:.2e} m off, |e| decays at {rate:.2}/s over the last 1 s (λ = {LAMBDA}); base-frame lines {base_end:.1e} m off",
            p_d.as_slice(),
            end.as_slice(),
            (end - p_d).norm()
        );
        assert!(base_end < 1e-5, "{base_end:e}");
        if k == 0 {
            assert!((end - p_d).norm() < 1e-6 && (rate - LAMBDA).abs() < 0.05 * LAMBDA, "{end:?} {rate}");
        } else {
            // the other way, to the rim of the reachable set, and crawling
            assert!((end - p_d).norm() > 0.5 && end.x < -0.5 && rate.abs() < 0.1, "{end:?} {rate}");
        }
    }
    // where the reach ends along x at p0's height
    for x in [0.20, 0.22, 0.24, 0.25, 0.26] {
        let p_d = Vector3::new(x, 0.0, -0.6);
        let (points, _) = run(&m, &cam, &p_d);
        println!("target ({x}, 0, −0.6): {:.1e} m off after 3 s", (points.last().unwrap() - p_d).norm());
    }
}
