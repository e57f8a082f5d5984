//! Where everything goes: margins, plot area, axis ranges and ticks, and the
//! data-to-pixel mapping.

use crate::axis::{auto_range, linear_ticks, log_ticks, Axis, Scale, Ticks};
use crate::text::{text_height, text_width};
use crate::{Figure, PlotError, MAX_SIDE_PX, MIN_SIDE_PX};

/// The axes box in pixel coordinates; the box lines lie on these rows and
/// columns (inclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlotRect {
    pub left: i32,
    pub top: i32,
    pub right: i32,
    pub bottom: i32,
}

impl PlotRect {
    pub fn width(&self) -> i32 {
        self.right - self.left
    }

    pub fn height(&self) -> i32 {
        self.bottom - self.top
    }

    /// Strictly inside the box (not on its lines).
    pub fn contains(&self, x: i32, y: i32) -> bool {
        x > self.left && x < self.right && y > self.top && y < self.bottom
    }
}

/// The computed geometry of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    pub plot: PlotRect,
    pub x: Axis,
    pub y: Axis,
    pub title_scale: u32,
    pub label_scale: u32,
    pub tick_scale: u32,
}

/// Gap between tick labels and the axes box, in pixels.
pub(crate) const TICK_LABEL_GAP: i32 = 6;
/// Outer margin of the image, in pixels.
pub(crate) const OUTER: i32 = 10;

impl Layout {
    /// Pixel position (x right, y down; fractional) of a data point, or
    /// `None` when it is not drawable (NaN/inf, `<= 0` on a log axis).
    /// Points outside the visible range map outside the plot area.
    pub fn data_to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        Some((self.x_to_px(x)?, self.y_to_px(y)?))
    }

    pub fn x_to_px(&self, x: f64) -> Option<f64> {
        let f = self.x.fraction(x)?;
        Some(f64::from(self.plot.left) + f * f64::from(self.plot.width()))
    }

    pub fn y_to_px(&self, y: f64) -> Option<f64> {
        let f = self.y.fraction(y)?;
        Some(f64::from(self.plot.bottom) - f * f64::from(self.plot.height()))
    }

    /// Computes the layout of `fig`; fails with `NoData`, `InvalidRange` or
    /// `InvalidSize`.
    pub fn compute(fig: &Figure) -> Result<Self, PlotError> {
        let (w, h) = (fig.width_px, fig.height_px);
        let side = MIN_SIDE_PX..=MAX_SIDE_PX;
        if !side.contains(&w) || !side.contains(&h) {
            return Err(PlotError::InvalidSize { title: fig.title.clone(), width: w, height: h });
        }
        let fixed_x = checked_range(fig, fig.x_range, fig.x_scale, "x")?;
        let fixed_y = checked_range(fig, fig.y_range, fig.y_scale, "y")?;
        let (ext_x, ext_y) = extents(fig, fixed_x, fixed_y)?;
        let base_x = fixed_x.unwrap_or_else(|| auto_range(ext_x.0, ext_x.1, fig.x_scale));
        let base_y = fixed_y.unwrap_or_else(|| auto_range(ext_y.0, ext_y.1, fig.y_scale));

        let tick_scale = if w >= 600 && h >= 400 { 2 } else { 1 };
        let label_scale = tick_scale;
        let title_scale = label_scale;
        let tick_h = text_height(tick_scale) as i32;
        let label_h = text_height(label_scale) as i32;

        let top = if fig.title.is_empty() { OUTER + tick_h / 2 } else { OUTER + text_height(title_scale) as i32 + 12 };
        let mut bottom = TICK_LABEL_GAP + tick_h + OUTER;
        if !fig.x_label.is_empty() {
            bottom += label_h + 8;
        }
        let left_base = if fig.y_label.is_empty() { OUTER } else { OUTER + label_h + 10 };
        let right_margin = OUTER + 8;
        let plot_h = (h as i32 - top - bottom).max(10);
        let y_max = (plot_h / (3 * tick_h)).clamp(2, 8) as usize;

        // The left margin depends on the y tick labels, which (with equal
        // aspect) depend on the plot width: iterate until the labels fit.
        let y_ticks0 = make_ticks(fig.y_scale, base_y, y_max);
        let margin_for = |t: &Ticks| left_base + max_label_width(t, tick_scale) + TICK_LABEL_GAP + 2;
        let solve = |left: i32| {
            let plot_w = (w as i32 - left - right_margin).max(10);
            let (xr, yr) = if fig.equal_aspect { equalize(base_x, base_y, plot_w, plot_h) } else { (base_x, base_y) };
            let y_ticks = make_ticks(fig.y_scale, yr, y_max);
            let need = margin_for(&y_ticks);
            (xr, yr, y_ticks, need)
        };
        let mut left = margin_for(&y_ticks0);
        let mut sol = solve(left);
        for _ in 0..3 {
            if sol.3 <= left {
                break;
            }
            left = sol.3;
            sol = solve(left);
        }
        let (xr, yr, y_ticks, _) = sol;
        let plot = PlotRect { left, top, right: (w as i32 - right_margin).max(left + 10), bottom: top + plot_h };
        let x_ticks = fitting_x_ticks(fig.x_scale, xr, plot.width(), tick_scale);
        Ok(Layout {
            width: w,
            height: h,
            plot,
            x: Axis { scale: fig.x_scale, lo: xr.0, hi: xr.1, ticks: x_ticks },
            y: Axis { scale: fig.y_scale, lo: yr.0, hi: yr.1, ticks: y_ticks },
            title_scale,
            label_scale,
            tick_scale,
        })
    }
}

