//! Image-space edge detector: moving-edges tracking of a leg's two image
//! edges (in the manner of ViSP's `vpMeLine`).
//!
//! Along each predicted edge, at regular steps, the detector reads an
//! intensity profile across the edge, takes the intensity gradient peak of
//! the expected polarity nearest to the prediction, locates the edge there
//! with sub-pixel accuracy, and fits a line through the points robustly
//! (total least squares, reweighted with Tukey's biweight on a MAD scale).
//! The predicted normal gives the orientation: the fitted line keeps the leg
//! on its negative side. All buffers are allocated once.
//!
//! The default locator, [`EdgeLocator::PixelArea`], reads raw pixels along
//! the pixel row (an edge more vertical than 45°) or column through each
//! sample point and locates the edge by the partial-area rule, which is exact
//! for an area-sampled straight edge at any phase and slope; the older
//! locators sample the profile along the normal by bilinear interpolation.

use nalgebra::{Vector2, Vector3};

pub use crate::image::GreyImage;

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
    /// The partial-area rule on raw pixels: one profile per pixel row (an
    /// edge more vertical than 45°) or column (more horizontal), read without
    /// interpolation. A pixel is the area integral of the intensity, so the
    /// sum of a window of three pixels across the edge is the integral of the
    /// two sides' intensities split at the edge; with each side modelled as
    /// linear (through the two pixels beyond the window on that side) the
    /// edge's crossing of the row's centre line follows, exact at every phase
    /// and slope for a straight edge between linear shadings. What is left is
    /// the shading's curvature right at a lit limb (0.0013–0.0074 px on the
    /// five-bar's, none where the limb is unlit; `examples/locator_bias.rs`),
    /// 8-bit rounding and the renderer's own coverage error.
    #[default]
    PixelArea,
    /// Where the profile crosses the mid-level of its two sides (each side
    /// extrapolated linearly), on a profile sampled along the normal by
    /// bilinear interpolation: unbiased on average over the edge's phase
    /// relative to the pixel grid, but off by up to ~0.1 px at a given phase,
    /// so biased for an edge along a row, a column or a diagonal (every
    /// sample at the same phase).
    LevelCrossing,
    /// Where the two sides' linear models must meet for their integral to
    /// equal the profile's (the partial-area effect), on a profile sampled
    /// along the normal by bilinear interpolation: exact at every phase for
    /// an edge along a row or a column, but the interpolation smears a
    /// slanted edge (errors of a few thousandths of a pixel that vary along
    /// the edge).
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
            locator: EdgeLocator::PixelArea,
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
    /// What this frame's searches read (see `reads.rs`).
    pub(crate) reads: reads::ReadLog,
}

