//! The five-bar's estimator: from each distal leg's two image edges to the
//! leg's line in space (Plücker coordinates, camera frame), and for
//! monitoring the end-effector position the lines imply.
//!
//! The generic leg-line estimator ([`LegLines`]: edges → interpretation-plane
//! normals → the cylinder's axis, oriented by the prediction) with the
//! five-bar's part: in a rendered frame each leg is looked for along its
//! predicted axis back from the end effector, and the end effector is the
//! two lines' least-squares intersection.
//!
//! It knows the *calibrated* camera and the legs' radius and length, nothing
//! of the robot's other geometry, of the control law or of transport.

use super::model::LEGS;
use crate::leg_lines::{LegFinder, LegLines, LegModel};
use estimator::{DetectorConfig, GreyImage, LegSearch};
use kinematics::plucker::closest_point;
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{CameraModel, Line};
use nalgebra::{Point3, Vector3};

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
pub type Estimator = LegLines<EstimatorConfig, LEGS>;

impl Estimator {
    /// `initial_c`: the legs' lines at the scenario's initial configuration,
    /// in the camera frame (used to orient the first estimates).
    pub fn new(config: EstimatorConfig, initial_c: [Line; LEGS]) -> Self {
        LegLines::start(config, initial_c, config.detector)
    }
}

impl LegModel<LEGS> for EstimatorConfig {
    fn camera(&self) -> &CameraModel {
        &self.camera
    }

    fn leg_radius_m(&self) -> f64 {
        self.leg_radius_m
    }

    /// Each leg along its predicted axis, from the legs' common end point
    /// (their predictions' least-squares intersection) back by its length.
    fn detect(
        &self,
        finder: &mut LegFinder<'_, LEGS>,
        image: &GreyImage<'_>,
        prediction_c: &[Line; LEGS],
    ) -> [Option<LegEdges>; LEGS] {
        let k = self.camera.intrinsics;
        let mut legs = [None; LEGS];
        let Ok(end_c) = closest_point(prediction_c) else { return legs };
        for (i, leg) in legs.iter_mut().enumerate() {
            let pred = prediction_c[i];
            // the leg's two ends: the common end point and L back along −u
            let foot = pred.closest_point_to_origin();
            let end_on_axis = foot + pred.u * pred.u.dot(&(end_c - foot));
            let start_on_axis = end_on_axis - pred.u * self.leg_length_m[i];
            let (Ok(p_end), Ok(p_start)) = (k.project(&end_on_axis), k.project(&start_on_axis)) else { continue };
            let search = LegSearch { line_c: pred, radius_m: self.leg_radius_m, from_px: p_start, to_px: p_end };
            *leg = finder.leg_edges(i, image, &search, |_, _, _| true);
        }
        legs
    }

    /// The end effector: the lines' least-squares intersection, base frame,
    /// when both legs were measured.
    fn point_b(&mut self, legs: &[LegEstimate; LEGS], _state_stamp_ns: u64) -> Option<Vector3<f64>> {
        if !legs.iter().all(|l| l.valid) {
            return None;
        }
        let p_c = closest_point(&legs.map(|l| l.line_c)).ok()?;
        Some(self.camera.b_from_c().transform_point(&Point3::from(p_c)).coords)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fivebar::law::tests::cam;
    use crate::fivebar::model::FiveBar;
    use crate::stage::Edges;
    use kinematics::{edges_of_cylinder, NoiseModel};
    use nalgebra::Vector2;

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
}
