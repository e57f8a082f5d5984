//! The five-bar's estimator: from each distal leg's two image edges to the
//! leg's line in space (Plücker coordinates, camera frame), and for
//! monitoring the end-effector position the lines imply.
//!
//! Edges become interpretation-plane normals (`h̲ ∝ Kᵀ ℓ_p`, eq. 3.5), the
//! normals become the cylinder axis (eqs. 3.8, 3.12, 3.13 corrected), and the
//! axis direction is oriented to agree with the prediction (the last estimate,
//! or the scenario's initial configuration at start-up). In a rendered frame
//! the edges are found by `estimator`'s moving-edges detector.
//!
//! It knows the *calibrated* camera and the legs' radius and length, nothing
//! of the robot's other geometry, of the control law or of transport.

use super::model::LEGS;
use crate::stage::{Edges, Lines};
use estimator::{DetectorConfig, EdgeDetector, EstimatorStage, GreyImage};
use kinematics::plucker::closest_point;
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{axis_from_edges, edges_of_cylinder, CameraModel, Line};
use nalgebra::Point3;

/// Static parameters of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// The calibrated camera (intrinsics and pose).
    pub camera: CameraModel,
    /// Radius of the observed legs (m).
    pub leg_radius_m: f64,
    /// Length of each observed leg's axis, back from the legs' common end
    /// point (the end effector): where along the predicted edges to look.
    pub leg_length_m: [f64; LEGS],
    /// The image-space edge detector (rendered images only).
    pub detector: DetectorConfig,
}

/// The edge points the detector found in the last image, for overlays.
pub type DetectionTrace = estimator::DetectionTrace<LEGS>;

/// Estimates leg lines from edges, keeping each leg's direction consistent.
#[derive(Debug, Clone)]
pub struct Estimator {
    config: EstimatorConfig,
    prediction_c: [Line; LEGS],
    detector: EdgeDetector,
    /// The last frame's detection, while a recording keeps it.
    trace: estimator::KeptTrace<LEGS>,
}

impl Estimator {
    /// `initial_c`: the legs' lines at the scenario's initial configuration,
    /// in the camera frame (used to orient the first estimates).
    pub fn new(config: EstimatorConfig, initial_c: [Line; LEGS]) -> Self {
        Self {
            config,
            prediction_c: initial_c,
            detector: EdgeDetector::new(config.detector),
            trace: Default::default(),
        }
    }

    /// The current prediction of each leg (its last valid estimate).
    pub fn prediction(&self) -> &[Line; LEGS] {
        &self.prediction_c
    }

    /// One leg's line from its two pixel edges, oriented like `prediction`.
    fn leg_line(&self, edges_px: &[nalgebra::Vector3<f64>; 2], prediction: &Line) -> Option<Line> {
        let k = &self.config.camera.intrinsics;
        let n1 = k.normal_from_image_line(&edges_px[0]).ok()?;
        let n2 = k.normal_from_image_line(&edges_px[1]).ok()?;
        let line = axis_from_edges(&n1, &n2, self.config.leg_radius_m).ok()?;
        let line = if line.u.dot(&prediction.u) < 0.0 { line.reversed() } else { line };
        let finite = line.u.iter().chain(line.h.iter()).all(|v| v.is_finite());
        finite.then_some(line)
    }

    /// Find both legs' edges in an image around their predictions and
    /// estimate the lines (the `rendered` path). `trace`, when given, receives
    /// the edge points for an overlay (it allocates; keep it off the loop).
    pub fn update_from_image(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        mut trace: Option<&mut DetectionTrace>,
    ) -> Lines<2> {
        let obs = self.detect(image, state_stamp_ns, &mut trace);
        self.update(&obs)
    }

