//! The Delta module end to end without a renderer: its default scene,
//! scenarios refused with a clear message, the estimator over the working
//! box on exact and on rounded edges, a Delta sample refused as MEPaM's
//! (same leg count, other robot).

use std::path::Path;

use camera::CameraStage;
use estimator::EstimatorStage;
use nalgebra::Vector3;
use robots::delta::model::{working_box_m, Delta as Model};
use robots::delta::{build, Delta, DeltaScenario};
use robots::mepam::Mepam;
use robots::stage::JointState;
use robots::Robot;

fn default() -> DeltaScenario {
    Delta::parse(Delta::DEFAULT_SCENARIO, Path::new("scenarios/delta.toml")).expect("the default scene is valid")
}

fn refused(text: &str) -> String {
    Delta::parse(text, Path::new("scenarios/bad.toml")).expect_err("must be refused").to_string()
}

#[test]
fn the_default_scene_is_the_documented_one() {
    let s = default();
    assert_eq!(s.start(), Vector3::new(0.0, 0.0, -0.60));
    assert_eq!(s.model_robot(), Model::default_delta());
    assert_eq!(s.true_robot(), s.model_robot());
    let (lo, hi) = working_box_m();
    let t = s.target();
    assert!((0..3).all(|k| t[k] >= lo[k] && t[k] <= hi[k]), "the target {t:?} lies in the working box");
    assert_eq!(Delta::settings(&s).law, "line");
}

#[test]
fn bad_scenarios_are_refused_naming_the_key_and_the_value() {
    let text = Delta::DEFAULT_SCENARIO;
    let m = refused(&text.replace("start_m = [0.0, 0.0, -0.60]", "start_m = [0.0, 0.0, -1.20]"));
    assert!(m.contains("scenarios/bad.toml") && m.contains("plant.start_m") && m.contains("not reachable"), "{m}");
    let m = refused(&text.replace("target_m = [0.10, -0.05, -0.70]", "target_m = [0.9, 0.0, -0.6]"));
    assert!(m.contains("run.target_m") && m.contains("not reachable") && m.contains("0.9"), "{m}");
    // a forearm out of view: a lens too long for the scene
    let m = refused(&text.replace("fx_px = 1100.0", "fx_px = 3000.0").replace("fy_px = 1100.0", "fy_px = 3000.0"));
    assert!(m.contains("camera.pose") && m.contains("out of view") && m.contains("forearm"), "{m}");
    let m = refused(&text.replace("forearm_m = 0.70", "forearm_m = -0.70"));
    assert!(m.contains("model.forearm_m") && m.contains("-0.7"), "{m}");
    let m = refused(&text.replace("arm_angles_deg = [0.0, 120.0, 240.0]", "arm_angles_deg = [0.0, 120.0, 120.0]"));
    assert!(m.contains("model.arm_angles_deg") && m.contains("differ"), "{m}");
    let m = refused(
        &text.replace("working_mode = [\"out\", \"out\", \"out\"]", "working_mode = [\"out\", \"up\", \"out\"]"),
    );
    assert!(m.contains("up"), "{m}");
    let m = refused(&text.replace("lambda_per_s = 5.0", "lambda_per_s = 5.0\nlamda = 1.0"));
    assert!(m.contains("lamda"), "{m}");
    let m = refused(&text.replace("robot = \"delta\"", "robot = \"mepam\""));
    assert!(m.contains("robot") && m.contains("mepam"), "{m}");
}

/// A grid of platform points over the working box, corners included.
fn box_grid(n: usize) -> Vec<Vector3<f64>> {
    let (lo, hi) = working_box_m();
    let at = |k: usize, i: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / (n - 1) as f64;
    let mut out = vec![];
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                out.push(Vector3::new(at(0, i), at(1, j), at(2, k)));
            }
        }
    }
    out
}

/// The estimator's platform point from the camera's exact-edge view of the
/// true robot at `p`, for the noise the scenario names.
fn estimated(s: &DeltaScenario, p: &Vector3<f64>) -> (Vector3<f64>, [kinematics::Line; 3]) {
    let mut camera = build::camera(s).unwrap();
    let mut est = build::estimator_at(s, p).unwrap();
    let state = JointState::new(7, s.true_robot().ik(p).unwrap(), Vector3::zeros());
    let obs = camera.observe(&state).unwrap();
    let lines = EstimatorStage::update(&mut est, &obs);
    assert!(lines.all_valid(), "every forearm seen at {p:?}");
    let _ = &mut camera;
    (lines.point_b.expect("a platform point"), lines.legs.map(|f| f.line_c))
}

