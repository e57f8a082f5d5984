//! One rendered frame of the Delta, its detection, and an overlay a person
//! can read (`supervisor render`).

use std::path::Path;

use camera::{Camera, CameraStage};
use estimator::GreyImage;
use nalgebra::Vector3;

use super::build::{body, estimator_at, render_config};
use super::estimate::DetectionTrace;
use super::schema::DeltaScenario;
use crate::overlay::write_edges_overlay_png;
use crate::robot::{BuildError, RenderFailure};
use crate::stage::{JointState, Lines};

/// A rendered frame and what the estimator made of it.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub trace: DetectionTrace,
    pub lines: Lines<3>,
    /// The true platform point (base frame).
    pub truth: Vector3<f64>,
    pub renderer: String,
}

/// Render the scenario's robot with its platform at `at` (the start when
/// `None`) and run the estimator on it, its prediction the model there.
pub fn render_frame(s: &DeltaScenario, at: Option<[f64; 3]>) -> Result<Frame, BuildError> {
    let err = BuildError::stage;
    let p = at.map_or(s.start(), Vector3::from);
    let q = s.true_robot().ik(&p).map_err(|e| err("render target")(&e))?;
    let true_camera = s.true_camera().map_err(|e| err("camera.true_pose")(&e))?;
    let mut camera = Camera::rendered(body(s), true_camera, render_config(s)).map_err(|e| err("camera")(&e))?;
    let mut pixels = vec![0u8; camera.frame_len().unwrap_or(0)];
    let state = JointState::new(0, q, Vector3::zeros());
    camera.capture(&state, &mut pixels).map_err(|e| err("camera")(&e))?;
    let mut est = estimator_at(s, &p)?;
    let k = s.camera.intrinsics();
    let (w, h) = (k.width_px, k.height_px);
    let image = GreyImage::new(&pixels, w, h).ok_or_else(|| err("camera")(&"frame size"))?;
    let mut trace = DetectionTrace::default();
    let lines = est.update_from_image(&image, 0, Some(&mut trace));
    Ok(Frame { width: w, height: h, trace, lines, truth: p, renderer: camera.describe(), pixels })
}

/// `supervisor render` on a Delta scenario: the frame at the start (or at
/// the target), written grey or with the overlay; the lines to print.
pub fn render_cmd(s: &DeltaScenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
    let frame = render_frame(s, at_target.then_some(s.run.target_m))?;
    if overlay {
        write_edges_overlay_png(
            out,
            frame.width,
            frame.height,
            &frame.pixels,
            &frame.trace.points,
            &frame.trace.lines,
        )?;
    } else {
        crate::overlay::write_grey_png(out, frame.width, frame.height, &frame.pixels)?;
    }
    let mut text = format!("{} · {}×{} · {}\n", s.name, frame.width, frame.height, frame.renderer);
    let t = frame.truth;
    text += &format!("  platform at  ({:.4}, {:.4}, {:.4}) m\n", t.x, t.y, t.z);
    for (i, leg) in frame.lines.legs.iter().enumerate() {
        if leg.valid {
            text += &format!("  forearm {}    {} edge points, residual {:.3} px\n", i + 1, leg.points, leg.residual_px);
        } else {
            text += &format!("  forearm {}    not found\n", i + 1);
        }
    }
    text += &match frame.lines.point_b {
        Some(p) => {
            format!("  estimate     ({:.6}, {:.6}, {:.6}) m, error {:.3} mm\n", p.x, p.y, p.z, (p - t).norm() * 1e3)
        }
        None => "  estimate     none (a forearm is missing)\n".to_string(),
    };
    text += &format!("  wrote        {}", out.display());
    Ok(text)
}
