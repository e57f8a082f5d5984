//! The Gough–Stewart platform's model (6-UPS): six prismatic legs, each
//! from a base joint `A_i` (universal, fixed) to a platform joint
//! `B_i = p + R b_i` (spherical). The leg lengths `l_i = |B_i − A_i|` are
//! the actuated joints.
//!
//! - IK: closed form; `u_i = (B_i − A_i) / l_i`.
//! - `J_inv` (`q̇ = J_inv τ`, twist `τ = (v, ω)` of the point `o`): row `i`
//!   is `[u_iᵀ, ((B_i − o) × u_i)ᵀ]`; with `o` the camera centre the rows
//!   are the legs' Plücker lines `(u_i, (A_i − o) × u_i)`.
//! - FK: Newton on the six lengths from a previous pose (one assembly mode);
//!   refused, never guessed, when it does not converge.
//! - Type 2 singularities where `J_inv` loses rank: [`Gough::type2`] is its
//!   smallest singular value over its largest.

use kinematics::{GeometryError, Line};
use nalgebra::{Isometry3, Matrix6, Point3, UnitQuaternion, Vector3, Vector6};

/// Legs (and joints).
pub const LEGS: usize = 6;

/// The platform's pose: position `p` (m) and rotation `R`, written as six
/// numbers `(x, y, z, rx, ry, rz)` with `(rx, ry, rz)` the rotation vector
/// (axis × angle, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub p: Vector3<f64>,
    pub r: UnitQuaternion<f64>,
}

impl Pose {
    pub fn from_array(x: [f64; 6]) -> Self {
        Self { p: Vector3::new(x[0], x[1], x[2]), r: UnitQuaternion::new(Vector3::new(x[3], x[4], x[5])) }
    }

    pub fn to_array(&self) -> [f64; 6] {
        let w = rotation_vector(&self.r);
        [self.p.x, self.p.y, self.p.z, w.x, w.y, w.z]
    }

    /// The angle (rad) of `R Rᵈᵀ`, exact down to round-off (from the
    /// quaternion, `2 atan2(|v|, |w|)`: a rotation matrix's trace loses
    /// everything below ~1e-8 rad).
    pub fn orientation_error_rad(&self, desired: &Pose) -> f64 {
        let q = self.r * desired.r.inverse();
        2.0 * q.imag().norm().atan2(q.w.abs())
    }

    /// This pose moved by `δ = (δp, δθ)`: `p + δp`, `exp([δθ]×) R` (a rotation
    /// in base axes).
    pub fn moved(&self, d: &Vector6<f64>) -> Self {
        let (dp, dw) = (d.fixed_rows::<3>(0).into_owned(), d.fixed_rows::<3>(3).into_owned());
        Self { p: self.p + dp, r: UnitQuaternion::new(dw) * self.r }
    }
}

/// The rotation vector (axis × angle, the angle in `[0, π]`) of `q`, as
/// `2 atan2(|v|, w) v/|v|`: exact down to round-off near the identity,
/// where `acos` of `w` or of a matrix's trace loses everything below ~1e-8.
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (v, w) = (q.imag(), q.w);
    let (v, w) = if w < 0.0 { (-v, -w) } else { (v, w) };
    let n = v.norm();
    if n == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * n.atan2(w) / n)
}

/// The geometry: joints, stroke, the legs' radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoughGeometry {
    /// `A_i` (base frame).
    pub base_m: [Vector3<f64>; LEGS],
    /// `b_i` (platform frame).
    pub platform_m: [Vector3<f64>; LEGS],
    /// The legs' stroke `[l_min, l_max]`.
    pub stroke_m: [f64; 2],
    /// The observed cylinders' radius.
    pub leg_radius_m: f64,
}

impl GoughGeometry {
    /// Joints on two circles (radii in m, angles in degrees), in the plane `z = 0`.
    pub fn on_circles(base: (f64, [f64; LEGS]), platform: (f64, [f64; LEGS]), stroke_m: [f64; 2], r: f64) -> Self {
        let on =
            |radius: f64, deg: f64| Vector3::new(radius * deg.to_radians().cos(), radius * deg.to_radians().sin(), 0.0);
        Self {
            base_m: base.1.map(|a| on(base.0, a)),
            platform_m: platform.1.map(|a| on(platform.0, a)),
            stroke_m,
            leg_radius_m: r,
        }
    }
}

/// The model: the geometry and the pose that names its assembly mode (the
/// forward kinematics of [`Gough::fk`] starts from it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gough {
    pub geometry: GoughGeometry,
    pub home: Pose,
}

/// The leg lengths and directions of a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Legs {
    pub lengths_m: Vector6<f64>,
    pub u: [Vector3<f64>; LEGS],
    /// `B_i` (base frame).
    pub platform_b: [Vector3<f64>; LEGS],
}

/// The words of a leg outside its stroke, by leg.
const OUT_OF_STROKE: [&str; LEGS] = [
    "leg 1's length (m), outside its stroke",
    "leg 2's length (m), outside its stroke",
    "leg 3's length (m), outside its stroke",
    "leg 4's length (m), outside its stroke",
    "leg 5's length (m), outside its stroke",
    "leg 6's length (m), outside its stroke",
];

/// Newton's budget and tolerance on the leg lengths (m).
const NEWTON_ITERATIONS: usize = 30;
const NEWTON_TOL_M: f64 = 1e-13;
/// The largest step (m or rad) Newton takes at once.
const NEWTON_MAX_STEP: f64 = 0.05;

impl Gough {
    /// `B_i` of a pose, base frame.
    pub fn platform_joints_b(&self, pose: &Pose) -> [Vector3<f64>; LEGS] {
        self.geometry.platform_m.map(|b| pose.p + pose.r * b)
    }

