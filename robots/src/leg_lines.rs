//! The leg-line estimator every robot whose legs each give a line on their
//! own runs: per observed leg, its two image edges → interpretation-plane
//! normals → the cylinder's axis, oriented to agree with the prediction
//! (the leg's last valid estimate, or the scenario's start), and the point
//! the lines give. A robot plugs in a [`LegModel`]: where in a frame each
//! leg's edges are looked for, and its point from the lines; the rest (the
//! predictions, the detector and the trace a recording keeps, the
//! [`EstimatorStage`] with its `resume`) is written here once.
//!
//! It knows the *calibrated* camera and what the robot's part tells it,
//! nothing of the control law or of transport.

use estimator::leg::{leg_line, LegSearch};
use estimator::{DetectionTrace, DetectorConfig, EdgeDetector, EstimatorStage, GreyImage, KeptTrace};
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{CameraModel, Intrinsics, Line};
use nalgebra::{Vector2, Vector3};

use crate::stage::{Edges, Lines};

/// A robot's part of the estimator of its `L` observed legs: its
/// configuration, and whatever it tracks besides the lines.
pub trait LegModel<const L: usize> {
    /// The calibrated camera (intrinsics and pose).
    fn camera(&self) -> &CameraModel;

    /// The observed legs' radius (m).
    fn leg_radius_m(&self) -> f64;

    /// Each leg's edges in `image` (a frame of the state stamped
    /// `state_stamp_ns`), looked for around the predictions with
    /// [`EdgeDetector::leg_edges`]; `None` for a leg not found.
    fn detect(
        &self,
        finder: &mut LegFinder<'_, L>,
        image: &GreyImage<'_>,
        prediction_c: &[Line; L],
    ) -> [Option<LegEdges>; L];

    /// The point (base frame) the estimated legs give, for monitoring; it
    /// may also update what the part tracks.
    fn point_b(&mut self, legs: &[LegEstimate; L], state_stamp_ns: u64) -> Option<Vector3<f64>>;

    /// Whether the lines give a pose ([`LegModel::pose`], `Monitor::Pose`):
    /// then they carry one exactly when every leg was measured, and legs
    /// that give no pose (Gauss–Newton does not settle on them) are reported
    /// invalid together.
    const GIVES_POSE: bool = false;

    /// Whether the lines carry a point exactly when every leg was measured
    /// (`Monitor::PointWhenValid`, and `Monitor::Pose`): then legs that give
    /// no point are reported invalid together, as the decoders demand.
    const POINT_WHEN_VALID: bool = Self::GIVES_POSE;

    /// The pose (the robot's six numbers) the last [`LegModel::point_b`]
    /// found, for a robot whose lines fix one (its position is that point):
    /// none by default.
    fn pose(&self) -> Option<[f64; 6]> {
        None
    }

    /// Takes up tracking from published lines (after the predictions have
    /// taken their valid legs): nothing more by default.
    fn resume(&mut self, _lines: &Lines<L>) {}
}

/// What a [`LegModel`] finds a frame's legs with: the detector and the
/// trace being filled, for a frame of the state stamped `state_stamp_ns`.
pub struct LegFinder<'a, const L: usize> {
    detector: &'a mut EdgeDetector,
    trace: Option<&'a mut DetectionTrace<L>>,
    k: Intrinsics,
    pub state_stamp_ns: u64,
}

impl<const L: usize> LegFinder<'_, L> {
    /// Leg `leg`'s two edges ([`EdgeDetector::leg_edges`]), its detection
    /// put into the trace.
    pub fn leg_edges(
        &mut self,
        leg: usize,
        image: &GreyImage<'_>,
        search: &LegSearch,
        keep: impl Fn(&Vector2<f64>, f64, &Vector2<f64>) -> bool,
    ) -> Option<LegEdges> {
        self.detector.leg_edges(image, &self.k, search, keep, self.trace.as_deref_mut().map(|t| t.leg(leg)))
    }
}

/// The estimator: the robot's part `P`, each leg's prediction, the detector.
#[derive(Debug, Clone)]
pub struct LegLines<P, const L: usize> {
    part: P,
    /// Each leg's last valid line (camera frame).
    prediction_c: [Line; L],
    detector: EdgeDetector,
    /// The last frame's detection, while a recording keeps it.
    trace: KeptTrace<L>,
}

