//! Forward kinematics from the three arm points: the 3-PPPS problem of
//! thesis 5.3.1 (eqs. 5.6–5.16).
//!
//! Unknowns: the slides `l_i`. With `P_i` the arm point of leg `i` in the base
//! frame and `B_i = P_i + l_i y_i`, the constraints (eq. 5.9, corrected) are
//! `f_ij = |B_i − B_j|² − d_ij² = l_i² + l_j² − 2 c l_i l_j + 2 p l_i − 2 q l_j + s = 0`
//! for the pairs `(1,2), (2,3), (3,1)`, with `c = y_iᵀy_j`, `Δ = P_i − P_j`,
//! `p = Δᵀy_i`, `q = Δᵀy_j`, `s = |Δ|² − d_ij²` (eqs. 5.10–5.12).
//!
//! # All solutions (dialytic elimination, eq. 5.13)
//! `f_23` and `f_31` are monic quadratics in `l_3`; their resultant
//! `R(l_1, l_2)` is monic of degree 4 in `l_2`. `f_12` is a monic quadratic in
//! `l_2`, so `R ≡ r_0(l_1) + r_1(l_1) l_2 (mod f_12)` and
//! `P(l_1) = Res_{l_2}(f_12, R) = r_0² − β r_0 r_1 + γ r_1²` (with
//! `f_12 = l_2² + β l_2 + γ`). Bézout allows degree 8, but because every leg
//! is horizontal (`y_iᵀ z = 0`) the coefficients of `l_1^5 … l_1^8` cancel
//! identically: `P` has degree 4, as the thesis's eq. 5.13 says (its powers
//! are misprinted). Round-off leaves them at ~1e-14 of the largest
//! coefficient; they are dropped below 1e-11.
//!
//! **Completeness:** at every real solution `P(l_1) = 0`, because a resultant
//! vanishes wherever its polynomials have a common root. All roots of `P` are
//! the eigenvalues of its companion matrix (balanced, real Schur form); each
//! real one (and each nearly real one) is expanded into the 2 × 2 roots
//! `(l_2, l_3)` of `f_12 = 0` and `f_31 = 0`, which include the true pair,
//! and Newton on the three constraints polishes every candidate; a candidate
//! is kept only if its residual is at round-off level, duplicates are merged.
//! Nothing real is lost except where two solutions merge (a parallel
//! singularity, `det ∂f/∂l = 0`), where they are reported once. The tests
//! check this against an independent closed form and against Newton started
//! from many random slide triples.
//!
//! **How many:** the arm points fix the vertex heights `h_i = A_iz`, so the
//! platform's horizontal projection is one triangle (sides
//! `sqrt(d_ij² − (h_i − h_j)²)`) or its mirror image, and each can be placed
//! on the three vertical planes in at most two ways (a turn about `z`):
//! at most 4 real modes. In the workspace there are always exactly 2 with
//! the platform normal up, the true one and its *partner* turned about the
//! vertical (same `z`, `φ2`, `φ3`, another `φ1`, typically 0.3–2 rad away,
//! closer near a parallel singularity), plus 0 or 2 upside down.
//!
//! # Mirror images
//! A slide triple fixes the labelled points `B_1, B_2, B_3`, and exactly one
//! *proper* rigid motion maps `ᴱB_i` to `B_i` (eqs. 5.14–5.16 build the
//! right-handed frame `i, j, k = i × j` from the labelled points, for the
//! platform and for its model alike). So every real slide triple is a proper
//! pose, never a reflection, and none is discarded. The solutions from the
//! mirror-image projection are those whose vertices run the other way round
//! seen from above (`B_1 → B_2 → B_3` clockwise instead of anticlockwise):
//! they are the platform turned upside down (normal `k = R ẑ_E` with
//! `k_z < 0`), a real solution of the equations that the robot's universal
//! joints cannot reach (it would pass through the vertical-platform
//! singularity). They are returned and flagged by [`FkSolution::normal_up`];
//! [`Mepam::fk_closest`] never picks them from an upright previous pose, and
//! a start-up estimator should keep `normal_up()` solutions only.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{ensure_finite, ArmPoints, Mepam, Pose, ARMS};
use kinematics::poly::{resultant_monic_quadratics, BiPoly, Poly};
use kinematics::GeometryError;

/// One assembly mode: a slide triple and the pose it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    pub pose: Pose,
    /// Slides `l_i` (m).
    pub slides_m: Vector3<f64>,
    /// Platform vertices `B_i` in the base frame (m).
    pub vertices_b: [Vector3<f64>; ARMS],
}

