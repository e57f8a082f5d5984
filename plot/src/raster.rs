//! Pixel-level drawing on an RGB buffer with a clip rectangle: thick and
//! dashed anti-aliased lines (each pixel's coverage from its distance to the
//! segment; the segments that continue one another are one stroke, each
//! pixel blended once with its largest coverage, so joints do not darken),
//! discs, rings and rectangles.

use std::collections::HashMap;

use image::RgbImage;

/// Inclusive pixel rectangle used for clipping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Clip {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

/// State of a dash pattern carried along a polyline.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Dash {
    /// Length of the drawn part in pixels.
    pub on: f64,
    /// Length of the gap in pixels.
    pub off: f64,
    /// Distance already travelled in the current period.
    pub phase: f64,
}

impl Dash {
    pub fn for_width(width: u32) -> Self {
        let w = f64::from(width.max(1));
        Dash { on: 6.0 + 3.0 * w, off: 3.0 + 2.0 * w, phase: 0.0 }
    }

    /// Whether the pattern is "on" at distance `phase` into a period.
    pub(crate) fn is_on_at(&self, phase: f64) -> bool {
        phase % (self.on + self.off) < self.on
    }

    pub(crate) fn advance(&mut self, d: f64) {
        let period = self.on + self.off;
        if d.is_finite() {
            self.phase = (self.phase + d) % period;
        }
    }
}

/// The line being drawn: its pen, its last point and each touched pixel's
/// largest coverage so far.
struct Stroke {
    colour: [u8; 3],
    width: u32,
    last: (f64, f64),
    coverage: HashMap<(i32, i32), f32>,
}

/// An image plus the current clip rectangle.
pub(crate) struct Canvas {
    pub img: RgbImage,
    clip: Clip,
    stroke: Option<Stroke>,
}

impl Canvas {
    pub fn new(width: u32, height: u32) -> Self {
        let img = RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
        let mut c = Canvas { img, clip: Clip { x0: 0, y0: 0, x1: 0, y1: 0 }, stroke: None };
        c.reset_clip();
        c
    }

    /// The finished image (the open stroke blended in).
    pub fn finish(mut self) -> RgbImage {
        self.flush_stroke();
        self.img
    }

    fn flush_stroke(&mut self) {
        let Some(stroke) = self.stroke.take() else { return };
        for (&(x, y), &a) in &stroke.coverage {
            self.blend(x, y, stroke.colour, a);
        }
    }

    /// `c` over the pixel with opacity `a` (0..=1).
    pub fn blend(&mut self, x: i32, y: i32, c: [u8; 3], a: f32) {
        if self.stroke.is_some() {
            self.flush_stroke();
        }
        let k = self.clip;
        if !(a > 0.0) || x < k.x0 || x > k.x1 || y < k.y0 || y > k.y1 {
            return;
        }
        let a = a.min(1.0);
        let i = (y as usize * self.img.width() as usize + x as usize) * 3;
        let buf: &mut [u8] = &mut self.img;
        for (old, new) in buf[i..i + 3].iter_mut().zip(c) {
            *old = (f32::from(*old) * (1.0 - a) + f32::from(new) * a).round() as u8;
        }
    }

    fn full(&self) -> Clip {
        Clip { x0: 0, y0: 0, x1: self.img.width() as i32 - 1, y1: self.img.height() as i32 - 1 }
    }

    /// Restricts drawing to `clip` intersected with the image.
    pub fn set_clip(&mut self, clip: Clip) {
        self.flush_stroke();
        let f = self.full();
        self.clip = Clip { x0: clip.x0.max(f.x0), y0: clip.y0.max(f.y0), x1: clip.x1.min(f.x1), y1: clip.y1.min(f.y1) };
    }

    pub fn reset_clip(&mut self) {
        self.flush_stroke();
        self.clip = self.full();
    }

    #[inline]
    pub fn put(&mut self, x: i32, y: i32, c: [u8; 3]) {
        if self.stroke.is_some() {
            self.flush_stroke();
        }
        let k = self.clip;
        if x < k.x0 || x > k.x1 || y < k.y0 || y > k.y1 {
            return;
        }
        let i = (y as usize * self.img.width() as usize + x as usize) * 3;
        let buf: &mut [u8] = &mut self.img;
        buf[i..i + 3].copy_from_slice(&c);
    }

