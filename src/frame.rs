//! One rendered frame, its detection, and an overlay a person can read
//! (`supervisor render`).

use std::path::Path;

use camera::RenderingCamera;
use estimator::{DetectionTrace, EdgePoints, Estimator, EstimatorConfig, GreyImage};
use image::{GrayImage, Rgb, RgbImage};
use kinematics::stage::{LegLines, PlantState};
use nalgebra::{Vector2, Vector3};
use scenario::Scenario;

use crate::lockstep::{render_config, SetupError};
use crate::OutputError;

/// A rendered frame and what the estimator made of it.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub trace: DetectionTrace,
    pub lines: LegLines,
    /// The true end-effector position (base frame).
    pub truth: Vector2<f64>,
    pub renderer: String,
}

/// Render the scenario's robot at `at` (end-effector position; the start when
/// `None`) and run the estimator on it, predictions from the model there.
pub fn render_frame(s: &Scenario, at: Option<[f64; 2]>) -> Result<Frame, SetupError> {
    let err = |what: &'static str| move |e: &dyn std::fmt::Display| SetupError::Stage { what, message: e.to_string() };
    let c = at.map_or(s.start(), Vector2::from);
    let true_robot = s.true_robot();
    let model = s.model_robot();
    let q = true_robot.ik(&c).map_err(|e| err("render target")(&e))?;
    let true_camera = s.true_camera().map_err(|e| err("camera.true_pose")(&e))?;
    let camera_model = s.camera_model().map_err(|e| err("camera.pose")(&e))?;
    let mut camera = RenderingCamera::new(true_robot, true_camera, render_config(s)).map_err(|e| err("camera")(&e))?;
    let mut pixels = vec![0u8; camera.frame_len()];
    let state = PlantState { stamp_ns: 0, q, qdot: Vector2::zeros() };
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
        detector: estimator::DetectorConfig::default(),
    };
    let mut est = Estimator::new(cfg, predicted);
    let (w, h) = (camera_model.intrinsics.width_px, camera_model.intrinsics.height_px);
    let image = GreyImage::new(&pixels, w, h).ok_or_else(|| err("camera")(&"frame size"))?;
    let mut trace = DetectionTrace::default();
    let lines = est.update_from_image(&image, 0, Some(&mut trace));
    Ok(Frame { width: w, height: h, trace, lines, truth: c, renderer: camera.renderer().describe(), pixels })
}

/// Write the grey frame as PNG.
pub fn write_grey_png(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    let img = GrayImage::from_raw(frame.width, frame.height, frame.pixels.clone())
        .ok_or_else(|| OutputError::Plot { path: path.to_path_buf(), message: "frame size".into() })?;
    img.save(path).map_err(|e| OutputError::Plot { path: path.to_path_buf(), message: e.to_string() })
}

/// Write a colour PNG with the detected edge points (green: kept, red:
/// rejected by the robust fit) and the fitted edge lines (yellow) over the frame.
pub fn write_overlay_png(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    write_edges_overlay_png(path, frame.width, frame.height, &frame.pixels, &frame.trace.points, &frame.trace.lines)
}

/// Write a grey `width × height` frame as a colour PNG with, per leg and
/// edge, the edge points (green: kept, red: rejected by the robust fit) and
/// the fitted line (yellow) over it (any robot's legs).
pub fn write_edges_overlay_png(
    path: &Path,
    w: u32,
    h: u32,
    pixels: &[u8],
    points: &[[EdgePoints; 2]],
    lines: &[[Option<Vector3<f64>>; 2]],
) -> Result<(), OutputError> {
    if pixels.len() != w as usize * h as usize {
        return Err(OutputError::Plot { path: path.to_path_buf(), message: "frame size".into() });
    }
    let mut img = RgbImage::from_fn(w, h, |x, y| {
        let v = pixels[(y * w + x) as usize];
        Rgb([v, v, v])
    });
    let mut put = |x: f64, y: f64, c: [u8; 3]| {
        let (xi, yi) = (x.round(), y.round());
        if xi >= 0.0 && yi >= 0.0 && xi < f64::from(w) && yi < f64::from(h) {
            img.put_pixel(xi as u32, yi as u32, Rgb(c));
        }
    };
    for (leg_points, leg_lines) in points.iter().zip(lines) {
        for (pts, line) in leg_points.iter().zip(leg_lines) {
            if let (Some(line), Some(first), Some(last)) = (line, pts.first(), pts.last()) {
                // the fitted line over the span of its points, extended a little
                let n = Vector2::new(line.x, line.y);
                let dir = Vector2::new(-n.y, n.x);
                let foot = |p: Vector2<f64>| p - n * (line.dot(&Vector3::new(p.x, p.y, 1.0)));
                let (a, b) = (foot(first.0), foot(last.0));
                let (s0, s1) = (dir.dot(&a).min(dir.dot(&b)) - 20.0, dir.dot(&a).max(dir.dot(&b)) + 20.0);
                let base = a - dir * dir.dot(&a);
                let mut s = s0;
                while s <= s1 {
                    let p = base + dir * s;
                    put(p.x, p.y, [255, 220, 0]);
                    s += 0.5;
                }
            }
            for (p, kept) in pts {
                let c = if *kept { [0, 230, 60] } else { [255, 40, 40] };
                for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                    put(p.x + dx, p.y + dy, c);
                }
            }
        }
    }
    img.save(path).map_err(|e| OutputError::Plot { path: path.to_path_buf(), message: e.to_string() })
}
