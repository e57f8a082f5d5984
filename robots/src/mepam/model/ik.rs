//! Arm kinematics, inverse kinematics of the robot, leg lines and the arm
//! point of an observed leg line (thesis 5.3.1–5.3.2, 5.3.4).

use nalgebra::{Vector2, Vector3, Vector6};

use super::{ensure_finite, ArmGeometry, ArmPoints, ElbowBranch, Mepam, Pose, ARMS};
use kinematics::wrap_angle;
use kinematics::{GeometryError, Line};

/// A segment `(start, end)` in the base frame (m), for a renderer.
pub type Segment = (Vector3<f64>, Vector3<f64>);

/// Smallest `|y_iᵀ u|` of an observed leg line accepted by
/// [`Mepam::arm_point_from_line`]: leg lines are perpendicular to their
/// plane (`|y_iᵀ u| = 1`), a line within 0.06° of the plane is rejected.
pub const MIN_LINE_PLANE_COSINE: f64 = 1e-3;

/// Everything the inverse kinematics computes on the way to the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// `q = (θ_1a, θ_1b, θ_2a, θ_2b, θ_3a, θ_3b)` (rad), absolute link angles.
    pub q: Vector6<f64>,
    /// Slides `l_i` (m): `y_i` coordinate of `B_i` in frame `i` (eq. 5.6).
    pub slides_m: Vector3<f64>,
    /// Arm points `A_i = (x_i, z_i)` of `B_i` in plane `i` (m).
    pub arm_points_m: ArmPoints,
    /// Platform vertices `B_i` in the base frame (m, eq. 5.21).
    pub vertices_b: [Vector3<f64>; ARMS],
}

/// Arm forward kinematics (eqs. 5.4–5.5):
/// `A = (w_x + d1 cos θa + d2 cos θb, w_z + d1 sin θa + d2 sin θb)`.
pub fn arm_point(arm: &ArmGeometry, theta_a: f64, theta_b: f64) -> Vector2<f64> {
    arm.sun_m
        + arm.link_a_m * Vector2::new(theta_a.cos(), theta_a.sin())
        + arm.link_b_m * Vector2::new(theta_b.cos(), theta_b.sin())
}

/// Arm inverse kinematics (2R, law of cosines): with `p = A − w`,
/// `cos δ = (|p|² − d1² − d2²)/(2 d1 d2)`, `δ = θb − θa = ±acos` (branch),
/// `θa = wrap(atan2(p) − atan2(d2 sin δ, d1 + d2 cos δ))`, `θb = θa + δ`.
/// `arm_number` (1-based) only labels the error.
pub fn arm_ik(
    arm: &ArmGeometry,
    arm_number: usize,
    point: &Vector2<f64>,
    branch: ElbowBranch,
) -> Result<(f64, f64), GeometryError> {
    ensure_finite(point.iter(), "arm point")?;
    let (d1, d2) = (arm.link_a_m, arm.link_b_m);
    let p = point - arm.sun_m;
    let reach = p.norm();
    let cos_delta = (reach * reach - d1 * d1 - d2 * d2) / (2.0 * d1 * d2);
    if !(cos_delta.abs() <= 1.0) {
        let (min_m, max_m) = arm.reach_bounds_m();
        return Err(GeometryError::ArmOutOfReach { arm: arm_number, reach_m: reach, min_m, max_m });
    }
    let delta = branch.sign() * cos_delta.acos();
    let theta_a = wrap_angle(p.y.atan2(p.x) - (d2 * delta.sin()).atan2(d1 + d2 * delta.cos()));
    Ok((theta_a, theta_a + delta))
}

impl Mepam {
    /// Arm point of arm `arm` (0-based) at `(θ_ia, θ_ib)` (eqs. 5.4–5.5).
    pub fn arm_point(&self, arm: usize, theta_a: f64, theta_b: f64) -> Result<Vector2<f64>, GeometryError> {
        Ok(arm_point(self.arm(arm)?, theta_a, theta_b))
    }

    /// The three arm points of the joints `q` (eqs. 5.4–5.5).
    pub fn arm_points(&self, q: &Vector6<f64>) -> Result<ArmPoints, GeometryError> {
        ensure_finite(q.iter(), "joint angles q")?;
        let arms = &self.geometry.arms;
        Ok(std::array::from_fn(|i| arm_point(&arms[i], q[2 * i], q[2 * i + 1])))
    }

    /// Arm inverse kinematics of arm `arm` (0-based) in its elbow branch.
    pub fn arm_ik(&self, arm: usize, point: &Vector2<f64>) -> Result<(f64, f64), GeometryError> {
        arm_ik(self.arm(arm)?, arm + 1, point, self.elbows[arm])
    }

    /// Platform vertices in the base frame, `⁰B_i = R ᴱB_i + p` (eq. 5.21).
    pub fn vertices_b(&self, pose: &Pose) -> [Vector3<f64>; ARMS] {
        let r = pose.rotation();
        std::array::from_fn(|i| r * self.geometry.vertices_e_m[i] + pose.position_m)
    }

