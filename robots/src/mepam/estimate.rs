//! MEPaM estimation (thesis 5.3.2): from the two image edges of each of the
//! three rods to the rods' Plücker lines (camera frame), and from the lines
//! to the platform pose in the current assembly mode.
//!
//! Per rod: edges → interpretation-plane normals (`h̲ ∝ Kᵀ ℓ_p`, eq. 3.5) →
//! cylinder axis (eqs. 3.8, 3.12, 3.13 corrected, [`leg_line`]),
//! oriented like the prediction (the five-bar estimator's path; a rod's
//! direction never changes, so the prediction always orients it right).
//! Then the lines go to the base frame with the *calibrated* camera pose,
//! each meets its driving plane in the arm point `A_i` (eq. 5.18,
//! [`Mepam::arm_points_from_lines`]), and the forward problem of thesis 5.3.1
//! gives the pose: Newton from the previous estimate ([`Mepam::fk_newton`]),
//! falling back to the assembly mode closest to it ([`Mepam::fk_closest`])
//! when Newton fails or moves the platform further than
//! [`MepamEstimatorConfig::newton_trust_m`]. Start-up is from the scenario's
//! initial pose.
//!
//! Noisy lines may admit no assembly at all: depth comes from a rod's
//! apparent width (`docs/frames.md`), and the depth error moves the arm point
//! within its plane by the full amount (the direction of depth, from the
//! camera to the rod's nearest point, is perpendicular to the rod, so parallel
//! to its plane). A 6 mm rod 0.5–0.6 m away is 20–25 px wide: half a pixel of
//! width error moves `A_i` by about 1 cm, and on a steeply tilted platform the
//! vertex heights may then be farther apart than the side `d3` allows. With
//! [`NoAssembly::LeastSquares`] (the default) the estimator then reports the
//! pose whose vertices come closest to the arm points
//! ([`least_squares_pose`], from the previous estimate, so in its assembly
//! mode), flagged [`FkPath::LeastSquares`] with its residual.
//!
//! An update is all or nothing: a rod without edges, with edges that give no
//! axis, seen nearly end-on or nearly parallel to its driving plane, or (with
//! [`NoAssembly::Fail`]) lines on which the platform cannot be assembled, is
//! an error naming the rod (or the problem), and the prediction and the pose
//! are left as they were: nothing is guessed.
//!
//! Per tick the Newton path allocates nothing; the closest-mode search (a
//! fallback) allocates its list of assembly modes.
//!
//! Knows the *calibrated* camera and the estimator's model of the robot
//! (planes, platform, rod radius); nothing of images (the edges come from the
//! detector or an exact-edge camera), of the control law or of transport.

use crate::mepam::model::{ArmPoints, FkSolution, Mepam, Pose, ARMS};
use controller::line_is_finite;
use estimator::leg_line;
use kinematics::stage::LegEdges;
use kinematics::{CameraModel, GeometryError, Line};
use nalgebra::{Matrix6, Vector2, Vector3, Vector6};

/// Why an update produced no estimate (the previous one is kept).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MepamEstimateError {
    #[error("rod {rod}: no edges (out of view or hidden)")]
    RodMissing { rod: usize },
    #[error("rod {rod}: its edges give no axis: {source}")]
    RodEdges { rod: usize, source: GeometryError },
    #[error(
        "rod {rod} is seen nearly end-on: {angle_deg:.2}° between the rod and the viewing ray, below {min_deg:.2}°"
    )]
    RodEndOn { rod: usize, angle_deg: f64, min_deg: f64 },
    #[error("rod {rod} is nearly parallel to its driving plane (|y_i·u| = {n_dot_u:.3e}): no arm point (eq. 5.18)")]
    RodParallelToPlane { rod: usize, n_dot_u: f64 },
    #[error("rod {rod}: no arm point: {source}")]
    ArmPoint { rod: usize, source: GeometryError },
    #[error("the platform cannot be assembled on the observed rods: {source}")]
    Assembly { source: GeometryError },
    #[error("invalid MEPaM estimator configuration: {what} = {value}")]
    Config { what: &'static str, value: f64 },
}

