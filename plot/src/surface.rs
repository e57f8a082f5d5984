//! What the figure drawing needs of a backend: the raster canvas (PNG) and
//! the SVG document both implement it, so one drawing routine makes both.

use crate::raster::{Canvas, Clip, Dash};
use crate::text::{draw_text, draw_text_up};

pub(crate) trait Surface {
    /// Filled rectangle, pixel corners inclusive.
    fn fill_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]);
    /// One-pixel outline, pixel corners inclusive.
    fn rect_outline(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]);
    fn disc(&mut self, cx: i32, cy: i32, r: u32, c: [u8; 3]);
    fn ring(&mut self, cx: i32, cy: i32, r: u32, thickness: u32, c: [u8; 3]);
    /// A segment between pixel centres; a dash pattern carries its phase on.
    fn line(&mut self, p0: (f64, f64), p1: (f64, f64), width: u32, c: [u8; 3], dash: Option<&mut Dash>);
    /// Text with its top-left corner at `(x, y)` (cells of 8 px × `scale`).
    fn text(&mut self, x: i32, y: i32, s: &str, scale: u32, c: [u8; 3]);
    /// Text reading upwards, its block's bottom-left corner at `(x, y_bottom)`.
    fn text_up(&mut self, x: i32, y_bottom: i32, s: &str, scale: u32, c: [u8; 3]);
    fn set_clip(&mut self, clip: Clip);
    fn reset_clip(&mut self);
}

impl Surface for Canvas {
    fn fill_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        Canvas::fill_rect(self, x0, y0, x1, y1, c);
    }
    fn rect_outline(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        Canvas::rect_outline(self, x0, y0, x1, y1, c);
    }
    fn disc(&mut self, cx: i32, cy: i32, r: u32, c: [u8; 3]) {
        Canvas::disc(self, cx, cy, r, c);
    }
    fn ring(&mut self, cx: i32, cy: i32, r: u32, thickness: u32, c: [u8; 3]) {
        Canvas::ring(self, cx, cy, r, thickness, c);
    }
    fn line(&mut self, p0: (f64, f64), p1: (f64, f64), width: u32, c: [u8; 3], dash: Option<&mut Dash>) {
        Canvas::line(self, p0, p1, width, c, dash);
    }
    fn text(&mut self, x: i32, y: i32, s: &str, scale: u32, c: [u8; 3]) {
        draw_text(self, x, y, s, scale, c);
    }
    fn text_up(&mut self, x: i32, y_bottom: i32, s: &str, scale: u32, c: [u8; 3]) {
        draw_text_up(self, x, y_bottom, s, scale, c);
    }
    fn set_clip(&mut self, clip: Clip) {
        Canvas::set_clip(self, clip);
    }
    fn reset_clip(&mut self) {
        Canvas::reset_clip(self);
    }
}
