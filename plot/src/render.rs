//! Drawing a figure onto a canvas given its [`Layout`]: grid, series,
//! annotations, legend, axes box, ticks and text.

use crate::layout::{Layout, PlotRect, OUTER, TICK_LABEL_GAP};
use crate::raster::{Canvas, Clip, Dash};
use crate::surface::Surface;
use crate::svg::Svg;
use crate::text::{fitting_scale, text_height, text_width, truncate};
use crate::{Axis, Figure, Series, Style};

const BLACK: [u8; 3] = [0, 0, 0];
const WHITE: [u8; 3] = [255, 255, 255];
const GRID: [u8; 3] = [225, 225, 225];
const LEGEND_EDGE: [u8; 3] = [90, 90, 90];

/// Renders `fig` laid out as `layout` into a new image.
pub(crate) fn draw_figure(fig: &Figure, layout: &Layout) -> image::RgbImage {
    let mut c = Canvas::new(layout.width, layout.height);
    draw_on(&mut c, fig, layout);
    c.finish()
}

/// The same drawing as an SVG document.
pub(crate) fn draw_svg(fig: &Figure, layout: &Layout) -> String {
    let mut s = Svg::new(layout.width, layout.height);
    draw_on(&mut s, fig, layout);
    s.finish()
}

fn draw_on<S: Surface>(c: &mut S, fig: &Figure, layout: &Layout) {
    let p = layout.plot;
    let inner = Clip { x0: p.left + 1, y0: p.top + 1, x1: p.right - 1, y1: p.bottom - 1 };
    c.set_clip(inner);
    draw_grid(c, layout);
    for s in &fig.series {
        draw_series(c, layout, s);
    }
    draw_annotations(c, fig, layout);
    draw_legend(c, fig, layout);
    c.reset_clip();
    c.rect_outline(p.left, p.top, p.right, p.bottom, BLACK);
    draw_ticks(c, layout);
    draw_labels(c, fig, layout);
}

fn tick_px(axis: &Axis, v: f64, lo_px: i32, len_px: i32) -> Option<i32> {
    let f = axis.fraction(v)?;
    (-1e-9..=1.0 + 1e-9).contains(&f).then(|| (f64::from(lo_px) + f * f64::from(len_px)).round() as i32)
}

fn x_tick_px(l: &Layout, v: f64) -> Option<i32> {
    tick_px(&l.x, v, l.plot.left, l.plot.width())
}

fn y_tick_px(l: &Layout, v: f64) -> Option<i32> {
    tick_px(&l.y, v, l.plot.bottom, -l.plot.height())
}

fn draw_grid(c: &mut impl Surface, l: &Layout) {
    let p = l.plot;
    for &v in &l.x.ticks.major {
        if let Some(x) = x_tick_px(l, v) {
            c.fill_rect(x, p.top, x, p.bottom, GRID);
        }
    }
    for &v in &l.y.ticks.major {
        if let Some(y) = y_tick_px(l, v) {
            c.fill_rect(p.left, y, p.right, y, GRID);
        }
    }
}

fn draw_series<S: Surface>(c: &mut S, l: &Layout, s: &Series) {
    let round = |q: (f64, f64)| (q.0.round() as i32, q.1.round() as i32);
    match s.style {
        Style::Line { width_px } | Style::Dashed { width_px } => {
            let dashed = matches!(s.style, Style::Dashed { .. });
            let mut dash = Dash::for_width(width_px);
            let mut prev: Option<(f64, f64)> = None;
            let mut run = 0usize;
            let flush_single = |c: &mut S, prev: Option<(f64, f64)>, run: usize| {
                if let (Some(q), 1) = (prev, run) {
                    let (x, y) = round(q);
                    c.disc(x, y, width_px.max(2) / 2 + 1, s.color);
                }
            };
            for &(x, y) in &s.points {
                match l.data_to_pixel(x, y) {
                    Some(q) => {
                        if let Some(p0) = prev {
                            c.line(p0, q, width_px, s.color, dashed.then_some(&mut dash));
                        }
                        prev = Some(q);
                        run += 1;
                    }
                    None => {
                        flush_single(c, prev, run);
                        prev = None;
                        run = 0;
                        dash.phase = 0.0;
                    }
                }
            }
            flush_single(c, prev, run);
        }
        Style::Points { radius_px } => {
            for &(x, y) in &s.points {
                if let Some(q) = l.data_to_pixel(x, y) {
                    let (px, py) = round(q);
                    if near(l.plot, px, py, radius_px) {
                        c.disc(px, py, radius_px, s.color);
                    }
                }
            }
        }
        Style::Markers { radius_px } => {
            for &(x, y) in &s.points {
                if let Some(q) = l.data_to_pixel(x, y) {
                    let (px, py) = round(q);
                    if near(l.plot, px, py, radius_px) {
                        draw_marker(c, px, py, radius_px, s.color);
                    }
                }
            }
        }
    }
}

