//! `supervisor render`, for any robot: one rendered frame of the robot at
//! its scenario's start (or target), what its estimator found in it, written
//! grey or with an overlay a person can read, and the lines to print. Each
//! stage is the robot's own, built from the scenario as a run builds it; the
//! robot says only where its start is ([`Frames`]).

use std::path::Path;

use camera::{CameraError, CameraStage, Scene};
use estimator::{EstimatorStage, GreyImage};
use kinematics::stage::{LegEdges, LegEstimate};
use scenario::{Noise, RendererName};

use crate::overlay::{write_edges_overlay_png, write_grey_png};
use crate::robot::{BuildError, RenderFailure, Robot};
use crate::run::MAX_COORDS;
use crate::stage::{Sizes, Vocabulary};

/// Stage sizes whose edges and lines generic code reads leg by leg.
pub trait LegSizes: Vocabulary {
    /// The lines' estimate of each observed leg.
    fn leg_estimates(l: &Self::Lines) -> &[LegEstimate];
    /// The edges of each observed leg (`None`: not in the image).
    fn leg_edges(e: &Self::Edges) -> &[Option<LegEdges>];
}

impl<const J: usize, const L: usize> LegSizes for Sizes<J, L> {
    fn leg_estimates(l: &Self::Lines) -> &[LegEstimate] {
        &l.legs
    }
    fn leg_edges(e: &Self::Edges) -> &[Option<LegEdges>] {
        &e.legs
    }
}

/// A camera stage that says what it draws: the scene at a state (in the
/// true camera's frame, whatever the image size).
pub trait Scenes: CameraStage {
    fn scene_at(&self, state: &Self::State) -> Result<Scene, CameraError>;
}

impl<B: camera::Body> Scenes for camera::Camera<B> {
    fn scene_at(&self, state: &B::State) -> Result<Scene, CameraError> {
        self.scene(state)
    }
}

/// What `supervisor render` and `supervisor bench camera` need of a robot
/// beyond its stages.
pub trait Frames: Robot<Sizes: LegSizes, Camera: Scenes> {
    /// What one observed leg is called in the lines printed.
    const LEG: &'static str = "leg";
    /// What a pose places, in the lines printed ("robot at").
    const PLACED: &'static str = "robot";

    /// The scenario with its start at `pose` ([`Robot::POSE`] order).
    fn start_at(s: &Self::Scenario, pose: &[f64; MAX_COORDS]) -> Self::Scenario;

    /// The poses `bench camera` measures at: eleven from the scenario's
    /// start to its target, evenly spaced.
    fn bench_poses(s: &Self::Scenario) -> Vec<[f64; MAX_COORDS]> {
        let settings = Self::settings(s);
        let (a, b) = (settings.start, settings.target);
        (0..=10).map(|i| std::array::from_fn(|k| a[k] + (b[k] - a[k]) * f64::from(i) / 10.0)).collect()
    }

    /// Runs `estimator` (keeping its edge points) on a frame of the robot at
    /// `pose`; the lines that say what it found, leg by leg and as a pose.
    fn read_frame(estimator: &mut Self::Estimator, image: &GreyImage<'_>, pose: &[f64; MAX_COORDS]) -> String {
        let lines = estimator.update_from_image(image, 0);
        let mut text = String::new();
        for (i, leg) in Self::Sizes::leg_estimates(&lines).iter().enumerate() {
            let name = format!("{} {}", Self::LEG, i + 1);
            text += &if leg.valid {
                format!("  {name:<13}{} edge points, residual {:.3} px\n", leg.points, leg.residual_px)
            } else {
                format!("  {name:<13}not found\n")
            };
        }
        text += &match Self::Sizes::point_b(&lines) {
            Some(p) => {
                let n = position_len(Self::POSE);
                let error_m = (0..n).map(|i| (p[i] - pose[i]).powi(2)).sum::<f64>().sqrt();
                let at = (0..n).map(|i| format!("{:.6}", p[i])).collect::<Vec<_>>().join(", ");
                format!("  estimate     ({at}) m, error {:.3} mm\n", error_m * 1e3)
            }
            None => format!("  estimate     none (a {} is missing)\n", Self::LEG),
        };
        text
    }
}