#[test]
fn exact_edges_give_the_true_lines_and_platform_point_over_the_box() {
    let mut s = default();
    Delta::set_noise(&mut s, scenario::Noise::Ideal);
    let cam = s.camera_model().unwrap();
    let model = s.model_robot();
    for p in box_grid(5) {
        let (estimate, lines) = estimated(&s, &p);
        assert!((estimate - p).norm() < 1e-9, "platform at {p:?}: estimate {estimate:?}");
        let truth = model.forearm_lines_c(&p, &model.ik(&p).unwrap(), &cam.c_from_b).unwrap();
        for (l, t) in lines.iter().zip(&truth) {
            assert!((l.u - t.u).norm() < 1e-9 && (l.h - t.h).norm() < 1e-9);
        }
    }
}

/// Rounding each edge's border cuts to whole pixels moves an edge by up to
/// half a pixel, so a forearm's width `w = 2 r f / d` by up to a pixel and
/// its distance `d` by up to `d / w = d² / (2 r f)`: 8 cm for the farthest
/// forearm (1.2 m, 15 px wide; r = 8 mm, f = 1100 px). The platform point
/// moves by that much at most (measured: 7.4 cm) and by more than a
/// millimetre (the rendered frames' sub-pixel edges are 1000 times better:
/// `tests/suite/golden.rs`).
#[test]
fn rounded_edges_move_the_platform_point_by_centimetres_not_more() {
    let mut s = default();
    Delta::set_noise(&mut s, scenario::Noise::ThesisRounding);
    let mut worst = 0.0f64;
    for p in box_grid(4) {
        let (estimate, _) = estimated(&s, &p);
        worst = worst.max((estimate - p).norm());
    }
    let (r, f, d) = (0.008, 1100.0, 1.2);
    let bound = d * d / (2.0 * r * f);
    assert!(worst > 1e-3 && worst < bound, "worst rounding error {worst} m, bound {bound} m");
}

#[test]
fn a_delta_sample_is_not_a_mepam_one_though_both_have_three_legs() {
    let s = default();
    let state = plant::PlantStage::state(&Delta::plant(&s).unwrap());
    let w = Delta::encode_state(&state, 1);
    assert_eq!(Delta::decode_state(&w).unwrap(), state);
    assert!(matches!(Mepam::decode_state(&w), Err(messages::DecodeError::WrongRobot { expected: 2, found: 3, .. })));
}

/// In real time frames come tens of milliseconds apart: the estimator looks
/// for the forearms where the platform will be, moved on at the velocity of
/// its last two estimates, and holds still after a frame without one.
#[test]
fn the_estimator_looks_ahead_at_the_platform_s_velocity() {
    let mut s = default();
    Delta::set_noise(&mut s, scenario::Noise::Ideal);
    let camera = build::camera(&s).unwrap();
    let robot = s.true_robot();
    let mut est = build::estimator_at(&s, &s.start()).unwrap();
    let at = |p: Vector3<f64>, stamp_ns: u64| {
        let state = JointState::new(stamp_ns, robot.ik(&p).unwrap(), Vector3::zeros());
        camera.observe(&state).unwrap()
    };
    let v = Vector3::new(0.2, -0.1, 0.05); // m/s
    let p0 = s.start();
    for k in 0..3u64 {
        let lines = EstimatorStage::update(&mut est, &at(p0 + v * (0.03 * k as f64), 30_000_000 * k));
        assert!(lines.point_b.is_some());
    }
    let ahead = est.predicted_platform_b(90_000_000);
    assert!((ahead - (p0 + v * 0.09)).norm() < 1e-9, "{ahead:?}");
    // a frame without the forearms: the prediction stops where the last estimate was
    let mut lost = at(p0 + v * 0.09, 90_000_000);
    lost.legs[1] = None;
    assert!(EstimatorStage::update(&mut est, &lost).point_b.is_none());
    assert!((est.predicted_platform_b(120_000_000) - (p0 + v * 0.06)).norm() < 1e-9);
}
