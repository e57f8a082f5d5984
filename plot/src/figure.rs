//! The figure description: series, styles, annotations and builders.

use crate::axis::Scale;
use crate::layout::Layout;
use crate::render::{draw_figure, draw_svg};
use crate::{PlotError, PALETTE};
use std::path::Path;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Solid polyline; breaks at undrawable points.
    Line { width_px: u32 },
    /// Filled discs, for scatter data (fast for many points).
    Points { radius_px: u32 },
    /// Hollow circle with a filled centre, for a few labelled points.
    Markers { radius_px: u32 },
    /// Dashed polyline; breaks at undrawable points.
    Dashed { width_px: u32 },
}

/// One data series: name (shown in the legend unless empty), points,
/// colour and style.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub color: [u8; 3],
    pub style: Style,
}

impl Series {
    pub fn new(name: &str, points: Vec<(f64, f64)>, color: [u8; 3], style: Style) -> Self {
        Series { name: name.to_string(), points, color, style }
    }

    /// Solid line, 2 px wide.
    pub fn line(name: &str, points: Vec<(f64, f64)>, color: [u8; 3]) -> Self {
        Self::new(name, points, color, Style::Line { width_px: 2 })
    }

    /// Dashed line, 2 px wide.
    pub fn dashed(name: &str, points: Vec<(f64, f64)>, color: [u8; 3]) -> Self {
        Self::new(name, points, color, Style::Dashed { width_px: 2 })
    }

    /// Scatter points of radius 2 px.
    pub fn points(name: &str, points: Vec<(f64, f64)>, color: [u8; 3]) -> Self {
        Self::new(name, points, color, Style::Points { radius_px: 2 })
    }

    /// Markers (hollow circle + centre) of radius 6 px.
    pub fn markers(name: &str, points: Vec<(f64, f64)>, color: [u8; 3]) -> Self {
        Self::new(name, points, color, Style::Markers { radius_px: 6 })
    }

    /// Series from separate x and y slices (extra values of the longer one
    /// are ignored).
    pub fn from_xy(name: &str, xs: &[f64], ys: &[f64], color: [u8; 3], style: Style) -> Self {
        let points = xs.iter().copied().zip(ys.iter().copied()).collect();
        Self::new(name, points, color, style)
    }

    pub fn with_style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    pub fn with_color(mut self, color: [u8; 3]) -> Self {
        self.color = color;
        self
    }
}

/// Text drawn next to a data point (to its upper right when there is room).
#[derive(Clone, Debug, PartialEq)]
pub struct Annotation {
    pub x: f64,
    pub y: f64,
    pub text: String,
    pub color: [u8; 3],
}

impl Annotation {
    pub fn new(x: f64, y: f64, text: &str, color: [u8; 3]) -> Self {
        Annotation { x, y, text: text.to_string(), color }
    }
}

/// A complete chart description. Build it with [`Figure::new`] and the
/// `with_*` helpers (or set the public fields), then [`Figure::render`] or
/// [`Figure::save_png`].
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub width_px: u32,
    pub height_px: u32,
    /// Fixed x range in data units; `None` for automatic.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range in data units; `None` for automatic.
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
    pub annotations: Vec<Annotation>,
    /// One data unit spans the same number of pixels on both axes (in the
    /// axes' working space, i.e. decades for a log axis). The ranges,
    /// including fixed ones, are widened about their centres to achieve it.
    pub equal_aspect: bool,
}

impl Figure {
    /// 900x600 px, linear axes, automatic ranges, no data.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Figure {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            width_px: 900,
            height_px: 600,
            x_range: None,
            y_range: None,
            series: Vec::new(),
            annotations: Vec::new(),
            equal_aspect: false,
        }
    }

    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    pub fn with_annotation(mut self, a: Annotation) -> Self {
        self.annotations.push(a);
        self
    }

    pub fn with_size(mut self, width_px: u32, height_px: u32) -> Self {
        self.width_px = width_px;
        self.height_px = height_px;
        self
    }

    pub fn with_x_scale(mut self, scale: Scale) -> Self {
        self.x_scale = scale;
        self
    }

    pub fn with_y_scale(mut self, scale: Scale) -> Self {
        self.y_scale = scale;
        self
    }

    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    pub fn with_equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// Adds a series in place.
    pub fn add_series(&mut self, s: Series) {
        self.series.push(s);
    }

    /// Palette colour for the next series (cycles through [`PALETTE`]).
    pub fn next_color(&self) -> [u8; 3] {
        PALETTE[self.series.len() % PALETTE.len()]
    }

    /// Plot area and axis mappings this figure would be rendered with.
    pub fn layout(&self) -> Result<Layout, PlotError> {
        Layout::compute(self)
    }

    /// Renders the figure into a `width_px` x `height_px` RGB image.
    pub fn render(&self) -> Result<image::RgbImage, PlotError> {
        let layout = self.layout()?;
        Ok(draw_figure(self, &layout))
    }

    /// The figure as an SVG document (the same drawing as the PNG).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let layout = self.layout()?;
        Ok(draw_svg(self, &layout))
    }

    /// Renders the figure and writes it to `path` as PNG, and as SVG beside
    /// it (`path` with the extension `svg`).
    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        let layout = self.layout()?;
        crate::write_png(&draw_figure(self, &layout), path)?;
        crate::write_svg(&draw_svg(self, &layout), &path.with_extension("svg"))
    }
}
