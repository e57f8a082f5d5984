//! Read-out windows of a multi-window camera: the image regions a tracker
//! will read in the next frame, as convex quadrilaterals in pixel
//! coordinates (pixel-centre convention), and the pixels they hold, as
//! spans of image rows.
//!
//! A camera that reads out windows draws and delivers only the pixels of
//! [`RowSpans`]; a detector reading such a frame checks each read against
//! the same spans, so a pixel outside them is never taken for data.

use nalgebra::Vector2;

/// Most windows one frame carries (bounds the wire sample).
pub const MAX_WINDOWS: usize = 128;

/// One window: a convex quadrilateral (corners in order, either sense).
pub type Quad = [Vector2<f64>; 4];

/// The windows the next frame should hold, or a request for a full frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Windows {
    /// Whether the next frame must be read out whole (the first frame, a
    /// tracker that lost an edge, more windows than [`MAX_WINDOWS`]).
    pub full: bool,
    pub quads: Vec<Quad>,
}

impl Windows {
    /// A request for a full frame.
    pub fn full() -> Self {
        Self { full: true, quads: Vec::new() }
    }

    /// Empties it into a request for windows (none yet).
    pub fn clear(&mut self) {
        self.full = false;
        self.quads.clear();
    }

    /// Adds a window; more than [`MAX_WINDOWS`] turns the request into a
    /// full frame.
    pub fn push(&mut self, quad: Quad) {
        if self.quads.len() == MAX_WINDOWS {
            self.full = true;
        } else {
            self.quads.push(quad);
        }
    }
}

/// The quadrilateral `a → b` swept `half_width` px either side along the
/// unit normal `n` of the segment, and extended `half_width` px beyond
/// each end: the band a detector reads around the segment.
pub fn band(a: &Vector2<f64>, b: &Vector2<f64>, n: &Vector2<f64>, half_width: f64, extend: f64) -> Quad {
    let d = Vector2::new(-n.y, n.x);
    let (a, b) =
        if (b - a).dot(&d) >= 0.0 { (a - d * extend, b + d * extend) } else { (a + d * extend, b - d * extend) };
    let o = n * half_width;
    [a - o, b - o, b + o, a + o]
}

/// The pixels a set of windows holds: per image row, sorted, disjoint,
/// non-adjacent inclusive spans `x0..=x1` of pixel columns.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RowSpans {
    width: u32,
    height: u32,
    /// Row `y`'s spans are `spans[rows[y]..rows[y + 1]]`; empty for a full frame.
    rows: Vec<u32>,
    spans: Vec<(u16, u16)>,
    /// Scratch: each window's (y, x0, x1), then the same by row.
    raw: Vec<(u16, u16, u16)>,
    by_row: Vec<(u16, u16)>,
    full: bool,
}

impl RowSpans {
    /// The spans of `windows` in a `width × height` image (every pixel for
    /// a full frame). Reuses its buffers: no allocation once grown.
    pub fn build(&mut self, windows: &Windows, width: u32, height: u32) {
        self.width = width;
        self.height = height;
        self.full = windows.full || width > u32::from(u16::MAX) + 1 || height > u32::from(u16::MAX) + 1;
        self.rows.clear();
        self.spans.clear();
        self.raw.clear();
        if self.full {
            return;
        }
        for quad in &windows.quads {
            if quad.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
                continue;
            }
            let (lo, hi) = quad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
            let y0 = lo.ceil().max(0.0);
            let y1 = hi.floor().min(f64::from(height) - 1.0);
            if !(y0 <= y1) {
                continue;
            }
            for y in (y0 as u32)..=(y1 as u32) {
                let Some((a, b)) = row_extent(quad, f64::from(y), 0.0) else { continue };
                let x0 = a.ceil().max(0.0);
                let x1 = b.floor().min(f64::from(width) - 1.0);
                if x0 <= x1 {
                    self.raw.push((y as u16, x0 as u16, x1 as u16));
                }
            }
        }
        // by row (a counting sort: `rows` counts, then starts), then each
        // row's stretches sorted and merged
        let h = height as usize;
        self.rows.resize(h + 1, 0);
        for &(y, _, _) in &self.raw {
            self.rows[usize::from(y) + 1] += 1;
        }
        for y in 0..h {
            self.rows[y + 1] += self.rows[y];
        }
        self.by_row.clear();
        self.by_row.resize(self.raw.len(), (0, 0));
        for &(y, x0, x1) in &self.raw {
            let next = &mut self.rows[usize::from(y)];
            self.by_row[*next as usize] = (x0, x1);
            *next += 1;
        }
        // `rows[y]` is now row y's end: row y's stretches start at `rows[y − 1]`
        let mut start = 0usize;
        for y in 0..h {
            let end = self.rows[y] as usize;
            self.rows[y] = self.spans.len() as u32;
            let row = &mut self.by_row[start..end];
            row.sort_unstable();
            let first = self.spans.len();
            for &(x0, x1) in row.iter() {
                match self.spans[first..].last_mut() {
                    Some(last) if u32::from(x0) <= u32::from(last.1) + 1 => last.1 = last.1.max(x1),
                    _ => self.spans.push((x0, x1)),
                }
            }
            start = end;
        }
        self.rows[h] = self.spans.len() as u32;
    }

    /// Makes this a copy of `other`, reusing its buffers.
    pub fn assign(&mut self, other: &RowSpans) {
        self.width = other.width;
        self.height = other.height;
        self.full = other.full;
        self.rows.clone_from(&other.rows);
        self.spans.clone_from(&other.spans);
    }

    /// Every pixel of a `width × height` image.
    pub fn full(width: u32, height: u32) -> Self {
        let mut s = Self::default();
        s.build(&Windows::full(), width, height);
        s
    }

    /// Whether they hold every pixel.
    pub fn is_full(&self) -> bool {
        self.full
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Row `y`'s spans for windows (none for a full frame, whose pixels
    /// [`RowSpans::covers`] and [`RowSpans::each_in`] take as one span a
    /// row; none outside the image).
    pub fn row(&self, y: u32) -> &[(u16, u16)] {
        if y >= self.height || self.full {
            return &[];
        }
        &self.spans[self.rows[y as usize] as usize..self.rows[y as usize + 1] as usize]
    }

    /// Whether pixels `x0..=x1` of row `y` are all held.
    pub fn covers(&self, y: i64, x0: i64, x1: i64) -> bool {
        if y < 0 || x0 < 0 || x1 < x0 || y >= i64::from(self.height) || x1 >= i64::from(self.width) {
            return false;
        }
        if self.full {
            return true;
        }
        self.row(y as u32).iter().any(|&(a, b)| i64::from(a) <= x0 && x1 <= i64::from(b))
    }

    /// Calls `f(x0..=x1)` for each stretch of `x0..=x1` in row `y` that
    /// they hold, left to right.
    pub fn each_in(&self, y: u32, x0: u32, x1: u32, mut f: impl FnMut(u32, u32)) {
        if self.full {
            if y < self.height && x0 <= x1 && x0 < self.width {
                f(x0, x1.min(self.width - 1));
            }
            return;
        }
        for &(a, b) in self.row(y) {
            let (a, b) = (u32::from(a).max(x0), u32::from(b).min(x1));
            if a <= b {
                f(a, b);
            }
        }
    }

    /// How many pixels they hold.
    pub fn pixels(&self) -> u64 {
        if self.full {
            return u64::from(self.width) * u64::from(self.height);
        }
        self.spans.iter().map(|&(a, b)| u64::from(b - a) + 1).sum()
    }
}

