//! `plot`: simple, readable scientific charts rendered to PNG in pure Rust.
//!
//! A [`Figure`] holds a title, axis labels, axis scales ([`Scale::Linear`] or
//! [`Scale::Log10`]), optional fixed ranges, a list of [`Series`] (lines,
//! dashed lines, scatter points or labelled markers) and free-text
//! [`Annotation`]s. [`Figure::render`] rasterises it into an
//! [`image::RgbImage`], [`Figure::to_svg`] draws it as an SVG document;
//! [`Figure::save_png`] writes the PNG and the SVG beside it (same stem) and
//! [`save_grid_png`] tiles several figures into one PNG (and one SVG).
//!
//! The chart has a white background, a black axes box, light grey grid lines
//! at the major ticks, "nice" tick values (1, 2, 5 × 10^k on linear axes, one
//! per decade on log axes), a centred title, an x label below, a rotated y
//! label on the left and a legend in the top-right corner of the plot area.
//!
//! What this crate deliberately does **not** know or do:
//!
//! * nothing about robots, simulations or units: it plots `(f64, f64)` pairs;
//! * no system fonts: the PNG's text is DejaVu Sans compiled into the
//!   binary (the `dejavu` crate), rasterised with anti-aliasing, so it
//!   renders identically on a bare machine; the SVG names the same family
//!   (with generic fallbacks) for the reader's renderer; lines are
//!   anti-aliased in the PNG and vectors in the SVG;
//! * no colour management, no time stamps or other metadata: the same
//!   figure always gives byte-identical PNG and SVG output.
//!
//! Odd data never panics: non-finite values (and values with magnitude above
//! 1e300), as well as non-positive values on a log axis, are skipped and a
//! line breaks where they occur. Only a figure with no drawable point at all
//! is an error ([`PlotError::NoData`]).

mod axis;
mod figure;
mod layout;
mod raster;
mod render;
mod surface;
mod svg;
mod text;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub use axis::{linear_ticks, log_ticks, Axis, Scale, Ticks};
pub use figure::{Annotation, Figure, Series, Style};
pub use layout::{Layout, PlotRect};
pub use text::{text_width, GLYPH_PX};

/// Eight colours that stay distinguishable on white (Tableau 10, first eight).
pub const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],  // blue
    [255, 127, 14],  // orange
    [44, 160, 44],   // green
    [214, 39, 40],   // red
    [148, 103, 189], // purple
    [140, 86, 75],   // brown
    [227, 119, 194], // pink
    [127, 127, 127], // grey
];

/// Smallest accepted figure side in pixels.
pub const MIN_SIDE_PX: u32 = 120;
/// Largest accepted figure side in pixels.
pub const MAX_SIDE_PX: u32 = 16_384;

/// Everything that can go wrong while rendering or saving a figure.
#[derive(thiserror::Error, Debug)]
pub enum PlotError {
    /// The output file could not be created or written.
    #[error("cannot write plot file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The PNG encoder rejected the image.
    #[error("cannot encode plot file {path} as PNG: {message}")]
    Encode { path: PathBuf, message: String },
    /// The figure has no drawable point (all series empty, non-finite, or
    /// non-positive on a log axis).
    #[error("figure \"{title}\" has no drawable data point")]
    NoData { title: String },
    /// An explicitly given axis range is unusable.
    #[error("figure \"{title}\": invalid {axis} range ({lo}, {hi}): {reason}")]
    InvalidRange { title: String, axis: &'static str, lo: f64, hi: f64, reason: &'static str },
    /// The requested image size is too small or too large.
    #[error(
        "figure \"{title}\": size {width}x{height} px is outside \
         {MIN_SIDE_PX}..={MAX_SIDE_PX} px per side"
    )]
    InvalidSize { title: String, width: u32, height: u32 },
    /// `save_grid_png` was given no figure.
    #[error("grid plot {path}: no figure given")]
    EmptyGrid { path: PathBuf },
}

