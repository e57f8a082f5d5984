//! MEPaM from rendered images: the rods' image edges found by the
//! moving-edges detector ([`crate::detector`]) around their predictions,
//! then the pose as from exact edges ([`MepamEstimator::update`]).
//!
//! Per rod `i`, from the estimator's prediction (its last estimate):
//! - the predicted line (camera frame) gives the two predicted image edges,
//!   `edges_of_cylinder` (eqs. 3.6–3.7) then `ℓ_p ∝ K⁻ᵀ h̲` (eq. 3.5);
//! - the predicted line meets driving plane `i` in the arm point `A_i`
//!   (eq. 5.18); the rod runs from there `rod_length_m` along `y_i`, and the
//!   projections of its two ends bound the search along each edge (the
//!   detector skips its end margin at each end: the joint to the arm at `A_i`,
//!   the rod's cap at the other end);
//! - every other cylinder of the predicted robot (the other two rods, the six
//!   arm links, the three platform edges) is projected as a capsule; samples
//!   whose profile would come within [`MepamDetectorConfig::clearance_px`] of
//!   one are left out. Where another rod crosses a rod, or a platform edge
//!   meets it at `B_i`, the profile would see two overlapping limbs: the
//!   robust fit rejects the grossly wrong points, but the ones a fraction of
//!   a pixel off would stay and bias the fit by hundredths of a pixel, which
//!   is a millimetre of depth here ([`super::estimate`]).
//!
//! The estimator's model of those other parts is only their axes (from its
//! model robot) and a radius for each kind ([`MepamDetectorConfig`]); it
//! knows nothing of how they are drawn. A rod with an edge not found is
//! missing, and the update is an error naming it: nothing is guessed.
//!
//! No allocation per frame (the detector's buffers are allocated once),
//! except for the trace of an overlay when one is asked for.

use crate::mepam::model::{Mepam, Pose, ARMS};
use kinematics::stage::LegEdges;
use kinematics::{CameraModel, Line};
use nalgebra::{Vector2, Vector3};

use crate::mepam::estimate::{MepamEstimate, MepamEstimateError, MepamEstimator};
use estimator::detector::{DetectorConfig, EdgeDetector, EdgeLocator, GreyImage};
use estimator::silhouette::Silhouette;
use estimator::LegSearch;

/// Cylinders besides the rods that can hide a rod: 6 arm links, 3 platform edges.
const OTHER_PARTS: usize = 2 * ARMS + ARMS;

/// Parameters of the MEPaM rod detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamDetectorConfig {
    /// The moving-edges detector run on every rod edge.
    pub detector: DetectorConfig,
    /// Radius assumed for the arm links (m), at least the real one.
    pub link_radius_m: f64,
    /// Radius assumed for the platform's edges (m), at least the real one.
    pub platform_edge_radius_m: f64,
    /// Clearance (px) kept between a sample's profile and every other
    /// predicted cylinder's silhouette; negative disables the masking.
    pub clearance_px: f64,
}

impl Default for MepamDetectorConfig {
    /// The five-bar's detector settings with the partial-area edge locator
    /// ([`EdgeLocator::Area`]; the mid-level crossing's error depends on the
    /// sampling phase and leaves ~0.002 px on a rod's width, where the rendered
    /// default scene then settles 0.7–8.6 mrad off the thesis poses instead of
    /// 0.1–0.6 mrad); the thesis robot's parts with some margin (links 8 mm,
    /// platform edges 3 mm in [`super::scene`]); 2 px of clearance.
    fn default() -> Self {
        Self {
            detector: DetectorConfig { locator: EdgeLocator::Area, ..DetectorConfig::default() },
            link_radius_m: 0.010,
            platform_edge_radius_m: 0.005,
            clearance_px: 2.0,
        }
    }
}

/// The edge points found in the last image, for overlays (per rod and edge).
pub type MepamDetectionTrace = estimator::DetectionTrace<ARMS>;

/// Finds the three rods' edges in an image, around the estimator's
/// prediction. Holds the detector and its buffers.
#[derive(Debug, Clone)]
pub struct MepamRodDetector {
    config: MepamDetectorConfig,
    detector: EdgeDetector,
}

impl MepamRodDetector {
    pub fn new(config: MepamDetectorConfig) -> Self {
        Self { config, detector: EdgeDetector::new(config.detector) }
    }

    pub fn config(&self) -> &MepamDetectorConfig {
        &self.config
    }

    /// The edge detector (what it read of the last frame, the next windows).
    pub fn edge_detector(&self) -> &EdgeDetector {
        &self.detector
    }