impl EdgeDetector {
    pub fn new(config: DetectorConfig) -> Self {
        // a profile along the normal, or along a row or column (up to √2 longer)
        let search = config.search_px.max(config.recovery_search_px);
        let along_normal = (2.0 * search).ceil() as usize + 3;
        let along_pixels = 2 * ((search * std::f64::consts::SQRT_2).ceil() as usize + PIXEL_MARGIN as usize) + 1;
        let n = along_normal.max(along_pixels);
        Self {
            config,
            points: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            weights: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            residuals: Vec::with_capacity(MAX_POINTS_PER_EDGE),
            profile: Vec::with_capacity(n),
            reads: reads::ReadLog::default(),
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
    /// the half-length (px) of the profile read there (along the normal, or
    /// along the pixel row or column for [`EdgeLocator::PixelArea`]), so a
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
        if cfg.locator == EdgeLocator::PixelArea {
            let line = predicted / predicted.x.hypot(predicted.y);
            let (p0, p1) = (a + dir * start, a + dir * stop);
            self.reads.log_pixel_band(&line, &p0, &p1, search);
            self.pixel_points(image, &line, &p0, &p1, search, sign, &keep);
        } else {
            self.reads.log_normal_band(&(a + dir * start), &(a + dir * stop), &n, half);
            self.normal_points(image, &a, &n, &dir, (start, stop), half, sign, &keep);
        }
        if self.points.len() < cfg.min_points {
            return None;
        }
        let fit = self.robust_fit(predicted)?;
        (fit.inliers as usize >= cfg.min_points && fit.residual_px <= cfg.max_residual_px).then_some(fit)
    }

    /// Edge points from profiles along the normal `n` (bilinear samples) at
    /// every `step_px` from `a + dir · start` to `a + dir · stop`
    /// ([`EdgeLocator::LevelCrossing`], [`EdgeLocator::Area`]).
    #[allow(clippy::too_many_arguments)]
    fn normal_points(
        &mut self,
        image: &GreyImage<'_>,
        a: &Vector2<f64>,
        n: &Vector2<f64>,
        dir: &Vector2<f64>,
        (start, stop): (f64, f64),
        half: i32,
        sign: f64,
        keep: &impl Fn(&Vector2<f64>, f64) -> bool,
    ) {
        let cfg = self.config;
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
                    Some(v) if image.holds_sample(p.x, p.y) => self.profile.push(v),
                    Some(_) => {
                        self.reads.missed += 1;
                        inside = false;
                        break;
                    }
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
                EdgeLocator::Area => self.locate_area(i, sign),
                EdgeLocator::LevelCrossing | EdgeLocator::PixelArea => self.locate(i, sign),
            };
            let Some(sub) = located else { continue };
            let offset = (i as f64 - f64::from(half + 1)) + sub;
            self.points.push(centre + n * offset);
        }
    }

    /// Edge points from raw pixel profiles ([`EdgeLocator::PixelArea`]): for
    /// an edge more vertical than 45° one profile per pixel row between `p0`
    /// and `p1` (every `step_px` along the edge, rounded to whole rows), read
    /// outwards along the row from the pixel nearest to the predicted
    /// crossing; for a more horizontal edge the same along the columns.
    /// `line` is the predicted line with a unit normal; the search covers
    /// `search` px along the normal.
    #[allow(clippy::too_many_arguments)]
    fn pixel_points(
        &mut self,
        image: &GreyImage<'_>,
        line: &Vector3<f64>,
        p0: &Vector2<f64>,
        p1: &Vector2<f64>,
        search: f64,
        sign: f64,
        keep: &impl Fn(&Vector2<f64>, f64) -> bool,
    ) {
        let cfg = self.config;
        let rows = line.x.abs() >= line.y.abs();
        // along: the profile's axis; across: the lines (rows or columns) stepped over
        let (major, minor) = if rows { (line.x, line.y) } else { (line.y, line.x) };
        let (w, h) = (image.width as i64, image.height as i64);
        let (along_len, across_len) = if rows { (w, h) } else { (h, w) };
        let outward: i64 = if major > 0.0 { 1 } else { -1 };
        let stride = outward * if rows { 1 } else { w };
        // the edge's shift along the profile over one pixel across it (≤ 1)
        let t = minor / major;
        let half = (search / major.abs()).ceil() as i64;
        let mid = (half + PIXEL_MARGIN) as usize;
        let len = 2 * mid + 1;
        let (c0, c1) = if rows { (p0.y, p1.y) } else { (p0.x, p1.x) };
        let (c0, c1) = (c0.min(c1).ceil().max(0.0), c0.max(c1).floor().min((across_len - 1) as f64));
        if !(c1 >= c0) {
            return;
        }
        let step = (cfg.step_px * major.abs()).round().max(1.0) as i64;
        let (c0, c1) = (c0 as i64, c1 as i64);
        let data = image.data;
        let mut c = c0;
        while c <= c1 && self.points.len() < MAX_POINTS_PER_EDGE {
            let across = c;
            c += step;
            // the predicted edge's crossing of this line's centre
            let x_p = -(minor * across as f64 + line.z) / major;
            let centre = if rows { Vector2::new(x_p, across as f64) } else { Vector2::new(across as f64, x_p) };
            // the nearest pixel (x_p > 0 here, so truncation rounds down)
            if !(x_p >= mid as f64 && x_p + (mid as f64) < (along_len - 1) as f64) {
                continue;
            }
            let i0 = (x_p + 0.5) as i64;
            if !keep(&centre, mid as f64 + 0.5) {
                continue;
            }
            let held = if rows {
                image.holds(across, i0 - mid as i64, i0 + mid as i64)
            } else {
                (i0 - mid as i64..=i0 + mid as i64).all(|y| image.holds(y, across, across))
            };
            if !held {
                self.reads.missed += 1;
                continue;
            }
            let first = if rows { across * w + i0 } else { i0 * w + across } - stride * mid as i64;
            self.profile.clear();
            self.profile.extend((0..len as i64).map(|k| f64::from(data[(first + k * stride) as usize])));
            let Some(i) = self.nearest_peak(mid, PIXEL_MARGIN as usize, sign) else { continue };
            let Some(sub) = locate_pixels(&self.profile, i, t * t, -sign) else { continue };
            let along = i0 as f64 + outward as f64 * ((i as f64 - mid as f64) + sub);
            self.points.push(if rows {
                Vector2::new(along, across as f64)
            } else {
                Vector2::new(across as f64, along)
            });
        }
    }

    /// The gradient peak (central difference, signed so the expected edge is
    /// positive) nearest to profile sample `centre`, at least `margin` samples
    /// from either end of the profile: not the strongest (another link's edge
    /// may be stronger but farther, as where a proximal link runs close to the
    /// leg).
    fn nearest_peak(&self, centre: usize, margin: usize, sign: f64) -> Option<usize> {
        let p = &self.profile;
        if p.len() < 2 * margin + 1 || margin < 2 {
            return None;
        }
        let g = |i: usize| sign * 0.5 * (p[i + 1] - p[i - 1]);
        let mut best: Option<(usize, f64)> = None;
        let mut prev = g(margin - 1);
        let mut here = g(margin);
        for i in margin..p.len() - margin {
            let next = g(i + 1);
            if here >= self.config.min_gradient && here >= prev && here > next {
                let closer = best.is_none_or(|(b, bv)| {
                    let (d, bd) = (i.abs_diff(centre), b.abs_diff(centre));
                    d < bd || (d == bd && here > bv)
                });
                if closer {
                    best = Some((i, here));
                }
            }
            (prev, here) = (here, next);
        }
        best.map(|(i, _)| i)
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
        for iteration in 0..8 {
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
            let next = tls(&self.points, &self.weights)?;
            // converged: no coefficient moves by more than 1e-7 (the line by
            // ~1e-5 px at most over its span; the iterations shrink the step
            // about eightfold each)
            let moved = (next - line).abs().max().min((next + line).abs().max());
            line = next;
            if iteration > 0 && moved < 1e-7 {
                break;
            }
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

/// Pixels beyond the gradient peak that [`locate_pixels`] reads on each side.
pub(crate) const PIXEL_MARGIN: i64 = 3;

/// Sub-pixel edge position along a raw pixel profile `p` (pixel `k` at
/// `k`, the leg side first), relative to pixel `i` (the gradient peak), by
/// the partial-area rule. Each side is modelled as linear through the two
/// pixels just beyond a three-pixel window: the leg side through `i − 3` and
/// `i − 2`, `G(τ)`, the far side through `i + 2` and `i + 3`, `B(τ)`. A pixel
/// is the mean of the intensity over its square, so for a straight edge
/// crossing the profile's centre line at `x` with slope `t` (its shift along
/// the profile over one pixel across, `t2 = t²`),
/// `Σ_{i−1}^{i+1} p = ∫₋₁.₅ˣ G + ∫ₓ¹·⁵ B + (B′ − G′) t²/24`, exactly, while
/// the edge stays inside the window over the pixel's height
/// (`|x| + |t|/2 ≤ 1.5`). The quadratic's root nearest to the peak, found
/// once more around the pixel the edge is in when that is not `i`. The leg
/// side's level is read this close to the edge (rather than 3–4 px inside)
/// because the shading at a lit limb rises as the square root of the
/// distance from it, which a line through farther pixels misses by more;
/// through these it is 0.0013–0.0074 px on the five-bar's lit limbs.
/// `None` without contrast of the sign `polarity` (+1: the leg side
/// brighter) or when the edge leaves the window.
pub fn locate_pixels(p: &[f64], i: usize, t2: f64, polarity: f64) -> Option<f64> {
    let x = locate_window(p, i, t2, polarity)?;
    if x.abs() <= 0.5 {
        return Some(x);
    }
    let shift: isize = if x > 0.0 { 1 } else { -1 };
    let y = locate_window(p, i.checked_add_signed(shift)?, t2, polarity)?;
    (y.abs() <= 0.5 + 1e-9).then_some(y + shift as f64)
}

/// [`locate_pixels`] around pixel `i` only: the edge within `1.5 − |t|/2`
/// of `i`, or `None`.
fn locate_window(p: &[f64], i: usize, t2: f64, polarity: f64) -> Option<f64> {
    if i < 3 || i + 3 >= p.len() {
        return None;
    }
    let (g0, g1) = (p[i - 2], p[i - 2] - p[i - 3]);
    let (b0, b1) = (p[i + 2], p[i + 3] - p[i + 2]);
    let mass = p[i - 1] + p[i] + p[i + 1] - (b1 - g1) * t2 / 24.0;
    // ∫₋₁.₅ˣ G + ∫ₓ¹·⁵ B − mass = a x² + b x + c, with G(τ) = g0 + g1 (τ + 2),
    // B(τ) = b0 + b1 (τ − 2); b = G(0) − B(0), the contrast at the peak
    let a = 0.5 * (g1 - b1);
    let b = (g0 - b0) + 2.0 * (g1 + b1);
    let c = 1.5 * (g0 + b0) + 1.875 * (g1 - b1) - mass;
    if !(b * polarity > 0.0) {
        return None;
    }
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) {
        return None;
    }
    // the root nearest to the peak, in the form that does not cancel
    let x = -2.0 * c / (b + b.signum() * disc.sqrt());
    // the contrast keeps its sign up to the edge, or the model is void
    let contrast = b + 2.0 * a * x;
    (contrast * polarity > 0.0 && x.abs() + 0.5 * t2.sqrt() <= 1.5 + 1e-9).then_some(x)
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

mod reads;
#[cfg(test)]
mod tests;
