use super::*;

/// A straight edge through `p0` with unit normal `n` (outwards): the leg on
/// the side `n·(q − p0) < 0`.
#[derive(Debug, Clone, Copy)]
struct Edge {
    p0: Vector2<f64>,
    n: Vector2<f64>,
}

impl Edge {
    /// The edge whose direction is `deg` degrees from the image x axis; the
    /// leg on the left of the direction (`flip`: on its right).
    fn at(deg: f64, p0: Vector2<f64>, flip: bool) -> Self {
        let a = deg.to_radians();
        let n = Vector2::new(-a.sin(), a.cos());
        Self { p0, n: if flip { -n } else { n } }
    }

    fn dir(&self) -> Vector2<f64> {
        Vector2::new(-self.n.y, self.n.x)
    }

    /// Signed distance to the edge (> 0 outside the leg).
    fn s(&self, q: &Vector2<f64>) -> f64 {
        self.n.dot(&(q - self.p0))
    }

    /// The pixel line `(a, b, c)`, leg on the negative side.
    fn line(&self) -> Vector3<f64> {
        Vector3::new(self.n.x, self.n.y, -self.n.dot(&self.p0))
    }
}

/// The part of polygon `poly` where `f ≤ 0` (`f` affine), Sutherland–Hodgman.
fn clip(poly: &[Vector2<f64>], f: impl Fn(&Vector2<f64>) -> f64) -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let (fa, fb) = (f(&a), f(&b));
        if fa <= 0.0 {
            out.push(a);
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            out.push(a + (b - a) * (fa / (fa - fb)));
        }
    }
    out
}

/// Area and centroid of a simple polygon.
fn area_centroid(poly: &[Vector2<f64>]) -> (f64, Vector2<f64>) {
    let (mut a, mut c) = (0.0, Vector2::zeros());
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        let cross = p.x * q.y - q.x * p.y;
        a += cross;
        c += (p + q) * cross;
    }
    if a.abs() < 1e-300 {
        return (0.0, Vector2::zeros());
    }
    (a / 2.0, c / (3.0 * a))
}

fn square(i: usize, j: usize) -> [Vector2<f64>; 4] {
    let (x, y) = (i as f64, j as f64);
    [
        Vector2::new(x - 0.5, y - 0.5),
        Vector2::new(x + 0.5, y - 0.5),
        Vector2::new(x + 0.5, y + 0.5),
        Vector2::new(x - 0.5, y + 0.5),
    ]
}

/// The exact value of pixel `(i, j)` (the mean over its square, pixel-centre
/// convention) of an image that is `leg + leg_slope · (−s)` on the leg's side
/// of `edge` and `bg + bg_slope · s` beyond it: each side is linear, so its
/// integral is its area times its value at its centroid.
fn exact_pixel(edge: &Edge, i: usize, j: usize, (leg, leg_slope): (f64, f64), (bg, bg_slope): (f64, f64)) -> f64 {
    let sq = square(i, j);
    let (al, cl) = area_centroid(&clip(&sq, |q| edge.s(q)));
    let (ab, cb) = area_centroid(&clip(&sq, |q| -edge.s(q)));
    al * (leg - leg_slope * edge.s(&cl)) + ab * (bg + bg_slope * edge.s(&cb))
}

/// Area of pixel `(i, j)` where `a ≤ s < b` (slabs parallel to `edge`).
fn slab_area(edge: &Edge, i: usize, j: usize, a: f64, b: f64) -> f64 {
    let sq = square(i, j);
    area_centroid(&clip(&sq, |q| edge.s(q) - b)).0 - area_centroid(&clip(&sq, |q| edge.s(q) - a)).0
}

const W: usize = 240;
const H: usize = 240;

fn quantise(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}

/// An 8-bit frame of `edge` between linear shadings.
fn render(edge: &Edge, leg: (f64, f64), bg: (f64, f64)) -> Vec<u8> {
    (0..W * H).map(|k| quantise(exact_pixel(edge, k % W, k / W, leg, bg))).collect()
}