impl FkSolution {
    /// Platform normal `R ẑ_E` in the base frame.
    pub fn normal_b(&self) -> Vector3<f64> {
        self.pose.rotation() * Vector3::z()
    }

    /// Whether the platform normal points up (`z` component > 0).
    pub fn normal_up(&self) -> bool {
        self.normal_b().z > 0.0
    }
}

/// Pairs of the constraints, in the thesis's order `j = i + 1 (mod 3)`.
const PAIRS: [(usize, usize); ARMS] = [(0, 1), (1, 2), (2, 0)];
/// Newton iterations (quadratic convergence needs < 10 from a good start).
const NEWTON_ITERATIONS: usize = 40;
/// Accepted residual of the scaled constraints (`f / L²`).
const RESIDUAL_TOL: f64 = 1e-12;
/// Slide triples closer than this (scaled) are the same solution.
const SAME_SOLUTION_TOL: f64 = 1e-7;

/// `f = l_i² + l_j² − 2 c l_i l_j + 2 p l_i − 2 q l_j + s` (scaled units).
#[derive(Debug, Clone, Copy)]
struct PairCoef {
    c: f64,
    p: f64,
    q: f64,
    s: f64,
}

/// The three constraints in units of `scale_m` (coefficients near 1).
struct SlideSystem {
    scale_m: f64,
    coef: [PairCoef; ARMS],
}

impl SlideSystem {
    fn new(model: &Mepam, arm_points: &ArmPoints) -> Result<Self, GeometryError> {
        ensure_finite(arm_points.iter().flat_map(|p| p.iter()), "arm points")?;
        let g = &model.geometry;
        let scale_m = g.arms.iter().map(|a| a.plane_radius_m).sum::<f64>() / 3.0;
        if !(scale_m > 0.0) {
            return Err(GeometryError::Invalid { what: "plane radius", value: scale_m });
        }
        let pts: [Vector3<f64>; ARMS] = std::array::from_fn(|i| g.arms[i].point_b(&arm_points[i], 0.0) / scale_m);
        let dirs: [Vector3<f64>; ARMS] = std::array::from_fn(|i| g.arms[i].normal_b());
        let sides = g.sides_m();
        let coef = std::array::from_fn(|k| {
            let (i, j) = PAIRS[k];
            let delta = pts[i] - pts[j];
            let d = sides[k] / scale_m;
            PairCoef {
                c: dirs[i].dot(&dirs[j]),
                p: delta.dot(&dirs[i]),
                q: delta.dot(&dirs[j]),
                s: delta.norm_squared() - d * d,
            }
        });
        Ok(Self { scale_m, coef })
    }

