//! The Delta's estimator: from each forearm's two image edges to its line in
//! space (Plücker coordinates, camera frame), and from the three lines the
//! platform point (`g(l)`: the least-squares point of the lines each shifted
//! by its platform offset).
//!
//! Edges become interpretation-plane normals, the normals the cylinder axis
//! (`kinematics::axis_from_edges`), oriented to agree with the prediction
//! (the last estimate, or the scenario's start at start-up). In a rendered
//! frame the edges are found by `estimator`'s moving-edges detector along
//! each forearm's predicted image, as the model places it at the predicted
//! platform point: the last estimate moved on at the velocity of the last
//! two (frames come at tens of hertz in real time, while the platform
//! moves up to half a metre a second: a forearm's edge would leave the
//! detector's search band between two frames if it were looked for where
//! it last was). After a frame without a platform point the prediction
//! holds still (the controller then commands zero).
//!
//! It knows the *calibrated* camera and the controller's model of the robot
//! (the forearms' radius, where they end, the platform offsets), nothing of
//! the control law, of the plant's true geometry or of transport.

use estimator::{DetectorConfig, EdgeDetector, EdgePoints, EstimatorStage, GreyImage};
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{axis_from_edges, edges_of_cylinder, CameraModel, Line};
use nalgebra::{Point3, Vector3};

use super::model::laws::{line_features, platform_point_from_lines};
use super::model::{Delta, ARMS};
use super::stage::{DeltaLines, DeltaObservation};

/// Static parameters of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// The calibrated camera (intrinsics and pose).
    pub camera: CameraModel,
    /// The controller's model of the robot.
    pub model: Delta,
    /// The image-space edge detector (rendered images only).
    pub detector: DetectorConfig,
    /// Where along each forearm its edges are fitted, as fractions of its
    /// length from the elbow (rendered images only): a stretch no other
    /// part comes near in the image over the working box (the default
    /// scene's camera and [`FIT_WINDOW`]).
    pub window: (f64, f64),
}

/// The default stretch of each forearm its edges are fitted on (from the
/// elbow): near the top of the box a forearm's upper third passes its own
/// upper arm and the base's edge in the default camera's image.
pub const FIT_WINDOW: (f64, f64) = (0.36, 0.89);

/// The edge points the detector found in the last image, for overlays.
#[derive(Debug, Clone, Default)]
pub struct DetectionTrace {
    /// Per forearm and edge: (point, kept by the robust fit).
    pub points: [[EdgePoints; 2]; ARMS],
    /// Per forearm and edge: the fitted pixel line.
    pub lines: [[Option<Vector3<f64>>; 2]; ARMS],
}

/// Estimates forearm lines from edges and the platform point from the lines.
#[derive(Debug, Clone)]
pub struct Estimator {
    config: EstimatorConfig,
    /// Each forearm's last valid line (camera frame).
    prediction_c: [Line; ARMS],
    /// The last platform point (base frame) and the state stamp it is of.
    platform_b: Vector3<f64>,
    platform_stamp_ns: Option<u64>,
    /// Its velocity from the last two estimates (m/s); zero after a miss.
    velocity_b: Vector3<f64>,
    detector: EdgeDetector,
}

/// The Delta's edge detector: the default one with a recovery search of
/// ±40 px. Before the second estimate gives a velocity, and after a frame
/// without the forearms, an edge is where it last was plus whatever the
/// platform did meanwhile: at 20 frames/s and 0.6 m/s that is 3 cm, about
/// 22 px in the default camera. The forearms are ≥ 32 px from any other
/// part's edge of the same polarity in the fitted stretch.
pub fn detector_config() -> DetectorConfig {
    DetectorConfig { recovery_search_px: 40.0, ..DetectorConfig::default() }
}

/// The longest extrapolation of the prediction (s): beyond it, the last
/// estimate is used as it is.
const MAX_EXTRAPOLATION_S: f64 = 0.2;
/// The fastest platform velocity believed (m/s).
const MAX_SPEED_M_S: f64 = 3.0;

impl Estimator {
    /// Starts from the model's forearms with the platform at `start_b`.
    pub fn new(config: EstimatorConfig, start_b: Vector3<f64>) -> Result<Self, super::model::DeltaError> {
        let theta = config.model.ik(&start_b)?;
        let prediction_c = config.model.forearm_lines_c(&start_b, &theta, &config.camera.c_from_b)?;
        Ok(Self {
            config,
            prediction_c,
            platform_b: start_b,
            platform_stamp_ns: None,
            velocity_b: Vector3::zeros(),
            detector: EdgeDetector::new(config.detector),
        })
    }

    /// Where the platform is expected in a frame of the state stamped
    /// `state_stamp_ns`: the last estimate moved on at its velocity.
    pub fn predicted_platform_b(&self, state_stamp_ns: u64) -> Vector3<f64> {
        match self.platform_stamp_ns {
            Some(t) if state_stamp_ns > t => {
                let dt = (state_stamp_ns - t) as f64 * 1e-9;
                if dt <= MAX_EXTRAPOLATION_S {
                    self.platform_b + self.velocity_b * dt
                } else {
                    self.platform_b
                }
            }
            _ => self.platform_b,
        }
    }

    /// The current prediction of each forearm (its last valid estimate).
    pub fn prediction(&self) -> &[Line; ARMS] {
        &self.prediction_c
    }

