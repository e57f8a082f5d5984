//! One rendered frame, its detection, and an overlay a person can read
//! (`supervisor render`).

use std::path::Path;

use super::estimate::{DetectionTrace, Estimator, EstimatorConfig};
use super::scene::FivebarLook;
use crate::fivebar::schema::Scenario;
use crate::stage::{JointState, Lines};
use camera::{Camera, CameraStage};
use estimator::GreyImage;
use nalgebra::Vector2;

use super::build::{render_config, Body};
use crate::output::OutputError;
use crate::overlay::write_edges_overlay_png;
use crate::robot::{BuildError, RenderFailure};

/// A rendered frame and what the estimator made of it.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub trace: DetectionTrace,
    pub lines: Lines<2>,
    /// The true end-effector position (base frame).
    pub truth: Vector2<f64>,
    pub renderer: String,
}

/// Render the scenario's robot at `at` (end-effector position; the start when
/// `None`) and run the estimator on it, predictions from the model there.
pub fn render_frame(s: &Scenario, at: Option<[f64; 2]>) -> Result<Frame, BuildError> {
    let err = BuildError::stage;
    let c = at.map_or(s.start(), Vector2::from);
    let true_robot = s.true_robot();
    let model = s.model_robot();
    let q = true_robot.ik(&c).map_err(|e| err("render target")(&e))?;
    let true_camera = s.true_camera().map_err(|e| err("camera.true_pose")(&e))?;
    let camera_model = s.camera_model().map_err(|e| err("camera.pose")(&e))?;
    let body = Body { robot: true_robot, look: FivebarLook::default() };
    let mut camera = Camera::rendered(body, true_camera, render_config(s)).map_err(|e| err("camera")(&e))?;
    let mut pixels = vec![0u8; camera.frame_len().unwrap_or(0)];
    let state = JointState::new(0, q, Vector2::zeros());
    camera.capture(&state, &mut pixels).map_err(|e| err("camera")(&e))?;
    let q_model = model.ik(&c).map_err(|e| err("model")(&e))?;
    let predicted = model
        .distal_lines_b(&q_model, &c)
        .map_err(|e| err("model")(&e))?
        .map(|l| l.transformed(&camera_model.c_from_b));
    let cfg = EstimatorConfig {
        camera: camera_model,
        leg_radius_m: model.geometry.leg_radius_m,
        leg_length_m: model.geometry.distal_m,
        detector: crate::tuning::detector(estimator::DetectorConfig::default(), &s.estimator),
    };
    let mut est = Estimator::new(cfg, predicted);
    let (w, h) = (camera_model.intrinsics.width_px, camera_model.intrinsics.height_px);
    let image = GreyImage::new(&pixels, w, h).ok_or_else(|| err("camera")(&"frame size"))?;
    let mut trace = DetectionTrace::default();
    let lines = est.update_from_image(&image, 0, Some(&mut trace));
    Ok(Frame { width: w, height: h, trace, lines, truth: c, renderer: camera.describe(), pixels })
}

/// Write the grey frame as PNG.
pub fn write_grey_png(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    crate::overlay::write_grey_png(path, frame.width, frame.height, &frame.pixels)
}

/// Write a colour PNG with the detected edge points (green: kept, red:
/// rejected by the robust fit) and the fitted edge lines (yellow) over the frame.
pub fn write_overlay_png(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    write_edges_overlay_png(path, frame.width, frame.height, &frame.pixels, &frame.trace.points, &frame.trace.lines)
}

/// `supervisor render` on a five-bar scenario: the frame at the start (or
/// at the target), written grey or with the overlay; the lines to print.
pub fn render_cmd(s: &Scenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
    let frame = render_frame(s, at_target.then_some(s.run.target_m))?;
    if overlay {
        write_overlay_png(out, &frame)?;
    } else {
        write_grey_png(out, &frame)?;
    }
    let mut text = format!("{} · {}×{} · {}\n", s.name, frame.width, frame.height, frame.renderer);
    text += &format!("  robot at     ({:.4}, {:.4}) m\n", frame.truth.x, frame.truth.y);
    for (i, leg) in frame.lines.legs.iter().enumerate() {
        if leg.valid {
            text += &format!("  leg {}        {} edge points, residual {:.3} px\n", i + 1, leg.points, leg.residual_px);
        } else {
            text += &format!("  leg {}        not found\n", i + 1);
        }
    }
    text += &match frame.lines.point_b {
        Some(p) => {
            format!("  estimate     ({:.6}, {:.6}) m, error {:.3} mm\n", p.x, p.y, (p.xy() - frame.truth).norm() * 1e3)
        }
        None => "  estimate     none (a leg is missing)\n".to_string(),
    };
    text += &format!("  wrote        {}", out.display());
    Ok(text)
}
