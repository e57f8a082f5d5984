//! Each robot's camera: the generic `camera::Camera` over the robot's body,
//! exact edges and rendered frames.

use std::f64::consts::FRAC_PI_4;

use camera::{Backend, Camera, CameraError, CameraStage, RenderConfig, RenderError};
use kinematics::{CameraModel, Intrinsics, NoiseModel};
use nalgebra::{Vector2, Vector3, Vector6};
use robots::fivebar::model::FiveBar;
use robots::fivebar::scene::FivebarLook;
use robots::mepam::model::{Mepam, Pose};
use robots::mepam::scene::{mepam_default_camera, mepam_dome_shading, MepamLook};
use robots::stage::JointState;
use robots::{fivebar, mepam};

fn fivebar_camera() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

fn fivebar_body() -> fivebar::build::Body {
    fivebar::build::Body { robot: FiveBar::thesis(), look: FivebarLook::default() }
}

#[test]
fn the_five_bar_s_legs_are_seen_at_c0_and_the_edges_bracket_each_leg() {
    let robot = FiveBar::thesis();
    let cam = Camera::edges(fivebar_body(), fivebar_camera(), NoiseModel::Ideal).unwrap();
    assert_eq!(cam.frame_size(), None);
    let c = Vector2::new(0.0, 0.196);
    let q = robot.ik(&c).unwrap();
    let obs = cam.observe(&JointState::new(7, q, Vector2::zeros())).unwrap();
    assert_eq!(obs.state_stamp_ns, 7);
    let [b1, _] = robot.elbows(&q);
    let mid = (b1 + c) / 2.0;
    let px = fivebar_camera().project_b(&Vector3::new(mid.x, mid.y, 0.0)).unwrap();
    for e in obs.legs[0].unwrap().edges_px {
        // the leg's axis is on the negative side of each edge, about R·f/Z = 10 px inside
        let d = e.dot(&Vector3::new(px.x, px.y, 1.0));
        assert!(d < -9.0 && d > -11.0, "signed distance {d}");
    }
    // an unassemblable state is the camera's error, not a panic
    let bad = JointState::new(8, Vector2::new(std::f64::consts::PI, 0.0), Vector2::zeros());
    assert!(matches!(cam.observe(&bad), Err(CameraError::Robot(_))));
}

#[test]
fn rendered_noise_needs_the_renderer_and_an_edge_camera_draws_nothing() {
    assert!(matches!(
        Camera::edges(fivebar_body(), fivebar_camera(), NoiseModel::Rendered),
        Err(CameraError::NeedsRenderer("rendered"))
    ));
    let mut cam = Camera::edges(fivebar_body(), fivebar_camera(), NoiseModel::ThesisRounding).unwrap();
    let state = JointState::new(0, FiveBar::thesis().ik(&Vector2::new(0.0, 0.196)).unwrap(), Vector2::zeros());
    assert!(matches!(cam.capture(&state, &mut [0u8; 4]), Err(CameraError::NeedsRenderer(_))));
    assert!(cam.describe().contains("thesis-rounding"));
}

fn small_mepam_camera() -> CameraModel {
    // the default placement at a quarter of the resolution (fast on the CPU)
    let mut c = mepam_default_camera();
    c.intrinsics = Intrinsics::centred(320, 256, 250.0, 250.0);
    c
}

fn mepam_cpu(samples_per_axis: u32, noise_sigma_grey: f64, seed: u64) -> Camera<mepam::build::Body> {
    let cfg = RenderConfig {
        backend: Backend::Cpu,
        samples_per_axis,
        coverage: camera::Coverage::Supersampled,
        noise_sigma_grey,
        seed,
        shading: mepam_dome_shading(),
    };
    Camera::rendered(
        mepam::build::Body { robot: Mepam::thesis(), look: MepamLook::default() },
        small_mepam_camera(),
        cfg,
    )
    .unwrap()
}

fn at(pose: Pose) -> JointState<6> {
    JointState { true_pose: Some(pose.to_array()), ..JointState::new(0, Vector6::zeros(), Vector6::zeros()) }
}

#[test]
fn mepam_frames_show_the_rods_and_the_noise_is_seeded() {
    let x0 = at(Pose::new(0.0, 0.0, 0.18, -FRAC_PI_4, 0.0, 0.0));
    let mut a = mepam_cpu(2, 0.0, 0);
    let mut frame = vec![0u8; a.frame_len().unwrap()];
    a.capture(&x0, &mut frame).unwrap();
    // a point on each rod's axis, a third of the way along, is bright; the image corner is background
    let k = a.camera().intrinsics;
    for c in &a.scene(&x0).unwrap().cylinders()[..3] {
        let p = k.project(&(c.p0 + (c.p1 - c.p0) / 3.0)).unwrap();
        let v = frame[p.y.round() as usize * k.width_px as usize + p.x.round() as usize];
        assert!(v > 100, "rod pixel {v}");
    }
    assert!(frame[0] < 40, "background {}", frame[0]);
    assert_eq!(a.background_grey(), mepam_dome_shading().background_grey());
    // the same seed gives the same noisy frame, another seed another one
    let noisy = |seed: u64| {
        let mut cam = mepam_cpu(1, 4.0, seed);
        let mut f = vec![0u8; cam.frame_len().unwrap()];
        cam.capture(&x0, &mut f).unwrap();
        f
    };
    assert_eq!(noisy(3), noisy(3));
    assert_ne!(noisy(3), noisy(4));
}

#[test]
fn an_unreachable_pose_and_a_wrong_buffer_are_errors() {
    let mut cam = mepam_cpu(1, 0.0, 0);
    let mut frame = vec![0u8; cam.frame_len().unwrap()];
    let far = at(Pose { position_m: Vector3::new(0.0, 0.0, 0.9), rpy_rad: Vector3::zeros() });
    assert!(matches!(cam.capture(&far, &mut frame), Err(CameraError::Robot(_))));
    let x0 = at(Pose::new(0.0, 0.0, 0.18, -FRAC_PI_4, 0.0, 0.0));
    let mut short = vec![0u8; 10];
    assert!(matches!(cam.capture(&x0, &mut short), Err(CameraError::Render(RenderError::BufferSize { .. }))));
}
