use std::path::Path;

use scenario::validate::Checker;
use scenario::{ControllerSection, Noise, PlantSection, RunSection, ScenarioError};
use serde::{Deserialize, Serialize};

use super::*;

/// A one-link robot: enough of a schema to exercise the generic code.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Arm {
    length_m: f64,
}

type Point = ScenarioFile<Arm, PlantSection<[f64; 2], Arm>, ControllerSection, RunSection<[f64; 2]>>;

impl GeometryKeys for Arm {
    fn check(&self, c: &Checker<'_>, prefix: &str) -> Result<(), ScenarioError> {
        c.range(&format!("{prefix}.length_m"), self.length_m, 0.0, 10.0, false)
    }
}

impl ModelKeys for Arm {
    type Geometry = Arm;

    fn geometry_keys(&self) -> Arm {
        *self
    }
}

impl Schema for Point {
    const ROBOT: &'static str = "point";

    fn check_robot(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        let [x, y] = self.run.target_m;
        if x.hypot(y) > self.model.length_m {
            return Err(c.fail("run.target_m", format!("{:?}", self.run.target_m), "not reachable"));
        }
        self.checked_cameras(c).map(|_| ())
    }
}

const TEXT: &str = r#"
name = "arm"
robot = "point"

[model]
length_m = 0.5

[plant]
start_m = [0.1, 0.2]
max_joint_speed_rad_s = 2.0
actuator_lag_s = 0.0
substeps = 1

[camera]
width_px = 640
height_px = 480
fx_px = 500.0
fy_px = 500.0
skew_px = 0.0
principal_point_px = [319.5, 239.5]

[camera.pose]
position_b_m = [0.0, 0.0, 1.0]
x_axis_b = [1.0, 0.0, 0.0]
z_axis_b = [0.0, 0.0, -1.0]

[camera.render]
renderer = "cpu"
samples_per_axis = 2
noise_sigma_grey = 0.0

[measurement]
noise = "ideal"

[controller]
law = "line-joint"
lambda_per_s = 4.0
period_s = 0.002
max_joint_speed_rad_s = 1.5
desired = "model"

[run]
target_m = [0.3, -0.1]
duration_s = 1.0
tolerance_m = 0.001
seed = 7
"#;

const ORIGIN: &str = "scenarios/point.toml";

fn parse(text: &str) -> Result<Point, ScenarioError> {
    Point::parse(text, Path::new(ORIGIN))
}

fn message(text: &str) -> String {
    parse(text).expect_err("must be refused").to_string()
}

