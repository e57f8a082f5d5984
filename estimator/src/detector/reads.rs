//! What the detector reads of a frame, and the windows it asks the camera
//! for: every search logs the band of pixels it may read (a convex
//! quadrilateral that holds every pixel its profiles touch), and the next
//! frame's windows are this frame's bands grown by the largest shift of a
//! band between the last two frames (twice it, and at least a pixel), so
//! that a search around the next prediction stays inside them while the
//! legs move as they did. A read outside a frame's windows is refused and
//! counted (`missed`); a caller that sees one asks for a full frame.

use kinematics::windows::{band, Quad, Windows};
use nalgebra::{Vector2, Vector3};

use super::{EdgeDetector, PIXEL_MARGIN};

/// How far past the exact support a band reaches (px): round-off.
const SLACK_PX: f64 = 0.01;
/// The smallest growth of a band into the next frame's window (px).
const MIN_GROWTH_PX: f64 = 1.0;

/// One frame's bands, the last frame's, and the refused reads.
#[derive(Debug, Clone, Default)]
pub(crate) struct ReadLog {
    bands: Vec<Quad>,
    previous: Vec<Quad>,
    /// Reads refused this frame: outside the frame's windows.
    pub(crate) missed: u32,
}

impl ReadLog {
    /// The band of a raw-pixel search ([`EdgeDetector`]'s `pixel_points`)
    /// along `line` (unit normal) from `p0` to `p1`, `search` px along the
    /// normal: on each pixel row (or column) it crosses, the pixels within
    /// `mid + ½` of the line's crossing there.
    pub(crate) fn log_pixel_band(&mut self, line: &Vector3<f64>, p0: &Vector2<f64>, p1: &Vector2<f64>, search: f64) {
        let rows = line.x.abs() >= line.y.abs();
        let (major, minor) = if rows { (line.x, line.y) } else { (line.y, line.x) };
        let mid = ((search / major.abs()).ceil() as i64 + PIXEL_MARGIN) as f64;
        let r = mid + 0.5 + SLACK_PX;
        let (c0, c1) = if rows { (p0.y, p1.y) } else { (p0.x, p1.x) };
        let (c0, c1) = (c0.min(c1) - SLACK_PX, c0.max(c1) + SLACK_PX);
        let at = |c: f64, d: f64| {
            let along = -(minor * c + line.z) / major + d;
            if rows {
                Vector2::new(along, c)
            } else {
                Vector2::new(c, along)
            }
        };
        self.bands.push([at(c0, -r), at(c1, -r), at(c1, r), at(c0, r)]);
    }

    /// The band of a search along the normals `n` of the segment `p0 → p1`
    /// (profiles `half + 1` px either side, each sample bilinear: the pixels
    /// within one pixel of the point in x and in y, so within √2).
    pub(crate) fn log_normal_band(&mut self, p0: &Vector2<f64>, p1: &Vector2<f64>, n: &Vector2<f64>, half: i32) {
        let reach = std::f64::consts::SQRT_2 + SLACK_PX;
        self.bands.push(band(p0, p1, n, f64::from(half + 1) + reach, reach));
    }
}

/// `quad` (convex) grown by `d` px: each side moved `d` outwards, the
/// corners where the moved sides meet (at least `d` from the old corner).
fn grow(quad: &Quad, d: f64) -> Quad {
    let area: f64 = (0..4).map(|i| quad[i].perp(&quad[(i + 1) % 4])).sum();
    let outward = if area >= 0.0 { 1.0 } else { -1.0 };
    let side = |i: usize| {
        let e = quad[(i + 1) % 4] - quad[i];
        let len = e.norm();
        if len < 1e-9 {
            return None;
        }
        let normal = Vector2::new(e.y, -e.x) / len * outward;
        Some((quad[i] + normal * d, e / len))
    };
    std::array::from_fn(|i| {
        let prev = side((i + 3) % 4);
        let next = side(i);
        match (prev, next) {
            (Some((p, u)), Some((q, v))) => {
                let det = u.perp(&v);
                if det.abs() < 1e-9 {
                    // a straight corner: move it along the common normal
                    q
                } else {
                    // p + s u = q + t v
                    let s = (q - p).perp(&v) / det;
                    p + u * s
                }
            }
            _ => quad[i],
        }
    })
}

impl EdgeDetector {
    /// Starts a frame: this frame's searches log their bands anew, the
    /// last frame's are kept to measure the motion, the refused reads are
    /// counted from zero.
    pub fn begin_frame(&mut self) {
        let log = &mut self.reads;
        std::mem::swap(&mut log.bands, &mut log.previous);
        log.bands.clear();
        log.missed = 0;
    }

    /// Reads refused in this frame because they fell outside its windows.
    pub fn missed_reads(&self) -> u32 {
        self.reads.missed
    }

    /// Adds to `out` the windows the next frame should hold for this
    /// detector's searches: this frame's bands grown by twice the largest
    /// shift of a band's corner since the last frame (at least
    /// [`MIN_GROWTH_PX`]; the search's half-length when the two frames'
    /// searches do not pair up). A frame with a refused read asks for a
    /// full frame.
    pub fn next_windows(&self, out: &mut Windows) {
        let log = &self.reads;
        if log.missed > 0 || log.bands.is_empty() {
            out.full = true;
            return;
        }
        let growth = if log.bands.len() == log.previous.len() {
            let shift = log
                .bands
                .iter()
                .zip(&log.previous)
                .flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q).norm()))
                .fold(0.0, f64::max);
            (2.0 * shift).max(MIN_GROWTH_PX)
        } else {
            self.config.search_px.max(MIN_GROWTH_PX)
        };
        if !growth.is_finite() {
            out.full = true;
            return;
        }
        for b in &log.bands {
            out.push(grow(b, growth));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grown quad holds every point within `d` of the quad, and no point
    /// farther than the corners' miter.
    #[test]
    fn a_grown_quad_holds_the_points_within_its_growth() {
        let n = Vector2::new(0.6f64, 0.8);
        let q = band(&Vector2::new(3.0, 4.0), &Vector2::new(40.0, -23.75), &n, 5.5, 0.0);
        for (quad, d) in [(q, 2.0), ([q[3], q[2], q[1], q[0]], 0.7)] {
            let g = grow(&quad, d);
            let inside = |p: &Vector2<f64>| {
                let s = |i: usize| (g[(i + 1) % 4] - g[i]).perp(&(p - g[i]));
                (0..4).all(|i| s(i) >= -1e-9) || (0..4).all(|i| s(i) <= 1e-9)
            };
            for (i, c) in quad.iter().enumerate() {
                for k in 0..16 {
                    let a = f64::from(k) * std::f64::consts::TAU / 16.0;
                    let p = c + Vector2::new(a.cos(), a.sin()) * d * 0.999;
                    assert!(inside(&p), "corner {i}, angle {a}");
                }
                // a rectangle's corner moves by d√2
                assert!(((g[i] - c).norm() - d * std::f64::consts::SQRT_2).abs() < 1e-9);
            }
        }
    }
}