/// Writes `image` to `path` as PNG, mapping errors to [`PlotError`].
pub fn write_png(image: &image::RgbImage, path: &Path) -> Result<(), PlotError> {
    use image::ImageEncoder;
    use std::io::Write;

    let io_err = |source| PlotError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::create(path).map_err(io_err)?;
    let mut writer = std::io::BufWriter::new(file);
    let encoder = image::codecs::png::PngEncoder::new(&mut writer);
    encoder.write_image(image.as_raw(), image.width(), image.height(), image::ExtendedColorType::Rgb8).map_err(
        |e| match e {
            image::ImageError::IoError(source) => io_err(source),
            other => PlotError::Encode { path: path.to_path_buf(), message: other.to_string() },
        },
    )?;
    writer.flush().map_err(io_err)?;
    Ok(())
}

/// Renders every figure and tiles them left-to-right, top-to-bottom in a
/// grid with `columns` columns (clamped to `1..=figures.len()`), then saves
/// the result as one PNG. Each cell is as large as the largest figure;
/// smaller figures sit in the top-left corner of their cell on white.
///
/// Fails on the first figure that cannot be rendered (e.g. `NoData`).
pub fn save_grid_png(figures: &[Figure], columns: usize, path: &Path) -> Result<(), PlotError> {
    let image = render_grid(figures, columns).map_err(|e| match e {
        PlotError::EmptyGrid { .. } => PlotError::EmptyGrid { path: path.to_path_buf() },
        other => other,
    })?;
    write_png(&image, path)?;
    let svg = grid_svg(figures, columns)?;
    write_svg(&svg, &path.with_extension("svg"))
}

/// The grid of [`save_grid_png`] as one SVG document: each figure's own
/// document nested at its cell.
pub fn grid_svg(figures: &[Figure], columns: usize) -> Result<String, PlotError> {
    if figures.is_empty() {
        return Err(PlotError::EmptyGrid { path: PathBuf::new() });
    }
    let columns = columns.clamp(1, figures.len());
    let rows = figures.len().div_ceil(columns);
    let layouts = figures.iter().map(Figure::layout).collect::<Result<Vec<_>, _>>()?;
    let cell_w = layouts.iter().map(|l| l.width).max().unwrap_or(1);
    let cell_h = layouts.iter().map(|l| l.height).max().unwrap_or(1);
    let (w, h) = (cell_w.saturating_mul(columns as u32), cell_h.saturating_mul(rows as u32));
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n"
    );
    for (i, (fig, layout)) in figures.iter().zip(&layouts).enumerate() {
        let (x, y) = ((i % columns) as u32 * cell_w, (i / columns) as u32 * cell_h);
        // each clip id made unique by the cell it is in
        let doc = render::draw_svg(fig, layout)
            .replace("id=\"clip", &format!("id=\"c{i}-clip"))
            .replace("url(#clip", &format!("url(#c{i}-clip"));
        out.push_str(&doc.replacen("<svg ", &format!("<svg x=\"{x}\" y=\"{y}\" "), 1));
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// Writes an SVG document to `path`.
pub fn write_svg(svg: &str, path: &Path) -> Result<(), PlotError> {
    std::fs::write(path, svg).map_err(|source| PlotError::Io { path: path.to_path_buf(), source })
}

/// Renders the grid of [`save_grid_png`] without saving it.
pub fn render_grid(figures: &[Figure], columns: usize) -> Result<image::RgbImage, PlotError> {
    if figures.is_empty() {
        return Err(PlotError::EmptyGrid { path: PathBuf::new() });
    }
    let columns = columns.clamp(1, figures.len());
    let rows = figures.len().div_ceil(columns);
    let images = figures.iter().map(Figure::render).collect::<Result<Vec<_>, _>>()?;
    let cell_w = images.iter().map(|i| i.width()).max().unwrap_or(1);
    let cell_h = images.iter().map(|i| i.height()).max().unwrap_or(1);
    let total_w = cell_w.saturating_mul(columns as u32);
    let total_h = cell_h.saturating_mul(rows as u32);
    if total_w > MAX_SIDE_PX * 4 || total_h > MAX_SIDE_PX * 4 {
        return Err(PlotError::InvalidSize {
            title: format!("grid of {} figures", figures.len()),
            width: total_w,
            height: total_h,
        });
    }
    let mut out = image::RgbImage::from_pixel(total_w, total_h, image::Rgb([255, 255, 255]));
    for (i, img) in images.iter().enumerate() {
        let x = (i % columns) as i64 * i64::from(cell_w);
        let y = (i / columns) as i64 * i64::from(cell_h);
        image::imageops::replace(&mut out, img, x, y);
    }
    Ok(out)
}