/// Validates a fixed range and converts it to working space.
fn checked_range(
    fig: &Figure,
    range: Option<(f64, f64)>,
    scale: Scale,
    axis: &'static str,
) -> Result<Option<(f64, f64)>, PlotError> {
    let Some((lo, hi)) = range else {
        return Ok(None);
    };
    let err = |reason| PlotError::InvalidRange { title: fig.title.clone(), axis, lo, hi, reason };
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Err(err("lower end must be below upper end (and not NaN)"));
    }
    match (scale.transform(lo), scale.transform(hi)) {
        (Some(a), Some(b)) if b > a => Ok(Some((a, b))),
        _ if scale == Scale::Log10 => Err(err("log axis needs finite positive ends")),
        _ => Err(err("ends must be finite")),
    }
}

/// Working-space extents of the drawable data. Each axis' extent only uses
/// points inside the other axis' fixed range (when that leaves any).
type Span = (f64, f64);
fn extents(fig: &Figure, fx: Option<Span>, fy: Option<Span>) -> Result<(Span, Span), PlotError> {
    let empty = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut all_x, mut all_y, mut ex, mut ey) = (empty, empty, empty, empty);
    let grow = |e: &mut Span, v: f64| *e = (e.0.min(v), e.1.max(v));
    let inside = |r: Option<Span>, v: f64| match r {
        None => true,
        Some((lo, hi)) => v >= lo && v <= hi,
    };
    for s in &fig.series {
        for &(x, y) in &s.points {
            let (Some(tx), Some(ty)) = (fig.x_scale.transform(x), fig.y_scale.transform(y)) else {
                continue;
            };
            grow(&mut all_x, tx);
            grow(&mut all_y, ty);
            if inside(fy, ty) {
                grow(&mut ex, tx);
            }
            if inside(fx, tx) {
                grow(&mut ey, ty);
            }
        }
    }
    if all_x.0 > all_x.1 {
        return Err(PlotError::NoData { title: fig.title.clone() });
    }
    let pick = |e: Span, all: Span| if e.0 <= e.1 { e } else { all };
    Ok((pick(ex, all_x), pick(ey, all_y)))
}

fn make_ticks(scale: Scale, r: Span, max_count: usize) -> Ticks {
    match scale {
        Scale::Linear => linear_ticks(r.0, r.1, max_count),
        Scale::Log10 => log_ticks(r.0, r.1, max_count),
    }
}

fn max_label_width(t: &Ticks, scale: u32) -> i32 {
    t.labels.iter().map(|l| text_width(l, scale) as i32).max().unwrap_or(0)
}

/// Widens one of the ranges so both have the same units per pixel.
fn equalize(x: Span, y: Span, w_px: i32, h_px: i32) -> (Span, Span) {
    let (w, h) = (f64::from(w_px.max(1)), f64::from(h_px.max(1)));
    let u = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    if !(u.is_finite() && u > 0.0) {
        return (x, y);
    }
    let widen = |r: Span, px: f64| {
        let mid = r.0 * 0.5 + r.1 * 0.5;
        let half = u * px * 0.5;
        (mid - half, mid + half)
    };
    (widen(x, w), widen(y, h))
}

/// X ticks with as many labels as fit side by side without overlapping.
fn fitting_x_ticks(scale: Scale, r: Span, plot_w: i32, tick_scale: u32) -> Ticks {
    let gap = 12 * tick_scale as i32;
    let mut max = (plot_w / 60).clamp(2, 10) as usize;
    loop {
        let t = make_ticks(scale, r, max);
        let pos: Vec<f64> = t
            .major
            .iter()
            .filter_map(|&v| scale.transform(v))
            .map(|tv| (tv - r.0) / (r.1 - r.0) * f64::from(plot_w))
            .collect();
        let fits = pos.windows(2).zip(t.labels.windows(2)).all(|(p, l)| {
            let need = (text_width(&l[0], tick_scale) + text_width(&l[1], tick_scale)) as f64 / 2.0;
            p[1] - p[0] >= need + f64::from(gap)
        });
        if fits || max <= 2 {
            return t;
        }
        max -= 1;
    }
}
