//! A frame as the detector reads it: an 8-bit grey image borrowed from the
//! caller, whole or read out in windows (then only the pixels the windows
//! hold may be read).

use kinematics::windows::RowSpans;

/// An 8-bit grey image borrowed from the caller (row-major, `width` bytes a
/// row), whole or read out in windows.
#[derive(Debug, Clone, Copy)]
pub struct GreyImage<'a> {
    pub data: &'a [u8],
    pub width: u32,
    pub height: u32,
    /// The pixels the frame holds when it was read out in windows: the
    /// detector reads no other (`None`: every pixel).
    pub windows: Option<&'a RowSpans>,
}

impl<'a> GreyImage<'a> {
    /// `None` when the buffer does not hold `width × height` bytes.
    pub fn new(data: &'a [u8], width: u32, height: u32) -> Option<Self> {
        (data.len() == width as usize * height as usize && width > 1 && height > 1).then_some(Self {
            data,
            width,
            height,
            windows: None,
        })
    }

    /// The same frame, holding only the pixels of `windows` (a full
    /// [`RowSpans`] holds every pixel); `None` when their size is not the frame's.
    pub fn windowed(self, windows: &'a RowSpans) -> Option<Self> {
        (windows.size() == (self.width, self.height))
            .then_some(Self { windows: (!windows.is_full()).then_some(windows), ..self })
    }

    /// Whether pixels `x0..=x1` of row `y` are in the frame and held by it.
    #[inline]
    pub fn holds(&self, y: i64, x0: i64, x1: i64) -> bool {
        match self.windows {
            Some(w) => w.covers(y, x0, x1),
            None => y >= 0 && x0 >= 0 && x0 <= x1 && y < i64::from(self.height) && x1 < i64::from(self.width),
        }
    }

    /// Whether the pixels the bilinear [`GreyImage::sample`] at `(x, y)` reads are held.
    #[inline]
    pub(crate) fn holds_sample(&self, x: f64, y: f64) -> bool {
        let Some(w) = self.windows else { return true };
        let (x0, y0) = (x.floor() as i64, y.floor() as i64);
        let x1 = (x0 + 1).min(i64::from(self.width) - 1);
        let y1 = (y0 + 1).min(i64::from(self.height) - 1);
        w.covers(y0, x0, x1) && w.covers(y1, x0, x1)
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
