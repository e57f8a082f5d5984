use std::path::Path;

use scenario::ScenarioError;

use super::*;

const DEFAULT: &str = include_str!("../../../../scenarios/fivebar.toml");

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, Path::new("scenarios/test.toml"))
}

fn message(text: &str) -> String {
    parse(text).expect_err("must be refused").to_string()
}

#[test]
fn the_default_scenario_is_valid_and_matches_the_spec() {
    let s = parse(DEFAULT).unwrap();
    assert_eq!(s.start(), nalgebra::Vector2::new(0.0, 0.196));
    assert_eq!(s.model_robot(), FiveBar::thesis());
    assert_eq!(s.true_robot(), s.model_robot());
    assert_eq!(s.ticks(), 3000);
    let cam = s.camera_model().unwrap();
    let k = kinematics::Intrinsics::centred(1280, 1024, 1000.0, 1000.0);
    assert_eq!(cam.intrinsics, k);
    let p = cam.project_b(&nalgebra::Vector3::new(0.0, 0.15, 0.0)).unwrap();
    assert!((p - nalgebra::Vector2::new(639.5, 511.5)).norm() < 1e-9);
}

#[test]
fn unknown_key_is_named_with_the_file() {
    let text = DEFAULT.replace("lambda_per_s = 5.0", "lambda_per_s = 5.0\nlamda = 3.0");
    let m = message(&text);
    assert!(m.contains("scenarios/test.toml") && m.contains("lamda"), "{m}");
}

#[test]
fn missing_key_is_named() {
    let text = DEFAULT.replace("period_s = 0.001\n", "");
    let m = message(&text);
    assert!(m.contains("period_s") && m.contains("missing"), "{m}");
}

#[test]
fn out_of_range_value_names_key_and_value() {
    let text = DEFAULT.replace("lambda_per_s = 5.0", "lambda_per_s = -2.5");
    let m = message(&text);
    assert!(m.contains("controller.lambda_per_s") && m.contains("-2.5"), "{m}");
    let text = DEFAULT.replace("width_px = 1280", "width_px = 3");
    assert!(message(&text).contains("camera.width_px"));
    let text = DEFAULT.replace("noise = \"rendered\"", "noise = \"gaussian\"");
    assert!(message(&text).contains("gaussian"));
}

#[test]
fn unreachable_target_is_refused() {
    let text = DEFAULT.replace("target_m = [0.036, 0.082]", "target_m = [0.0, 0.9]");
    let m = message(&text);
    assert!(m.contains("run.target_m") && m.contains("not reachable"), "{m}");
}

#[test]
fn camera_axes_must_be_orthogonal() {
    let text = DEFAULT.replace("x_axis_b = [1.0, 0.0, 0.0]", "x_axis_b = [1.0, 0.0, -0.5]");
    assert!(message(&text).contains("camera.pose.x_axis_b"));
}

#[test]
fn true_geometry_is_kept_separate_from_the_model() {
    let text = DEFAULT.replace(
        "# [plant.true_geometry]\n# base_m = [[-0.275, 0.0], [0.275, 0.0]]\n# proximal_m = [0.301, 0.30]\n# distal_m = [0.35, 0.35]\n# leg_radius_m = 0.01",
        "[plant.true_geometry]\nbase_m = [[-0.275, 0.0], [0.275, 0.0]]\nproximal_m = [0.301, 0.30]\ndistal_m = [0.35, 0.35]\nleg_radius_m = 0.01",
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.true_robot().geometry.proximal_m, [0.301, 0.30]);
    assert_eq!(s.model_robot().geometry.proximal_m, [0.30, 0.30]);
}

#[test]
fn unreadable_file_names_the_path() {
    let e = Scenario::load(Path::new("/nonexistent/x.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.toml"));
}

#[test]
fn the_supervision_bounds_default_to_the_robot_s_and_are_checked() {
    use crate::robot::Robot;
    let s = parse(DEFAULT).unwrap();
    assert_eq!(s.supervision, None);
    assert_eq!(crate::fivebar::Fivebar::settings(&s).supervision, crate::fivebar::Fivebar::SUPERVISION);
    // the commented block in the file, switched on, with one bound changed
    let on = DEFAULT
        .replace("# [supervision]", "[supervision]")
        .replace("# max_lines_age_ms = 30.0", "max_lines_age_ms = 45.0");
    let s = parse(&on).unwrap();
    let bounds = crate::fivebar::Fivebar::settings(&s).supervision;
    assert_eq!(bounds.max_lines_age_ns(), 45_000_000);
    assert_eq!(bounds.command_timeout_s, crate::fivebar::Fivebar::SUPERVISION.command_timeout_s);
    // it writes back as it was read
    let again = parse(&crate::fivebar::Fivebar::to_toml(&s).unwrap()).unwrap();
    assert_eq!(again.supervision, s.supervision);
    for bad in ["0.0", "-5.0", "nan", "20000.0"] {
        let m = message(&on.replace("max_lines_age_ms = 45.0", &format!("max_lines_age_ms = {bad}")));
        assert!(m.contains("supervision.max_lines_age_ms"), "{bad}: {m}");
    }
    let m = message(&on.replace("max_lines_age_ms = 45.0", "max_line_age_ms = 45.0"));
    assert!(m.contains("max_line_age_ms"), "{m}");
}

#[test]
fn a_start_in_the_other_assembly_mode_is_refused() {
    // C0 lies below its elbows: a scenario that says "above" cannot start there
    let above = DEFAULT.replacen("assembly_mode = \"below\"", "assembly_mode = \"above\"", 1);
    assert_ne!(above, DEFAULT);
    let m = message(&above);
    assert!(m.contains("plant.start_m") && m.contains("\"below\" assembly mode") && m.contains("\"above\""), "{m}");
}
