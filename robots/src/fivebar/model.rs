//! The planar five-bar mechanism (thesis chapter 4).
//!
//! Base frame: the mechanism moves in the plane `z = 0`; actuated joints at
//! `A_i`, elbows `B_i = A_i + l1_i v_i` with `v_i = (cos q_i, sin q_i)`, end
//! effector `C = B_i + l2_i u_i` (eq. 4.1). The observed legs are the distal
//! links `B_i C`, directed from the passive elbow towards the end effector.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use kinematics::{wrap_angle, GeometryError, Line};

/// The five-bar's joints and observed legs (its two distal links).
pub const LEGS: usize = 2;

/// Sign of the square root in the inverse kinematics (eq. 4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RootSign {
    Plus,
    Minus,
}

impl RootSign {
    fn value(self) -> f64 {
        match self {
            Self::Plus => 1.0,
            Self::Minus => -1.0,
        }
    }
}

/// Working mode: which IK root each leg uses. The thesis runs use
/// `(Plus, Minus)`: elbows up and out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WorkingMode(pub [RootSign; 2]);

impl WorkingMode {
    pub const THESIS: Self = Self([RootSign::Plus, RootSign::Minus]);
}

/// Assembly mode: on which side of the directed line `B1 → B2` the end
/// effector lies. `Below` means `(B2 − B1) × (C − B1) < 0` (C below `B1B2`
/// when `B1` is on the left), the mode of the thesis runs.
pub use scenario::Assembly as AssemblyMode;

/// Geometric parameters. Per-leg values, so that a plant can carry a
/// calibration error on one leg only. Thesis 4.3 values by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveBarGeometry {
    /// Actuated joint positions `A_i` in the base plane (m).
    pub base_m: [Vector2<f64>; 2],
    /// Proximal link lengths `l1_i = |A_i B_i|` (m).
    pub proximal_m: [f64; 2],
    /// Distal link lengths `l2_i = |B_i C|` (m).
    pub distal_m: [f64; 2],
    /// Radius of the observed distal legs (m).
    pub leg_radius_m: f64,
}

impl FiveBarGeometry {
    /// Thesis 4.3: `d = 0.275`, `l1 = 0.30`, `l2 = 0.35` m; leg radius 0.01 m.
    pub fn thesis() -> Self {
        Self {
            base_m: [Vector2::new(-0.275, 0.0), Vector2::new(0.275, 0.0)],
            proximal_m: [0.30, 0.30],
            distal_m: [0.35, 0.35],
            leg_radius_m: 0.01,
        }
    }
}

impl Default for FiveBarGeometry {
    fn default() -> Self {
        Self::thesis()
    }
}

/// Values that vanish at the singularities (thesis 4.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularities {
    /// `b_ii` (eq. 4.6): zero when leg `i` is stretched or folded (Type 1).
    pub type1: [f64; 2],
    /// `det A`: zero when `B1`, `B2`, `C` are aligned (Type 2 of the real robot).
    pub type2: f64,
    /// `sin(q1 − q2)`: zero when the proximal links are parallel, the Type 2
    /// singularity of the leg-direction controller's hidden robot (4.2.1).
    pub hidden_type2: f64,
}

/// The five-bar model: geometry plus the modes it is operated in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveBar {
    pub geometry: FiveBarGeometry,
    pub working_mode: WorkingMode,
    pub assembly_mode: AssemblyMode,
}

/// Embed a base-plane point in 3-D (`z = 0`).
pub fn to_3d(p: &Vector2<f64>) -> Vector3<f64> {
    Vector3::new(p.x, p.y, 0.0)
}

impl FiveBar {
    /// The thesis robot in the thesis's working and assembly modes.
    pub fn thesis() -> Self {
        Self {
            geometry: FiveBarGeometry::thesis(),
            working_mode: WorkingMode::THESIS,
            assembly_mode: AssemblyMode::Below,
        }
    }