    /// The edge observation of an image (no line estimation).
    pub fn detect(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        trace: &mut Option<&mut DetectionTrace>,
    ) -> Edges<2> {
        let cam = self.config.camera;
        let k = cam.intrinsics;
        let mut legs = [None; LEGS];
        let end_c = closest_point(&self.prediction_c).ok();
        for (i, leg) in legs.iter_mut().enumerate() {
            let pred = self.prediction_c[i];
            let Some(end_c) = end_c else { continue };
            // the leg's two ends: the common end point and L back along −u
            let foot = pred.closest_point_to_origin();
            let end_on_axis = foot + pred.u * pred.u.dot(&(end_c - foot));
            let start_on_axis = end_on_axis - pred.u * self.config.leg_length_m[i];
            let (Ok(p_end), Ok(p_start)) = (k.project(&end_on_axis), k.project(&start_on_axis)) else { continue };
            let Ok(normals) = edges_of_cylinder(&pred, self.config.leg_radius_m) else { continue };
            let mut fits = [None; 2];
            for (j, n) in normals.iter().enumerate() {
                let Ok(predicted) = k.image_line_from_normal(n) else { continue };
                let mut fit = self.detector.detect(image, &predicted, &p_start, &p_end, false);
                if fit.is_none() {
                    fit = self.detector.detect(image, &predicted, &p_start, &p_end, true);
                }
                if let Some(t) = trace.as_deref_mut() {
                    t.points[i][j] = self.detector.last_points().collect();
                    t.lines[i][j] = fit.map(|f| f.line_px);
                }
                fits[j] = fit;
            }
            if let [Some(a), Some(b)] = fits {
                let points = a.inliers + b.inliers;
                let residual = ((a.residual_px.powi(2) * f64::from(a.inliers)
                    + b.residual_px.powi(2) * f64::from(b.inliers))
                    / f64::from(points.max(1)))
                .sqrt();
                *leg = Some(LegEdges { edges_px: [a.line_px, b.line_px], residual_px: residual, points });
            }
        }
        Edges { state_stamp_ns, legs }
    }

    /// Estimate both legs from one observation. A leg without edges, or whose
    /// edges give no axis, is reported invalid with its prediction as line.
    pub fn update(&mut self, obs: &Edges<2>) -> Lines<2> {
        let mut legs =
            [LegEstimate { line_c: self.prediction_c[0], valid: false, residual_px: f64::NAN, points: 0 }; LEGS];
        for (i, leg) in legs.iter_mut().enumerate() {
            leg.line_c = self.prediction_c[i];
            let Some(edges) = &obs.legs[i] else { continue };
            if let Some(line) = self.leg_line(&edges.edges_px, &self.prediction_c[i]) {
                *leg = LegEstimate { line_c: line, valid: true, residual_px: edges.residual_px, points: edges.points };
                self.prediction_c[i] = line;
            }
        }
        let point_b = if legs.iter().all(|l| l.valid) {
            let lines = [legs[0].line_c, legs[1].line_c];
            closest_point(&lines)
                .ok()
                .map(|p_c| self.config.camera.b_from_c().transform_point(&Point3::from(p_c)).coords)
        } else {
            None
        };
        Lines { state_stamp_ns: obs.state_stamp_ns, legs, point_b, pose: None }
    }
}

impl EstimatorStage for Estimator {
    type Edges = Edges<2>;
    type Lines = Lines<2>;

    fn update(&mut self, edges: &Edges<2>) -> Lines<2> {
        Estimator::update(self, edges)
    }

    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> Lines<2> {
        let mut trace = std::mem::take(&mut self.trace);
        let lines = Estimator::update_from_image(self, image, state_stamp_ns, trace.get_mut());
        self.trace = trace;
        lines
    }

    fn resume(&mut self, lines: &Lines<2>) {
        for (prediction, leg) in self.prediction_c.iter_mut().zip(&lines.legs) {
            if leg.valid {
                *prediction = leg.line_c;
            }
        }
    }

    estimator::kept_trace_methods!(trace);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fivebar::model::FiveBar;
    use kinematics::stage::LegEdges;
    use kinematics::{Intrinsics, NoiseModel};
    use nalgebra::{Vector2, Vector3};