/// The x extent of the convex polygon `pts` over the horizontal band
/// `[y − reach, y + reach]` (the line `y` for `reach = 0`), or `None` when
/// the band misses it.
pub fn row_extent(pts: &[Vector2<f64>], y: f64, reach: f64) -> Option<(f64, f64)> {
    let (y0, y1) = (y - reach, y + reach);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = pts.len();
    for e in 0..n {
        let (p, q) = (pts[e], pts[(e + 1) % n]);
        let (a, b) = if p.y <= q.y { (p, q) } else { (q, p) };
        if b.y < y0 || a.y > y1 {
            continue;
        }
        let x_at = |yy: f64| if b.y - a.y < 1e-12 { a.x } else { a.x + (b.x - a.x) * (yy - a.y) / (b.y - a.y) };
        for yy in [y0.max(a.y), y1.min(b.y)] {
            let x = x_at(yy);
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inside(q: &Quad, p: &Vector2<f64>) -> bool {
        let side = |i: usize| (q[(i + 1) % 4] - q[i]).perp(&(p - q[i]));
        (0..4).all(|i| side(i) >= -1e-9) || (0..4).all(|i| side(i) <= 1e-9)
    }

    /// The spans hold exactly the pixels whose centre lies in a window,
    /// once each, clipped to the image; a full frame holds every pixel.
    #[test]
    fn spans_hold_exactly_the_pixel_centres_inside_the_windows() {
        let (w, h) = (97u32, 61u32);
        let mut windows = Windows::default();
        let n = |a: f64| Vector2::new(a.cos(), a.sin());
        windows.push(band(&Vector2::new(10.3, 5.2), &Vector2::new(60.7, 40.1), &n(2.3), 3.4, 1.0));
        windows.push(band(&Vector2::new(55.0, 2.0), &Vector2::new(58.5, 58.0), &n(0.05), 2.2, 0.5));
        windows.push(band(&Vector2::new(-5.0, 50.0), &Vector2::new(120.0, 52.5), &n(1.6), 1.5, 0.0));
        let mut spans = RowSpans::default();
        spans.build(&windows, w, h);
        let mut count = 0;
        for y in 0..h {
            let row = spans.row(y);
            assert!(row.windows(2).all(|p| u32::from(p[0].1) + 1 < u32::from(p[1].0)), "row {y}: {row:?}");
            for x in 0..w {
                let p = Vector2::new(f64::from(x), f64::from(y));
                let want = windows.quads.iter().any(|q| inside(q, &p));
                assert_eq!(spans.covers(i64::from(y), i64::from(x), i64::from(x)), want, "({x}, {y})");
                count += u64::from(want);
            }
        }
        assert_eq!(spans.pixels(), count);
        assert!(count > 500, "{count}");
        assert!(!spans.covers(-1, 0, 0) && !spans.covers(0, -1, 0) && !spans.covers(0, 0, i64::from(w)));
        let full = RowSpans::full(w, h);
        assert!(full.is_full() && full.covers(60, 0, 96) && !full.covers(61, 0, 0));
        assert_eq!(full.pixels(), u64::from(w * h));
        let mut seen = 0;
        full.each_in(3, 90, 200, |a, b| seen += b - a + 1);
        assert_eq!(seen, 7);
    }

    /// More windows than the wire carries ask for a full frame.
    #[test]
    fn too_many_windows_ask_for_a_full_frame() {
        let mut windows = Windows::default();
        let q = band(&Vector2::new(1.0, 1.0), &Vector2::new(5.0, 1.0), &Vector2::new(0.0, 1.0), 1.0, 0.0);
        for _ in 0..MAX_WINDOWS {
            windows.push(q);
        }
        assert!(!windows.full);
        windows.push(q);
        assert!(windows.full && windows.quads.len() == MAX_WINDOWS);
        let mut spans = RowSpans::default();
        spans.build(&windows, 10, 10);
        assert!(spans.is_full());
    }
}