    /// Inverse kinematics of one leg (eq. 4.5), generalised to a base point
    /// off the x axis: `a = 2 l1 (δx − x)`, `b = −2 (y − δy) l1`,
    /// `c = (x − δx)² + (y − δy)² + l1² − l2²`,
    /// `q = 2 atan((−b ± sqrt(b² − c² + a²)) / (c − a))` (atan2 form).
    pub fn ik_leg(&self, leg: usize, c: &Vector2<f64>, sign: RootSign) -> Result<f64, GeometryError> {
        let g = &self.geometry;
        let (l1, l2) = (g.proximal_m[leg], g.distal_m[leg]);
        let (dx, dy) = (c.x - g.base_m[leg].x, c.y - g.base_m[leg].y);
        let a = -2.0 * l1 * dx;
        let b = -2.0 * dy * l1;
        let cc = dx * dx + dy * dy + l1 * l1 - l2 * l2;
        let disc = b * b - cc * cc + a * a;
        if !(disc >= 0.0) {
            return Err(GeometryError::Unreachable { x: c.x, y: c.y, leg: leg + 1, discriminant: disc });
        }
        let q = 2.0 * (-b + sign.value() * disc.sqrt()).atan2(cc - a);
        Ok(wrap_angle(q))
    }

    /// Inverse kinematics in the model's working mode.
    pub fn ik(&self, c: &Vector2<f64>) -> Result<Vector2<f64>, GeometryError> {
        let wm = self.working_mode.0;
        Ok(Vector2::new(self.ik_leg(0, c, wm[0])?, self.ik_leg(1, c, wm[1])?))
    }

    /// Elbow points `B_i = A_i + l1_i (cos q_i, sin q_i)`.
    pub fn elbows(&self, q: &Vector2<f64>) -> [Vector2<f64>; 2] {
        let g = &self.geometry;
        std::array::from_fn(|i| g.base_m[i] + g.proximal_m[i] * Vector2::new(q[i].cos(), q[i].sin()))
    }

    /// Both forward-kinematics solutions, `[Below, Above]`: the intersections
    /// of the circles of radius `l2_i` around `B_i`.
    pub fn fk_both(&self, q: &Vector2<f64>) -> Result<[Vector2<f64>; 2], GeometryError> {
        let [b1, b2] = self.elbows(q);
        let (r1, r2) = (self.geometry.distal_m[0], self.geometry.distal_m[1]);
        let d_vec = b2 - b1;
        let d = d_vec.norm();
        let not_assemblable = || GeometryError::NotAssemblable { q1: q[0], q2: q[1], distance_m: d };
        if !(d > 1e-12) || d > r1 + r2 || d < (r1 - r2).abs() {
            return Err(not_assemblable());
        }
        let along = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
        let off_sq = r1 * r1 - along * along;
        if !(off_sq >= 0.0) {
            return Err(not_assemblable());
        }
        let e = d_vec / d;
        let perp = Vector2::new(-e.y, e.x); // left of B1 → B2
        let mid = b1 + along * e;
        let off = off_sq.sqrt();
        Ok([mid - off * perp, mid + off * perp])
    }

    /// Forward kinematics in the model's assembly mode.
    pub fn fk(&self, q: &Vector2<f64>) -> Result<Vector2<f64>, GeometryError> {
        self.fk_mode(q, self.assembly_mode)
    }

    /// Forward kinematics in a given assembly mode.
    pub fn fk_mode(&self, q: &Vector2<f64>, mode: AssemblyMode) -> Result<Vector2<f64>, GeometryError> {
        let [below, above] = self.fk_both(q)?;
        Ok(match mode {
            AssemblyMode::Below => below,
            AssemblyMode::Above => above,
        })
    }