/// Whether a symbol of radius `r` at `(x, y)` can touch the plot area.
fn near(p: PlotRect, x: i32, y: i32, r: u32) -> bool {
    let r = r.min(1000) as i32;
    x + r >= p.left && x - r <= p.right && y + r >= p.top && y - r <= p.bottom
}

fn draw_marker(c: &mut impl Surface, x: i32, y: i32, r: u32, color: [u8; 3]) {
    let r = r.max(2);
    c.ring(x, y, r, (r / 3).max(1), color);
    c.disc(x, y, (r / 4).max(1), color);
}

fn draw_annotations(c: &mut impl Surface, fig: &Figure, l: &Layout) {
    let sc = l.tick_scale;
    let th = text_height(sc) as i32;
    for a in &fig.annotations {
        let Some((fx, fy)) = l.data_to_pixel(a.x, a.y) else {
            continue;
        };
        if !(fx.abs() < 1e9 && fy.abs() < 1e9) {
            continue;
        }
        let (px, py) = (fx.round() as i32, fy.round() as i32);
        let tw = text_width(&a.text, sc) as i32;
        let off = 8 + sc as i32 * 2;
        let mut x = px + off;
        if x + tw > l.plot.right - 2 && px - off - tw > l.plot.left + 2 {
            x = px - off - tw;
        }
        let mut y = py - off - th;
        if y < l.plot.top + 2 {
            y = py + off;
        }
        // A one-pixel white halo keeps the text legible over data.
        for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
            c.text(x + dx, y + dy, &a.text, sc, WHITE);
        }
        c.text(x, y, &a.text, sc, a.color);
    }
}

fn legend_sample(c: &mut impl Surface, s: &Series, x: i32, y_mid: i32, w: i32) {
    match s.style {
        Style::Line { width_px } | Style::Dashed { width_px } => {
            let mut dash = Dash::for_width(width_px);
            let dashed = matches!(s.style, Style::Dashed { .. }).then_some(&mut dash);
            let (a, b) = ((f64::from(x), f64::from(y_mid)), (f64::from(x + w), f64::from(y_mid)));
            c.line(a, b, width_px.min(6), s.color, dashed);
        }
        Style::Points { radius_px } => {
            let r = radius_px.clamp(2, 5);
            for i in 0..3 {
                c.disc(x + w * (2 * i + 1) / 6, y_mid, r, s.color);
            }
        }
        Style::Markers { radius_px } => draw_marker(c, x + w / 2, y_mid, radius_px.clamp(3, 8), s.color),
    }
}

fn draw_legend(c: &mut impl Surface, fig: &Figure, l: &Layout) {
    let entries: Vec<&Series> = fig.series.iter().filter(|s| !s.name.is_empty()).collect();
    if entries.is_empty() {
        return;
    }
    let sc = l.tick_scale;
    let th = text_height(sc) as i32;
    let (pad, sample_w, inset) = (6 * sc as i32, 14 * sc as i32 + 4, 8);
    let row_h = th.max(16) + 4 * sc as i32;
    let p = l.plot;
    let max_text = (p.width() - 2 * inset - 3 * pad - sample_w).max(8);
    let max_chars = (max_text / text_width("W", sc) as i32).max(1) as usize;
    let names: Vec<String> = entries.iter().map(|s| truncate(&s.name, max_chars)).collect();
    let text_w = names.iter().map(|n| text_width(n, sc) as i32).max().unwrap_or(0);
    let box_w = pad + sample_w + pad + text_w + pad;
    let box_h = (pad + row_h * names.len() as i32 + pad - 4 * sc as i32).min(p.height() - 2 * inset);
    let (x0, y0) = legend_corner(fig, l, box_w, box_h, inset);
    c.fill_rect(x0, y0, x0 + box_w, y0 + box_h, WHITE);
    c.rect_outline(x0, y0, x0 + box_w, y0 + box_h, LEGEND_EDGE);
    for (i, (s, name)) in entries.iter().zip(&names).enumerate() {
        let top = y0 + pad + i as i32 * row_h;
        if top + th > y0 + box_h {
            break;
        }
        legend_sample(c, s, x0 + pad, top + th / 2, sample_w);
        c.text(x0 + pad + sample_w + pad, top, name, sc, BLACK);
    }
}

