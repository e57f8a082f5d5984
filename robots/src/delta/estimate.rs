//! The Delta's estimator: from each forearm's two image edges to its line in
//! space (Plücker coordinates, camera frame), and from the three lines the
//! platform point (`g(l)`: the least-squares point of the lines each shifted
//! by its platform offset).
//!
//! The generic leg-line estimator ([`LegLines`]: edges → interpretation-plane
//! normals → the cylinder's axis, oriented by the prediction) with the
//! Delta's part ([`PlatformTracker`]). In a rendered
//! frame the edges are found by `estimator`'s moving-edges detector along
//! each forearm's predicted image, as the model places it at the predicted
//! platform point: the last estimate moved on at the velocity of the last
//! two (frames come at tens of hertz in real time, while the platform
//! moves up to half a metre a second: a forearm's edge would leave the
//! detector's search band between two frames if it were looked for where
//! it last was). After a frame without a platform point the prediction
//! holds still (the controller then commands zero). Each forearm is looked
//! for along all of its length, less the samples whose profile would come
//! near another predicted part's silhouette (`estimator::silhouette`): the
//! platform point is at the forearms' far ends, and each forearm's tilt in
//! depth, which carries to it, is measured from the change of the
//! forearm's width along the fitted stretch: the longer, the better.
//!
//! It knows the *calibrated* camera, the controller's model of the robot
//! (the forearms' radius, where they end, the platform offsets) and a size
//! for each other part ([`OtherParts`]), nothing of the control law, of the
//! plant's true geometry, of how the parts are drawn or of transport.

use estimator::silhouette::Silhouette;
use estimator::{DetectorConfig, GreyImage, LegSearch};
use kinematics::stage::{LegEdges, LegEstimate};
use kinematics::{CameraModel, Line};
use nalgebra::{Point3, Vector2, Vector3};

use super::model::laws::{line_features, platform_point_from_lines};
use super::model::{Delta, ARMS};
use crate::leg_lines::{LegFinder, LegLines, LegModel};
use crate::stage::Lines;

/// Static parameters of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// The calibrated camera (intrinsics and pose).
    pub camera: CameraModel,
    /// The controller's model of the robot.
    pub model: Delta,
    /// The image-space edge detector (rendered images only).
    pub detector: DetectorConfig,
    /// Where along each forearm its edges are looked for, as fractions of
    /// its length from the elbow (rendered images only; the detector then
    /// skips its end margin at each end).
    pub window: (f64, f64),
    /// The other parts the fitted stretches keep clear of (rendered images
    /// only).
    pub parts: OtherParts,
}

impl EstimatorConfig {
    /// The default detector, window and parts for `camera` and `model`.
    pub fn new(camera: CameraModel, model: Delta) -> Self {
        Self { camera, model, detector: detector_config(), window: FIT_WINDOW, parts: OtherParts::default() }
    }
}

/// The default stretch of each forearm its edges are looked for on: all of
/// it. The detector's end margin leaves out its ends, the other parts'
/// silhouettes whatever comes near it (its own upper arm at the elbow, the
/// platform at its end, the base, the other arms where they cross it in
/// the image). The longer the stretch, the better the forearm's tilt in
/// depth is measured (from the change of its width along it), and so the
/// platform point, at the stretch's far end.
pub const FIT_WINDOW: (f64, f64) = (0.0, 1.0);

/// What the estimator assumes of the parts besides the forearms (each at
/// least as large as drawn), and the clearance (px) an edge sample's profile
/// keeps from their silhouettes ([`estimator::silhouette`]). Negative
/// clearance: no part is left out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtherParts {
    pub upper_arm_radius_m: f64,
    /// The base disc: radius and thickness, its lower face at `z = 0`.
    pub base_radius_m: f64,
    pub base_thickness_m: f64,
    /// The platform disc, centred on the platform point.
    pub platform_radius_m: f64,
    pub platform_thickness_m: f64,
    pub clearance_px: f64,
}

impl Default for OtherParts {
    /// The default scene's parts ([`super::scene::DeltaLook`]) with a few
    /// millimetres of margin, 2 px of clearance.
    fn default() -> Self {
        Self {
            upper_arm_radius_m: 0.018,
            base_radius_m: 0.185,
            base_thickness_m: 0.035,
            platform_radius_m: 0.075,
            platform_thickness_m: 0.02,
            clearance_px: 2.0,
        }
    }
}

/// The edge points the detector found in the last image, for overlays
/// (per forearm and edge).
pub type DetectionTrace = estimator::DetectionTrace<ARMS>;

