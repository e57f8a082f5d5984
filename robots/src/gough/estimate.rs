//! The Gough–Stewart platform's estimator: each leg's two image edges → its
//! line (the generic [`LegLines`]), and the six lines → the platform pose,
//! by Gauss–Newton from the last pose: the pose whose platform joints `B_i`
//! lie nearest the measured lines, each line's depth (which only the leg's
//! apparent width measures) weighed down ([`pose_from_lines`]). From the
//! last pose it keeps the solution in the robot's assembly mode.
//!
//! In a rendered frame each leg is looked for along the stretch
//! [`FIT_WINDOW`] of its predicted image, as the model places it at the
//! predicted pose (the last one moved on at the velocity of the last two):
//! the base ring hides its lowest ~5 %, the joint caps its ends.
//!
//! It knows the *calibrated* camera and the model, nothing of the law (the
//! legs it servoes on), of the plant's true geometry or of transport.

use estimator::{DetectorConfig, GreyImage, LegSearch};
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{CameraModel, Line};
use nalgebra::{Isometry3, Matrix6, Point3, SMatrix, Vector3, Vector6};

use super::model::{Gough, Pose, LEGS};
use crate::leg_lines::{LegFinder, LegLines, LegModel};
use crate::stage::Lines;

/// The stretch of each leg (fractions of `|A_i B_i|` from `A_i`) its edges
/// are looked for on; the detector's end margin comes on top.
pub const FIT_WINDOW: (f64, f64) = (0.14, 0.93);

/// The longest extrapolation of the prediction (s).
const MAX_EXTRAPOLATION_S: f64 = 0.2;
/// Gauss–Newton's budget and its step tolerance (m, rad).
const ITERATIONS: usize = 30;
const STEP_TOL: f64 = 1e-13;

/// Static parameters of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    pub camera: CameraModel,
    pub model: Gough,
    pub detector: DetectorConfig,
    pub window: (f64, f64),
}

/// The estimator.
pub type Estimator = LegLines<PoseTracker, LEGS>;

/// The Gough's part of its estimator: the pose it tracks.
#[derive(Debug, Clone)]
pub struct PoseTracker {
    config: EstimatorConfig,
    pose: Pose,
    stamp_ns: Option<u64>,
    /// `(ṗ, ω)` from the last two estimates; zero after a miss.
    velocity: Vector6<f64>,
    /// Whether the last frame gave a pose.
    found: bool,
}

impl Estimator {
    /// Starts from the model's legs at `start`.
    pub fn new(config: EstimatorConfig, start: &Pose) -> Result<Self, kinematics::GeometryError> {
        let prediction_c = config.model.leg_lines(start, &config.camera.c_from_b)?;
        let tracker = PoseTracker { config, pose: *start, stamp_ns: None, velocity: Vector6::zeros(), found: false };
        Ok(LegLines::start(tracker, prediction_c, config.detector))
    }
}

/// The pose whose platform joints lie nearest the measured lines `lines_c`
/// (camera frame `c_from_b`), by Gauss–Newton from `from`; `None` when it
/// does not settle. Each leg's residual `B_i × u_i − h_i` is weighed as
/// the controller weighs a moment's error: its part along the
/// interpretation-plane normal `h_i/|h_i|` (the line's depth, which only
/// the leg's apparent width measures) by [`controller::MOMENT_DEPTH_WEIGHT`];
/// the rest (`B_i` in the plane through the camera centre and the leg's
/// image) is what an image measures well.
pub fn pose_from_lines(model: &Gough, lines_c: &[Line; LEGS], c_from_b: &Isometry3<f64>, from: &Pose) -> Option<Pose> {
    let r_cb = c_from_b.rotation.to_rotation_matrix();
    let weights = lines_c.map(|line| {
        let n = line.h.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
        controller::shrink_along(&n, controller::MOMENT_DEPTH_WEIGHT)
    });
    let mut pose = *from;
    for _ in 0..ITERATIONS {
        let (mut jtj, mut jtr) = (Matrix6::zeros(), Vector6::zeros());
        for (i, line) in lines_c.iter().enumerate() {
            let rb = pose.r * model.geometry.platform_m[i];
            let b_c = c_from_b.transform_point(&Point3::from(pose.p + rb)).coords;
            let (u, w) = (line.u.normalize(), &weights[i]);
            let r = w * (b_c.cross(&u) - line.h / line.u.norm());
            let ux = w * u.cross_matrix() * r_cb.matrix();
            let mut j = SMatrix::<f64, 3, 6>::zeros();
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-ux));
            j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(ux * rb.cross_matrix()));
            jtj += j.transpose() * j;
            jtr += j.transpose() * r;
        }
        let step = jtj.cholesky()?.solve(&(-jtr));
        if !step.iter().all(|v| v.is_finite()) {
            return None;
        }
        pose = pose.moved(&step);
        if step.amax() <= STEP_TOL {
            return Some(pose);
        }
    }
    None
}

