//! Image-space edge detector: moving-edges tracking of a leg's two image
//! edges (in the manner of ViSP's `vpMeLine`).
//!
//! Along each predicted edge, at regular steps, the detector samples the
//! image along the edge normal (bilinear interpolation), takes the intensity
//! gradient peak of the expected polarity nearest to the prediction, locates
//! the edge there with sub-pixel accuracy (mid-level crossing, see
//! `locate`), and fits a line through the points robustly (total least squares, reweighted with Tukey's biweight on
//! a MAD scale). The predicted normal gives the orientation: the fitted line
//! keeps the leg on its negative side. All buffers are allocated once.

use nalgebra::{Vector2, Vector3};

/// An 8-bit grey image borrowed from the caller (row-major, `width` bytes a row).
#[derive(Debug, Clone, Copy)]
pub struct GreyImage<'a> {
    pub data: &'a [u8],
    pub width: u32,
    pub height: u32,
}

impl<'a> GreyImage<'a> {
    /// `None` when the buffer does not hold `width × height` bytes.
    pub fn new(data: &'a [u8], width: u32, height: u32) -> Option<Self> {
        (data.len() == width as usize * height as usize && width > 1 && height > 1).then_some(Self {
            data,
            width,
            height,
        })
    }

    /// Bilinear intensity at pixel coordinates (pixel-centre convention), or
    /// `None` outside `[0, W−1] × [0, H−1]`.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> Option<f64> {
        let (w, h) = (self.width as usize, self.height as usize);
        if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (h - 1) as f64) {
            return None;
        }
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let p = |xx: usize, yy: usize| f64::from(self.data[yy * w + xx]);
        let top = p(x0, y0) + (p(x1, y0) - p(x0, y0)) * fx;
        let bottom = p(x0, y1) + (p(x1, y1) - p(x0, y1)) * fx;
        Some(top + (bottom - top) * fy)
    }
}

/// Which side is brighter at an edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Polarity {
    /// The leg is brighter than what lies beyond its edge (dark background).
    LegBrighter,
    /// The leg is darker than its surroundings.
    LegDarker,
}

/// Parameters of the moving-edges detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Half-length of the search along the normal (px).
    pub search_px: f64,
    /// Search half-length after tracking was lost (px).
    pub recovery_search_px: f64,
    /// Spacing of the sample points along the edge (px).
    pub step_px: f64,
    /// Fraction of the leg's length skipped at each end (joints, other links).
    pub end_margin: f64,
    /// Smallest accepted gradient peak (grey levels per px).
    pub min_gradient: f64,
    /// Fewest inliers for a valid edge.
    pub min_points: usize,
    /// Largest accepted RMS distance of the inliers to the fitted line (px).
    pub max_residual_px: f64,
    pub polarity: Polarity,
    /// How the edge is located in a profile, to sub-pixel accuracy.
    pub locator: EdgeLocator,
}

/// Sub-pixel location of an edge in an intensity profile across it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EdgeLocator {
    /// Where the profile crosses the mid-level of its two sides (each side
    /// extrapolated linearly): unbiased on average over the edge's phase
    /// relative to the pixel grid, but off by up to ~0.1 px at a given phase,
    /// so biased for an edge along a row, a column or a diagonal (every
    /// sample at the same phase).
    #[default]
    LevelCrossing,
    /// Where the two sides' linear models must meet for their integral to
    /// equal the profile's (the partial-area effect): pixel values are area
    /// integrals, so this holds at every phase, along any direction.
    Area,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            search_px: 4.0,
            recovery_search_px: 20.0,
            step_px: 1.0,
            end_margin: 0.08,
            min_gradient: 8.0,
            min_points: 12,
            max_residual_px: 1.0,
            polarity: Polarity::LegBrighter,
            locator: EdgeLocator::LevelCrossing,
        }
    }
}

/// One fitted edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeFit {
    /// Pixel line, `(a, b)` unit, leg on the negative side.
    pub line_px: Vector3<f64>,
    pub inliers: u32,
    pub residual_px: f64,
}

