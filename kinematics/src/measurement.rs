//! Measurement noise models that act on exact edges (`docs/frames.md`):
//! `ideal` (exact edges) and `thesis-rounding` (thesis 4.3.1: each edge is cut
//! by the image border, the two cut points are rounded to integer pixels and
//! the edge is refit through them). The `rendered` model lives in the camera
//! and estimator crates: it needs an image.

use nalgebra::{Vector2, Vector3};

use crate::camera::normalise_image_line;
use crate::{GeometryError, Intrinsics};

/// How exact edges become measured edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NoiseModel {
    /// Exact edges, no noise (for unit tests and for checking the laws).
    Ideal,
    /// The thesis's 1-pixel rounding of the edges' cuts with the image border.
    ThesisRounding,
    /// Edges found by the detector in a rendered image.
    Rendered,
}

impl NoiseModel {
    /// The word used on the command line and in scenarios.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::ThesisRounding => "thesis-rounding",
            Self::Rendered => "rendered",
        }
    }

    /// Inverse of [`NoiseModel::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::Ideal, Self::ThesisRounding, Self::Rendered].into_iter().find(|m| m.name() == s)
    }
}

/// The segment of an image line inside the image area
/// `[-0.5, W − 0.5] × [-0.5, H − 0.5]` (its border, in the pixel-centre
/// convention), as its two end points, or `None` when the line misses the
/// image (or only touches a corner).
pub fn clip_to_image(line_px: &Vector3<f64>, k: &Intrinsics) -> Option<[Vector2<f64>; 2]> {
    let (w, h) = (f64::from(k.width_px) - 0.5, f64::from(k.height_px) - 0.5);
    let (a, b, c) = (line_px.x, line_px.y, line_px.z);
    let (x0, y0) = (-0.5, -0.5);
    let tol = 1e-9;
    let mut pts: [Vector2<f64>; 4] = [Vector2::zeros(); 4];
    let mut n = 0;
    let mut push = |p: Vector2<f64>| {
        if p.x >= x0 - tol && p.x <= w + tol && p.y >= y0 - tol && p.y <= h + tol && n < 4 {
            pts[n] = p;
            n += 1;
        }
    };
    if b.abs() > 1e-15 {
        push(Vector2::new(x0, -(c + a * x0) / b));
        push(Vector2::new(w, -(c + a * w) / b));
    }
    if a.abs() > 1e-15 {
        push(Vector2::new(-(c + b * y0) / a, y0));
        push(Vector2::new(-(c + b * h) / a, h));
    }
    // the two points furthest apart (a line through a corner is found twice)
    let mut best: Option<([Vector2<f64>; 2], f64)> = None;
    for i in 0..n {
        for j in i + 1..n {
            let d = (pts[i] - pts[j]).norm();
            if best.is_none_or(|(_, bd)| d > bd) {
                best = Some(([pts[i], pts[j]], d));
            }
        }
    }
    best.filter(|(_, d)| *d > 0.5).map(|(p, _)| p)
}

