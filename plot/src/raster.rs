//! Pixel-level drawing on an RGB buffer with a clip rectangle: thick and
//! dashed Bresenham lines, discs, rings and rectangles. No anti-aliasing.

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
    fn is_on_at(&self, phase: f64) -> bool {
        phase % (self.on + self.off) < self.on
    }

    fn advance(&mut self, d: f64) {
        let period = self.on + self.off;
        if d.is_finite() {
            self.phase = (self.phase + d) % period;
        }
    }
}

/// An image plus the current clip rectangle.
pub(crate) struct Canvas {
    pub img: RgbImage,
    clip: Clip,
    /// Offsets of a filled disc used as the pen for thick lines.
    pen: Vec<(i32, i32)>,
    pen_width: u32,
}

impl Canvas {
    pub fn new(width: u32, height: u32) -> Self {
        let img = RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
        let mut c = Canvas { img, clip: Clip { x0: 0, y0: 0, x1: 0, y1: 0 }, pen: vec![(0, 0)], pen_width: 1 };
        c.reset_clip();
        c
    }

    fn full(&self) -> Clip {
        Clip { x0: 0, y0: 0, x1: self.img.width() as i32 - 1, y1: self.img.height() as i32 - 1 }
    }

    /// Restricts drawing to `clip` intersected with the image.
    pub fn set_clip(&mut self, clip: Clip) {
        let f = self.full();
        self.clip = Clip { x0: clip.x0.max(f.x0), y0: clip.y0.max(f.y0), x1: clip.x1.min(f.x1), y1: clip.y1.min(f.y1) };
    }

    pub fn reset_clip(&mut self) {
        self.clip = self.full();
    }

    #[inline]
    pub fn put(&mut self, x: i32, y: i32, c: [u8; 3]) {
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

    fn set_pen(&mut self, width: u32) {
        let width = width.clamp(1, 64);
        if width == self.pen_width {
            return;
        }
        self.pen_width = width;
        self.pen.clear();
        // Disc of diameter `width` centred on the pixel (offset for even widths).
        let w = width as i32;
        let lo = -(w - 1) / 2;
        let c = f64::from(w - 1) / 2.0 + f64::from(lo);
        let r2 = (f64::from(w) / 2.0).powi(2) + 0.25;
        for dy in lo..lo + w {
            for dx in lo..lo + w {
                let (fx, fy) = (f64::from(dx) - c, f64::from(dy) - c);
                if fx * fx + fy * fy <= r2 {
                    self.pen.push((dx, dy));
                }
            }
        }
    }

    #[inline]
    fn stamp(&mut self, x: i32, y: i32, c: [u8; 3]) {
        if self.pen_width == 1 {
            self.put(x, y, c);
            return;
        }
        for i in 0..self.pen.len() {
            let (dx, dy) = self.pen[i];
            self.put(x + dx, y + dy, c);
        }
    }

    /// Line from `(x0, y0)` to `(x1, y1)` (pixel coordinates, any magnitude)
    /// with the given pen width, clipped first in floating point so that far
    /// off-screen coordinates cost nothing. With `dash`, the pattern state
    /// carries over so consecutive segments of a polyline stay in phase.
    pub fn line(&mut self, p0: (f64, f64), p1: (f64, f64), width: u32, c: [u8; 3], dash: Option<&mut Dash>) {
        self.set_pen(width);
        let pad = f64::from(self.pen_width) + 1.0;
        let k = self.clip;
        let bounds = (f64::from(k.x0) - pad, f64::from(k.y0) - pad, f64::from(k.x1) + pad, f64::from(k.y1) + pad);
        let total = (p1.0 - p0.0).hypot(p1.1 - p0.1);
        let Some((t0, t1)) = clip_segment(p0, p1, bounds) else {
            if let Some(d) = dash {
                d.advance(total);
            }
            return;
        };
        let lerp = |t: f64| (p0.0 + (p1.0 - p0.0) * t, p0.1 + (p1.1 - p0.1) * t);
        let (a, b) = (lerp(t0), lerp(t1));
        let (mut x, mut y) = (a.0.round() as i32, a.1.round() as i32);
        let (xe, ye) = (b.0.round() as i32, b.1.round() as i32);
        // Dash phase at `a`, and unit direction to measure distance along
        // the segment, so that even sub-pixel segments keep the pattern.
        let phase0 = dash.as_deref().map(|d| d.phase + total * t0);
        let (ux, uy) =
            if total > 0.0 && total.is_finite() { ((p1.0 - p0.0) / total, (p1.1 - p0.1) / total) } else { (0.0, 0.0) };
        let dx = (xe - x).abs();
        let dy = -(ye - y).abs();
        let sx = if x < xe { 1 } else { -1 };
        let sy = if y < ye { 1 } else { -1 };
        let mut err = dx + dy;
        loop {
            let on = match (phase0, dash.as_deref()) {
                (Some(ph), Some(d)) => {
                    let along = (f64::from(x) - a.0) * ux + (f64::from(y) - a.1) * uy;
                    d.is_on_at(ph + along.max(0.0))
                }
                _ => true,
            };
            if on {
                self.stamp(x, y, c);
            }
            if x == xe && y == ye {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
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