/// How many of a robot's pose coordinates ([`Robot::POSE`]) are a
/// position: the leading ones in metres, at most three.
pub fn position_len(coords: &[(&str, &str)]) -> usize {
    coords.iter().take_while(|(_, unit)| *unit == "m").count().min(3)
}

/// The first `coords.len()` numbers of `pose`, grouped by unit:
/// `(0.1000, 0.2000) m, (0.0000) rad`.
pub fn pose_text(coords: &[(&str, &str)], pose: &[f64]) -> String {
    let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
    for ((_, unit), v) in coords.iter().zip(pose) {
        match groups.last_mut() {
            Some((u, values)) if u == unit => values.push(format!("{v:.4}")),
            _ => groups.push((unit, vec![format!("{v:.4}")])),
        }
    }
    groups.iter().map(|(unit, values)| format!("({}) {unit}", values.join(", "))).collect::<Vec<_>>().join(", ")
}

/// The scenario as `render` and `bench camera` draw it: rendered frames
/// (`renderer`: the scenario's own when `None`).
pub fn rendering<R: Robot>(s: &R::Scenario, renderer: Option<RendererName>) -> R::Scenario {
    let mut s = s.clone();
    R::set_noise(&mut s, Noise::Rendered);
    if let Some(r) = renderer {
        R::camera_mut(&mut s).render.renderer = r;
    }
    s
}

/// `supervisor render` on a scenario: the frame at its start (at its
/// target when `at_target`), written to `out` grey or with the overlay of
/// the edge points (green: kept, red: rejected) and fitted edges (yellow);
/// the lines to print.
pub fn render<R: Frames>(s: &R::Scenario, at_target: bool, out: &Path, overlay: bool) -> Result<String, RenderFailure> {
    let settings = R::settings(s);
    let pose = if at_target { settings.target } else { settings.start };
    let placed = rendering::<R>(&R::start_at(s, &pose), None);
    let state = plant::PlantStage::state(&R::plant(&placed)?);
    let mut camera = R::camera(&placed)?;
    let err = BuildError::stage("camera");
    let (w, h) = camera.frame_size().ok_or_else(|| err(&"no frames"))?;
    let mut pixels = vec![0u8; w as usize * h as usize];
    camera.capture(&state, &mut pixels).map_err(|e| err(&e))?;
    let image = GreyImage::new(&pixels, w, h).ok_or_else(|| err(&"frame size"))?;
    let mut estimator = R::estimator(&placed)?;
    estimator.keep_edge_points(true);
    let read = R::read_frame(&mut estimator, &image, &pose);
    if overlay {
        write_edges_overlay_png(out, w, h, &pixels, estimator.edge_points(), estimator.fitted_edges())?;
    } else {
        write_grey_png(out, w, h, &pixels)?;
    }
    let mut text = format!("{} · {w}×{h} · {}\n", settings.name, camera.describe());
    let placed_at = format!("{} at", R::PLACED);
    text += &format!("  {placed_at:<13}{}\n", pose_text(R::POSE, &pose));
    text += &read;
    text += &format!("  wrote        {}", out.display());
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_is_written_grouped_by_unit() {
        let six = [("x", "m"), ("y", "m"), ("z", "m"), ("a", "rad"), ("b", "rad"), ("c", "rad")];
        let pose = [0.1, -0.02, 0.25, 0.0, 0.012_34, -1.0];
        assert_eq!(pose_text(&six, &pose), "(0.1000, -0.0200, 0.2500) m, (0.0000, 0.0123, -1.0000) rad");
        assert_eq!(pose_text(&six[..2], &pose), "(0.1000, -0.0200) m");
        assert_eq!(pose_text(&[("x", "m"), ("a", "rad"), ("y", "m")], &pose), "(0.1000) m, (-0.0200) rad, (0.2500) m");
    }

    #[test]
    fn the_position_is_the_leading_metres() {
        assert_eq!(position_len(&[("x", "m"), ("y", "m")]), 2);
        assert_eq!(position_len(&[("x", "m"), ("y", "m"), ("z", "m"), ("a", "rad"), ("b", "m")]), 3);
        assert_eq!(position_len(&[("a", "rad"), ("x", "m")]), 0);
        assert_eq!(position_len(&[("w", "m"), ("x", "m"), ("y", "m"), ("z", "m")]), 3);
    }
}