/// Estimates forearm lines from edges and the platform point from the lines.
pub type Estimator = LegLines<PlatformTracker, ARMS>;

/// The Delta's part of its estimator: the configuration, and the platform
/// point it tracks to predict where the forearms are in the next frame.
#[derive(Debug, Clone)]
pub struct PlatformTracker {
    config: EstimatorConfig,
    /// The last platform point (base frame) and the state stamp it is of.
    point_b: Vector3<f64>,
    platform_stamp_ns: Option<u64>,
    /// Its velocity from the last two estimates (m/s); zero after a miss.
    velocity_b: Vector3<f64>,
    /// The base disc's silhouette: fixed, as the base and the camera are.
    base_silhouette: Option<Silhouette>,
}

/// The Delta's edge detector: the default one with a recovery search of
/// ±40 px and an end margin of 2 % (the joints at a forearm's ends are left
/// out by the other parts' silhouettes). Before the second estimate gives a
/// velocity, and after a frame without the forearms, an edge is where it
/// last was plus whatever the platform did meanwhile: at 18 frames/s and
/// 0.6 m/s that is 3.3 cm, about 31 px in the default camera.
pub fn detector_config() -> DetectorConfig {
    DetectorConfig { recovery_search_px: 40.0, end_margin: 0.02, ..DetectorConfig::default() }
}

/// How far (px) from a sample's centre another part is looked for. A
/// tracking profile reaches the search band and the locator's margin
/// (4 + 3 px); a recovery profile reaches ±44 px, but the locator reads only
/// the pixels around the edge it finds, near the prediction: leaving out
/// every sample with a part 44 px away would leave out most of a forearm
/// just when it is to be found again.
const PROFILE_REACH_PX: f64 = 8.0;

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
        let parts = config.parts;
        let base_centre = Vector3::new(0.0, 0.0, parts.base_thickness_m / 2.0);
        let base_silhouette =
            Silhouette::disc(&config.camera, &base_centre, &Vector3::z(), parts.base_radius_m, parts.base_thickness_m);
        let tracker = PlatformTracker {
            config,
            point_b: start_b,
            platform_stamp_ns: None,
            velocity_b: Vector3::zeros(),
            base_silhouette,
        };
        Ok(LegLines::start(tracker, prediction_c, config.detector))
    }

    /// Where the platform is expected in a frame of the state stamped
    /// `state_stamp_ns` ([`PlatformTracker::predicted_platform_b`]).
    pub fn predicted_platform_b(&self, state_stamp_ns: u64) -> Vector3<f64> {
        self.part().predicted_platform_b(state_stamp_ns)
    }
}

impl PlatformTracker {
    /// Where the platform is expected in a frame of the state stamped
    /// `state_stamp_ns`: the last estimate moved on at its velocity.
    pub fn predicted_platform_b(&self, state_stamp_ns: u64) -> Vector3<f64> {
        match self.platform_stamp_ns {
            Some(t) if state_stamp_ns > t => {
                let dt = (state_stamp_ns - t) as f64 * 1e-9;
                if dt <= MAX_EXTRAPOLATION_S {
                    self.point_b + self.velocity_b * dt
                } else {
                    self.point_b
                }
            }
            _ => self.point_b,
        }
    }
}

impl LegModel<ARMS> for PlatformTracker {
    /// `Monitor::PointWhenValid`: three forearms whose lines give no
    /// platform point are not a measurement.
    const POINT_WHEN_VALID: bool = true;

    fn camera(&self) -> &CameraModel {
        &self.config.camera
    }

    fn leg_radius_m(&self) -> f64 {
        self.config.model.geometry.forearm_radius_m
    }