    /// Inverse kinematics: the legs at `pose` (closed form). Errors on a
    /// zero-length leg.
    pub fn ik(&self, pose: &Pose) -> Result<Legs, GeometryError> {
        let platform_b = self.platform_joints_b(pose);
        let mut lengths_m = Vector6::zeros();
        let mut u = [Vector3::zeros(); LEGS];
        for i in 0..LEGS {
            let d = platform_b[i] - self.geometry.base_m[i];
            lengths_m[i] = d.norm();
            if !(lengths_m[i] > 0.0) {
                return Err(GeometryError::ZeroDirection);
            }
            u[i] = d / lengths_m[i];
        }
        Ok(Legs { lengths_m, u, platform_b })
    }

    /// The first leg (0-based) outside the stroke, with its length.
    pub fn out_of_stroke(&self, q: &Vector6<f64>) -> Option<(usize, f64)> {
        let [lo, hi] = self.geometry.stroke_m;
        (0..LEGS).find(|&i| !(q[i] >= lo && q[i] <= hi)).map(|i| (i, q[i]))
    }

    /// The leg lengths at `pose`, refused where a leg leaves the stroke.
    pub fn joints_in_stroke(&self, pose: &Pose) -> Result<Vector6<f64>, GeometryError> {
        let q = self.ik(pose)?.lengths_m;
        self.check_stroke(&q)?;
        Ok(q)
    }

    /// An error naming the first leg outside the stroke.
    pub fn check_stroke(&self, q: &Vector6<f64>) -> Result<(), GeometryError> {
        match self.out_of_stroke(q) {
            Some((i, l)) => Err(GeometryError::Invalid { what: OUT_OF_STROKE[i], value: l }),
            None => Ok(()),
        }
    }

    /// `J_inv` at `pose` for the twist of the point `o` (base axes): row `i`
    /// is `[u_iᵀ, ((B_i − o) × u_i)ᵀ]`.
    pub fn inverse_jacobian(&self, pose: &Pose, o: &Vector3<f64>) -> Result<Matrix6<f64>, GeometryError> {
        let legs = self.ik(pose)?;
        let mut j = Matrix6::zeros();
        for i in 0..LEGS {
            let m = (legs.platform_b[i] - o).cross(&legs.u[i]);
            for k in 0..3 {
                j[(i, k)] = legs.u[i][k];
                j[(i, 3 + k)] = m[k];
            }
        }
        Ok(j)
    }

    /// The Type 2 measure at `pose`: `σ_min / σ_max` of `J_inv` (twist at
    /// the platform centre, moments scaled by the platform radius so both
    /// halves are lengths); 0 on a singularity.
    pub fn type2(&self, pose: &Pose) -> Result<f64, GeometryError> {
        let mut j = self.inverse_jacobian(pose, &pose.p)?;
        let scale = self.geometry.platform_m.iter().map(|b| b.norm()).fold(0.0, f64::max).max(1e-9);
        for i in 0..LEGS {
            for k in 3..6 {
                j[(i, k)] /= scale;
            }
        }
        let s = j.singular_values();
        Ok(s.min() / s.max())
    }

    /// Forward kinematics: the pose with leg lengths `q`, by Newton from
    /// `from` (so in its assembly mode). Errors when Newton does not bring
    /// every leg within 1e-13 m in its budget.
    pub fn fk_from(&self, q: &Vector6<f64>, from: &Pose) -> Result<Pose, GeometryError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(GeometryError::NotFinite { what: "the leg lengths" });
        }
        let mut pose = *from;
        for _ in 0..NEWTON_ITERATIONS {
            let f = self.ik(&pose)?.lengths_m - q;
            if f.amax() <= NEWTON_TOL_M {
                return Ok(pose);
            }
            let j = self.inverse_jacobian(&pose, &pose.p)?;
            let mut step = j.lu().solve(&(-f)).ok_or(GeometryError::Singular { what: "J_inv", value: 0.0 })?;
            let largest = step.amax();
            if !largest.is_finite() {
                return Err(GeometryError::NotFinite { what: "the forward kinematics' Newton step" });
            }
            if largest > NEWTON_MAX_STEP {
                step *= NEWTON_MAX_STEP / largest;
            }
            pose = pose.moved(&step);
        }
        let f = (self.ik(&pose)?.lengths_m - q).amax();
        Err(GeometryError::Invalid { what: "the forward kinematics' leg-length residual after Newton (m)", value: f })
    }

    /// Forward kinematics in the model's assembly mode (Newton from its home).
    pub fn fk(&self, q: &Vector6<f64>) -> Result<Pose, GeometryError> {
        self.fk_from(q, &self.home)
    }

    /// The legs' lines at `pose`, each directed from `A_i` to `B_i`, in the
    /// frame `to_from_b` maps base coordinates to.
    pub fn leg_lines(&self, pose: &Pose, to_from_b: &Isometry3<f64>) -> Result<[Line; LEGS], GeometryError> {
        let legs = self.ik(pose)?;
        let mut out = [Line { u: Vector3::z(), h: Vector3::zeros() }; LEGS];
        for (i, line) in out.iter_mut().enumerate() {
            *line = Line::from_point_direction(&self.geometry.base_m[i], &legs.u[i])?.transformed(to_from_b);
        }
        Ok(out)
    }

    /// `A_i` in the frame `to_from_b` maps to.
    pub fn base_joints_in(&self, to_from_b: &Isometry3<f64>) -> [Vector3<f64>; LEGS] {
        self.geometry.base_m.map(|a| to_from_b.transform_point(&Point3::from(a)).coords)
    }
}

#[cfg(test)]
#[path = "tests_model.rs"]
pub(crate) mod tests;
