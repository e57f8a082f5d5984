//! Small dense polynomials, resultants of monic quadratics and the real
//! roots of a univariate polynomial (companion matrix, balancing, Schur), for
//! the dialytic elimination of a forward kinematics.

use nalgebra::{DMatrix, Schur};

use crate::GeometryError;

/// `Σ c_k x^k`, ascending coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly(pub Vec<f64>);

impl Poly {
    pub fn new(c: &[f64]) -> Self {
        Self(c.to_vec())
    }

    fn coef(&self, k: usize) -> f64 {
        self.0.get(k).copied().unwrap_or(0.0)
    }

    pub fn plus(&self, o: &Self) -> Self {
        let n = self.0.len().max(o.0.len());
        Self((0..n).map(|k| self.coef(k) + o.coef(k)).collect())
    }

    pub fn minus(&self, o: &Self) -> Self {
        let n = self.0.len().max(o.0.len());
        Self((0..n).map(|k| self.coef(k) - o.coef(k)).collect())
    }

    pub fn times(&self, o: &Self) -> Self {
        if self.0.is_empty() || o.0.is_empty() {
            return Self(Vec::new());
        }
        let mut out = vec![0.0; self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in o.0.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        Self(out)
    }

    /// Horner evaluation.
    pub fn eval(&self, x: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * x + c)
    }
}

/// `Σ c_k(x) y^k`: a polynomial in `y` with coefficients polynomial in `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct BiPoly(pub Vec<Poly>);

impl BiPoly {
    /// `c_0(x) + c_1(x) y + …` from the coefficient polynomials.
    pub fn in_y(coefs: &[Poly]) -> Self {
        Self(coefs.to_vec())
    }

    fn coef(&self, k: usize) -> Poly {
        self.0.get(k).cloned().unwrap_or(Poly(Vec::new()))
    }

    pub fn plus(&self, o: &Self) -> Self {
        let n = self.0.len().max(o.0.len());
        Self((0..n).map(|k| self.coef(k).plus(&o.coef(k))).collect())
    }

    pub fn minus(&self, o: &Self) -> Self {
        let n = self.0.len().max(o.0.len());
        Self((0..n).map(|k| self.coef(k).minus(&o.coef(k))).collect())
    }

    pub fn times(&self, o: &Self) -> Self {
        if self.0.is_empty() || o.0.is_empty() {
            return Self(Vec::new());
        }
        let mut out = vec![Poly(Vec::new()); self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in o.0.iter().enumerate() {
                out[i + j] = out[i + j].plus(&a.times(b));
            }
        }
        Self(out)
    }

    /// Remainder modulo the monic quadratic `y² + β(x) y + γ(x)`:
    /// `(r0(x), r1(x))` with `self ≡ r0 + r1 y`.
    pub fn rem_monic_quadratic(&self, beta: &Poly, gamma: &Poly) -> (Poly, Poly) {
        let mut c = self.0.clone();
        c.resize(c.len().max(2), Poly(Vec::new()));
        for k in (2..c.len()).rev() {
            let top = std::mem::replace(&mut c[k], Poly(Vec::new()));
            c[k - 1] = c[k - 1].minus(&top.times(beta));
            c[k - 2] = c[k - 2].minus(&top.times(gamma));
        }
        (c[0].clone(), c[1].clone())
    }
}

/// Resultant in `t` of two monic quadratics `t² + b1 t + c1`, `t² + b2 t + c2`
/// (coefficients may be polynomials):
/// `(c1 − c2)² + (b1 − b2)(b1 c2 − b2 c1)`.
pub fn resultant_monic_quadratics(b1: &BiPoly, c1: &BiPoly, b2: &BiPoly, c2: &BiPoly) -> BiPoly {
    let dc = c1.minus(c2);
    let db = b1.minus(b2);
    dc.times(&dc).plus(&db.times(&b1.times(c2).minus(&b2.times(c1))))
}

/// Relative size under which leading coefficients count as zero (their roots
/// would lie beyond ~1e10 times the working scale).
const LEADING_REL_TOL: f64 = 1e-11;