    fn residual(&self, l: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|k, _| {
            let (i, j) = PAIRS[k];
            let f = &self.coef[k];
            l[i] * l[i] + l[j] * l[j] - 2.0 * f.c * l[i] * l[j] + 2.0 * f.p * l[i] - 2.0 * f.q * l[j] + f.s
        })
    }

    fn jacobian(&self, l: &Vector3<f64>) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        for (k, &(i, j)) in PAIRS.iter().enumerate() {
            let f = &self.coef[k];
            m[(k, i)] = 2.0 * (l[i] - f.c * l[j] + f.p);
            m[(k, j)] = 2.0 * (l[j] - f.c * l[i] - f.q);
        }
        m
    }

    /// Newton from `l` (scaled); `(l, max |f|)` after the iterations.
    fn newton(&self, mut l: Vector3<f64>) -> (Vector3<f64>, f64) {
        for _ in 0..NEWTON_ITERATIONS {
            let f = self.residual(&l);
            let Some(step) = self.jacobian(&l).lu().solve(&f) else {
                break;
            };
            if !step.iter().all(|v| v.is_finite()) {
                break;
            }
            l -= step;
            if step.norm() <= 1e-15 * (1.0 + l.norm()) {
                break;
            }
        }
        let r = self.residual(&l).amax();
        (l, if r.is_finite() { r } else { f64::INFINITY })
    }

    /// The elimination polynomial `P(l_1)` (module docs), ascending coefficients.
    fn elimination_polynomial(&self) -> Poly {
        let [f12, f23, f31] = self.coef;
        let k = |v: f64| Poly::new(&[v]);
        // f_23 in l_3, coefficients in l_2 (the "y" of BiPoly)
        let b1 = BiPoly::in_y(&[k(-2.0 * f23.q), k(-2.0 * f23.c)]);
        let c1 = BiPoly::in_y(&[k(f23.s), k(2.0 * f23.p), k(1.0)]);
        // f_31 in l_3, coefficients in l_1 (the "x")
        let b2 = BiPoly::in_y(&[Poly::new(&[2.0 * f31.p, -2.0 * f31.c])]);
        let c2 = BiPoly::in_y(&[Poly::new(&[f31.s, -2.0 * f31.q, 1.0])]);
        let r = resultant_monic_quadratics(&b1, &c1, &b2, &c2);
        let (beta, gamma) = Self::f12_in_l2(&f12);
        let (r0, r1) = r.rem_monic_quadratic(&beta, &gamma);
        r0.times(&r0).minus(&beta.times(&r0).times(&r1)).plus(&gamma.times(&r1).times(&r1))
    }

    /// `f_12 = l_2² + β(l_1) l_2 + γ(l_1)`.
    fn f12_in_l2(f: &PairCoef) -> (Poly, Poly) {
        (Poly::new(&[-2.0 * f.q, -2.0 * f.c]), Poly::new(&[f.s, 2.0 * f.p, 1.0]))
    }

    /// Every real solution (scaled slides), sorted by `l_1`.
    fn all_solutions(&self) -> Result<Vec<Vector3<f64>>, GeometryError> {
        let roots = kinematics::poly::real_root_candidates(&self.elimination_polynomial().0, 1e-4)?;
        let (beta, gamma) = Self::f12_in_l2(&self.coef[0]);
        let f31 = self.coef[2];
        let mut out: Vec<Vector3<f64>> = Vec::new();
        for &l1 in roots.iter().filter(|r| r.abs() < 1e6) {
            let l2s = monic_quadratic_roots(beta.eval(l1), gamma.eval(l1));
            let l3s = monic_quadratic_roots(2.0 * f31.p - 2.0 * f31.c * l1, l1 * l1 - 2.0 * f31.q * l1 + f31.s);
            for &l2 in &l2s {
                for &l3 in &l3s {
                    let (l, r) = self.newton(Vector3::new(l1, l2, l3));
                    if r <= RESIDUAL_TOL && !out.iter().any(|o| (o - l).amax() <= SAME_SOLUTION_TOL * (1.0 + l.amax()))
                    {
                        out.push(l);
                    }
                }
            }
        }
        out.sort_by(|a, b| a[0].total_cmp(&b[0]));
        Ok(out)
    }
}

/// Roots of `t² + b t + c`; the double root `−b/2` when the discriminant is
/// negative (a nearly real pair, for Newton to settle).
fn monic_quadratic_roots(b: f64, c: f64) -> [f64; 2] {
    let disc = (b * b - 4.0 * c).max(0.0).sqrt();
    // numerically stable pair
    let q = -0.5 * (b + b.signum() * disc);
    if q == 0.0 {
        [0.0, 0.0]
    } else {
        [q, c / q]
    }
}

/// Right-handed frame `[i, j, k]` of three labelled points (eqs. 5.14–5.16).
fn triangle_frame(p: &[Vector3<f64>; ARMS]) -> Result<Matrix3<f64>, GeometryError> {
    let e1 = p[1] - p[0];
    let n1 = e1.norm();
    let i = e1 / n1;
    let w = (p[2] - p[0]) - i * i.dot(&(p[2] - p[0]));
    let nw = w.norm();
    if !(n1 > 1e-12 && nw > 1e-9 * n1) {
        return Err(GeometryError::Singular { what: "platform vertices (collinear)", value: nw });
    }
    let j = w / nw;
    Ok(Matrix3::from_columns(&[i, j, i.cross(&j)]))
}

impl Mepam {
    /// The pose that puts platform vertex `i` at `vertices_b[i]`: with the
    /// frames `Q = [i, j, k]` of eqs. 5.14–5.16 of the observed and of the
    /// model vertices, `R = Q_B Q_Eᵀ`, `p = mean(B_i − R ᴱB_i)`. Exact when the
    /// vertices are congruent to the model's; angles on the branch nearest
    /// `reference` if given, the canonical branch otherwise.
    pub fn pose_from_vertices(
        &self,
        vertices_b: &[Vector3<f64>; ARMS],
        reference: Option<&Pose>,
    ) -> Result<Pose, GeometryError> {
        ensure_finite(vertices_b.iter().flat_map(|v| v.iter()), "vertices")?;
        let e = &self.geometry.vertices_e_m;
        let r = triangle_frame(vertices_b)? * triangle_frame(e)?.transpose();
        let rot = Rotation3::from_matrix_unchecked(r);
        let p = (0..ARMS).map(|i| vertices_b[i] - r * e[i]).sum::<Vector3<f64>>() / 3.0;
        Ok(match reference {
            Some(reference) => Pose::from_rotation_near(p, &rot, reference),
            None => Pose::from_rotation(p, &rot),
        })
    }