/// The measured image line (pixels, normalised, same orientation as the exact
/// one) of an exact edge whose interpretation-plane normal is `n_c`, or `None`
/// when the edge does not cross the image.
///
/// `thesis-rounding`: each cut of the edge with the image border is rounded
/// to the pixel it falls in (`floor(x + 0.5)`, the centre of that pixel,
/// clamped into the image), and the edge is refit through the two pixel
/// centres.
pub fn measure_edge(
    n_c: &Vector3<f64>,
    k: &Intrinsics,
    noise: NoiseModel,
) -> Result<Option<Vector3<f64>>, GeometryError> {
    let exact = k.image_line_from_normal(n_c)?;
    let Some([p, q]) = clip_to_image(&exact, k) else {
        return Ok(None);
    };
    match noise {
        NoiseModel::Ideal => Ok(Some(exact)),
        NoiseModel::ThesisRounding => {
            let (wm, hm) = (f64::from(k.width_px) - 1.0, f64::from(k.height_px) - 1.0);
            let px = |v: f64, m: f64| (v + 0.5).floor().clamp(0.0, m);
            let pr = Vector3::new(px(p.x, wm), px(p.y, hm), 1.0);
            let qr = Vector3::new(px(q.x, wm), px(q.y, hm), 1.0);
            if pr == qr {
                return Ok(None);
            }
            let mut refit = normalise_image_line(&pr.cross(&qr))?;
            // keep the side the leg is on (the negative side of the exact line)
            if refit.x * exact.x + refit.y * exact.y < 0.0 {
                refit = -refit;
            }
            Ok(Some(refit))
        }
        NoiseModel::Rendered => Err(GeometryError::Invalid {
            what: "noise model for exact edges (rendered needs an image)",
            value: f64::NAN,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0)
    }

    fn normal_through(k: &Intrinsics, a: (f64, f64), b: (f64, f64)) -> Vector3<f64> {
        let ra = k.ray(&Vector2::new(a.0, a.1));
        let rb = k.ray(&Vector2::new(b.0, b.1));
        ra.cross(&rb).normalize()
    }

    #[test]
    fn clipping_finds_the_border_cuts() {
        let k = k();
        // horizontal line v = 100.3
        let l = Vector3::new(0.0, 1.0, -100.3);
        let [p, q] = clip_to_image(&l, &k).unwrap();
        let xs = [p.x.min(q.x), p.x.max(q.x)];
        assert_eq!(xs, [-0.5, 1279.5]);
        assert!((p.y - 100.3).abs() < 1e-12);
        assert!(clip_to_image(&Vector3::new(0.0, 1.0, 5.0), &k).is_none());
        // a diagonal through the corner (0,0) is cut twice there: still two distinct points
        let d = Vector3::new(1.0, -1.0, 0.0);
        let [a, b] = clip_to_image(&d, &k).unwrap();
        assert!((a - b).norm() > 1000.0);
    }

    #[test]
    fn ideal_edge_is_the_exact_projection() {
        let k = k();
        let n = normal_through(&k, (10.2, 20.7), (900.1, 1000.4));
        let l = measure_edge(&n, &k, NoiseModel::Ideal).unwrap().unwrap();
        for p in [(10.2, 20.7), (900.1, 1000.4)] {
            assert!(l.dot(&Vector3::new(p.0, p.1, 1.0)).abs() < 1e-8);
        }
    }

    #[test]
    fn rounding_noise_is_deterministic_and_passes_through_integer_pixels() {
        let k = k();
        let n = normal_through(&k, (10.2, 20.7), (900.1, 1000.4));
        let a = measure_edge(&n, &k, NoiseModel::ThesisRounding).unwrap().unwrap();
        let b = measure_edge(&n, &k, NoiseModel::ThesisRounding).unwrap().unwrap();
        assert_eq!(a, b);
        let exact = measure_edge(&n, &k, NoiseModel::Ideal).unwrap().unwrap();
        let [p, q] = clip_to_image(&exact, &k).unwrap();
        for c in [p, q] {
            let px = |v: f64, m: f64| (v + 0.5).floor().clamp(0.0, m);
            let r = Vector3::new(px(c.x, 1279.0), px(c.y, 1023.0), 1.0);
            assert!((r.x - c.x).abs() <= 1.0 && (r.y - c.y).abs() <= 1.0);
            assert!(a.dot(&r).abs() < 1e-9);
            // the refit line stays within a pixel of the exact cut points
            assert!(a.dot(&Vector3::new(c.x, c.y, 1.0)).abs() <= 2f64.sqrt() + 1e-12);
        }
        // orientation kept
        assert!(a.x * exact.x + a.y * exact.y > 0.0);
        assert!(a != exact);
    }

    #[test]
    fn an_edge_outside_the_image_is_not_measured() {
        let k = k();
        let n = normal_through(&k, (-100.0, -50.0), (-50.0, -100.0));
        assert_eq!(measure_edge(&n, &k, NoiseModel::Ideal).unwrap(), None);
        assert_eq!(measure_edge(&n, &k, NoiseModel::ThesisRounding).unwrap(), None);
    }

    #[test]
    fn noise_names_round_trip() {
        for m in [NoiseModel::Ideal, NoiseModel::ThesisRounding, NoiseModel::Rendered] {
            assert_eq!(NoiseModel::from_name(m.name()), Some(m));
        }
        assert_eq!(NoiseModel::from_name("gaussian"), None);
    }
}