/// Static parameters of the MEPaM estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamEstimatorConfig {
    /// The calibrated camera (intrinsics and pose).
    pub camera: CameraModel,
    /// The estimator's model: driving planes, platform, rod radius and length.
    pub model: Mepam,
    /// Smallest angle (rad) between a rod and the viewing rays to its two
    /// ends and its middle: below it the rod is seen end-on, its edges are
    /// short and its line ill-conditioned.
    pub min_view_angle_rad: f64,
    /// Largest RMS motion of the platform vertices (m) from the previous
    /// estimate that the Newton fast path may report; beyond it the closest
    /// assembly mode is searched among all of them (a guard against Newton
    /// jumping to the partner mode after a large motion).
    pub newton_trust_m: f64,
    /// What to do when the arm points admit no assembly.
    pub on_no_assembly: NoAssembly,
}

/// What the estimator does when the observed arm points admit no assembly
/// of the platform (noise; module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoAssembly {
    /// Report [`MepamEstimateError::Assembly`].
    Fail,
    /// Report the least-squares pose ([`least_squares_pose`]).
    LeastSquares,
}

impl MepamEstimatorConfig {
    /// The model's rods seen by `camera`, 10° end-on limit, 1 cm Newton
    /// trust, least-squares pose when there is no assembly.
    pub fn new(camera: CameraModel, model: Mepam) -> Self {
        Self {
            camera,
            model,
            min_view_angle_rad: 10f64.to_radians(),
            newton_trust_m: 0.01,
            on_no_assembly: NoAssembly::LeastSquares,
        }
    }

    pub fn validate(&self) -> Result<(), MepamEstimateError> {
        let g = &self.model.geometry;
        for (what, value) in [("rod_radius_m", g.rod_radius_m), ("rod_length_m", g.rod_length_m)] {
            if !(value > 0.0) || !value.is_finite() {
                return Err(MepamEstimateError::Config { what, value });
            }
        }
        let angle = self.min_view_angle_rad;
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&angle) {
            return Err(MepamEstimateError::Config { what: "min_view_angle_rad", value: angle });
        }
        if !(self.newton_trust_m >= 0.0) || !self.newton_trust_m.is_finite() {
            return Err(MepamEstimateError::Config { what: "newton_trust_m", value: self.newton_trust_m });
        }
        Ok(())
    }
}

/// Which forward-kinematics path gave the pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FkPath {
    /// Newton from the previous estimate.
    Newton,
    /// The assembly mode closest to the previous estimate, among all.
    Closest,
    /// No assembly: the least-squares pose from the previous estimate.
    LeastSquares,
}

/// One update's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamEstimate {
    /// The rods' lines, camera frame, oriented like the prediction.
    pub lines_c: [Line; ARMS],
    /// The arm points `A_i` in their planes' `(x_i, z_i)` coordinates (m).
    pub arm_points_m: ArmPoints,
    /// The platform in the assembly mode of the previous estimate.
    pub fk: FkSolution,
    pub path: FkPath,
    /// RMS distance (m) of the platform vertices' in-plane coordinates to
    /// the arm points: round-off for an assembly, the misfit for
    /// [`FkPath::LeastSquares`].
    pub arm_point_residual_m: f64,
    /// RMS of the rods' edge-fit residuals (px; 0 for exact edges).
    pub residual_px: f64,
}

/// Estimates the rods' lines and the platform pose, keeping the rods'
/// orientation and the platform's assembly mode.
#[derive(Debug, Clone)]
pub struct MepamEstimator {
    config: MepamEstimatorConfig,
    prediction_c: [Line; ARMS],
    pose: Pose,
}

impl MepamEstimator {
    /// Start-up at `initial_pose` (the scenario's): the predictions are the
    /// model's rods there, seen by the calibrated camera.
    pub fn new(config: MepamEstimatorConfig, initial_pose: &Pose) -> Result<Self, MepamEstimateError> {
        config.validate()?;
        if !initial_pose.is_finite() {
            return Err(MepamEstimateError::Assembly { source: GeometryError::NotFinite { what: "initial pose" } });
        }
        let prediction_c = config.model.leg_lines_of_pose(initial_pose).map(|l| l.transformed(&config.camera.c_from_b));
        Ok(Self { config, prediction_c, pose: *initial_pose })
    }

    pub fn config(&self) -> &MepamEstimatorConfig {
        &self.config
    }

    /// Takes up tracking from a published estimate: its rods' lines become
    /// the predictions, and its pose (where it had one) the assembly mode's
    /// reference. Non-finite values are left out.
    pub fn resume(&mut self, lines_c: &[Line; ARMS], pose: Option<&Pose>) {
        for (prediction, line) in self.prediction_c.iter_mut().zip(lines_c) {
            if line_is_finite(line) {
                *prediction = *line;
            }
        }
        if let Some(p) = pose.filter(|p| p.is_finite()) {
            self.pose = *p;
        }
    }