    fn solution_of(
        &self,
        sys: &SlideSystem,
        arm_points: &ArmPoints,
        l_scaled: &Vector3<f64>,
        reference: Option<&Pose>,
    ) -> Result<FkSolution, GeometryError> {
        let slides_m = l_scaled * sys.scale_m;
        let arms = &self.geometry.arms;
        let vertices_b = std::array::from_fn(|i| arms[i].point_b(&arm_points[i], slides_m[i]));
        Ok(FkSolution { pose: self.pose_from_vertices(&vertices_b, reference)?, slides_m, vertices_b })
    }

    /// All real assembly modes for the arm points (module docs: elimination to
    /// `P(l_1)`, companion-matrix roots, back-substitution, Newton polishing),
    /// sorted by `l_1`. Empty when the platform cannot be assembled. Start-up
    /// and reference path (allocates; ~25 µs in release on the build host).
    pub fn fk_all(&self, arm_points: &ArmPoints) -> Result<Vec<FkSolution>, GeometryError> {
        let sys = SlideSystem::new(self, arm_points)?;
        sys.all_solutions()?.iter().map(|l| self.solution_of(&sys, arm_points, l, None)).collect()
    }

    /// Fast path: Newton on the three constraints from the slides of `guess`
    /// (the previous estimate); the pose's angles on the branch nearest
    /// `guess`. Converges to the assembly mode of `guess` when the motion
    /// since is small compared with the distance to the partner mode; no
    /// allocation (~1 µs).
    pub fn fk_newton(&self, arm_points: &ArmPoints, guess: &Pose) -> Result<FkSolution, GeometryError> {
        if !guess.is_finite() {
            return Err(GeometryError::NotFinite { what: "guess pose" });
        }
        let sys = SlideSystem::new(self, arm_points)?;
        let (_, slides) = self.arm_points_of_pose(guess);
        let (l, r) = sys.newton(slides / sys.scale_m);
        if !(r <= RESIDUAL_TOL) {
            return Err(GeometryError::NewtonDiverged {
                iterations: NEWTON_ITERATIONS,
                residual_m2: r * sys.scale_m * sys.scale_m,
            });
        }
        self.solution_of(&sys, arm_points, &l, Some(guess))
    }

    /// The assembly mode closest to `previous` (smallest `Σ |B_i − B_i,prev|²`
    /// over all of [`Mepam::fk_all`]), angles on the branch nearest
    /// `previous`.
    pub fn fk_closest(&self, arm_points: &ArmPoints, previous: &Pose) -> Result<FkSolution, GeometryError> {
        if !previous.is_finite() {
            return Err(GeometryError::NotFinite { what: "previous pose" });
        }
        let prev_v = self.vertices_b(previous);
        let distance =
            |s: &FkSolution| -> f64 { (0..ARMS).map(|i| (s.vertices_b[i] - prev_v[i]).norm_squared()).sum() };
        let all = self.fk_all(arm_points)?;
        let best = all
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .ok_or(GeometryError::NoAssemblyMode { arm_points_m: arm_points.map(|a| [a.x, a.y]) })?;
        let pose = self.pose_from_vertices(&best.vertices_b, Some(previous))?;
        Ok(FkSolution { pose, ..*best })
    }

    /// `|B_i − B_j| − d_ij` for the pairs `(1,2), (2,3), (3,1)` (m): how far
    /// a set of vertices is from satisfying eq. 5.9.
    pub fn side_errors_m(&self, vertices_b: &[Vector3<f64>; ARMS]) -> [f64; ARMS] {
        let sides = self.geometry.sides_m();
        std::array::from_fn(|k| {
            let (i, j) = PAIRS[k];
            (vertices_b[i] - vertices_b[j]).norm() - sides[k]
        })
    }

    /// Coefficients of the elimination polynomial `P(l_1)` (ascending, `l_1`
    /// in units of the mean plane radius), for tests of the elimination.
    #[cfg(test)]
    pub(crate) fn elimination_coefficients(&self, arm_points: &ArmPoints) -> Result<Vec<f64>, GeometryError> {
        Ok(SlideSystem::new(self, arm_points)?.elimination_polynomial().0)
    }

    /// The elimination polynomial's value at `l_1 = slide_m` relative to its
    /// largest coefficient, for tests of the elimination.
    #[cfg(test)]
    pub(crate) fn elimination_residual(&self, arm_points: &ArmPoints, slide_m: f64) -> Result<f64, GeometryError> {
        let sys = SlideSystem::new(self, arm_points)?;
        let p = sys.elimination_polynomial();
        let max = p.0.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Ok(p.eval(slide_m / sys.scale_m) / max)
    }
}
