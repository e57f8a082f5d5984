//! A frame as a person reads what the estimator saw in it.

use std::path::Path;

use estimator::EdgePoints;
use image::{GrayImage, Rgb, RgbImage};
use nalgebra::{Vector2, Vector3};

use crate::output::OutputError;

/// Write a grey `width × height` frame as a PNG (any robot's frame).
pub fn write_grey_png(path: &Path, w: u32, h: u32, pixels: &[u8]) -> Result<(), OutputError> {
    let img = GrayImage::from_raw(w, h, pixels.to_vec())
        .ok_or_else(|| OutputError::Plot { path: path.to_path_buf(), message: "frame size".into() })?;
    img.save(path).map_err(|e| OutputError::Plot { path: path.to_path_buf(), message: e.to_string() })
}

/// Write a grey `width × height` frame as a colour PNG with, per leg and
/// edge, the edge points (green: kept, red: rejected by the robust fit) and
/// the fitted line (yellow) over it (any robot's legs).
pub fn write_edges_overlay_png(
    path: &Path,
    w: u32,
    h: u32,
    pixels: &[u8],
    points: &[[EdgePoints; 2]],
    lines: &[[Option<Vector3<f64>>; 2]],
) -> Result<(), OutputError> {
    if pixels.len() != w as usize * h as usize {
        return Err(OutputError::Plot { path: path.to_path_buf(), message: "frame size".into() });
    }
    let mut img = RgbImage::from_fn(w, h, |x, y| {
        let v = pixels[(y * w + x) as usize];
        Rgb([v, v, v])
    });
    let mut put = |x: f64, y: f64, c: [u8; 3]| {
        let (xi, yi) = (x.round(), y.round());
        if xi >= 0.0 && yi >= 0.0 && xi < f64::from(w) && yi < f64::from(h) {
            img.put_pixel(xi as u32, yi as u32, Rgb(c));
        }
    };
    for (leg_points, leg_lines) in points.iter().zip(lines) {
        for (pts, line) in leg_points.iter().zip(leg_lines) {
            if let (Some(line), Some(first), Some(last)) = (line, pts.first(), pts.last()) {
                // the fitted line over the span of its points, extended a little
                let n = Vector2::new(line.x, line.y);
                let dir = Vector2::new(-n.y, n.x);
                let foot = |p: Vector2<f64>| p - n * (line.dot(&Vector3::new(p.x, p.y, 1.0)));
                let (a, b) = (foot(first.0), foot(last.0));
                let (s0, s1) = (dir.dot(&a).min(dir.dot(&b)) - 20.0, dir.dot(&a).max(dir.dot(&b)) + 20.0);
                let base = a - dir * dir.dot(&a);
                let mut s = s0;
                while s <= s1 {
                    let p = base + dir * s;
                    put(p.x, p.y, [255, 220, 0]);
                    s += 0.5;
                }
            }
            for (p, kept) in pts {
                let c = if *kept { [0, 230, 60] } else { [255, 40, 40] };
                for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                    put(p.x + dx, p.y + dy, c);
                }
            }
        }
    }
    img.save(path).map_err(|e| OutputError::Plot { path: path.to_path_buf(), message: e.to_string() })
}