#[test]
fn the_settings_come_from_the_common_keys() {
    let s = parse(TEXT).unwrap();
    let defaults = Supervision { max_lines_age_s: 0.5, ..Supervision::DEFAULT };
    let t = s.settings(defaults);
    assert_eq!((t.name, t.origin, t.law), ("arm", Path::new(ORIGIN), "line-joint"));
    assert_eq!((t.period_s, t.duration_s, t.max_joint_speed_rad_s), (0.002, 1.0, 1.5));
    assert_eq!((t.lambda_per_s, t.tolerance_m, t.tolerance_rad), (4.0, 0.001, None));
    assert_eq!(t.start, [0.1, 0.2, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(t.target, [0.3, -0.1, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!((t.noise, t.supervision, t.frame_rate_hz), (NoiseModel::Ideal, defaults, None));
    assert_eq!(t.intrinsics, kinematics::Intrinsics::centred(640, 480, 500.0, 500.0));
    assert_eq!(t.c_from_b, Some(s.camera_model().unwrap().c_from_b));
    assert_eq!((s.ticks(), t.ticks()), (500, 500));
    assert_eq!(s.true_camera().unwrap(), s.camera_model().unwrap());
    let c = Checker { origin: &s.origin };
    assert_eq!(s.checked_cameras(&c).unwrap(), s.camera_model().unwrap());
}

#[test]
fn the_common_sections_are_what_the_overrides_change() {
    let mut s = parse(TEXT).unwrap();
    let c = s.common();
    *c.duration_s = 2.5;
    c.measurement.noise = Noise::Rendered;
    c.camera.frame_rate_hz = Some(50.0);
    *c.origin = "other.toml".into();
    let t = s.settings(Supervision::DEFAULT);
    assert_eq!((t.duration_s, t.noise, t.frame_rate_hz), (2.5, NoiseModel::Rendered, Some(50.0)));
    assert_eq!((t.origin, s.run.duration_s), (Path::new("other.toml"), 2.5));
}

#[test]
fn the_file_survives_its_own_toml() {
    let s = parse(TEXT).unwrap();
    let text = toml::to_string(&s).unwrap();
    assert!(!text.contains("supervision") && !text.contains("sub_goals") && !text.contains("origin"), "{text}");
    assert_eq!(format!("{:?}", parse(&text).unwrap()), format!("{s:?}"));
    let on = TEXT.replace("desired = \"model\"", "desired = \"image\"\nsub_goals = false")
        + "\n[supervision]\nrestarts = 2\n\n[plant.true_geometry]\nlength_m = 0.6\n";
    let s = parse(&on).unwrap();
    assert_eq!((s.controller.sub_goals, s.plant.true_geometry), (Some(false), Some(Arm { length_m: 0.6 })));
    assert_eq!(s.settings(Supervision::DEFAULT).supervision.restarts, 2);
    assert_eq!(format!("{:?}", parse(&toml::to_string(&s).unwrap()).unwrap()), format!("{s:?}"));
}

#[test]
fn every_common_key_is_checked_and_named() {
    for (from, to, key) in [
        ("robot = \"point\"", "robot = \"fivebar\"", "robot"),
        ("name = \"arm\"", "name = \" \"", "name"),
        ("start_m = [0.1, 0.2]", "start_m = [0.1, nan]", "plant.start_m"),
        ("actuator_lag_s = 0.0", "actuator_lag_s = -1.0", "plant.actuator_lag_s"),
        ("substeps = 1", "substeps = 0", "plant.substeps"),
        ("width_px = 640", "width_px = 8", "camera.width_px"),
        ("lambda_per_s = 4.0", "lambda_per_s = 0.0", "controller.lambda_per_s"),
        ("duration_s = 1.0", "duration_s = 0.001", "run.duration_s"),
        ("tolerance_m = 0.001", "tolerance_m = inf", "run.tolerance_m"),
        ("target_m = [0.3, -0.1]", "target_m = [nan, 0.0]", "run.target_m"),
    ] {
        let text = TEXT.replace(from, to);
        assert_ne!(text, TEXT, "{from}");
        let m = message(&text);
        assert!(m.contains(ORIGIN) && m.contains(&format!("`{key}`")), "{to}: {m}");
    }
    let m = message(&(TEXT.to_string() + "\n[supervision]\nmax_lines_age_ms = 0.0\n"));
    assert!(m.contains("supervision.max_lines_age_ms"), "{m}");
    let m = message(&(TEXT.to_string() + "\n[estimator.detector]\nmin_points = 1\n"));
    assert!(m.contains("estimator.detector.min_points"), "{m}");
}

#[test]
fn the_robot_s_checks_run_in_file_order_around_the_common_ones() {
    // the geometry right after the names: before a bad camera
    let both = TEXT.replace("length_m = 0.5", "length_m = -1.0").replace("width_px = 640", "width_px = 8");
    assert!(message(&both).contains("`model.length_m`"));
    let m = message(&(TEXT.to_string() + "\n[plant.true_geometry]\nlength_m = 20.0\n"));
    assert!(m.contains("`plant.true_geometry.length_m`"), "{m}");
    // the whole-scenario checks after every range: a bad target range first
    let far = TEXT.replace("target_m = [0.3, -0.1]", "target_m = [3.0, 0.0]");
    let m = message(&far);
    assert!(m.contains("`run.target_m`") && m.contains("not reachable"), "{m}");
    assert!(message(&far.replace("tolerance_m = 0.001", "tolerance_m = 0.0")).contains("`run.tolerance_m`"));
}

#[test]
fn unknown_missing_and_unreadable_are_named() {
    let m = message(&TEXT.replace("seed = 7", "seed = 7\nsede = 1"));
    assert!(m.contains(ORIGIN) && m.contains("sede"), "{m}");
    let m = message(&TEXT.replace("desired = \"model\"\n", ""));
    assert!(m.contains("desired") && m.contains("missing"), "{m}");
    let m = message(&TEXT.replace("law = \"line-joint\"", "law = \"pid\""));
    assert!(m.contains("pid"), "{m}");
    let m = message(&(TEXT.to_string() + "\n[plant.true_geometry]\nlength_m = 0.6\nwidth_m = 0.1\n"));
    assert!(m.contains("width_m"), "{m}");
    let e = Point::load(Path::new("/nonexistent/point.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/point.toml"), "{e}");
}

#[test]
fn padded_fills_with_zeros() {
    assert_eq!(padded(&[1.0, 2.0]), [1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(padded(&[1.0; 6]), [1.0; 6]);
}

#[test]
fn sub_goals_are_refused_for_a_law_they_do_not_apply_to() {
    let with = |law: &str| TEXT.replacen("law = \"line-joint\"", &format!("law = \"{law}\"\nsub_goals = false"), 1);
    assert_ne!(with("line"), TEXT);
    let e = message(&with("line"));
    assert!(e.contains("controller.sub_goals") && e.contains("line-joint law only") && e.contains("\"line\""), "{e}");
    assert!(message(&with("direction")).contains("controller.sub_goals"));
    assert_eq!(parse(&with("line-joint")).unwrap().controller.sub_goals, Some(false));
}
