use super::*;
use kinematics::NoiseModel;
use nalgebra::Vector3;
use validate::Checker;

/// A document of the shared sections only, parsed as strictly as a robot's schema.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    camera: CameraSection,
    measurement: MeasurementSection,
}

const CAMERA: &str = r#"
[camera]
width_px = 1280
height_px = 1024
fx_px = 1000.0
fy_px = 1000.0
skew_px = 0.0
principal_point_px = [639.5, 511.5]

[camera.pose]
position_b_m = [0.0, 0.15, 1.0]
x_axis_b = [1.0, 0.0, 0.0]
z_axis_b = [0.0, 0.0, -1.0]

[camera.render]
renderer = "gpu"
samples_per_axis = 4
noise_sigma_grey = 0.0

[measurement]
noise = "thesis-rounding"
"#;

fn doc(text: &str) -> Result<Doc, ScenarioError> {
    from_toml(text, Path::new("scenarios/test.toml"))
}

fn checked(text: &str) -> Result<Doc, ScenarioError> {
    let d = doc(text)?;
    Checker { origin: Path::new("scenarios/test.toml") }.camera(&d.camera)?;
    Ok(d)
}

#[test]
fn shared_sections_parse_and_give_the_camera() {
    let d = checked(CAMERA).unwrap();
    assert_eq!(d.measurement.noise, Noise::ThesisRounding);
    assert_eq!(NoiseModel::from(d.measurement.noise), NoiseModel::ThesisRounding);
    let cam = d.camera.calibrated().unwrap();
    assert_eq!(cam.intrinsics, kinematics::Intrinsics::centred(1280, 1024, 1000.0, 1000.0));
    let p = cam.project_b(&Vector3::new(0.0, 0.15, 0.0)).unwrap();
    assert!((p - nalgebra::Vector2::new(639.5, 511.5)).norm() < 1e-9);
    assert_eq!(d.camera.actual().unwrap(), cam, "no true pose: the calibrated one");
}

#[test]
fn a_true_camera_pose_is_kept_apart_from_the_calibrated_one() {
    let text = format!("{CAMERA}\n[camera.true_pose]\nposition_b_m = [0.002, 0.15, 1.0]\nx_axis_b = [1.0, 0.0, 0.0]\nz_axis_b = [0.0, 0.0, -1.0]\n");
    // The true pose table must follow [camera]'s own keys: put it where TOML allows.
    let text =
        text.replace("[measurement]\nnoise = \"thesis-rounding\"\n", "") + "\n[measurement]\nnoise = \"ideal\"\n";
    let d = checked(&text).unwrap();
    let shift = d.camera.actual().unwrap().centre_b() - d.camera.calibrated().unwrap().centre_b();
    assert!((shift - Vector3::new(0.002, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn true_intrinsics_render_while_the_calibrated_ones_estimate() {
    let table = "\n[camera.true_intrinsics]\nfx_px = 1010.0\nfy_px = 1010.0\nskew_px = 0.0\nprincipal_point_px = [642.5, 511.5]\n";
    let text = CAMERA.replace("[measurement]\nnoise = \"thesis-rounding\"\n", "")
        + table
        + "\n[measurement]\nnoise = \"ideal\"\n";
    let d = checked(&text).unwrap();
    let (truth, calibrated) = (d.camera.actual().unwrap().intrinsics, d.camera.calibrated().unwrap().intrinsics);
    assert_eq!((truth.fx, truth.u0, truth.width_px), (1010.0, 642.5, calibrated.width_px));
    assert_eq!((calibrated.fx, calibrated.u0), (d.camera.fx_px, d.camera.principal_point_px[0]));
    let e = checked(&text.replace("fx_px = 1010.0", "fx_px = -3.0")).unwrap_err().to_string();
    assert!(e.contains("camera.true_intrinsics.fx_px") && e.contains("-3"), "{e}");
}

#[test]
fn an_unknown_key_is_named_with_the_file() {
    let e = doc(&CAMERA.replace("fx_px = 1000.0", "fx_px = 1000.0\nfocal = 3.0")).unwrap_err().to_string();
    assert!(e.contains("scenarios/test.toml") && e.contains("focal"), "{e}");
    let e = doc(&CAMERA.replace("noise = \"thesis-rounding\"", "noise = \"gaussian\"")).unwrap_err().to_string();
    assert!(e.contains("gaussian"), "{e}");
}

#[test]
fn camera_values_out_of_range_name_key_and_value() {
    let e = checked(&CAMERA.replace("width_px = 1280", "width_px = 3")).unwrap_err().to_string();
    assert!(e.contains("camera.width_px") && e.contains('3'), "{e}");
    let e = checked(&CAMERA.replace("fx_px = 1000.0", "fx_px = -5.0")).unwrap_err().to_string();
    assert!(e.contains("camera.fx_px") && e.contains("-5"), "{e}");
    let e = checked(&CAMERA.replace("samples_per_axis = 4", "samples_per_axis = 0")).unwrap_err().to_string();
    assert!(e.contains("camera.render.samples_per_axis"), "{e}");
}

#[test]
fn camera_axes_must_be_orthogonal_and_not_zero() {
    let e = checked(&CAMERA.replace("x_axis_b = [1.0, 0.0, 0.0]", "x_axis_b = [1.0, 0.0, -0.5]")).unwrap_err();
    assert!(e.to_string().contains("camera.pose.x_axis_b") && e.to_string().contains("orthogonal"), "{e}");
    let e = checked(&CAMERA.replace("z_axis_b = [0.0, 0.0, -1.0]", "z_axis_b = [0.0, 0.0, 0.0]")).unwrap_err();
    assert!(e.to_string().contains("camera.pose.z_axis_b"), "{e}");
}

#[test]
fn checker_ranges_say_which_bound() {
    let c = Checker { origin: Path::new("f.toml") };
    assert!(c.range("k", 0.0, 0.0, 1.0, true).is_ok());
    let e = c.range("k", 0.0, 0.0, 1.0, false).unwrap_err().to_string();
    assert!(e.contains("f.toml") && e.contains("`k`") && e.contains("(0, 1]"), "{e}");
    let e = c.range("k", f64::NAN, 0.0, 1.0, true).unwrap_err().to_string();
    assert!(e.contains("NaN") && e.contains("[0, 1]"), "{e}");
    assert!(c.finite("v", &[1.0, f64::INFINITY]).unwrap_err().to_string().contains("inf"));
}

#[test]
fn a_law_s_name_is_how_a_scenario_writes_it() {
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Doc {
        law: LawName,
    }
    for law in [LawName::Direction, LawName::Line, LawName::LineJoint] {
        let text = toml::to_string(&Doc { law }).unwrap();
        assert_eq!(text.trim(), format!("law = \"{}\"", law.name()));
        assert_eq!(toml::from_str::<Doc>(&text).unwrap().law, law);
    }
}