/// Most sample points per edge (bounds the preallocated buffers).
pub const MAX_POINTS_PER_EDGE: usize = 2048;

/// The moving-edges detector with its scratch buffers.
#[derive(Debug, Clone)]
pub struct EdgeDetector {
    pub config: DetectorConfig,
    points: Vec<Vector2<f64>>,
    weights: Vec<f64>,
    residuals: Vec<f64>,
    profile: Vec<f64>,
}

impl EdgeDetector {
    pub fn new(config: DetectorConfig) -> Self {
        let n = (2.0 * config.search_px.max(config.recovery_search_px)).ceil() as usize + 3;
        Self {
            config,
            points: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            weights: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            residuals: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            profile: Vec::with_capacity(n),
        }
    }

    /// The edge points found by the last [`EdgeDetector::detect`] call and
    /// whether each was kept by the robust fit (weight > 0).
    pub fn last_points(&self) -> impl Iterator<Item = (Vector2<f64>, bool)> + '_ {
        let fitted = self.weights.len() == self.points.len();
        self.points.iter().enumerate().map(move |(i, p)| (*p, !fitted || self.weights[i] > 0.0))
    }

    /// Track one edge: `predicted` is the predicted pixel line (unit normal,
    /// leg on the negative side), `from`/`to` the predicted image positions of
    /// the leg's two ends (projected onto the line here). With
    /// `recovery`, the search along the normal is wider.
    pub fn detect(
        &mut self,
        image: &GreyImage<'_>,
        predicted: &Vector3<f64>,
        from: &Vector2<f64>,
        to: &Vector2<f64>,
        recovery: bool,
    ) -> Option<EdgeFit> {
        self.detect_where(image, predicted, from, to, recovery, |_, _| true)
    }

    /// [`EdgeDetector::detect`], sampling only where `keep(centre, reach)`
    /// holds: `centre` is the sample point on the predicted edge and `reach`
    /// the half-length (px) of the profile read along the normal there, so a
    /// caller can leave out the stretches where something else is predicted
    /// to cross or touch the edge (another link, a joint).
    pub fn detect_where(
        &mut self,
        image: &GreyImage<'_>,
        predicted: &Vector3<f64>,
        from: &Vector2<f64>,
        to: &Vector2<f64>,
        recovery: bool,
        keep: impl Fn(&Vector2<f64>, f64) -> bool,
    ) -> Option<EdgeFit> {
        self.points.clear();
        self.weights.clear();
        let n = Vector2::new(predicted.x, predicted.y);
        if !(n.norm() > 0.5) || !predicted.z.is_finite() {
            return None;
        }
        let n = n.normalize();
        let dir = Vector2::new(-n.y, n.x);
        let on_line = |p: &Vector2<f64>| {
            p - n * (predicted.x * p.x + predicted.y * p.y + predicted.z) / (predicted.x.hypot(predicted.y))
        };
        let (a, b) = (on_line(from), on_line(to));
        let length = (b - a).dot(&dir);
        let (s0, s1) = if length >= 0.0 { (0.0, length) } else { (length, 0.0) };
        let span = s1 - s0;
        let cfg = self.config;
        let start = s0 + cfg.end_margin * span;
        let stop = s1 - cfg.end_margin * span;
        if !(stop > start) {
            return None;
        }
        let search = if recovery { cfg.recovery_search_px } else { cfg.search_px };
        let half = search.ceil() as i32;
        let sign = match cfg.polarity {
            Polarity::LegBrighter => -1.0,
            Polarity::LegDarker => 1.0,
        };
        let count = (((stop - start) / cfg.step_px).floor() as usize + 1).min(MAX_POINTS_PER_EDGE);
        for k in 0..count {
            let s = start + k as f64 * cfg.step_px;
            let centre = a + dir * s;
            if !keep(&centre, f64::from(half + 1)) {
                continue;
            }
            // intensity profile at offsets −half−1 ..= half+1 along the outward normal
            self.profile.clear();
            let mut inside = true;
            for o in -(half + 1)..=(half + 1) {
                let p = centre + n * f64::from(o);
                match image.sample(p.x, p.y) {
                    Some(v) => self.profile.push(v),
                    None => {
                        inside = false;
                        break;
                    }
                }
            }
            if !inside {
                continue;
            }
            // gradient (central difference) at offsets −half ..= half, signed so
            // the expected edge is a positive peak
            let g = |i: usize| sign * 0.5 * (self.profile[i + 1] - self.profile[i - 1]);
            // the gradient peak of the right polarity nearest to the prediction
            // (not the strongest: another link's edge may be stronger but
            // farther, as where a proximal link runs close to the leg)
            let centre_index = (half + 1) as usize;
            let mut best: Option<(usize, f64)> = None;
            for i in 2..self.profile.len() - 2 {
                let v = g(i);
                if v < cfg.min_gradient || v < g(i - 1) || v <= g(i + 1) {
                    continue;
                }
                let closer = best.is_none_or(|(b, bv)| {
                    let (d, bd) = (i.abs_diff(centre_index), b.abs_diff(centre_index));
                    d < bd || (d == bd && v > bv)
                });
                if closer {
                    best = Some((i, v));
                }
            }
            let Some((i, _)) = best else { continue };
            if i < 3 || i > self.profile.len() - 4 {
                continue;
            }
            let located = match cfg.locator {
                EdgeLocator::LevelCrossing => self.locate(i, sign),
                EdgeLocator::Area => self.locate_area(i, sign),
            };
            let Some(sub) = located else { continue };
            let offset = (i as f64 - f64::from(half + 1)) + sub;
            self.points.push(centre + n * offset);
        }
        if self.points.len() < cfg.min_points {
            return None;
        }
        let fit = self.robust_fit(predicted)?;
        (fit.inliers as usize >= cfg.min_points && fit.residual_px <= cfg.max_residual_px).then_some(fit)
    }

    /// Sub-pixel edge position relative to profile sample `i` (the gradient
    /// peak): where the profile crosses the mid-level between the two sides,
    /// each side's level extrapolated linearly to the edge from the samples 2
    /// and 3 px away. Unlike the gradient peak, this is not pulled by the
    /// shading slope inside the leg. `None` when the samples do not bracket
    /// the level.
    fn locate(&self, i: usize, sign: f64) -> Option<f64> {
        let p = &self.profile;
        if i < 3 || i + 3 >= p.len() {
            return None;
        }
        // signed so the profile decreases across the edge
        let v = |k: usize| -sign * p[k];
        let inside = v(i - 2) + 2.0 * (v(i - 2) - v(i - 3));
        let outside = v(i + 2) + 2.0 * (v(i + 2) - v(i + 3));
        let level = 0.5 * (inside + outside);
        for j in i - 1..=i {
            let (a, b) = (v(j), v(j + 1));
            if a >= level && level >= b && a > b {
                return Some(j as f64 - i as f64 + (a - level) / (a - b));
            }
        }
        None
    }

    /// Sub-pixel edge position relative to profile sample `i` (the gradient
    /// peak) by the partial-area effect: the inside and the outside are each
    /// modelled as linear from the samples 2 and 3 px away, `I(τ)` and `O(τ)`,
    /// and the edge `x` is where `∫₋₂.₅ˣ I + ∫ₓ²·⁵ O` equals the profile's
    /// integral over `[−2.5, 2.5]`, the sum of its five middle samples (exact
    /// for bilinear samples of area-integrated pixels, whatever the phase).
    /// Newton on that quadratic from the peak; `None` beyond ±1.5 px.
    fn locate_area(&self, i: usize, sign: f64) -> Option<f64> {
        let p = &self.profile;
        if i < 3 || i + 3 >= p.len() {
            return None;
        }
        // signed so the profile decreases across the edge
        let v = |k: usize| -sign * p[k];
        let (vi, si) = (v(i - 2), v(i - 2) - v(i - 3));
        let (vo, so) = (v(i + 2), v(i + 3) - v(i + 2));
        // the sum of the samples falls short of the integral by
        // f(1 − f)(s_I − s_O)/2 at pixel phase f, 1/12 (s_I − s_O) on average
        let area: f64 = (i - 2..=i + 2).map(v).sum::<f64>() + (si - so) / 12.0;
        let model = |x: f64| {
            vi * (x + 2.5)
                + si * ((x + 2.0).powi(2) - 0.25) / 2.0
                + vo * (2.5 - x)
                + so * (0.25 - (x - 2.0).powi(2)) / 2.0
        };
        let mut x = 0.0;
        for _ in 0..8 {
            let slope = (vi + (x + 2.0) * si) - (vo + (x - 2.0) * so);
            if !(slope > 0.0) {
                return None;
            }
            let step = (model(x) - area) / slope;
            x -= step;
            if step.abs() < 1e-9 {
                break;
            }
        }
        (x.abs() <= 1.5).then_some(x)
    }

    /// Weighted total-least-squares line with Tukey reweighting (on a MAD
    /// scale), started from the predicted line.
    fn robust_fit(&mut self, predicted: &Vector3<f64>) -> Option<EdgeFit> {
        let m = self.points.len();
        self.weights.clear();
        self.weights.resize(m, 1.0);
        // Start from the prediction, not from a plain fit that a cluster of
        // outliers (another link's edge) could drag; residuals are taken about
        // their median, so an offset prediction does not inflate the scale.
        let norm = predicted.x.hypot(predicted.y);
        let mut line = predicted / norm;
        for _ in 0..8 {
            self.residuals.clear();
            self.residuals.extend(self.points.iter().map(|p| line.x * p.x + line.y * p.y + line.z));
            let med = median(&mut self.residuals);
            for r in self.residuals.iter_mut() {
                *r = (*r - med).abs();
            }
            let scale = (1.4826 * median(&mut self.residuals)).max(0.02);
            let c = 4.685 * scale;
            for (w, p) in self.weights.iter_mut().zip(&self.points) {
                let r = (line.x * p.x + line.y * p.y + line.z - med) / c;
                *w = if r.abs() < 1.0 { (1.0 - r * r).powi(2) } else { 0.0 };
            }
            line = tls(&self.points, &self.weights)?;
        }
        let (mut sum, mut inliers) = (0.0, 0u32);
        for (w, p) in self.weights.iter().zip(&self.points) {
            if *w > 0.0 {
                let r = line.x * p.x + line.y * p.y + line.z;
                sum += r * r;
                inliers += 1;
            }
        }
        if inliers == 0 {
            return None;
        }
        if line.x * predicted.x + line.y * predicted.y < 0.0 {
            line = -line;
        }
        Some(EdgeFit { line_px: line, inliers, residual_px: (sum / f64::from(inliers)).sqrt() })
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m
}

/// Weighted total least squares: the line `(a, b, c)`, `(a, b)` unit.
fn tls(points: &[Vector2<f64>], weights: &[f64]) -> Option<Vector3<f64>> {
    let wsum: f64 = weights.iter().sum();
    if !(wsum > 0.0) {
        return None;
    }
    let mean = points.iter().zip(weights).fold(Vector2::zeros(), |acc, (p, w)| acc + p * *w) / wsum;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (p, w) in points.iter().zip(weights) {
        let d = p - mean;
        sxx += w * d.x * d.x;
        sxy += w * d.x * d.y;
        syy += w * d.y * d.y;
    }
    // normal = eigenvector of the smaller eigenvalue of [[sxx, sxy], [sxy, syy]]
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy); // direction of the larger one
    let nrm = Vector2::new(-theta.sin(), theta.cos());
    let c = -nrm.dot(&mean);
    let l = Vector3::new(nrm.x, nrm.y, c);
    l.iter().all(|v| v.is_finite()).then_some(l)
}