impl<P: LegModel<L>, const L: usize> LegLines<P, L> {
    /// Starts from the legs' lines `prediction_c` (camera frame, at the
    /// scenario's start), with the image-space edge detector `detector`.
    pub fn start(part: P, prediction_c: [Line; L], detector: DetectorConfig) -> Self {
        Self { part, prediction_c, detector: EdgeDetector::new(detector), trace: Default::default() }
    }

    /// The robot's part.
    pub fn part(&self) -> &P {
        &self.part
    }

    /// The current prediction of each leg (its last valid estimate).
    pub fn prediction(&self) -> &[Line; L] {
        &self.prediction_c
    }

    /// Find the legs' edges in an image around their predictions and
    /// estimate the lines (the `rendered` path). `trace`, when given,
    /// receives the edge points for an overlay (it allocates; keep it off
    /// the loop).
    pub fn update_from_image(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        mut trace: Option<&mut DetectionTrace<L>>,
    ) -> Lines<L> {
        let obs = self.detect(image, state_stamp_ns, &mut trace);
        self.update(&obs)
    }

    /// The edge observation of an image (no line estimation).
    pub fn detect(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        trace: &mut Option<&mut DetectionTrace<L>>,
    ) -> Edges<L> {
        let k = self.part.camera().intrinsics;
        self.detector.begin_frame();
        let mut finder = LegFinder { detector: &mut self.detector, trace: trace.as_deref_mut(), k, state_stamp_ns };
        Edges { state_stamp_ns, legs: self.part.detect(&mut finder, image, &self.prediction_c) }
    }

    /// Estimate the legs from one observation. A leg without edges, or whose
    /// edges give no axis, is reported invalid with its prediction as line
    /// (for a robot whose lines carry a point or a pose exactly when every
    /// leg was measured, every leg when they give none);
    /// a valid one becomes its prediction.
    pub fn update(&mut self, obs: &Edges<L>) -> Lines<L> {
        let k = self.part.camera().intrinsics;
        let radius_m = self.part.leg_radius_m();
        let mut legs =
            self.prediction_c.map(|line_c| LegEstimate { line_c, valid: false, residual_px: f64::NAN, points: 0 });
        for (i, leg) in legs.iter_mut().enumerate() {
            let Some(edges) = &obs.legs[i] else { continue };
            let line = leg_line(&k, &edges.edges_px, radius_m, &self.prediction_c[i]).ok();
            if let Some(line) = line.filter(controller::line_is_finite) {
                *leg = LegEstimate { line_c: line, valid: true, residual_px: edges.residual_px, points: edges.points };
            }
        }
        let mut point_b = self.part.point_b(&legs, obs.state_stamp_ns);
        let pose = point_b.and_then(|_| self.part.pose());
        let unmatched = point_b.is_none() || P::GIVES_POSE && pose.is_none();
        if P::POINT_WHEN_VALID && unmatched && legs.iter().all(|l| l.valid) {
            point_b = None;
            legs =
                self.prediction_c.map(|line_c| LegEstimate { line_c, valid: false, residual_px: f64::NAN, points: 0 });
        }
        for (prediction, leg) in self.prediction_c.iter_mut().zip(&legs) {
            if leg.valid {
                *prediction = leg.line_c;
            }
        }
        Lines { state_stamp_ns: obs.state_stamp_ns, legs, point_b, pose }
    }
}

impl<P: LegModel<L> + Send, const L: usize> EstimatorStage for LegLines<P, L> {
    type Edges = Edges<L>;
    type Lines = Lines<L>;

    fn update(&mut self, edges: &Edges<L>) -> Lines<L> {
        LegLines::update(self, edges)
    }

    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> Lines<L> {
        let mut trace = std::mem::take(&mut self.trace);
        let lines = LegLines::update_from_image(self, image, state_stamp_ns, trace.get_mut());
        self.trace = trace;
        lines
    }

    fn next_windows(&self, out: &mut kinematics::Windows) {
        self.detector.next_windows(out);
    }

    fn missed_reads(&self) -> u32 {
        self.detector.missed_reads()
    }

    fn resume(&mut self, lines: &Lines<L>) {
        for (prediction, leg) in self.prediction_c.iter_mut().zip(&lines.legs) {
            if leg.valid {
                *prediction = leg.line_c;
            }
        }
        self.part.resume(lines);
    }

    estimator::kept_trace_methods!(trace);
}

#[cfg(test)]
#[path = "leg_lines_tests.rs"]
mod tests;
