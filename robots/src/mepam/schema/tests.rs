use std::path::Path;

use super::*;
use scenario::ScenarioError;

const DEFAULT: &str = include_str!("../../../../scenarios/mepam.toml");

fn parse(text: &str) -> Result<MepamScenario, ScenarioError> {
    MepamScenario::parse(text, Path::new("scenarios/test-mepam.toml"))
}

fn message(text: &str) -> String {
    parse(text).expect_err("must be refused").to_string()
}

#[test]
fn the_default_scenario_is_the_thesis_robot_x0_and_the_default_camera() {
    let s = parse(DEFAULT).unwrap();
    assert_eq!(s.model_robot(), crate::mepam::model::Mepam::thesis());
    let x0 = crate::mepam::model::Pose::new(0.0, 0.0, 0.180, -std::f64::consts::FRAC_PI_4, 0.0, 0.0);
    assert_eq!(s.start(), x0);
    assert_eq!(s.target_vector(), [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722]);
    assert_eq!(s.ticks(), 3000);
    assert_eq!(s.noise(), kinematics::NoiseModel::Rendered);
    assert_eq!(s.controller.lambda_per_s, 10.0);
    let cam = s.camera_model().unwrap();
    let default = camera_default();
    assert_eq!(cam.intrinsics, default.intrinsics);
    assert!((cam.c_from_b.to_homogeneous() - default.c_from_b.to_homogeneous()).norm() < 1e-12);
}

/// `crate::mepam::scene::mepam_default_camera()`, written out (this crate
/// does not depend on the camera crate): 0.8 m up, looking down, image x
/// along base x turned 22.5° about z.
fn camera_default() -> kinematics::CameraModel {
    let yaw = 22.5f64.to_radians();
    kinematics::CameraModel::from_axes(
        kinematics::Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &nalgebra::Vector3::new(0.0, 0.0, 0.8),
        &nalgebra::Vector3::new(yaw.cos(), yaw.sin(), 0.0),
        &nalgebra::Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

#[test]
fn unknown_and_missing_keys_are_named() {
    let m = message(&DEFAULT.replace("seed = 0", "seed = 0\nsede = 1"));
    assert!(m.contains("test-mepam.toml") && m.contains("sede"), "{m}");
    let m = message(&DEFAULT.replace("tolerance_rad = 0.001", ""));
    assert!(m.contains("tolerance_rad") && m.contains("missing"), "{m}");
}

#[test]
fn out_of_range_values_name_key_and_value() {
    for (from, to, key, value) in [
        ("lambda_per_s = 10.0", "lambda_per_s = -1.5", "controller.lambda_per_s", "-1.5"),
        ("rod_radius_m = 0.006", "rod_radius_m = 0.0", "model.rod_radius_m", "0"),
        ("tolerance_rad = 0.001", "tolerance_rad = 4.0", "run.tolerance_rad", "4"),
        ("azimuths_deg = [0.0, 120.0, 240.0]", "azimuths_deg = [0.0, 120.0, 120.0]", "model.azimuths_deg", "120"),
        ("samples_per_axis = 8", "samples_per_axis = 0", "camera.render.samples_per_axis", "0"),
    ] {
        let m = message(&DEFAULT.replace(from, to));
        assert!(m.contains(key) && m.contains(value), "{m}");
    }
}

#[test]
fn unreachable_start_and_target_are_refused() {
    let m =
        message(&DEFAULT.replace("target_position_m = [-0.051, -0.016, 0.223]", "target_position_m = [0.0, 0.0, 0.6]"));
    assert!(m.contains("run.target_position_m") && m.contains("not reachable"), "{m}");
    let m = message(&DEFAULT.replace("start_position_m = [0.0, 0.0, 0.180]", "start_position_m = [0.3, 0.0, 0.180]"));
    assert!(m.contains("plant.start_position_m") && m.contains("not reachable"), "{m}");
}

#[test]
fn every_thesis_target_is_valid_and_in_view() {
    let mut s = parse(DEFAULT).unwrap();
    for x in [
        [-0.051, -0.016, 0.223, -0.577, 0.022, 0.722],
        [0.052, 0.027, 0.174, -0.888, 0.298, 0.554],
        [4.2e-05, 0.049, 0.329, -0.520, 0.271, 0.013],
        [-0.027, 0.045, 0.246, -1.231, -0.200, 0.806],
        [0.043, 0.059, 0.259, -1.096, -0.448, -1.200],
    ] {
        s.set_target(x);
        s.validate().unwrap();
        assert_eq!(s.target_vector(), x);
    }
    // a camera that looks away sees no rod
    let away =
        DEFAULT.replace("z_axis_b = [0.0, 0.0, -1.0]              # optical axis", "z_axis_b = [0.0, 0.0, 1.0] #");
    let m = message(&away);
    assert!(m.contains("camera.pose") && m.contains("not wholly in the image"), "{m}");
}

#[test]
fn orientation_error_is_the_angle_between_the_rotations() {
    let a = Pose::from_parts(&[0.0, 0.0, 0.2], &[0.3, -0.2, 0.1]);
    let mut b = a;
    assert_eq!(a.orientation_error_rad(&b), 0.0);
    b.rpy_rad.x += 1e-3; // a turn about z of 1 mrad
    assert!((a.orientation_error_rad(&b) - 1e-3).abs() < 1e-12);
    b.rpy_rad.x = a.rpy_rad.x + 1e-11; // and of 1e-11 rad, not rounded to zero
    assert!((a.orientation_error_rad(&b) / 1e-11 - 1.0).abs() < 1e-3, "{}", a.orientation_error_rad(&b));
}

#[test]
fn a_true_geometry_drives_the_true_robot_and_is_checked_by_its_keys() {
    use crate::Robot;
    let s = parse(DEFAULT).unwrap();
    assert!(s.plant.true_geometry.is_none());
    let off = crate::mepam::Mepam::mismatched(&s, crate::GeometryMismatch::LinkLengths(0.001)).unwrap();
    off.validate().unwrap();
    let (t, m) = (off.true_robot().geometry, off.model_robot().geometry);
    assert!((t.arms[0].link_a_m - m.arms[0].link_a_m - 0.001).abs() < 1e-15);
    assert!((t.rod_length_m - m.rod_length_m - 0.001).abs() < 1e-15);
    // written out and read back, the table keeps `[model]`'s keys
    let text = crate::mepam::Mepam::to_toml(&off).unwrap();
    assert!(text.contains("[plant.true_geometry]"), "{text}");
    assert_eq!(parse(&text).unwrap().plant.true_geometry, off.plant.true_geometry);
    // the last rod radius in the file is the true geometry's
    let at = text.rfind("rod_radius_m = 0.006").unwrap();
    let bad = format!("{}rod_radius_m = -0.5{}", &text[..at], &text[at + "rod_radius_m = 0.006".len()..]);
    let m = message(&bad);
    assert!(m.contains("plant.true_geometry.rod_radius_m") && m.contains("-0.5"), "{m}");
}