    /// Per rod: its two edges found in `image` around `estimator`'s
    /// prediction, or `None` when either is not found (or the rod's
    /// prediction has no arm point or projection). `trace`, when given,
    /// receives the edge points (it allocates; keep it off the loop).
    pub fn detect(
        &mut self,
        image: &GreyImage<'_>,
        estimator: &MepamEstimator,
        mut trace: Option<&mut MepamDetectionTrace>,
    ) -> [Option<LegEdges>; ARMS] {
        self.detector.begin_frame();
        let cfg = estimator.config();
        let (model, camera) = (&cfg.model, &cfg.camera);
        let k = camera.intrinsics;
        let b_from_c = camera.b_from_c();
        let rod_r = model.geometry.rod_radius_m;
        let predictions = estimator.prediction();
        // the rods' axis segments (base frame) from the predicted lines
        let rods_b: [Option<(Vector3<f64>, Vector3<f64>)>; ARMS] = std::array::from_fn(|i| {
            let a = model.arm_point_from_line(i, &predictions[i].transformed(&b_from_c)).ok()?;
            let arm = &model.geometry.arms[i];
            Some((arm.point_b(&a, 0.0), arm.point_b(&a, model.geometry.rod_length_m)))
        });
        // every predicted cylinder's silhouette: rods 0–2, then the other parts
        let mut parts = [None; ARMS + OTHER_PARTS];
        for (slot, rod) in parts.iter_mut().zip(rods_b.iter()) {
            *slot = rod.and_then(|(p0, p1)| Silhouette::cylinder(camera, &p0, &p1, rod_r));
        }
        parts[ARMS..].copy_from_slice(&self.other_parts(model, camera, estimator.pose()));
        let clearance_px = self.config.clearance_px;
        let mut out = [None; ARMS];
        for (rod, result) in out.iter_mut().enumerate() {
            let Some(own) = parts[rod] else { continue };
            // the profile at `centre` runs `reach_px` both ways along the edge normal `n`
            let keep = |centre: &Vector2<f64>, reach_px: f64, n: &Vector2<f64>| {
                clearance_px < 0.0 || {
                    let (p, q) = (centre - n * reach_px, centre + n * reach_px);
                    !parts.iter().enumerate().any(|(j, s)| j != rod && s.is_some_and(|s| s.near(&p, &q, clearance_px)))
                }
            };
            let search = LegSearch { line_c: predictions[rod], radius_m: rod_r, from_px: own.a_px, to_px: own.b_px };
            *result = self.detector.leg_edges(image, &k, &search, keep, trace.as_deref_mut().map(|t| t.leg(rod)));
        }
        out
    }

    /// Silhouettes of the arm links (at the model's inverse kinematics of
    /// `pose`) and of the platform edges.
    fn other_parts(&self, model: &Mepam, camera: &CameraModel, pose: &Pose) -> [Option<Silhouette>; OTHER_PARTS] {
        let mut out = [None; OTHER_PARTS];
        if let Ok(links) = model.ik(pose).and_then(|q| model.arm_link_segments_b(&q)) {
            for (slot, (p0, p1)) in out.iter_mut().zip(links.iter().flatten()) {
                *slot = Silhouette::cylinder(camera, p0, p1, self.config.link_radius_m);
            }
        }
        let v = model.vertices_b(pose);
        for (k, slot) in out[2 * ARMS..].iter_mut().enumerate() {
            *slot = Silhouette::cylinder(camera, &v[k], &v[(k + 1) % ARMS], self.config.platform_edge_radius_m);
        }
        out
    }
}

impl MepamEstimator {
    /// Find the rods' edges in `image` around the prediction with `detector`
    /// and estimate the pose from them ([`MepamEstimator::update`]).
    pub fn update_from_image(
        &mut self,
        image: &GreyImage<'_>,
        detector: &mut MepamRodDetector,
        trace: Option<&mut MepamDetectionTrace>,
    ) -> Result<MepamEstimate, MepamEstimateError> {
        let edges = detector.detect(image, self, trace);
        self.update(&edges)
    }

    /// The predicted lines of the rods (camera frame) at a pose, as the
    /// estimator's model and calibrated camera see them.
    pub fn model_lines_c(&self, pose: &Pose) -> [Line; ARMS] {
        let cfg = self.config();
        cfg.model.leg_lines_of_pose(pose).map(|l| l.transformed(&cfg.camera.c_from_b))
    }
}

#[cfg(test)]
mod tests;
