//! Bitmap text from the `font8x8` glyph tables (ASCII, Latin-1, Greek),
//! drawn horizontally or rotated 90° counter-clockwise, scaled by an
//! integer factor. Characters without a glyph are drawn as `?`.

use crate::raster::Canvas;
use font8x8::legacy::{BASIC_LEGACY, GREEK_LEGACY, LATIN_LEGACY};

/// Size of one unscaled glyph cell in pixels (width = height).
pub const GLYPH_PX: u32 = 8;

/// The 8 rows of a glyph; bit `i` of a row is column `i` (left to right).
fn glyph(c: char) -> [u8; 8] {
    let code = c as u32;
    let g = match code {
        0x20..=0x7E => Some(BASIC_LEGACY[code as usize]),
        0xA0..=0xFF => Some(LATIN_LEGACY[(code - 0xA0) as usize]),
        0x390..=0x3C9 => Some(GREEK_LEGACY[(code - 0x390) as usize]),
        _ => None,
    };
    match g {
        Some(rows) if rows != [0; 8] || c.is_whitespace() => rows,
        _ => BASIC_LEGACY['?' as usize],
    }
}

/// Width in pixels of `s` drawn at `scale` (one glyph cell per char).
pub fn text_width(s: &str, scale: u32) -> u32 {
    (s.chars().count() as u32).saturating_mul(GLYPH_PX).saturating_mul(scale.max(1))
}

/// Height in pixels of one line of text at `scale`.
pub(crate) fn text_height(scale: u32) -> u32 {
    GLYPH_PX * scale.max(1)
}

/// Draws `s` with its top-left corner at `(x, y)`.
pub(crate) fn draw_text(canvas: &mut Canvas, x: i32, y: i32, s: &str, scale: u32, color: [u8; 3]) {
    let sc = scale.clamp(1, 16) as i32;
    let cell = GLYPH_PX as i32 * sc;
    for (i, ch) in s.chars().enumerate() {
        let ox = x.saturating_add((i as i32).saturating_mul(cell));
        for (gy, row) in glyph(ch).iter().enumerate() {
            for gx in 0..8 {
                if row & (1 << gx) != 0 {
                    let px = ox + gx * sc;
                    let py = y + gy as i32 * sc;
                    block(canvas, px, py, sc, color);
                }
            }
        }
    }
}

/// Draws `s` rotated 90° counter-clockwise (reading bottom to top) with the
/// bottom-left corner of the rotated text block at `(x, y_bottom)`.
pub(crate) fn draw_text_up(canvas: &mut Canvas, x: i32, y_bottom: i32, s: &str, scale: u32, color: [u8; 3]) {
    let sc = scale.clamp(1, 16) as i32;
    let cell = GLYPH_PX as i32 * sc;
    for (i, ch) in s.chars().enumerate() {
        // Top edge of this character's (rotated) cell.
        let top = y_bottom.saturating_sub((i as i32 + 1).saturating_mul(cell)).saturating_add(1);
        for (gy, row) in glyph(ch).iter().enumerate() {
            for gx in 0..8 {
                if row & (1 << gx) != 0 {
                    // Original (gx, gy) goes to column gy, row 7 - gx.
                    let px = x + gy as i32 * sc;
                    let py = top + (7 - gx) * sc;
                    block(canvas, px, py, sc, color);
                }
            }
        }
    }
}

#[inline]
fn block(canvas: &mut Canvas, x: i32, y: i32, sc: i32, color: [u8; 3]) {
    for dy in 0..sc {
        for dx in 0..sc {
            canvas.put(x + dx, y + dy, color);
        }
    }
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
    fn glyph_lookup_covers_ascii_latin_greek() {
        assert_ne!(glyph('A'), [0; 8]);
        assert_ne!(glyph('µ'), [0; 8]);
        assert_ne!(glyph('θ'), [0; 8]);
        assert_eq!(glyph(' '), [0; 8]);
        assert_eq!(glyph('\u{2603}'), glyph('?'));
    }

    #[test]
    fn rotated_text_occupies_a_tall_block() {
        let mut c = Canvas::new(40, 80);
        draw_text_up(&mut c, 10, 70, "III", 1, [0, 0, 0]);
        // Three glyphs stacked upwards: rows 47..=70, columns 10..=17.
        let mut min_y = u32::MAX;
        let mut max_x = 0;
        for y in 0..80 {
            for x in 0..40 {
                if dark(&c, x, y) {
                    min_y = min_y.min(y);
                    max_x = max_x.max(x);
                    assert!((10..18).contains(&x) && (47..=70).contains(&y));
                }
            }
        }
        assert!(min_y < 55, "text should extend upwards, top at {min_y}");
        assert!(max_x >= 14);
    }

    #[test]
    fn widths_and_truncation() {
        assert_eq!(text_width("abc", 2), 48);
        assert_eq!(fitting_scale("abcdef", 2, 60), 1);
        assert_eq!(truncate("abcdefgh", 5), "abc..");
        assert_eq!(truncate("abc", 5), "abc");
    }
}