    /// Filled rectangle, corners inclusive.
    pub fn fill_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        let k = self.clip;
        for y in y0.max(k.y0)..=y1.min(k.y1) {
            for x in x0.max(k.x0)..=x1.min(k.x1) {
                self.put(x, y, c);
            }
        }
    }

    /// One-pixel rectangle outline, corners inclusive.
    pub fn rect_outline(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        self.fill_rect(x0, y0, x1, y0, c);
        self.fill_rect(x0, y1, x1, y1, c);
        self.fill_rect(x0, y0, x0, y1, c);
        self.fill_rect(x1, y0, x1, y1, c);
    }

    /// Filled disc of radius `r` (0 gives a single pixel).
    pub fn disc(&mut self, cx: i32, cy: i32, r: u32, c: [u8; 3]) {
        let r = r.min(1000) as i32;
        let rr = r * r + r; // slightly rounder than r*r for small radii
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= rr {
                    self.put(cx + dx, cy + dy, c);
                }
            }
        }
    }

    /// Circle outline of radius `r` and the given ring thickness.
    pub fn ring(&mut self, cx: i32, cy: i32, r: u32, thickness: u32, c: [u8; 3]) {
        let r = r.min(1000) as i32;
        let inner = (r - thickness.max(1) as i32).max(0);
        let outer2 = r * r + r;
        let inner2 = inner * inner + inner;
        for dy in -r..=r {
            for dx in -r..=r {
                let d2 = dx * dx + dy * dy;
                if d2 <= outer2 && d2 > inner2 {
                    self.put(cx + dx, cy + dy, c);
                }
            }
        }
    }

    /// Line from `(x0, y0)` to `(x1, y1)` (pixel coordinates, any magnitude)
    /// with the given pen width, round ends, anti-aliased; clipped first in
    /// floating point so that far off-screen coordinates cost nothing. With
    /// `dash`, the pattern state carries over so consecutive segments of a
    /// polyline stay in phase.
    pub fn line(&mut self, p0: (f64, f64), p1: (f64, f64), width: u32, c: [u8; 3], dash: Option<&mut Dash>) {
        let width = width.clamp(1, 64);
        let continues = self.stroke.as_ref().is_some_and(|s| {
            s.colour == c && s.width == width && (s.last.0 - p0.0).abs() < 1e-9 && (s.last.1 - p0.1).abs() < 1e-9
        });
        if !continues {
            self.flush_stroke();
            self.stroke = Some(Stroke { colour: c, width, last: p0, coverage: HashMap::new() });
        }
        let r = f64::from(width) / 2.0;
        let pad = r + 2.0;
        let k = self.clip;
        let bounds = (f64::from(k.x0) - pad, f64::from(k.y0) - pad, f64::from(k.x1) + pad, f64::from(k.y1) + pad);
        let total = (p1.0 - p0.0).hypot(p1.1 - p0.1);
        let clipped = clip_segment(p0, p1, bounds);
        if let Some(s) = self.stroke.as_mut() {
            s.last = p1;
        }
        let Some((t0, t1)) = clipped else {
            if let Some(d) = dash {
                d.advance(total);
            }
            return;
        };
        let lerp = |t: f64| (p0.0 + (p1.0 - p0.0) * t, p0.1 + (p1.1 - p0.1) * t);
        let (a, b) = (lerp(t0), lerp(t1));
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let phase = dash.as_deref().map(|d| (d.phase + total * t0, *d));
        let Some(stroke) = self.stroke.as_mut() else { return };
        let mut cover = |x: i32, y: i32| {
            let (px, py) = (f64::from(x), f64::from(y));
            let t = if len2 > 0.0 { (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let d = (px - (a.0 + dx * t)).hypot(py - (a.1 + dy * t));
            let cov = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
            if cov <= 0.0 {
                return;
            }
            if let Some((ph, pattern)) = phase {
                if !pattern.is_on_at(ph + t * len2.sqrt()) {
                    return;
                }
            }
            let e = stroke.coverage.entry((x, y)).or_insert(0.0);
            *e = e.max(cov);
        };
        // walk the longer axis; across it, the pixels within reach of the pen
        let reach = |slope: f64| (r * (1.0 + slope * slope).sqrt() + 1.5).ceil() as i32;
        if dx.abs() >= dy.abs() {
            let (lo, hi) = ((a.0.min(b.0) - r - 1.0).floor() as i32, (a.0.max(b.0) + r + 1.0).ceil() as i32);
            let slope = if dx != 0.0 { dy / dx } else { 0.0 };
            let w = reach(slope);
            for x in lo.max(k.x0)..=hi.min(k.x1) {
                let t = if dx != 0.0 { ((f64::from(x) - a.0) / dx).clamp(0.0, 1.0) } else { 0.0 };
                let yc = (a.1 + dy * t).round() as i32;
                for y in (yc - w).max(k.y0)..=(yc + w).min(k.y1) {
                    cover(x, y);
                }
            }
        } else {
            let (lo, hi) = ((a.1.min(b.1) - r - 1.0).floor() as i32, (a.1.max(b.1) + r + 1.0).ceil() as i32);
            let w = reach(dx / dy);
            for y in lo.max(k.y0)..=hi.min(k.y1) {
                let t = ((f64::from(y) - a.1) / dy).clamp(0.0, 1.0);
                let xc = (a.0 + dx * t).round() as i32;
                for x in (xc - w).max(k.x0)..=(xc + w).min(k.x1) {
                    cover(x, y);
                }
            }
        }
        if let Some(d) = dash {
            d.advance(total);
        }
    }
}

/// Liang–Barsky: parameter interval `[t0, t1]` of the segment inside
/// `(xmin, ymin, xmax, ymax)`, or `None` when it misses (or is not finite).
fn clip_segment(p0: (f64, f64), p1: (f64, f64), b: (f64, f64, f64, f64)) -> Option<(f64, f64)> {
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    if ![p0.0, p0.1, p1.0, p1.1, dx, dy].iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    let checks = [(-dx, p0.0 - b.0), (dx, b.2 - p0.0), (-dy, p0.1 - b.1), (dy, b.3 - p0.1)];
    for (p, q) in checks {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}