    /// The current prediction of each rod (its last estimate).
    pub fn prediction(&self) -> &[Line; ARMS] {
        &self.prediction_c
    }

    /// The last estimated pose (the initial pose before the first update).
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// Rod `rod`'s (0-based) line from its two pixel edges, oriented like its
    /// prediction ([`leg_line`], as for every robot).
    pub fn rod_line(&self, rod: usize, edges: &LegEdges) -> Result<Line, MepamEstimateError> {
        let k = &self.config.camera.intrinsics;
        let fail = |source| MepamEstimateError::RodEdges { rod: rod + 1, source };
        let prediction = self.prediction_c.get(rod).ok_or(MepamEstimateError::RodMissing { rod: rod + 1 })?;
        let line = leg_line(k, &edges.edges_px, self.config.model.geometry.rod_radius_m, prediction).map_err(fail)?;
        if line_is_finite(&line) {
            Ok(line)
        } else {
            Err(fail(GeometryError::NotFinite { what: "rod line" }))
        }
    }

    /// Estimate from one observation: per rod its edges, or `None` when the
    /// camera or detector found none.
    pub fn update(&mut self, edges: &[Option<LegEdges>; ARMS]) -> Result<MepamEstimate, MepamEstimateError> {
        let mut lines_c = self.prediction_c;
        let mut sum_sq = 0.0;
        for (i, (rod_edges, line)) in edges.iter().zip(lines_c.iter_mut()).enumerate() {
            let e = rod_edges.as_ref().ok_or(MepamEstimateError::RodMissing { rod: i + 1 })?;
            *line = self.rod_line(i, e)?;
            sum_sq += e.residual_px * e.residual_px;
        }
        let mut estimate = self.update_from_lines(&lines_c)?;
        estimate.residual_px = (sum_sq / ARMS as f64).sqrt();
        Ok(estimate)
    }

    /// Estimate the pose from the rods' lines (camera frame, oriented like
    /// the predictions): the arm points (eq. 5.18), then the forward problem
    /// in the previous estimate's assembly mode.
    pub fn update_from_lines(&mut self, lines_c: &[Line; ARMS]) -> Result<MepamEstimate, MepamEstimateError> {
        let arm_points_m = self.arm_points(lines_c)?;
        let model = &self.config.model;
        let previous = model.vertices_b(&self.pose);
        let rms_motion_m = |s: &FkSolution| {
            ((0..ARMS).map(|i| (s.vertices_b[i] - previous[i]).norm_squared()).sum::<f64>() / ARMS as f64).sqrt()
        };
        let (fk, path) = match model.fk_newton(&arm_points_m, &self.pose) {
            Ok(s) if rms_motion_m(&s) <= self.config.newton_trust_m => (s, FkPath::Newton),
            _ => match (model.fk_closest(&arm_points_m, &self.pose), self.config.on_no_assembly) {
                (Ok(s), _) => (s, FkPath::Closest),
                (Err(GeometryError::NoAssemblyMode { .. }), NoAssembly::LeastSquares) => {
                    let pose = least_squares_pose(model, &arm_points_m, &self.pose)
                        .map_err(|source| MepamEstimateError::Assembly { source })?;
                    let (_, slides_m) = model.arm_points_of_pose(&pose);
                    (FkSolution { pose, slides_m, vertices_b: model.vertices_b(&pose) }, FkPath::LeastSquares)
                }
                (Err(source), _) => return Err(MepamEstimateError::Assembly { source }),
            },
        };
        let arm_point_residual_m = arm_point_residual(model, &arm_points_m, &fk.pose).norm() / (ARMS as f64).sqrt();
        self.prediction_c = *lines_c;
        self.pose = fk.pose;
        Ok(MepamEstimate { lines_c: *lines_c, arm_points_m, fk, path, arm_point_residual_m, residual_px: 0.0 })
    }