/// Top-left corner of the legend box: the corner of the plot area covering
/// the fewest data points (ties prefer top-right, top-left, bottom-right).
fn legend_corner(fig: &Figure, l: &Layout, w: i32, h: i32, inset: i32) -> (i32, i32) {
    let p = l.plot;
    let corners = [
        (p.right - inset - w, p.top + inset),
        (p.left + inset, p.top + inset),
        (p.right - inset - w, p.bottom - inset - h),
        (p.left + inset, p.bottom - inset - h),
    ];
    let mut counts = [0usize; 4];
    for s in &fig.series {
        let mut prev: Option<(f64, f64)> = None;
        for &(x, y) in &s.points {
            let q = l.data_to_pixel(x, y);
            let mid = match (prev, q) {
                (Some(a), Some(b)) => Some(((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0)),
                _ => None,
            };
            for (px, py) in q.into_iter().chain(mid) {
                for (k, &(cx, cy)) in corners.iter().enumerate() {
                    let m = 4.0;
                    let inside = px >= f64::from(cx) - m
                        && px <= f64::from(cx + w) + m
                        && py >= f64::from(cy) - m
                        && py <= f64::from(cy + h) + m;
                    counts[k] += usize::from(inside);
                }
            }
            prev = q;
        }
    }
    let best = (0..4).min_by_key(|&k| (counts[k], k)).unwrap_or(0);
    corners[best]
}

fn draw_ticks(c: &mut impl Surface, l: &Layout) {
    let p = l.plot;
    let (major, minor) = (6, 3);
    for (vals, len) in [(&l.x.ticks.major, major), (&l.x.ticks.minor, minor)] {
        for &v in vals {
            if let Some(x) = x_tick_px(l, v) {
                c.fill_rect(x, p.bottom - len, x, p.bottom, BLACK);
                c.fill_rect(x, p.top, x, p.top + len, BLACK);
            }
        }
    }
    for (vals, len) in [(&l.y.ticks.major, major), (&l.y.ticks.minor, minor)] {
        for &v in vals {
            if let Some(y) = y_tick_px(l, v) {
                c.fill_rect(p.left, y, p.left + len, y, BLACK);
                c.fill_rect(p.right - len, y, p.right, y, BLACK);
            }
        }
    }
    let sc = l.tick_scale;
    let th = text_height(sc) as i32;
    let (w, h) = (l.width as i32, l.height as i32);
    for (v, label) in l.x.ticks.major.iter().zip(&l.x.ticks.labels) {
        if let Some(x) = x_tick_px(l, *v) {
            let tw = text_width(label, sc) as i32;
            let lx = (x - tw / 2).clamp(0, (w - tw).max(0));
            c.text(lx, p.bottom + TICK_LABEL_GAP, label, sc, BLACK);
        }
    }
    for (v, label) in l.y.ticks.major.iter().zip(&l.y.ticks.labels) {
        if let Some(y) = y_tick_px(l, *v) {
            let tw = text_width(label, sc) as i32;
            let ly = (y - th / 2).clamp(0, (h - th).max(0));
            c.text(p.left - TICK_LABEL_GAP - tw, ly, label, sc, BLACK);
        }
    }
}

fn draw_labels(c: &mut impl Surface, fig: &Figure, l: &Layout) {
    let p = l.plot;
    let w = l.width as i32;
    let centre_x = (p.left + p.right) / 2;
    let place = |tw: i32| (centre_x - tw / 2).clamp(0, (w - tw).max(0));
    if !fig.title.is_empty() {
        let max_w = (w - 2 * OUTER) as u32;
        let sc = fitting_scale(&fig.title, l.title_scale, max_w);
        let title = truncate(&fig.title, (max_w / text_width("W", sc)) as usize);
        let tw = text_width(&title, sc) as i32;
        c.text(place(tw), OUTER, &title, sc, BLACK);
    }
    if !fig.x_label.is_empty() {
        let max_w = (w - 2 * OUTER) as u32;
        let sc = fitting_scale(&fig.x_label, l.label_scale, max_w);
        let label = truncate(&fig.x_label, (max_w / text_width("W", sc)) as usize);
        let tw = text_width(&label, sc) as i32;
        let y = p.bottom + TICK_LABEL_GAP + text_height(l.tick_scale) as i32 + 8;
        c.text(place(tw), y, &label, sc, BLACK);
    }
    if !fig.y_label.is_empty() {
        let max_h = (l.height as i32 - 2 * OUTER) as u32;
        let sc = fitting_scale(&fig.y_label, l.label_scale, max_h);
        let label = truncate(&fig.y_label, (max_h / text_width("W", sc)) as usize);
        let tw = text_width(&label, sc) as i32;
        let centre_y = (p.top + p.bottom) / 2;
        let bottom = (centre_y + tw / 2).clamp(tw.min(l.height as i32 - 1), l.height as i32 - 1);
        c.text_up(OUTER, bottom, &label, sc, BLACK);
    }
}