impl PoseTracker {
    /// Where the platform is expected in a frame of the state stamped `stamp_ns`.
    pub fn predicted(&self, stamp_ns: u64) -> Pose {
        match self.stamp_ns {
            Some(t) if stamp_ns > t && (stamp_ns - t) as f64 * 1e-9 <= MAX_EXTRAPOLATION_S => {
                self.pose.moved(&(self.velocity * ((stamp_ns - t) as f64 * 1e-9)))
            }
            _ => self.pose,
        }
    }
}

impl LegModel<LEGS> for PoseTracker {
    fn camera(&self) -> &CameraModel {
        &self.config.camera
    }

    fn leg_radius_m(&self) -> f64 {
        self.config.model.geometry.leg_radius_m
    }

    /// Each leg along its window, as the model places it at the predicted pose.
    fn detect(
        &self,
        finder: &mut LegFinder<'_, LEGS>,
        image: &GreyImage<'_>,
        _prediction_c: &[Line; LEGS],
    ) -> [Option<LegEdges>; LEGS] {
        let (cam, model) = (&self.config.camera, &self.config.model);
        let mut out = [None; LEGS];
        let pose = self.predicted(finder.state_stamp_ns);
        let (Ok(lines_c), Ok(legs)) = (model.leg_lines(&pose, &cam.c_from_b), model.ik(&pose)) else { return out };
        let px = |p: Vector3<f64>| cam.intrinsics.project(&cam.c_from_b.transform_point(&Point3::from(p)).coords);
        for (i, leg) in out.iter_mut().enumerate() {
            let (a, b) = (model.geometry.base_m[i], legs.platform_b[i]);
            let (w0, w1) = self.config.window;
            let (Ok(from_px), Ok(to_px)) = (px(a + (b - a) * w0), px(a + (b - a) * w1)) else { continue };
            let search = LegSearch { line_c: lines_c[i], radius_m: model.geometry.leg_radius_m, from_px, to_px };
            *leg = finder.leg_edges(i, image, &search, |_, _, _| true);
        }
        out
    }

    /// The pose, when all six legs were measured, and its velocity.
    fn point_b(&mut self, legs: &[LegEstimate; LEGS], stamp_ns: u64) -> Option<Vector3<f64>> {
        self.found = false;
        if !legs.iter().all(|l| l.valid) {
            self.velocity = Vector6::zeros();
            return None;
        }
        let lines_c = legs.map(|l| l.line_c);
        let Some(pose) = pose_from_lines(&self.config.model, &lines_c, &self.config.camera.c_from_b, &self.pose) else {
            self.velocity = Vector6::zeros();
            return None;
        };
        self.velocity = match self.stamp_ns {
            Some(t) if stamp_ns > t => {
                let dt = (stamp_ns - t) as f64 * 1e-9;
                let dw = super::model::rotation_vector(&(pose.r * self.pose.r.inverse()));
                let dp = pose.p - self.pose.p;
                Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z) / dt
            }
            _ => Vector6::zeros(),
        };
        (self.pose, self.stamp_ns, self.found) = (pose, Some(stamp_ns), true);
        Some(pose.p)
    }

    const GIVES_POSE: bool = true;

    fn pose(&self) -> Option<[f64; 6]> {
        self.found.then(|| self.pose.to_array())
    }

    /// The published pose, at rest.
    fn resume(&mut self, lines: &Lines<LEGS>) {
        if let Some(p) = lines.pose {
            (self.pose, self.stamp_ns) = (Pose::from_array(p), Some(lines.state_stamp_ns));
        }
        self.velocity = Vector6::zeros();
    }
}