    /// The arm points of the rods' lines, with the end-on and parallel-to-
    /// plane checks.
    fn arm_points(&self, lines_c: &[Line; ARMS]) -> Result<ArmPoints, MepamEstimateError> {
        let model = &self.config.model;
        let b_from_c = self.config.camera.b_from_c();
        let centre_b = self.config.camera.centre_b();
        let length_m = model.geometry.rod_length_m;
        let mut points = [Vector2::zeros(); ARMS];
        for (i, line_c) in lines_c.iter().enumerate() {
            let rod = i + 1;
            if !line_is_finite(line_c) {
                return Err(MepamEstimateError::RodEdges {
                    rod,
                    source: GeometryError::NotFinite { what: "rod line" },
                });
            }
            let line_b = line_c.transformed(&b_from_c);
            let a = model.arm_point_from_line(i, &line_b).map_err(|source| match source {
                GeometryError::LineParallelToPlane { n_dot_u } => {
                    MepamEstimateError::RodParallelToPlane { rod, n_dot_u }
                }
                source => MepamEstimateError::ArmPoint { rod, source },
            })?;
            // end-on check at the rod's start, middle and end (along the
            // observed line from its arm point)
            let arm = &model.geometry.arms[i];
            let start_b = arm.point_b(&a, 0.0);
            let u_b = line_b.u.normalize();
            let u_b = if u_b.dot(&arm.normal_b()) < 0.0 { -u_b } else { u_b };
            let angle = [0.0, 0.5 * length_m, length_m]
                .iter()
                .map(|s| view_angle_rad(&(start_b + u_b * *s), &u_b, &centre_b))
                .fold(f64::INFINITY, f64::min);
            if !(angle >= self.config.min_view_angle_rad) {
                return Err(MepamEstimateError::RodEndOn {
                    rod,
                    angle_deg: angle.to_degrees(),
                    min_deg: self.config.min_view_angle_rad.to_degrees(),
                });
            }
            points[i] = a;
        }
        Ok(points)
    }
}

/// Levenberg–Marquardt iterations of [`least_squares_pose`].
const LM_ITERATIONS: usize = 100;

/// `f(X)`: the vertices' in-plane coordinates minus the arm points, rows
/// `(x_1, z_1, x_2, z_2, x_3, z_3)` (the constraints of eqs. 5.29–5.30).
fn arm_point_residual(model: &Mepam, arm_points: &ArmPoints, pose: &Pose) -> Vector6<f64> {
    let (at_pose, _) = model.arm_points_of_pose(pose);
    Vector6::from_fn(|r, _| at_pose[r / 2][r % 2] - arm_points[r / 2][r % 2])
}

/// The pose whose vertices come closest to the arm points, `argmin |f(X)|²`
/// with `f` the in-plane constraints of eqs. 5.29–5.30 and `∂f/∂X = A`
/// (eq. 5.33): Levenberg–Marquardt from `guess`, so the result lies in the
/// assembly mode of `guess`. Equals the forward kinematics where an assembly
/// exists near `guess`; otherwise the least-squares compromise.
pub fn least_squares_pose(model: &Mepam, arm_points: &ArmPoints, guess: &Pose) -> Result<Pose, GeometryError> {
    if !guess.is_finite() {
        return Err(GeometryError::NotFinite { what: "guess pose" });
    }
    if !arm_points.iter().flat_map(|a| a.iter()).all(|v| v.is_finite()) {
        return Err(GeometryError::NotFinite { what: "arm points" });
    }
    let mut x = guess.to_vector();
    let mut f = arm_point_residual(model, arm_points, guess);
    let mut mu = 1e-6;
    for _ in 0..LM_ITERATIONS {
        let a = model.a_matrix(&Pose::from_vector(&x));
        let (jtj, jtf) = (a.transpose() * a, a.transpose() * f);
        let damped = jtj + Matrix6::from_diagonal(&jtj.diagonal().map(|d| mu * d.max(1e-12)));
        let Some(step) = damped.cholesky().map(|c| c.solve(&(-jtf))) else {
            mu *= 10.0;
            continue;
        };
        let candidate = x + step;
        let f_new = arm_point_residual(model, arm_points, &Pose::from_vector(&candidate));
        if f_new.norm_squared() < f.norm_squared() {
            (x, f, mu) = (candidate, f_new, (mu / 3.0).max(1e-12));
            if step.norm() <= 1e-14 * (1.0 + x.norm()) {
                break;
            }
        } else {
            mu *= 4.0;
            if mu > 1e12 {
                break;
            }
        }
    }
    let pose = Pose::from_vector(&x);
    if pose.is_finite() {
        Ok(pose)
    } else {
        Err(GeometryError::NotFinite { what: "least-squares pose" })
    }
}

/// Angle (rad, in `[0, π/2]`) between the direction `u` and the viewing ray
/// from `centre` to `p`; NaN when `p` is at the centre.
fn view_angle_rad(p: &Vector3<f64>, u: &Vector3<f64>, centre: &Vector3<f64>) -> f64 {
    let ray = p - centre;
    let c = (ray.dot(u) / (ray.norm() * u.norm())).abs().min(1.0);
    c.acos()
}

#[cfg(test)]
mod tests;