    /// One forearm's line from its two pixel edges, oriented like `prediction`.
    fn forearm_line(&self, edges_px: &[Vector3<f64>; 2], prediction: &Line) -> Option<Line> {
        let k = &self.config.camera.intrinsics;
        let n1 = k.normal_from_image_line(&edges_px[0]).ok()?;
        let n2 = k.normal_from_image_line(&edges_px[1]).ok()?;
        let line = axis_from_edges(&n1, &n2, self.config.model.geometry.forearm_radius_m).ok()?;
        let line = if line.u.dot(&prediction.u) < 0.0 { line.reversed() } else { line };
        line.u.iter().chain(line.h.iter()).all(|v| v.is_finite()).then_some(line)
    }

    /// Find the forearms' edges in an image around their predictions and
    /// estimate the lines (the `rendered` path). `trace`, when given,
    /// receives the edge points for an overlay (it allocates; keep it off
    /// the loop).
    pub fn update_from_image(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        mut trace: Option<&mut DetectionTrace>,
    ) -> DeltaLines {
        let obs = self.detect(image, state_stamp_ns, &mut trace);
        self.update(&obs)
    }

    /// The edge observation of an image (no line estimation).
    pub fn detect(
        &mut self,
        image: &GreyImage<'_>,
        state_stamp_ns: u64,
        trace: &mut Option<&mut DetectionTrace>,
    ) -> DeltaObservation {
        let cam = self.config.camera;
        let k = cam.intrinsics;
        let mut forearms = [None; ARMS];
        let model = &self.config.model;
        let seen_at = |p: &Vector3<f64>| {
            let theta = model.ik(p)?;
            Ok::<_, super::model::DeltaError>((
                model.segments_b(p, &theta)?,
                model.forearm_lines_c(p, &theta, &cam.c_from_b)?,
            ))
        };
        let predicted = self.predicted_platform_b(state_stamp_ns);
        let Ok((segments, lines_c)) = seen_at(&predicted).or_else(|_| seen_at(&self.platform_b)) else {
            return DeltaObservation { state_stamp_ns, forearms };
        };
        let to_c = |p: &Vector3<f64>| cam.c_from_b.transform_point(&Point3::from(*p)).coords;
        for (i, forearm) in forearms.iter_mut().enumerate() {
            let pred = lines_c[i];
            let (b, c) = segments[i][1];
            let (w0, w1) = self.config.window;
            let (start, end) = (b + (c - b) * w0, b + (c - b) * w1);
            let (Ok(p_start), Ok(p_end)) = (k.project(&to_c(&start)), k.project(&to_c(&end))) else { continue };
            let Ok(normals) = edges_of_cylinder(&pred, model.geometry.forearm_radius_m) else { continue };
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
                *forearm = Some(LegEdges { edges_px: [a.line_px, b.line_px], residual_px: residual, points });
            }
        }
        DeltaObservation { state_stamp_ns, forearms }
    }

    /// Estimate the three forearms from one observation. A forearm without
    /// edges, or whose edges give no axis, is reported invalid with its
    /// prediction as line; the platform point needs all three.
    pub fn update(&mut self, obs: &DeltaObservation) -> DeltaLines {
        let mut forearms =
            self.prediction_c.map(|line_c| LegEstimate { line_c, valid: false, residual_px: f64::NAN, points: 0 });
        for (i, leg) in forearms.iter_mut().enumerate() {
            let Some(edges) = &obs.forearms[i] else { continue };
            if let Some(line) = self.forearm_line(&edges.edges_px, &self.prediction_c[i]) {
                *leg = LegEstimate { line_c: line, valid: true, residual_px: edges.residual_px, points: edges.points };
            }
        }
        let mut platform_b = None;
        if forearms.iter().all(|l| l.valid) {
            let cam = &self.config.camera;
            let offsets_c = self.config.model.platform_offsets_c(&cam.c_from_b.rotation);
            let l = line_features(&forearms.map(|f| f.line_c));
            platform_b = platform_point_from_lines(&l, &offsets_c)
                .ok()
                .map(|p_c| cam.b_from_c().transform_point(&Point3::from(p_c)).coords)
                .filter(|p| p.iter().all(|v| v.is_finite()));
        }
        for (prediction, leg) in self.prediction_c.iter_mut().zip(&forearms) {
            if leg.valid {
                *prediction = leg.line_c;
            }
        }
        match platform_b {
            Some(p) => {
                let velocity = match self.platform_stamp_ns {
                    Some(t) if obs.state_stamp_ns > t => {
                        (p - self.platform_b) / ((obs.state_stamp_ns - t) as f64 * 1e-9)
                    }
                    _ => Vector3::zeros(),
                };
                self.velocity_b = if velocity.norm() <= MAX_SPEED_M_S { velocity } else { Vector3::zeros() };
                self.platform_b = p;
                self.platform_stamp_ns = Some(obs.state_stamp_ns);
            }
            None => self.velocity_b = Vector3::zeros(),
        }
        DeltaLines { state_stamp_ns: obs.state_stamp_ns, forearms, platform_b }
    }
}

impl EstimatorStage for Estimator {
    type Edges = DeltaObservation;
    type Lines = DeltaLines;

    fn update(&mut self, edges: &DeltaObservation) -> DeltaLines {
        Estimator::update(self, edges)
    }

    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> DeltaLines {
        Estimator::update_from_image(self, image, state_stamp_ns, None)
    }
}