    fn cam() -> CameraModel {
        CameraModel::from_axes(
            Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
            &Vector3::new(0.0, 0.15, 1.0),
            &Vector3::x(),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap()
    }

    fn setup(c: Vector2<f64>, noise: NoiseModel) -> (Estimator, Edges<2>, [Line; 2]) {
        let robot = FiveBar::thesis();
        let q = robot.ik(&c).unwrap();
        let truth_b = robot.distal_lines_b(&q, &c).unwrap();
        let truth_c = truth_b.map(|l| l.transformed(&cam().c_from_b));
        // the exact edges of both legs through the noise model
        let edges = |line_c: &Line| {
            let [n1, n2] = edges_of_cylinder(line_c, robot.geometry.leg_radius_m).unwrap();
            let m = |n| kinematics::measurement::measure_edge(n, &cam().intrinsics, noise).unwrap();
            m(&n1).zip(m(&n2)).map(|(a, b)| LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 })
        };
        let obs = Edges { state_stamp_ns: 42, legs: truth_c.map(|l| edges(&l)) };
        let est = Estimator::new(
            EstimatorConfig {
                camera: cam(),
                leg_radius_m: 0.01,
                leg_length_m: [0.35, 0.35],
                detector: DetectorConfig::default(),
            },
            truth_c,
        );
        (est, obs, truth_c)
    }

    #[test]
    fn resume_takes_the_published_valid_lines_as_the_predictions() {
        let (_, _, there) = setup(Vector2::new(0.036, 0.082), NoiseModel::Ideal);
        let (mut est, _, start) = setup(Vector2::new(0.0, 0.196), NoiseModel::Ideal);
        let estimate = |line_c, valid| LegEstimate { line_c, valid, residual_px: 0.0, points: 20 };
        // leg 1 measured there, leg 2 not: only leg 1's prediction moves
        let lines = Lines {
            state_stamp_ns: 7,
            legs: [estimate(there[0], true), estimate(there[1], false)],
            point_b: None,
            pose: None,
        };
        EstimatorStage::resume(&mut est, &lines);
        assert_eq!(est.prediction(), &[there[0], start[1]]);
    }

    #[test]
    fn ideal_edges_give_the_true_lines_and_end_effector() {
        let c = Vector2::new(0.036, 0.082);
        let (mut est, obs, truth) = setup(c, NoiseModel::Ideal);
        let out = est.update(&obs);
        assert_eq!(out.state_stamp_ns, 42);
        for (leg, t) in out.legs.iter().zip(truth.iter()) {
            assert!(leg.valid);
            assert!((leg.line_c.u - t.u).norm() < 1e-9 && (leg.line_c.h - t.h).norm() < 1e-9);
        }
        let p = out.point_b.unwrap();
        assert!((p - Vector3::new(c.x, c.y, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn rounding_noise_moves_the_end_effector_by_millimetres_not_more() {
        let c = Vector2::new(0.036, 0.082);
        let (mut est, obs, _) = setup(c, NoiseModel::ThesisRounding);
        let p = est.update(&obs).point_b.unwrap();
        let err = (p.xy() - c).norm();
        assert!(err > 1e-6 && err < 5e-3, "rounding error {err} m");
    }

    #[test]
    fn swapped_edges_are_oriented_by_the_prediction() {
        let c = Vector2::new(0.0, 0.196);
        let (mut est, mut obs, truth) = setup(c, NoiseModel::Ideal);
        let e = obs.legs[1].as_mut().unwrap();
        e.edges_px.swap(0, 1);
        let out = est.update(&obs);
        assert!((out.legs[1].line_c.u - truth[1].u).norm() < 1e-9);
    }

    #[test]
    fn a_missing_leg_is_invalid_and_never_guessed() {
        let c = Vector2::new(0.0, 0.196);
        let (mut est, mut obs, _) = setup(c, NoiseModel::Ideal);
        obs.legs[0] = None;
        let out = est.update(&obs);
        assert!(!out.legs[0].valid && out.legs[1].valid);
        assert!(out.point_b.is_none() && !out.all_valid());
        // garbage edges (NaN) from an untrusted source are rejected too
        obs.legs[0] = Some(LegEdges { edges_px: [Vector3::new(f64::NAN, 0.0, 1.0); 2], residual_px: 0.0, points: 0 });
        assert!(!est.update(&obs).legs[0].valid);
    }
}
