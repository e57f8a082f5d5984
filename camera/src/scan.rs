//! Which pixels a convex polygon holds, row by row, as the GPU renderer's
//! pixel list takes them (atlas.rs), and whether read-out windows hold any.

use std::ops::Range;

use nalgebra::Vector2;

use kinematics::windows::row_extent;
use kinematics::RowSpans;

/// How far (px) outside a piece a pixel centre may lie and still be listed:
/// more than the pieces' overlap, so that no pixel falls between two pieces.
/// A core piece lies this much inside its cylinder's interior (pieces.rs
/// `CORE_MARGIN_PX`), so the pixels it adds this way are shaded once too.
const EDGE_PX: f64 = 0.05;

/// Calls `f(y, x0..=x1)` for each image row `y` in `rows` of a `width ×
/// height` image whose pixel centres lie in the convex polygon `pts` grown
/// by [`EDGE_PX`] (and in `windows`, where given: once per stretch).
pub(crate) fn for_each_pixel(
    pts: &[Vector2<f64>],
    width: u32,
    height: u32,
    rows: &Range<u32>,
    windows: Option<&RowSpans>,
    mut f: impl FnMut(u32, std::ops::RangeInclusive<u32>),
) {
    let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
    let y0 = (lo - EDGE_PX).ceil().max(f64::from(rows.start));
    let y1 = (hi + EDGE_PX).floor().min(f64::from(height.min(rows.end)) - 1.0);
    if !(y0 <= y1) {
        return;
    }
    for y in (y0 as u32)..=(y1 as u32) {
        if windows.is_some_and(|w| !w.is_full() && w.row(y).is_empty()) {
            continue; // no window in this row
        }
        let Some((x0, x1)) = row_extent(pts, f64::from(y), EDGE_PX) else { continue };
        let x0 = (x0 - EDGE_PX).ceil().max(0.0);
        let x1 = (x1 + EDGE_PX).floor().min(f64::from(width) - 1.0);
        if x0 <= x1 {
            match windows {
                None => f(y, (x0 as u32)..=(x1 as u32)),
                Some(w) => w.each_in(y, x0 as u32, x1 as u32, |a, b| f(y, a..=b)),
            }
        }
    }
}

/// Whether `windows` hold a pixel that a piece inside the convex polygon
/// `pts` could list (a pixel centre within `EDGE_PX` of it, as
/// [`Atlas::build`](crate::atlas::Atlas::build) lists them).
pub fn meets_windows(pts: &[Vector2<f64>], windows: &RowSpans) -> bool {
    let (width, height) = windows.size();
    if windows.is_full() {
        let mut any = false;
        for_each_pixel(pts, width, height, &(0..height), None, |_, _| any = true);
        return any;
    }
    // `for_each_pixel`'s rows and extents, up to the first pixel found
    let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
    let y0 = (lo - EDGE_PX).ceil().max(0.0);
    let y1 = (hi + EDGE_PX).floor().min(f64::from(height) - 1.0);
    if !(y0 <= y1) {
        return false;
    }
    ((y0 as u32)..=(y1 as u32)).any(|y| {
        let row = windows.row(y);
        !row.is_empty()
            && row_extent(pts, f64::from(y), EDGE_PX).is_some_and(|(x0, x1)| {
                let x0 = (x0 - EDGE_PX).ceil().max(0.0);
                let x1 = (x1 + EDGE_PX).floor().min(f64::from(width) - 1.0);
                x0 <= x1 && row.iter().any(|&(a, b)| f64::from(a) <= x1 && x0 <= f64::from(b))
            })
    })
}