    /// Inverse kinematics (eqs. 5.21, 5.6, 5.4–5.5): vertices `B_i`, their
    /// frame-`i` coordinates `(x_i, l_i, z_i)`, the arm point `(x_i, z_i)`,
    /// the 2R arm inverse in each arm's elbow branch.
    pub fn ik_full(&self, pose: &Pose) -> Result<IkSolution, GeometryError> {
        if !pose.is_finite() {
            return Err(GeometryError::NotFinite { what: "pose" });
        }
        let vertices_b = self.vertices_b(pose);
        let mut q = Vector6::zeros();
        let mut slides_m = Vector3::zeros();
        let mut arm_points_m = [Vector2::zeros(); ARMS];
        for (i, arm) in self.geometry.arms.iter().enumerate() {
            let local = arm.to_plane(&vertices_b[i]);
            slides_m[i] = local.y;
            arm_points_m[i] = Vector2::new(local.x, local.z);
            let (ta, tb) = arm_ik(arm, i + 1, &arm_points_m[i], self.elbows[i])?;
            q[2 * i] = ta;
            q[2 * i + 1] = tb;
        }
        Ok(IkSolution { q, slides_m, arm_points_m, vertices_b })
    }

    /// Inverse kinematics: the joints `q` of a pose.
    pub fn ik(&self, pose: &Pose) -> Result<Vector6<f64>, GeometryError> {
        Ok(self.ik_full(pose)?.q)
    }

    /// Arm points and slides of a pose (no arm inverse: defined also where
    /// an arm cannot reach).
    pub fn arm_points_of_pose(&self, pose: &Pose) -> (ArmPoints, Vector3<f64>) {
        let v = self.vertices_b(pose);
        let mut slides = Vector3::zeros();
        let points = std::array::from_fn(|i| {
            let local = self.geometry.arms[i].to_plane(&v[i]);
            slides[i] = local.y;
            Vector2::new(local.x, local.z)
        });
        (points, slides)
    }

    /// `Err(SlideOffRod)` unless every slide is within `[0, rod_length_m]`.
    pub fn check_slides(&self, slides_m: &Vector3<f64>) -> Result<(), GeometryError> {
        let length_m = self.geometry.rod_length_m;
        for (i, &s) in slides_m.iter().enumerate() {
            if !(s >= 0.0 && s <= length_m) {
                return Err(GeometryError::SlideOffRod { leg: i + 1, slide_m: s, length_m });
            }
        }
        Ok(())
    }

    /// Leg lines in the base frame: leg `i` passes through the arm point
    /// `A_i` (on plane `i`) along `u = y_i` (towards the centre), `h = A_i × u`.
    pub fn leg_lines_b(&self, arm_points: &ArmPoints) -> [Line; ARMS] {
        std::array::from_fn(|i| {
            let arm = &self.geometry.arms[i];
            let u = arm.normal_b();
            Line { u, h: arm.point_b(&arm_points[i], 0.0).cross(&u) }
        })
    }

    /// Leg lines of a pose (through `B_i` along `y_i`).
    pub fn leg_lines_of_pose(&self, pose: &Pose) -> [Line; ARMS] {
        self.leg_lines_b(&self.arm_points_of_pose(pose).0)
    }

    /// Arm point of an observed leg line (base frame): its intersection with
    /// plane `i`, `y_iᵀ X = −r_i` (eq. 5.18), in `(x_i, z_i)` coordinates
    /// (eq. 5.17). The line's direction sign does not matter.
    pub fn arm_point_from_line(&self, arm: usize, line_b: &Line) -> Result<Vector2<f64>, GeometryError> {
        let a = self.arm(arm)?;
        ensure_finite(line_b.u.iter().chain(line_b.h.iter()), "leg line")?;
        let (n, d) = a.plane_b();
        let norm_u = line_b.u.norm();
        if !(norm_u > 1e-300) {
            return Err(GeometryError::ZeroDirection);
        }
        let unit = Line { u: line_b.u / norm_u, h: line_b.h / norm_u };
        let n_dot_u = n.dot(&unit.u);
        if !(n_dot_u.abs() >= MIN_LINE_PLANE_COSINE) {
            return Err(GeometryError::LineParallelToPlane { n_dot_u });
        }
        let local = a.to_plane(&unit.intersect_plane(&n, d)?);
        Ok(Vector2::new(local.x, local.z))
    }

    /// Arm points of the three observed leg lines (base frame).
    pub fn arm_points_from_lines(&self, lines_b: &[Line; ARMS]) -> Result<ArmPoints, GeometryError> {
        Ok([
            self.arm_point_from_line(0, &lines_b[0])?,
            self.arm_point_from_line(1, &lines_b[1])?,
            self.arm_point_from_line(2, &lines_b[2])?,
        ])
    }

    /// The rods as segments from `A_i` along `y_i`, `rod_length_m` long.
    pub fn rod_segments_b(&self, arm_points: &ArmPoints) -> [Segment; ARMS] {
        let g = &self.geometry;
        std::array::from_fn(|i| {
            let a = &g.arms[i];
            (a.point_b(&arm_points[i], 0.0), a.point_b(&arm_points[i], g.rod_length_m))
        })
    }

    /// The arm links of each arm as segments, `[sun → elbow, elbow → A_i]`,
    /// elbow `= w + d1 (cos θa, sin θa)` in plane `i`.
    pub fn arm_link_segments_b(&self, q: &Vector6<f64>) -> Result<[[Segment; 2]; ARMS], GeometryError> {
        ensure_finite(q.iter(), "joint angles q")?;
        Ok(std::array::from_fn(|i| {
            let a = &self.geometry.arms[i];
            let ta = q[2 * i];
            let elbow = a.sun_m + a.link_a_m * Vector2::new(ta.cos(), ta.sin());
            let end = arm_point(a, ta, q[2 * i + 1]);
            let (s, e, t) = (a.point_b(&a.sun_m, 0.0), a.point_b(&elbow, 0.0), a.point_b(&end, 0.0));
            [(s, e), (e, t)]
        }))
    }
}
