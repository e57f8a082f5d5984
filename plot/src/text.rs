//! Text in DejaVu Sans (the `dejavu` crate's copy, compiled into the binary,
//! so figures render the same on a machine without fonts), rasterised with
//! anti-aliasing by `ab_glyph`, horizontal or reading upwards. Sizes come in
//! integer `scale` steps of a [`GLYPH_PX`]-pixel line.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, Glyph, PxScale, ScaleFont};

use crate::raster::Canvas;

/// Height of one line of text per `scale` step (pixels).
pub const GLYPH_PX: u32 = 8;

fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(dejavu::sans::regular()).ok()).as_ref()
}

/// The font's pixel size at `scale`: capitals about 6.6 px a step.
fn px(scale: u32) -> PxScale {
    PxScale::from(9.0 * scale.clamp(1, 16) as f32)
}

/// Where the baseline sits below a line's top, at `scale`.
fn baseline(scale: u32) -> f32 {
    7.0 * scale.clamp(1, 16) as f32
}

/// The glyphs of `s` laid out from `(0, baseline)`, kerned.
fn layout(s: &str, scale: u32) -> (Vec<Glyph>, f32) {
    let Some(f) = font() else { return (Vec::new(), 0.0) };
    let sf = f.as_scaled(px(scale));
    let mut caret = 0.0f32;
    let mut prev = None;
    let mut out = Vec::with_capacity(s.len());
    for ch in s.chars() {
        let id = sf.glyph_id(if ch.is_control() { ' ' } else { ch });
        if let Some(p) = prev {
            caret += sf.kern(p, id);
        }
        out.push(id.with_scale_and_position(px(scale), point(caret, baseline(scale))));
        caret += sf.h_advance(id);
        prev = Some(id);
    }
    (out, caret)
}

/// Width in pixels of `s` drawn at `scale`.
pub fn text_width(s: &str, scale: u32) -> u32 {
    layout(s, scale).1.ceil() as u32
}

/// Height in pixels of one line of text at `scale`.
pub(crate) fn text_height(scale: u32) -> u32 {
    GLYPH_PX * scale.max(1)
}

/// Each pixel of `s`'s glyphs with its coverage, in text space (origin at
/// the line's top-left, `x` along the text, `y` down).
fn each_pixel(s: &str, scale: u32, mut f: impl FnMut(i32, i32, f32)) {
    let Some(font) = font() else { return };
    for g in layout(s, scale).0 {
        if let Some(outline) = font.outline_glyph(g) {
            let b = outline.px_bounds();
            let (ox, oy) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|x, y, c| f(ox + x as i32, oy + y as i32, c));
        }
    }
}

/// Draws `s` with its line's top-left corner at `(x, y)`.
pub(crate) fn draw_text(canvas: &mut Canvas, x: i32, y: i32, s: &str, scale: u32, color: [u8; 3]) {
    each_pixel(s, scale, |tx, ty, c| canvas.blend(x.saturating_add(tx), y.saturating_add(ty), color, c));
}

/// Draws `s` rotated 90° counter-clockwise (reading bottom to top) with the
/// bottom-left corner of the rotated text block at `(x, y_bottom)`.
pub(crate) fn draw_text_up(canvas: &mut Canvas, x: i32, y_bottom: i32, s: &str, scale: u32, color: [u8; 3]) {
    each_pixel(s, scale, |tx, ty, c| canvas.blend(x.saturating_add(ty), y_bottom.saturating_sub(tx), color, c));
}

/// Largest scale `<= preferred` (at least 1) at which `s` fits in `max_px`.
pub(crate) fn fitting_scale(s: &str, preferred: u32, max_px: u32) -> u32 {
    let mut scale = preferred.max(1);
    while scale > 1 && text_width(s, scale) > max_px {
        scale -= 1;
    }
    scale
}

/// Cuts `s` to at most `max_chars` characters, ending in `..` when cut.
pub(crate) fn truncate(s: &str, max_chars: usize) -> String {
    let n = s.chars().count();
    if n <= max_chars {
        return s.to_string();
    }
    if max_chars <= 2 {
        return s.chars().take(max_chars).collect();
    }
    let mut out: String = s.chars().take(max_chars - 2).collect();
    out.push_str("..");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dark(c: &Canvas, x: u32, y: u32) -> bool {
        c.img.get_pixel(x, y).0 != [255, 255, 255]
    }

    #[test]
    fn the_embedded_font_has_latin_greek_and_symbols() {
        let f = font().expect("the embedded DejaVu Sans parses");
        for ch in ['A', 'µ', 'θ', 'λ', '→', '×', '≤'] {
            assert_ne!(f.glyph_id(ch).0, 0, "{ch} has a glyph");
        }
        // proportional: an i is narrower than a W
        assert!(text_width("iiii", 2) * 2 < text_width("WWWW", 2));
        assert_eq!(text_width("", 2), 0);
    }

    #[test]
    fn text_is_anti_aliased_and_sits_in_its_line() {
        let mut c = Canvas::new(120, 40);
        draw_text(&mut c, 10, 10, "Hello", 2, [0, 0, 0]);
        let img = c.finish();
        let mut grey = 0;
        for (x, y, p) in img.enumerate_pixels() {
            if p.0 != [255, 255, 255] {
                assert!((10..10 + text_width("Hello", 2) + 2).contains(&x), "x {x}");
                assert!((10..10 + text_height(2) + 5).contains(&y), "y {y}");
                grey += usize::from(p.0[0] > 0 && p.0[0] < 255);
            }
        }
        assert!(grey > 10, "edge pixels are partly covered");
    }

    #[test]
    fn rotated_text_occupies_a_tall_block() {
        let mut c = Canvas::new(40, 120);
        draw_text_up(&mut c, 10, 110, "HHH", 1, [0, 0, 0]);
        let (mut min_y, mut max_y, mut max_x) = (u32::MAX, 0, 0);
        for y in 0..120 {
            for x in 0..40 {
                if dark(&c, x, y) {
                    min_y = min_y.min(y);
                    max_y = max_y.max(y);
                    max_x = max_x.max(x);
                    assert!((9..22).contains(&x), "x {x}");
                }
            }
        }
        assert!(max_y <= 110 && min_y < 110 - 3 * 5, "reads upwards from the bottom: {min_y}..{max_y}");
        assert!(max_x >= 14);
    }

    #[test]
    fn widths_and_truncation() {
        assert!(text_width("abc", 2) > text_width("abc", 1));
        assert_eq!(fitting_scale("abcdef", 4, text_width("abcdef", 2)), 2);
        assert_eq!(truncate("abcdefgh", 5), "abc..");
        assert_eq!(truncate("abc", 5), "abc");
    }
}