/// Run the detector on `frame` around `edge`, predicted 1.2 px outwards and
/// turned by 0.2°, over ±90 px of the edge.
fn detect_with(cfg: DetectorConfig, frame: &[u8], edge: &Edge) -> (EdgeDetector, Option<EdgeFit>) {
    let image = GreyImage::new(frame, W as u32, H as u32).unwrap();
    let rot = nalgebra::Rotation2::new(0.2f64.to_radians());
    let n = rot * edge.n;
    let predicted = Vector3::new(n.x, n.y, -n.dot(&(edge.p0 + edge.n * 1.2)));
    let (from, to) = (edge.p0 - edge.dir() * 90.0, edge.p0 + edge.dir() * 90.0);
    let mut det = EdgeDetector::new(cfg);
    let fit = det.detect(&image, &predicted, &from, &to, false);
    (det, fit)
}

/// Largest distance of the fitted line from the true edge over the sampled
/// span (at its two ends), and the fit's normal against the true one.
fn line_error(fit: &EdgeFit, edge: &Edge) -> f64 {
    let l = fit.line_px;
    assert!(Vector2::new(l.x, l.y).dot(&edge.n) > 0.99, "orientation: leg on the fitted line's negative side");
    [-0.84 * 90.0, 0.84 * 90.0]
        .iter()
        .map(|s| {
            let p = edge.p0 + edge.dir() * *s;
            // the fitted line's point on the true edge's normal through p
            let t = -(l.x * p.x + l.y * p.y + l.z) / (l.x * edge.n.x + l.y * edge.n.y);
            t.abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_pixel_area_rule_is_exact_for_a_straight_edge_between_linear_shadings() {
    // f64 pixels (no quantisation): the located crossing must be the true one
    // to rounding, at every phase and slope, with either profile direction
    let (leg, bg) = ((180.0, -4.0), (20.0, 1.5));
    let mut worst: f64 = 0.0;
    for deg in [0.0, 5.0, 30.0, 44.0, 45.0, 46.0, 80.0, 90.0, 100.0, 136.0, 170.0] {
        for flip in [false, true] {
            for phase in 0..7 {
                let p0 = Vector2::new(20.0 + f64::from(phase) / 7.0, 20.0 + f64::from(phase) * 0.313);
                let edge = Edge::at(deg, p0, flip);
                let rows = edge.n.x.abs() >= edge.n.y.abs();
                let (major, minor) = if rows { (edge.n.x, edge.n.y) } else { (edge.n.y, edge.n.x) };
                let outward = major.signum();
                let t = minor / major;
                for across in 17..24usize {
                    // the true crossing of this row's (column's) centre line
                    let (p_across, p_along) = if rows { (p0.y, p0.x) } else { (p0.x, p0.y) };
                    let crossing = p_along - t * (across as f64 - p_across);
                    for peak_off in [-1i64, 0, 1] {
                        let i0 = crossing.round() as i64 + peak_off * outward as i64;
                        let profile: Vec<f64> = (0..11i64)
                            .map(|k| {
                                let along = (i0 + (k - 5) * outward as i64) as usize;
                                let (i, j) = if rows { (along, across) } else { (across, along) };
                                exact_pixel(&edge, i, j, leg, bg)
                            })
                            .collect();
                        // inside the window's reach it must be found; beyond it, if
                        // found (around the next pixel), it must be right too
                        let inside = (i0 as f64 - crossing).abs() + t.abs() / 2.0 <= 1.5;
                        let Some(x) = locate_pixels(&profile, 5, t * t, 1.0) else {
                            assert!(!inside, "{deg}° flip {flip} phase {phase} off {peak_off}: not located");
                            continue;
                        };
                        let err = (i0 as f64 + outward * x - crossing).abs();
                        worst = worst.max(err);
                        assert!(err < 1e-9, "{deg}° flip {flip} phase {phase} off {peak_off}: error {err:e} px");
                    }
                }
            }
        }
    }
    eprintln!("worst error of the pixel-area rule on exact pixels: {worst:.2e} px");
}

#[test]
fn slanted_edges_are_found_to_a_hundredth_of_a_pixel_in_8_bit_frames() {
    // flat integer levels: only the three window pixels are quantised, so
    // every located point is within 1.5 / 180 px of the edge
    for deg in [0.0, 5.0, 30.0, 44.0, 46.0, 80.0, 90.0, 136.0, 170.0] {
        for flip in [false, true] {
            let edge = Edge::at(deg, Vector2::new(120.37, 119.71), flip);
            let frame = render(&edge, (200.0, 0.0), (20.0, 0.0));
            let (det, fit) = detect_with(DetectorConfig::default(), &frame, &edge);
            let fit = fit.unwrap_or_else(|| panic!("{deg}° flip {flip}: no edge"));
            let mut count = 0;
            for (p, kept) in det.last_points() {
                let d = edge.s(&p).abs();
                assert!(d <= 0.01, "{deg}° flip {flip}: point {p:?} {d:.4} px off the edge");
                count += usize::from(kept);
            }
            assert!(count >= 100 && fit.inliers as usize == count, "{deg}° flip {flip}: {count} points");
            // along a row or a column every point has the same phase, so the
            // same quantisation error; elsewhere the errors average out
            let e = line_error(&fit, &edge);
            let tol = if deg % 90.0 == 0.0 { 0.01 } else { 0.002 };
            assert!(e <= tol, "{deg}° flip {flip}: fitted line {e:.4} px off");
        }
    }
}

#[test]
fn a_shaded_leg_is_found_to_a_hundredth_of_a_pixel() {
    // the leg darkens inwards at 3 grey levels a pixel, the background rises
    // slowly: the linear side models absorb both; only quantisation is left
    for deg in [5.0, 30.0, 44.0, 46.0, 80.0] {
        let edge = Edge::at(deg, Vector2::new(120.61, 119.18), false);
        let frame = render(&edge, (190.0, -3.0), (25.0, 0.5));
        let (_, fit) = detect_with(DetectorConfig::default(), &frame, &edge);
        let fit = fit.unwrap_or_else(|| panic!("{deg}°: no edge"));
        let e = line_error(&fit, &edge);
        assert!(e <= 0.01, "{deg}°: fitted line {e:.4} px off");
        // the bilinear locators stay selectable and find it too, less exactly
        // (the mid-level crossing's phase error stays near a diagonal)
        for (locator, tol) in [(EdgeLocator::Area, 0.05), (EdgeLocator::LevelCrossing, 0.1)] {
            let (_, fit) = detect_with(DetectorConfig { locator, ..DetectorConfig::default() }, &frame, &edge);
            let e = line_error(&fit.unwrap(), &edge);
            assert!(e <= tol, "{deg}° {locator:?}: fitted line {e:.4} px off");
        }
    }
}

#[test]
fn polarity_decides_which_edges_are_seen() {
    let edge = Edge::at(30.0, Vector2::new(120.2, 119.6), false);
    let dark_leg = render(&edge, (40.0, 0.0), (200.0, 0.0));
    let (_, fit) = detect_with(DetectorConfig::default(), &dark_leg, &edge);
    assert!(fit.is_none(), "a darker leg is not a brighter one");
    let cfg = DetectorConfig { polarity: Polarity::LegDarker, ..DetectorConfig::default() };
    let (_, fit) = detect_with(cfg, &dark_leg, &edge);
    let e = line_error(&fit.unwrap(), &edge);
    assert!(e <= 0.002, "darker leg: fitted line {e:.4} px off");
}

#[test]
fn clutter_beside_and_across_the_edge_does_not_move_it() {
    for deg in [10.0, 46.0, 75.0] {
        let edge = Edge::at(deg, Vector2::new(120.4, 119.3), false);
        // a bright parallel link 4.5–14 px beyond a 200-level leg: its near
        // side rises outwards (the wrong polarity), its far side is out of reach
        let mut frame: Vec<u8> = (0..W * H)
            .map(|k| {
                let (i, j) = (k % W, k / W);
                let leg = slab_area(&edge, i, j, f64::NEG_INFINITY, 0.0);
                let link = slab_area(&edge, i, j, 4.5, 14.0);
                quantise(200.0 * leg + 230.0 * link + 20.0 * (1.0 - leg - link))
            })
            .collect();
        let (det, fit) = detect_with(DetectorConfig::default(), &frame, &edge);
        let fit = fit.unwrap_or_else(|| panic!("{deg}°: no edge beside the link"));
        assert!(det.last_points().all(|(p, _)| edge.s(&p).abs() <= 0.01), "{deg}°: a point off the edge");
        assert!(line_error(&fit, &edge) <= 0.002, "{deg}°: beside the link");
        // a bright disc over the edge 40 px along it, a dark notch into the
        // leg 40 px the other way: those points are wrong, the fit drops them
        for (k, px) in frame.iter_mut().enumerate() {
            let q = Vector2::new((k % W) as f64, (k / W) as f64);
            let (disc, notch) = (edge.p0 + edge.dir() * 40.0 + edge.n * 2.0, edge.p0 - edge.dir() * 40.0);
            let mut cover = [0.0; 2];
            for a in 0..8 {
                for b in 0..8 {
                    let s = q + Vector2::new((f64::from(a) + 0.5) / 8.0 - 0.5, (f64::from(b) + 0.5) / 8.0 - 0.5);
                    cover[0] += f64::from(u8::from((s - disc).norm() < 5.0)) / 64.0;
                    cover[1] += f64::from(u8::from((s - notch).norm() < 4.0 && edge.s(&s) < 0.0)) / 64.0;
                }
            }
            let v = f64::from(*px) * (1.0 - cover[0] - cover[1]) + 220.0 * cover[0] + 20.0 * cover[1];
            *px = quantise(v);
        }
        let (det, fit) = detect_with(DetectorConfig::default(), &frame, &edge);
        let fit = fit.unwrap_or_else(|| panic!("{deg}°: no edge with clutter"));
        let dropped = det.last_points().filter(|(_, kept)| !kept).count();
        assert!(dropped >= 3, "{deg}°: the clutter left only {dropped} outliers");
        let e = line_error(&fit, &edge);
        assert!(e <= 0.003, "{deg}°: fitted line {e:.4} px off with clutter");
    }
}

#[test]
fn the_recovery_search_finds_a_far_edge_without_allocating() {
    let edge = Edge::at(46.0, Vector2::new(120.4, 119.3), true);
    let frame = render(&edge, (200.0, 0.0), (20.0, 0.0));
    let image = GreyImage::new(&frame, W as u32, H as u32).unwrap();
    // predicted 12 px outwards: beyond the tracking search, inside the recovery one
    let predicted = Vector3::new(edge.n.x, edge.n.y, -edge.n.dot(&(edge.p0 + edge.n * 12.0)));
    let (from, to) = (edge.p0 - edge.dir() * 90.0, edge.p0 + edge.dir() * 90.0);
    let mut det = EdgeDetector::new(DetectorConfig::default());
    let capacity = (det.profile.capacity(), det.points.capacity());
    assert!(det.detect(&image, &predicted, &from, &to, false).is_none());
    let fit = det.detect(&image, &predicted, &from, &to, true).expect("recovery");
    assert!(line_error(&fit, &edge) <= 0.002);
    assert_eq!((det.profile.capacity(), det.points.capacity()), capacity, "no allocation while detecting");
    assert_eq!(fit.line_px.z.signum(), edge.line().z.signum());
}

#[test]
fn pixel_area_is_the_default_locator() {
    assert_eq!(DetectorConfig::default().locator, EdgeLocator::PixelArea);
}
