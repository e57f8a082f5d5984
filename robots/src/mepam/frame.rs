//! One rendered MEPaM frame, its rod detection and pose estimate, and an
//! overlay a person can read (`supervisor render` on a MEPaM scenario).

use std::path::Path;

use crate::mepam::detect::MepamDetectionTrace;
use crate::mepam::estimate::{MepamEstimate, MepamEstimateError, MepamEstimator, MepamEstimatorConfig};
use crate::mepam::model::Pose;
use crate::mepam::scene::MepamLook;
use crate::mepam::schema::MepamScenario;
use crate::stage::JointState;
use camera::{Camera, CameraStage};
use estimator::GreyImage;
use nalgebra::Vector6;

use super::build::{render_config, Body};
use crate::output::OutputError;
use crate::robot::{BuildError, RenderFailure};

/// A rendered MEPaM frame and what the estimator made of it.
pub struct MepamFrame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub trace: MepamDetectionTrace,
    /// The estimate, or why there is none.
    pub estimate: Result<MepamEstimate, MepamEstimateError>,
    /// The true pose the platform was drawn at.
    pub truth: Pose,
    pub renderer: String,
}

/// Render the scenario's robot at `at` (the start when `None`) and estimate
/// its pose from the frame, the estimator started at the true pose (its
/// prediction is the model's rods there).
pub fn render_mepam_frame(s: &MepamScenario, at: Option<&Pose>) -> Result<MepamFrame, BuildError> {
    let err = BuildError::stage;
    let truth = at.copied().unwrap_or_else(|| s.start());
    let true_camera = s.true_camera().map_err(|e| err("camera.true_pose")(&e))?;
    let camera_model = s.camera_model().map_err(|e| err("camera.pose")(&e))?;
    let body = Body { robot: s.true_robot(), look: MepamLook::default() };
    let mut camera = Camera::rendered(body, true_camera, render_config(s)).map_err(|e| err("camera")(&e))?;
    let mut pixels = vec![0u8; camera.frame_len().unwrap_or(0)];
    let state =
        JointState { true_pose: Some(truth.to_array()), ..JointState::new(0, Vector6::zeros(), Vector6::zeros()) };
    camera.capture(&state, &mut pixels).map_err(|e| err("camera")(&e))?;
    let mut estimator = MepamEstimator::new(MepamEstimatorConfig::new(camera_model, s.model_robot()), &truth)
        .map_err(|e| err("estimator")(&e))?;
    let (w, h) = (camera_model.intrinsics.width_px, camera_model.intrinsics.height_px);
    let image = GreyImage::new(&pixels, w, h).ok_or_else(|| err("camera")(&"frame size"))?;
    let mut detector = super::build::detector(s);
    let mut trace = MepamDetectionTrace::default();
    let estimate = estimator.update_from_image(&image, &mut detector, Some(&mut trace));
    Ok(MepamFrame { width: w, height: h, trace, estimate, truth, renderer: camera.describe(), pixels })
}

/// Write the grey frame as PNG.
pub fn write_mepam_grey_png(path: &Path, frame: &MepamFrame) -> Result<(), OutputError> {
    crate::overlay::write_grey_png(path, frame.width, frame.height, &frame.pixels)
}

/// Write the frame with the rods' edge points and fitted edges over it.
pub fn write_mepam_overlay_png(path: &Path, frame: &MepamFrame) -> Result<(), OutputError> {
    crate::overlay::write_edges_overlay_png(
        path,
        frame.width,
        frame.height,
        &frame.pixels,
        &frame.trace.points,
        &frame.trace.lines,
    )
}

/// `supervisor render` on a MEPaM scenario: the frame at the start (or at
/// the target), written grey or with the overlay; the lines to print.
pub fn render_cmd(s: &MepamScenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
    let at = at_target.then(|| s.target());
    let frame = render_mepam_frame(s, at.as_ref())?;
    if overlay {
        write_mepam_overlay_png(out, &frame)?;
    } else {
        write_mepam_grey_png(out, &frame)?;
    }
    let x = frame.truth.to_vector();
    let mut text = format!("{} · {}×{} · {}\n", s.name, frame.width, frame.height, frame.renderer);
    text += &format!(
        "  platform at  ({:.4}, {:.4}, {:.4}) m, ({:.4}, {:.4}, {:.4}) rad\n",
        x[0], x[1], x[2], x[3], x[4], x[5]
    );
    for (i, points) in frame.trace.points.iter().enumerate() {
        let kept = |e: usize| points[e].iter().filter(|(_, k)| *k).count();
        let found = frame.trace.lines[i].iter().all(Option::is_some);
        text += &format!(
            "  rod {}        {} + {} edge points{}\n",
            i + 1,
            kept(0),
            kept(1),
            if found { "" } else { ", not found" }
        );
    }
    text += &match &frame.estimate {
        Ok(e) => format!(
            "  estimate     error {:.4} mm, {:.4} mrad ({:?} path)\n",
            (e.fk.pose.position_m - frame.truth.position_m).norm() * 1e3,
            crate::mepam::schema::orientation_error_rad(&frame.truth, &e.fk.pose) * 1e3,
            e.path
        ),
        Err(e) => format!("  estimate     none: {e}\n"),
    };
    text += &format!("  wrote        {}", out.display());
    Ok(text)
}