    /// The assembly mode of a configuration.
    pub fn assembly_mode_of(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> AssemblyMode {
        let [b1, b2] = self.elbows(q);
        let d = b2 - b1;
        let w = c - b1;
        if d.x * w.y - d.y * w.x < 0.0 {
            AssemblyMode::Below
        } else {
            AssemblyMode::Above
        }
    }

    /// Rows `a_i = 2 (x − δx_i − l1 cos q_i, y − δy_i − l1 sin q_i)` of `A`
    /// (eq. 4.6), i.e. `a_i = 2 (C − B_i)`.
    pub fn a_matrix(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> Matrix2<f64> {
        let [b1, b2] = self.elbows(q);
        let (r1, r2) = (2.0 * (c - b1), 2.0 * (c - b2));
        Matrix2::new(r1.x, r1.y, r2.x, r2.y)
    }

    /// Diagonal of `B`: `b_ii = 2 l1 (sin q_i (x − δx_i) − (y − δy_i) cos q_i)` (eq. 4.6).
    pub fn b_diagonal(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> Vector2<f64> {
        let g = &self.geometry;
        Vector2::from_fn(|i, _| {
            let (dx, dy) = (c.x - g.base_m[i].x, c.y - g.base_m[i].y);
            2.0 * g.proximal_m[i] * (q[i].sin() * dx - dy * q[i].cos())
        })
    }

    /// `J⁺ = −B⁻¹ A` (eq. 4.10): `q̇ = J⁺ τ` with `τ = (ẋ, ẏ)` in the base frame.
    pub fn inverse_jacobian(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> Result<Matrix2<f64>, GeometryError> {
        let a = self.a_matrix(q, c);
        let b = self.b_diagonal(q, c);
        let scale = 2.0 * self.geometry.proximal_m[0] * self.geometry.distal_m[0];
        for (i, bi) in b.iter().enumerate() {
            if !(bi.abs() > 1e-9 * scale) {
                let what = if i == 0 { "b_11 (leg 1 stretched or folded)" } else { "b_22 (leg 2 stretched or folded)" };
                return Err(GeometryError::Singular { what, value: *bi });
            }
        }
        Ok(Matrix2::new(-a[(0, 0)] / b[0], -a[(0, 1)] / b[0], -a[(1, 0)] / b[1], -a[(1, 1)] / b[1]))
    }

    /// The singularity measures at a configuration (thesis 4.2).
    pub fn singularities(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> Singularities {
        let b = self.b_diagonal(q, c);
        Singularities {
            type1: [b[0], b[1]],
            type2: self.a_matrix(q, c).determinant(),
            hidden_type2: (q[0] - q[1]).sin(),
        }
    }

    /// The distal leg lines `B_i → C` in the base frame (3-D, `z = 0`).
    pub fn distal_lines_b(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> Result<[Line; 2], GeometryError> {
        let [b1, b2] = self.elbows(q);
        let c3 = to_3d(c);
        Ok([Line::through_points(&to_3d(&b1), &c3)?, Line::through_points(&to_3d(&b2), &c3)?])
    }

    /// The four links as segments `(start, end)` in the base frame:
    /// `[A1B1, A2B2, B1C, B2C]` (what a renderer draws).
    pub fn link_segments_b(&self, q: &Vector2<f64>, c: &Vector2<f64>) -> [(Vector3<f64>, Vector3<f64>); 4] {
        let [b1, b2] = self.elbows(q);
        let a = self.geometry.base_m;
        [(to_3d(&a[0]), to_3d(&b1)), (to_3d(&a[1]), to_3d(&b2)), (to_3d(&b1), to_3d(c)), (to_3d(&b2), to_3d(c))]
    }

    /// Interaction matrices of the leg directions in the base frame
    /// (thesis eq. 4.14): `M_uiᵀ = (I + l1 v_i⊥ a_i / b_ii) / l2`,
    /// `v_i⊥ = (−sin q_i, cos q_i, 0)`, `a_i` padded with a zero `z` entry, so
    /// that `u̇_i = M_uiᵀ τ` with `τ = (ẋ, ẏ, ż)`.
    pub fn direction_interaction_b(
        &self,
        q: &Vector2<f64>,
        c: &Vector2<f64>,
    ) -> Result<[Matrix3<f64>; 2], GeometryError> {
        let a = self.a_matrix(q, c);
        let b = self.b_diagonal(q, c);
        let g = &self.geometry;
        let mut out = [Matrix3::zeros(); 2];
        for (i, m) in out.iter_mut().enumerate() {
            if !(b[i].abs() > 1e-12) {
                return Err(GeometryError::Singular { what: "b_ii in eq. 4.14", value: b[i] });
            }
            let v_perp = Vector3::new(-q[i].sin(), q[i].cos(), 0.0);
            let a_row = Vector3::new(a[(i, 0)], a[(i, 1)], 0.0);
            *m = (Matrix3::identity() + (g.proximal_m[i] / b[i]) * v_perp * a_row.transpose()) / g.distal_m[i];
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