    /// Each forearm along its window, as the model places it at the
    /// predicted platform point, less the samples near another part.
    fn detect(
        &self,
        finder: &mut LegFinder<'_, ARMS>,
        image: &GreyImage<'_>,
        _prediction_c: &[Line; ARMS],
    ) -> [Option<LegEdges>; ARMS] {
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
        let predicted = self.predicted_platform_b(finder.state_stamp_ns);
        let Ok((segments, lines_c)) = seen_at(&predicted).or_else(|_| seen_at(&self.point_b)) else {
            return forearms;
        };
        let to_c = |p: &Vector3<f64>| cam.c_from_b.transform_point(&Point3::from(*p)).coords;
        let parts = self.config.parts;
        // the silhouettes: forearms 0–2, upper arms 3–5, the base, the platform
        let mut silhouettes = [None; 2 * ARMS + 2];
        for (i, [(a, b), (_, c)]) in segments.iter().enumerate() {
            silhouettes[i] = Silhouette::cylinder(&cam, b, c, model.geometry.forearm_radius_m);
            silhouettes[ARMS + i] = Silhouette::cylinder(&cam, a, b, parts.upper_arm_radius_m);
        }
        silhouettes[2 * ARMS] = self.base_silhouette;
        silhouettes[2 * ARMS + 1] =
            Silhouette::disc(&cam, &predicted, &Vector3::z(), parts.platform_radius_m, parts.platform_thickness_m);
        for (i, forearm) in forearms.iter_mut().enumerate() {
            let (b, c) = segments[i][1];
            let (w0, w1) = self.config.window;
            let (start, end) = (b + (c - b) * w0, b + (c - b) * w1);
            let (Ok(p_start), Ok(p_end)) = (k.project(&to_c(&start)), k.project(&to_c(&end))) else { continue };
            // a sample's profile reaches `reach` px from `centre` along a row
            // or a column: keep it when that disc (at most PROFILE_REACH_PX)
            // is clear of every other part
            let keep = |centre: &Vector2<f64>, reach: f64, _: &Vector2<f64>| {
                let reach = reach.min(PROFILE_REACH_PX) + parts.clearance_px;
                parts.clearance_px < 0.0
                    || !silhouettes
                        .iter()
                        .enumerate()
                        .any(|(j, s)| j != i && s.is_some_and(|s| s.near(centre, centre, reach)))
            };
            let radius_m = model.geometry.forearm_radius_m;
            let search = LegSearch { line_c: lines_c[i], radius_m, from_px: p_start, to_px: p_end };
            *forearm = finder.leg_edges(i, image, &search, keep);
        }
        forearms
    }

    /// The platform point, when all three forearms were measured, and its
    /// velocity from the last one (zero after a miss).
    fn point_b(&mut self, forearms: &[LegEstimate; ARMS], state_stamp_ns: u64) -> Option<Vector3<f64>> {
        let mut point_b = None;
        if forearms.iter().all(|l| l.valid) {
            let cam = &self.config.camera;
            let offsets_c = self.config.model.platform_offsets_c(&cam.c_from_b.rotation);
            let l = line_features(&forearms.map(|f| f.line_c));
            point_b = platform_point_from_lines(&l, &offsets_c)
                .ok()
                .map(|p_c| cam.b_from_c().transform_point(&Point3::from(p_c)).coords)
                .filter(|p| p.iter().all(|v| v.is_finite()));
        }
        match point_b {
            Some(p) => {
                let velocity = match self.platform_stamp_ns {
                    Some(t) if state_stamp_ns > t => (p - self.point_b) / ((state_stamp_ns - t) as f64 * 1e-9),
                    _ => Vector3::zeros(),
                };
                self.velocity_b = if velocity.norm() <= MAX_SPEED_M_S { velocity } else { Vector3::zeros() };
                self.point_b = p;
                self.platform_stamp_ns = Some(state_stamp_ns);
            }
            None => self.velocity_b = Vector3::zeros(),
        }
        point_b
    }

    /// The published platform point, at rest.
    fn resume(&mut self, lines: &Lines<ARMS>) {
        if let Some(p) = lines.point_b {
            (self.point_b, self.platform_stamp_ns) = (p, Some(lines.state_stamp_ns));
        }
        self.velocity_b = Vector3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::delta::schema::DeltaScenario;
    use crate::Robot;
    use estimator::EstimatorStage;

    #[test]
    fn resume_takes_the_platform_point_at_rest() {
        let s =
            DeltaScenario::parse(crate::delta::Delta::DEFAULT_SCENARIO, std::path::Path::new("delta.toml")).unwrap();
        let (model, camera) = (s.model_robot(), s.camera_model().unwrap());
        let (start, there) = (Vector3::new(0.0, 0.0, -0.6), Vector3::new(0.1, -0.05, -0.7));
        let mut est = Estimator::new(EstimatorConfig::new(camera, model), start).unwrap();
        let lines_at = |p: &Vector3<f64>| model.forearm_lines_c(p, &model.ik(p).unwrap(), &camera.c_from_b).unwrap();
        let at_there = lines_at(&there);
        let leg = |line_c, valid| LegEstimate { line_c, valid, residual_px: 0.0, points: 20 };
        let lines = Lines {
            state_stamp_ns: 5_000_000,
            legs: [leg(at_there[0], true), leg(at_there[1], false), leg(at_there[2], true)],
            point_b: Some(there),
            pose: None,
        };
        EstimatorStage::resume(&mut est, &lines);
        // at rest where the estimate was, whenever the next frame comes
        assert_eq!(est.predicted_platform_b(6_000_000), there);
    }
}