/// Candidate real roots of `Σ c_k x^k`: the eigenvalues of the balanced
/// companion matrix whose imaginary part is below `imag_tol (1 + |z|)`.
/// Every real root is among them (to the eigenvalue accuracy); some may be
/// real parts of nearly real complex pairs, so callers must validate.
pub fn real_root_candidates(c: &[f64], imag_tol: f64) -> Result<Vec<f64>, GeometryError> {
    let max = c.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !c.iter().all(|v| v.is_finite()) {
        return Err(GeometryError::NotFinite { what: "elimination polynomial" });
    }
    if !(max > 0.0) {
        return Err(GeometryError::Singular {
            what: "elimination polynomial (identically zero: a continuum of solutions)",
            value: max,
        });
    }
    let mut n = c.len() - 1;
    while n > 0 && c[n].abs() <= LEADING_REL_TOL * max {
        n -= 1;
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..n {
        m[(k, k - 1)] = 1.0;
    }
    for k in 0..n {
        m[(k, n - 1)] = -c[k] / c[n];
    }
    balance(&mut m);
    let schur = Schur::try_new(m, f64::EPSILON, 10_000).ok_or(GeometryError::Singular {
        what: "companion-matrix Schur decomposition (did not converge)",
        value: max,
    })?;
    Ok(schur.complex_eigenvalues().iter().filter(|z| z.im.abs() <= imag_tol * (1.0 + z.norm())).map(|z| z.re).collect())
}

/// Parlett–Reinsch balancing (radix 2): a diagonal similarity that makes row
/// and column norms comparable, so the eigenvalues are computed accurately.
fn balance(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                c += m[(j, i)].abs();
                r += m[(i, j)].abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > r * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                for j in 0..n {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn companion_roots_of_a_known_polynomial() {
        // (x − 1)(x − 2)(x + 3)(x² + 1)(x − 0.5)
        let p = Poly::new(&[-1.0, 1.0])
            .times(&Poly::new(&[-2.0, 1.0]))
            .times(&Poly::new(&[3.0, 1.0]))
            .times(&Poly::new(&[1.0, 0.0, 1.0]))
            .times(&Poly::new(&[-0.5, 1.0]));
        let mut r = real_root_candidates(&p.0, 1e-8).unwrap();
        r.sort_by(f64::total_cmp);
        let expected = [-3.0, 0.5, 1.0, 2.0];
        assert_eq!(r.len(), 4, "{r:?}");
        for (a, b) in r.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
    }

    #[test]
    fn negligible_leading_coefficients_are_dropped() {
        let mut c = Poly::new(&[-1.0, 1.0]).times(&Poly::new(&[2.0, 1.0])).0;
        c.push(1e-17);
        let r = real_root_candidates(&c, 1e-8).unwrap();
        assert_eq!(r.len(), 2);
        assert!(matches!(real_root_candidates(&[0.0, 0.0], 1e-8), Err(GeometryError::Singular { .. })));
        assert!(real_root_candidates(&[f64::NAN, 1.0], 1e-8).is_err());
    }

    #[test]
    fn resultant_of_quadratics_vanishes_with_a_common_root() {
        // t² − 1 and (t − 1)(t − 2) share t = 1; t² − 1 and t² + 1 do not.
        let k = |v: f64| BiPoly::in_y(&[Poly::new(&[v])]);
        let r = resultant_monic_quadratics(&k(0.0), &k(-1.0), &k(-3.0), &k(2.0));
        assert!(r.0[0].eval(0.0).abs() < 1e-15);
        let r = resultant_monic_quadratics(&k(0.0), &k(-1.0), &k(0.0), &k(1.0));
        assert!((r.0[0].eval(0.0) - 4.0).abs() < 1e-15);
    }

    #[test]
    fn remainder_modulo_a_quadratic_agrees_at_its_roots() {
        // y³ + 2y + x, modulo y² − x (β = 0, γ = −x): at y = ±√x both agree.
        let p = BiPoly::in_y(&[Poly::new(&[0.0, 1.0]), Poly::new(&[2.0]), Poly::new(&[]), Poly::new(&[1.0])]);
        let (r0, r1) = p.rem_monic_quadratic(&Poly::new(&[0.0]), &Poly::new(&[0.0, -1.0]));
        let x = 0.7_f64;
        for y in [x.sqrt(), -x.sqrt()] {
            let direct = y * y * y + 2.0 * y + x;
            assert!((r0.eval(x) + r1.eval(x) * y - direct).abs() < 1e-14);
        }
    }
}
