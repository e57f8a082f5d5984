//! The SVG backend: the same drawing as the raster one, as vector shapes
//! and text a browser, Inkscape or a paper's toolchain scales cleanly
//! (anti-aliased lines, the reader's proportional sans-serif font).

use std::fmt::Write as _;

use crate::raster::{Clip, Dash};
use crate::surface::Surface;
use crate::text::GLYPH_PX;

/// An SVG document being drawn; [`Svg::finish`] closes it.
pub(crate) struct Svg {
    out: String,
    clips: usize,
    clipped: bool,
    /// Segments that continue one another with the same pen, written as one
    /// polyline when something else is drawn (a dash pattern then runs on
    /// along it, as in the raster).
    path: Option<Path>,
}

struct Path {
    width: u32,
    colour: [u8; 3],
    /// The dash pattern and its phase at the first point.
    dash: Option<(f64, f64, f64)>,
    points: Vec<(f64, f64)>,
}

fn rgb(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Coordinates as short decimals (pixel centres at `+0.5`).
fn n(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The font of every label: the reader's proportional sans-serif.
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

impl Svg {
    pub fn new(width: u32, height: u32) -> Self {
        let mut out = String::new();
        let _ = write!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
             viewBox=\"0 0 {width} {height}\">\n<rect width=\"{width}\" height=\"{height}\" fill=\"#ffffff\"/>\n"
        );
        Svg { out, clips: 0, clipped: false, path: None }
    }

    /// The document, with its groups closed.
    pub fn finish(mut self) -> String {
        self.reset_clip();
        self.flush();
        self.out.push_str("</svg>\n");
        self.out
    }

    /// Writes the pending polyline.
    fn flush(&mut self) {
        let Some(p) = self.path.take() else { return };
        let points: Vec<String> = p.points.iter().map(|q| format!("{},{}", n(q.0 + 0.5), n(q.1 + 0.5))).collect();
        let dashing = p.dash.map_or(String::new(), |(on, off, phase)| {
            format!(" stroke-dasharray=\"{} {}\" stroke-dashoffset=\"{}\"", n(on), n(off), n(phase))
        });
        let cap = if p.dash.is_some() { "butt" } else { "round" };
        let _ = writeln!(
            self.out,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linecap=\"{cap}\" stroke-linejoin=\"round\"{dashing}/>",
            points.join(" "),
            rgb(p.colour),
            p.width
        );
    }

    /// The raster's text size and baseline (`text.rs`): 9 px and 7 px a
    /// scale step.
    fn font_size(scale: u32) -> f64 {
        9.0 * f64::from(scale.clamp(1, 16))
    }

    fn baseline(scale: u32) -> f64 {
        f64::from(GLYPH_PX - 1) * f64::from(scale.clamp(1, 16))
    }
}

impl Surface for Svg {
    fn fill_rect(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        self.flush();
        if x1 < x0 || y1 < y0 {
            return;
        }
        let _ = writeln!(
            self.out,
            "<rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
            x1 - x0 + 1,
            y1 - y0 + 1,
            rgb(c)
        );
    }

    fn rect_outline(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, c: [u8; 3]) {
        self.flush();
        let _ = writeln!(
            self.out,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\"/>",
            n(f64::from(x0) + 0.5),
            n(f64::from(y0) + 0.5),
            x1 - x0,
            y1 - y0,
            rgb(c)
        );
    }

    fn disc(&mut self, cx: i32, cy: i32, r: u32, c: [u8; 3]) {
        self.flush();
        let _ = writeln!(
            self.out,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"/>",
            n(f64::from(cx) + 0.5),
            n(f64::from(cy) + 0.5),
            n(f64::from(r.min(1000)) + 0.5),
            rgb(c)
        );
    }

    fn ring(&mut self, cx: i32, cy: i32, r: u32, thickness: u32, c: [u8; 3]) {
        self.flush();
        let t = f64::from(thickness.max(1));
        let _ = writeln!(
            self.out,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"/>",
            n(f64::from(cx) + 0.5),
            n(f64::from(cy) + 0.5),
            n((f64::from(r.min(1000)) + 0.5 - t / 2.0).max(0.5)),
            rgb(c),
            n(t)
        );
    }

    fn line(&mut self, p0: (f64, f64), p1: (f64, f64), width: u32, c: [u8; 3], dash: Option<&mut Dash>) {
        let total = (p1.0 - p0.0).hypot(p1.1 - p0.1);
        let finite = [p0.0, p0.1, p1.0, p1.1].iter().all(|v| v.is_finite() && v.abs() < 1e7);
        let width = width.clamp(1, 64);
        let pattern = dash.as_deref().map(|d| (d.on, d.off, d.phase));
        if finite {
            let continues = self.path.as_ref().is_some_and(|p| {
                p.width == width
                    && p.colour == c
                    && p.dash.is_some() == pattern.is_some()
                    && p.points.last().is_some_and(|q| (q.0 - p0.0).abs() < 1e-9 && (q.1 - p0.1).abs() < 1e-9)
            });
            if continues {
                if let Some(p) = self.path.as_mut() {
                    p.points.push(p1);
                }
            } else {
                self.flush();
                self.path = Some(Path { width, colour: c, dash: pattern, points: vec![p0, p1] });
            }
        } else {
            self.flush();
        }
        if let Some(d) = dash {
            d.advance(total);
        }
    }

    fn text(&mut self, x: i32, y: i32, s: &str, scale: u32, c: [u8; 3]) {
        self.flush();
        let size = Self::font_size(scale);
        let _ = writeln!(
            self.out,
            "<text x=\"{x}\" y=\"{}\" font-family=\"{FONT}\" font-size=\"{}\" fill=\"{}\">{}</text>",
            n(f64::from(y) + Self::baseline(scale)),
            n(size),
            rgb(c),
            escape(s)
        );
    }

    fn text_up(&mut self, x: i32, y_bottom: i32, s: &str, scale: u32, c: [u8; 3]) {
        self.flush();
        let size = Self::font_size(scale);
        let _ = writeln!(
            self.out,
            "<text transform=\"translate({} {y_bottom}) rotate(-90)\" font-family=\"{FONT}\" font-size=\"{}\" fill=\"{}\">{}</text>",
            n(f64::from(x) + Self::baseline(scale)),
            n(size),
            rgb(c),
            escape(s)
        );
    }

    fn set_clip(&mut self, clip: Clip) {
        self.flush();
        self.reset_clip();
        self.clips += 1;
        let _ = writeln!(
            self.out,
            "<clipPath id=\"clip{}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n<g clip-path=\"url(#clip{})\">",
            self.clips,
            clip.x0,
            clip.y0,
            (clip.x1 - clip.x0 + 1).max(0),
            (clip.y1 - clip.y0 + 1).max(0),
            self.clips
        );
        self.clipped = true;
    }

    fn reset_clip(&mut self) {
        self.flush();
        if std::mem::take(&mut self.clipped) {
            self.out.push_str("</g>\n");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_text_are_written_escaped_and_closed() {
        let mut s = Svg::new(200, 100);
        s.set_clip(Clip { x0: 10, y0: 10, x1: 189, y1: 89 });
        s.line((0.0, 0.0), (100.0, 50.0), 2, [255, 0, 0], None);
        let mut d = Dash::for_width(1);
        s.line((0.0, 0.0), (10.0, 0.0), 1, [0, 0, 0], Some(&mut d));
        assert!((d.phase - 10.0).abs() < 1e-12, "the dash phase carries on");
        s.line((0.0, f64::NAN), (1.0, 1.0), 1, [0, 0, 0], None);
        s.reset_clip();
        s.text(5, 5, "a < b & \"c\" φ", 2, [0, 0, 0]);
        s.text_up(5, 90, "y (m)", 1, [0, 0, 0]);
        let doc = s.finish();
        assert!(doc.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"100\""));
        assert!(doc.ends_with("</svg>\n"));
        assert!(
            doc.contains("<polyline points=\"0.5,0.5 100.5,50.5\" fill=\"none\" stroke=\"#ff0000\" stroke-width=\"2\"")
        );
        assert!(doc.contains("stroke-dasharray=\"9 5\""), "{doc}");
        assert!(doc.contains("a &lt; b &amp; &quot;c&quot; φ"));
        assert!(doc.contains("rotate(-90)"));
        assert_eq!(doc.matches("<g ").count(), doc.matches("</g>").count());
        assert_eq!(doc.matches("<polyline").count(), 2, "a non-finite segment is left out");
        // segments that continue one another are one polyline
        let mut s = Svg::new(100, 100);
        for k in 0..10 {
            s.line((f64::from(k), 0.0), (f64::from(k + 1), 1.0), 1, [0, 0, 0], None);
        }
        let doc = s.finish();
        assert_eq!(doc.matches("<polyline").count(), 10, "not continuous: {doc}");
        let mut s = Svg::new(100, 100);
        for k in 0..10 {
            s.line((f64::from(k), f64::from(k)), (f64::from(k + 1), f64::from(k + 1)), 1, [0, 0, 0], None);
        }
        assert_eq!(s.finish().matches("<polyline").count(), 1);
    }
}
