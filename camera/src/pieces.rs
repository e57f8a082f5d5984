//! How the GPU renderer splits each cylinder's proxy quad into pieces, so
//! that the expensive per-pixel work runs only where it is needed.
//!
//! Each proxy quad is cut, on the CPU, into convex pieces:
//!
//! - the **core**: pixels wholly inside the cylinder's [`Interior`] (with a
//!   small extra margin), where the cylinder is shaded once at the pixel
//!   centre;
//! - the **rim**: the rest of the quad (both limbs, both ends), where the
//!   renderer does the full work (per-pixel culling, supersampling);
//!
//! and every piece is cut along the cylinder's axis into chunks, each
//! carrying the set of cylinders whose proxy rectangles it touches
//! ([`ProxyRect::touches`]); runs of neighbouring chunks with the same set
//! are merged again (a piece far from other cylinders stays whole). A chunk
//! that touches no other cylinder is a core piece (in the core) or a rim
//! piece of one cylinder, or dropped where it lies beyond a limb (the
//! background is already right there); every other chunk is a rim piece of
//! several. The GPU renderer lists the pixels of every piece (atlas.rs):
//! a core piece's take one sample of its cylinder, the others are
//! classified among their piece's set by the rule (rule.rs).
//!
//! Nothing here changes a pixel: a cylinder is a candidate for a pixel only
//! when the pixel's centre lies in its (expanded) proxy rectangle and its
//! centre ray passes near the axis (the rule the CPU reference renderer
//! applies too), and a chunk's set contains every cylinder whose rectangle
//! meets the chunk. Pieces overlap by a hair so that no pixel falls between
//! two of them; a pixel in two is listed once.

use kinematics::Intrinsics;
use nalgebra::Vector2;

use crate::scene::{proxy_quad, Cylinder, Interior, MAX_CYLINDERS};

/// How far (px) a proxy rectangle is grown for the candidate rule: a pixel
/// whose centre lies this close outside the rectangle still counts it (the
/// quads already hold a 2 px margin around the cylinder's image, so this
/// never drops a cylinder a sample could hit).
pub const RECT_GROWTH_PX: f64 = 1.0;
/// Extra margin (px) of the core inside the interior region.
const CORE_MARGIN_PX: f64 = 0.05;
/// Overlap (px) of neighbouring pieces.
const SEAM_PX: f64 = 0.02;
/// Length (px) of a chunk along the cylinder's axis.
pub const CHUNK_PX: f64 = 8.0;
/// Most chunks per piece (longer pieces get longer chunks).
const MAX_CHUNKS: usize = 128;

/// A proxy quad as an oriented rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProxyRect {
    pub centre: Vector2<f64>,
    /// Unit direction of the first side.
    pub dir: Vector2<f64>,
    pub half_len: f64,
    pub half_width: f64,
    /// The candidate region inside it.
    pub capsule: ImageCapsule,
}

impl ProxyRect {
    /// The cylinder's proxy rectangle (see [`proxy_quad`]).
    pub fn of(cyl: &Cylinder, k: &Intrinsics) -> Option<Self> {
        let q = proxy_quad(cyl, k)?;
        let side = q[1] - q[0];
        let len = side.norm();
        let dir = if len > 1e-12 { side / len } else { Vector2::x() };
        Some(Self {
            centre: (q[0] + q[1] + q[2] + q[3]) * 0.25,
            dir,
            half_len: 0.5 * len,
            half_width: 0.5 * (q[3] - q[0]).norm(),
            capsule: ImageCapsule::of(cyl, k),
        })
    }

    fn perp(&self) -> Vector2<f64> {
        Vector2::new(-self.dir.y, self.dir.x)
    }

    /// Whether a pixel centre lies in the rectangle grown by [`RECT_GROWTH_PX`].
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let d = p - self.centre;
        d.dot(&self.dir).abs() <= self.half_len + RECT_GROWTH_PX
            && d.dot(&self.perp()).abs() <= self.half_width + RECT_GROWTH_PX
    }

    /// Corners of the rectangle grown by `grow` px.
    pub fn corners(&self, grow: f64) -> [Vector2<f64>; 4] {
        let (u, v) = (self.dir * (self.half_len + grow), self.perp() * (self.half_width + grow));
        [self.centre - u - v, self.centre + u - v, self.centre + u + v, self.centre - u + v]
    }

    /// Whether a convex polygon meets the cylinder's candidate region: the
    /// grown rectangle (separating axes) and the capsule inside it, each
    /// with a small margin.
    pub fn touches(&self, poly: &[Vector2<f64>]) -> bool {
        let rect = self.corners(RECT_GROWTH_PX + 0.01);
        // disjoint bounding boxes separate the polygons too (most pairs, at
        // once); else the edge normals decide
        let (lo, hi) = bounds(&rect);
        let (plo, phi) = bounds(poly);
        if plo.x > hi.x || plo.y > hi.y || phi.x < lo.x || phi.y < lo.y {
            return false;
        }
        !(separated(&rect, poly) || separated(poly, &rect)) && self.capsule.touches(poly)
    }
}

/// The image region where a cylinder can be seen by some supersample of a
/// pixel: pixel centres within `radius` px of its projected axis segment.
/// Every point of the cylinder lies within `r` of an axis point `P`, and a
/// disc of radius `r` at depth `z_P` projects within `f r / (z_P − r)` of
/// `P`'s image, so the image lies within `f r / (z_min − r)` of the segment;
/// the radius adds a sample's reach (1/√2 px) and a margin. A cylinder close
/// to the camera gets an infinite radius. This is the candidate rule both
/// renderers apply (with the 3-D test `scene::may_hit`); it lies inside the
/// grown [`ProxyRect`], so the pieces' sets hold every candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageCapsule {
    pub a: Vector2<f64>,
    pub b: Vector2<f64>,
    pub radius: f64,
    /// `b − a` and `1 / |b − a|²` (0 for a point), for [`ImageCapsule::contains`].
    ab: Vector2<f64>,
    inv_len2: f64,
}

impl ImageCapsule {
    /// Pixel centres within `radius` px of the segment `ab`.
    pub fn new(a: Vector2<f64>, b: Vector2<f64>, radius: f64) -> Self {
        let ab = b - a;
        let len2 = ab.norm_squared();
        Self { a, b, radius, ab, inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 } }
    }

    /// The whole image plane.
    pub fn everywhere() -> Self {
        Self::new(Vector2::zeros(), Vector2::zeros(), f64::INFINITY)
    }

    pub fn of(cyl: &Cylinder, k: &Intrinsics) -> Self {
        let r = cyl.radius_m;
        let z_min = cyl.p0.z.min(cyl.p1.z);
        if z_min - r <= r.max(1e-4) {
            return Self::everywhere();
        }
        let (Ok(a), Ok(b)) = (k.project(&cyl.p0), k.project(&cyl.p1)) else { return Self::everywhere() };
        let f = k.fx.max(k.fy) + k.skew.abs();
        Self::new(a, b, f * r / (z_min - r) + 1.0)
    }

    /// Whether the pixel centre `p` lies within the radius of the segment
    /// (per pixel and candidate in the rule: no division).
    #[inline]
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        if self.radius.is_infinite() {
            return true;
        }
        let ap = p - self.a;
        let t = (ap.dot(&self.ab) * self.inv_len2).clamp(0.0, 1.0);
        (ap - self.ab * t).norm_squared() <= self.radius * self.radius
    }

    /// Whether a convex polygon comes within the radius (+ 0.01 px) of the segment.
    pub fn touches(&self, poly: &[Vector2<f64>]) -> bool {
        if self.radius.is_infinite() {
            return true;
        }
        let n = poly.len();
        let inside = |p: &Vector2<f64>| {
            let side = |i: usize| (poly[(i + 1) % n] - poly[i]).perp(&(p - poly[i]));
            (0..n).all(|i| side(i) >= 0.0) || (0..n).all(|i| side(i) <= 0.0)
        };
        if n < 3 || inside(&self.a) || inside(&self.b) {
            return n >= 3;
        }
        let reach = self.radius + 0.01;
        (0..n).any(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            segments_cross(&p, &q, &self.a, &self.b)
                || segment_distance(&p, &self.a, &self.b) <= reach
                || segment_distance(&self.a, &p, &q) <= reach
                || segment_distance(&self.b, &p, &q) <= reach
        })
    }
}

/// Distance from `p` to the segment `ab`.
fn segment_distance(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    segment_distance_squared(p, a, b).sqrt()
}

/// Squared distance from `p` to the segment `ab`.
#[inline]
fn segment_distance_squared(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).norm_squared()
}

/// Whether the segments `pq` and `ab` cross.
fn segments_cross(p: &Vector2<f64>, q: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> bool {
    let side = |o: &Vector2<f64>, d: Vector2<f64>, x: &Vector2<f64>| d.perp(&(x - o));
    let (d1, d2) = (side(p, q - p, a), side(p, q - p, b));
    let (d3, d4) = (side(a, b - a, p), side(a, b - a, q));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

/// The corners of a point set's axis-aligned bounding box.
fn bounds(points: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let far = Vector2::repeat(f64::INFINITY);
    points.iter().fold((far, -far), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
}

/// Whether an edge normal of `a` separates the convex polygons `a` and `b`.
fn separated(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> bool {
    let n = a.len();
    // orientation of a (so that the edge normals point outwards)
    let area: f64 = (0..n).map(|i| a[i].perp(&a[(i + 1) % n])).sum();
    let sign = if area >= 0.0 { 1.0 } else { -1.0 };
    (0..n).any(|i| {
        let e = a[(i + 1) % n] - a[i];
        let normal = Vector2::new(e.y, -e.x) * sign;
        let lim = normal.dot(&a[i]);
        b.iter().all(|p| normal.dot(p) > lim)
    })
}

/// A convex polygon of at most `N` vertices, without allocation.
#[derive(Debug, Clone, Copy)]
pub struct Poly {
    v: [Vector2<f64>; 12],
    n: usize,
}

impl Poly {
    pub fn new(points: &[Vector2<f64>]) -> Self {
        let mut v = [Vector2::zeros(); 12];
        v[..points.len()].copy_from_slice(points);
        Self { v, n: points.len() }
    }

    pub fn points(&self) -> &[Vector2<f64>] {
        &self.v[..self.n]
    }

    /// The part where `a·p + c ≤ 0` (Sutherland–Hodgman against one half-plane).
    pub fn clip(&self, a: Vector2<f64>, c: f64) -> Self {
        let mut out = Self { v: [Vector2::zeros(); 12], n: 0 };
        let f = |p: &Vector2<f64>| a.dot(p) + c;
        for i in 0..self.n {
            let (p, q) = (self.v[i], self.v[(i + 1) % self.n]);
            let (fp, fq) = (f(&p), f(&q));
            if fp <= 0.0 && out.n < 12 {
                out.v[out.n] = p;
                out.n += 1;
            }
            if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                let t = fp / (fp - fq);
                if out.n < 12 {
                    out.v[out.n] = p + (q - p) * t;
                    out.n += 1;
                }
            }
        }
        out
    }

    /// Whether it encloses no area worth drawing.
    pub fn is_empty(&self) -> bool {
        if self.n < 3 {
            return true;
        }
        let area: f64 = (0..self.n).map(|i| self.v[i].perp(&self.v[(i + 1) % self.n])).sum();
        area.abs() < 1e-9
    }
}

/// A convex piece of a proxy quad with its cylinder set (bit `i` =
/// cylinder `i` of the frame); a core piece's set is its one cylinder.
#[derive(Debug, Clone, Copy)]
pub struct Piece {
    pub mask: u32,
    pub core: bool,
    pub poly: Poly,
}

/// The pieces of every cylinder of a frame (into `out`, cleared first).
///
/// `rects[i]` and `interiors[i]` belong to cylinder `i` (bit `i` of the
/// masks); `interiors` are all `None` for point sampling.
pub fn build(rects: &[Option<ProxyRect>], interiors: &[Option<Interior>], out: &mut Vec<Piece>) {
    build_some(rects, interiors, u32::MAX, out);
}

/// As [`build`], for the cylinders of `wanted` (bit `i` = cylinder `i`)
/// only: the others have no pieces, yet their rectangles still count in
/// every piece's set, so each piece built is the one [`build`] makes.
pub fn build_some(rects: &[Option<ProxyRect>], interiors: &[Option<Interior>], wanted: u32, out: &mut Vec<Piece>) {
    out.clear();
    for (i, interior) in interiors.iter().enumerate().take(rects.len().min(MAX_CYLINDERS)) {
        if wanted & (1 << i) != 0 {
            build_cylinder(i, rects, *interior, out);
        }
    }
}

/// Append cylinder `i`'s pieces (see [`build`]).
pub fn build_cylinder(i: usize, rects: &[Option<ProxyRect>], interior: Option<Interior>, out: &mut Vec<Piece>) {
    let Some(rect) = rects[i] else { return };
    // the proxy quad itself
    let quad = Poly::new(&rect.corners(0.0));
    match interior {
        None => emit_chunks(&quad, rect.dir, i, rects, Emit::General, out),
        Some(int) => {
            // f_k(p) = l_k·(p, 1): signed distance to limb k (cylinder on the negative side);
            // s(p) = (p − origin)·dir along the axis
            let m = crate::scene::PIXEL_REACH + CORE_MARGIN_PX;
            let e = SEAM_PX;
            let [l1, l2] = int.lines;
            let (n1, n2) = (Vector2::new(l1.x, l1.y), Vector2::new(l2.x, l2.y));
            let od = int.origin.dot(&int.dir);
            let (lo, hi) = (int.s_min + CORE_MARGIN_PX, int.s_max - CORE_MARGIN_PX);
            // half-planes as clips: f ≤ t, f ≥ t, s ≤ t, s ≥ t
            let below = |p: &Poly, n: Vector2<f64>, c: f64, t: f64| p.clip(n, c - t);
            let above = |p: &Poly, n: Vector2<f64>, c: f64, t: f64| p.clip(-n, t - c);
            let s_below = |p: &Poly, t: f64| p.clip(int.dir, -(od + t));
            let s_above = |p: &Poly, t: f64| p.clip(-int.dir, od + t);
            // beyond a limb by more than a pixel's reach: background unless another cylinder is near
            let out1 = above(&quad, n1, l1.z, m);
            let rest1 = below(&quad, n1, l1.z, m + e);
            let out2 = above(&rest1, n2, l2.z, m);
            let inner = below(&rest1, n2, l2.z, m + e);
            emit_chunks(&out1, int.dir, i, rects, Emit::UnlessAlone, out);
            emit_chunks(&out2, int.dir, i, rects, Emit::UnlessAlone, out);
            // the two ends: supersampled
            emit_chunks(&s_below(&inner, lo + e), int.dir, i, rects, Emit::General, out);
            emit_chunks(&s_above(&inner, hi - e), int.dir, i, rects, Emit::General, out);
            let middle = s_below(&s_above(&inner, lo - e), hi + e);
            // the limb bands: supersampled
            emit_chunks(&above(&middle, n1, l1.z, -m - e), int.dir, i, rects, Emit::General, out);
            emit_chunks(
                &above(&below(&middle, n1, l1.z, -m + e), n2, l2.z, -m - e),
                int.dir,
                i,
                rects,
                Emit::General,
                out,
            );
            // the core: one sample
            let core = s_below(&s_above(&below(&below(&inner, n1, l1.z, -m), n2, l2.z, -m), lo), hi);
            emit_chunks(&core, int.dir, i, rects, Emit::Core, out);
        }
    }
}

/// What a chunk becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Emit {
    General,
    /// Core when no other cylinder is near, else General.
    Core,
    /// Dropped when no other cylinder is near (the background is right), else General.
    UnlessAlone,
}

/// Cut `poly` into chunks along `dir`, find each chunk's set, and emit each
/// run of neighbouring chunks with the same set and kind as one piece.
fn emit_chunks(
    poly: &Poly,
    dir: Vector2<f64>,
    own: usize,
    rects: &[Option<ProxyRect>],
    emit: Emit,
    out: &mut Vec<Piece>,
) {
    if poly.is_empty() {
        return;
    }
    let (lo, hi) = poly.points().iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        let s = p.dot(&dir);
        (lo.min(s), hi.max(s))
    });
    let chunks = (((hi - lo) / CHUNK_PX).ceil() as usize).clamp(1, MAX_CHUNKS);
    let step = (hi - lo) / chunks as f64;
    // each other rectangle's extent along `dir` (as `touches` grows it): a
    // chunk is a slab across `dir`, so a rectangle outside the slab's extent
    // cannot touch it (disjoint convex sets: `touches` would say so too)
    let mut along = [(f64::INFINITY, f64::NEG_INFINITY); MAX_CYLINDERS];
    for (extent, r) in along.iter_mut().zip(rects) {
        if let Some(r) = r {
            *extent = r.corners(RECT_GROWTH_PX + 0.01).iter().fold(*extent, |(l, h), p| {
                let s = p.dot(&dir);
                (l.min(s), h.max(s))
            });
        }
    }
    // the run being gathered: (first chunk's start, mask, core) or none (dropped chunks)
    let mut run: Option<(f64, u32, bool)> = None;
    let flush = |run: Option<(f64, u32, bool)>, end: f64, out: &mut Vec<Piece>| {
        if let Some((start, mask, core)) = run {
            let piece = poly.clip(-dir, start).clip(dir, -end);
            if !piece.is_empty() {
                out.push(Piece { mask, core, poly: piece });
            }
        }
    };
    for c in 0..chunks {
        let (a, b) = (lo + step * c as f64 - SEAM_PX, lo + step * (c + 1) as f64 + SEAM_PX);
        let piece = poly.clip(-dir, a).clip(dir, -b);
        let this = if piece.is_empty() {
            None
        } else {
            let mut mask = 1u32 << own;
            for (j, (r, &(rlo, rhi))) in rects.iter().zip(&along).enumerate() {
                if j != own && rhi >= a && rlo <= b && r.is_some_and(|r| r.touches(piece.points())) {
                    mask |= 1 << j;
                }
            }
            let alone = mask == 1 << own;
            match emit {
                Emit::UnlessAlone if alone => None,
                Emit::Core if alone => Some((mask, true)),
                _ => Some((mask, false)),
            }
        };
        match (run, this) {
            (Some((_, m, k)), Some((mask, core))) if m == mask && k == core => {}
            _ => {
                // the previous run ends where this chunk starts (+ the seam)
                flush(run, a + 2.0 * SEAM_PX, out);
                run = this.map(|(mask, core)| (a, mask, core));
            }
        }
    }
    flush(run, hi + SEAM_PX, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn k() -> Intrinsics {
        Intrinsics::centred(640, 480, 500.0, 500.0)
    }

    fn cylinders() -> Vec<Cylinder> {
        vec![
            Cylinder {
                p0: Vector3::new(-0.2, 0.05, 1.0),
                p1: Vector3::new(0.15, -0.1, 1.1),
                radius_m: 0.01,
                albedo: 0.9,
            },
            // crosses the first one's end
            Cylinder {
                p0: Vector3::new(0.15, -0.1, 1.1),
                p1: Vector3::new(0.2, 0.2, 1.0),
                radius_m: 0.01,
                albedo: 0.9,
            },
            // seen end-on: no interior
            Cylinder {
                p0: Vector3::new(-0.2, 0.05, 1.0),
                p1: Vector3::new(-0.2, 0.05, 1.02),
                radius_m: 0.02,
                albedo: 0.6,
            },
        ]
    }

    fn inside(piece: &Piece, p: &Vector2<f64>) -> bool {
        let q = piece.poly.points();
        let n = q.len();
        let d: Vec<f64> = (0..n).map(|i| (q[(i + 1) % n] - q[i]).perp(&(p - q[i]))).collect();
        d.iter().all(|d| *d >= 0.0) || d.iter().all(|d| *d <= 0.0)
    }

    #[test]
    fn pieces_cover_every_proxy_and_core_pixels_are_interior_and_alone() {
        let k = k();
        let cyl = cylinders();
        let rects: Vec<_> = cyl.iter().map(|c| ProxyRect::of(c, &k)).collect();
        let quads: Vec<_> = cyl.iter().map(|c| proxy_quad(c, &k)).collect();
        let interiors: Vec<_> = cyl.iter().map(|c| Interior::of(c, &k)).collect();
        assert!(interiors[0].is_some() && interiors[1].is_some() && interiors[2].is_none());
        let (mut cores, mut skipped) = (0, 0);
        for (i, quad) in quads.iter().enumerate() {
            let mut out = Vec::new();
            build_cylinder(i, &rects, interiors[i], &mut out);
            assert!(out.iter().all(|p| p.poly.points().len() >= 3));
            let quad = quad.unwrap();
            let (x0, x1) = quad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.x), a.1.max(p.x)));
            let (y0, y1) = quad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.y), a.1.max(p.y)));
            for y in (y0.ceil() as i32)..=(y1.floor() as i32) {
                for x in (x0.ceil() as i32)..=(x1.floor() as i32) {
                    let p = Vector2::new(f64::from(x), f64::from(y));
                    let cross: Vec<f64> = (0..4).map(|e| (quad[(e + 1) % 4] - quad[e]).perp(&(p - quad[e]))).collect();
                    if !(cross.iter().all(|c| *c > 1e-6) || cross.iter().all(|c| *c < -1e-6)) {
                        continue;
                    }
                    // every pixel centre inside the quad lies in one of the cylinder's pieces
                    let mine: Vec<&Piece> = out.iter().filter(|t| inside(t, &p)).collect();
                    if mine.is_empty() {
                        // left to the clear colour: no sample can hit this cylinder, and no other is near
                        let int = interiors[i].unwrap_or_else(|| panic!("cylinder {i}: pixel {p:?} is in no piece"));
                        let [l1, l2] = int.lines;
                        let f = |l: Vector3<f64>| l.x * p.x + l.y * p.y + l.z;
                        assert!(f(l1).max(f(l2)) > 0.75, "cylinder {i}: pixel {p:?} near the cylinder is in no piece");
                        for (j, r) in rects.iter().enumerate() {
                            assert!(
                                j == i || !r.unwrap().capsule.contains(&p),
                                "pixel {p:?}: left out though {j} is near"
                            );
                        }
                        skipped += 1;
                        continue;
                    }
                    for t in &mine {
                        assert!(t.mask & (1 << i) != 0);
                        if t.core {
                            // alone and interior
                            cores += 1;
                            assert_eq!(t.mask, 1 << i);
                            assert!(interiors[i].unwrap().contains_pixel(&p), "core pixel {p:?} is not interior");
                        }
                        // every candidate of the pixel is in the piece's set
                        for (j, r) in rects.iter().enumerate() {
                            if r.unwrap().capsule.contains(&p) {
                                assert!(t.mask & (1 << j) != 0, "pixel {p:?}: piece of {i} misses {j}");
                            }
                        }
                    }
                }
            }
        }
        assert!(cores > 1000, "only {cores} core pixels");
        assert!(skipped > 500, "only {skipped} pixels left to the clear colour");
    }

    /// In windows, the pieces of the cylinders that meet them list the
    /// pixels, with the groups, that every cylinder's pieces list.
    #[test]
    fn the_cylinders_that_meet_the_windows_list_what_all_list() {
        use crate::atlas::Atlas;
        use crate::scan::meets_windows;
        let (k, cyl) = (k(), cylinders());
        let mut scene = crate::scene::Scene::new(crate::scene::Shading::default());
        assert!(cyl.iter().all(|c| scene.push(*c)));
        let rule = crate::rule::PixelRule::new(&scene, &k, 4);
        let rects: Vec<_> = cyl.iter().map(|c| ProxyRect::of(c, &k)).collect();
        let ints: Vec<_> = cyl.iter().map(|c| Interior::of(c, &k)).collect();
        // a band along the last quarter of cylinder 1, far from the others
        let (a, b) = (Vector2::new(412.0, 304.0), Vector2::new(420.0, 340.0));
        let n = Vector2::new(b.y - a.y, a.x - b.x).normalize();
        let mut windows = kinematics::Windows::default();
        windows.push(kinematics::windows::band(&a, &b, &n, 10.0, 2.0));
        let mut spans = kinematics::RowSpans::default();
        spans.build(&windows, k.width_px, k.height_px);
        let wanted =
            (0..3).filter(|&i| meets_windows(&rects[i].unwrap().corners(1.0), &spans)).fold(0, |m, i| m | 1 << i);
        assert_eq!(wanted, 0b010);
        let listing = |wanted: u32| {
            let mut pieces = Vec::new();
            build_some(&rects, &ints, wanted, &mut pieces);
            let mut atlas = Atlas::with_threads(k.width_px, k.height_px, 1);
            atlas.build(&pieces, &rule, &k.k_inv(), Some(&spans));
            let mut listed: Vec<_> = (atlas.groups.iter())
                .flat_map(|g| atlas.pixels[g.start as usize..g.end as usize].iter().map(|&p| (p, g.mask, g.samples)))
                .collect();
            listed.sort_unstable();
            listed
        };
        let all = listing(u32::MAX);
        assert!(all.len() > 200 && all.iter().any(|l| l.2 > 1), "{} pixels", all.len());
        assert_eq!(listing(wanted), all);
    }

    #[test]
    fn separating_axes() {
        let sq = |x: f64, y: f64| {
            [Vector2::new(x, y), Vector2::new(x + 1.0, y), Vector2::new(x + 1.0, y + 1.0), Vector2::new(x, y + 1.0)]
        };
        assert!(!separated(&sq(0.0, 0.0), &sq(0.5, 0.5)) && !separated(&sq(0.5, 0.5), &sq(0.0, 0.0)));
        assert!(separated(&sq(0.0, 0.0), &sq(1.5, 0.0)));
        // reversed orientation too
        let mut r = sq(3.0, 3.0);
        r.reverse();
        assert!(separated(&r, &sq(0.0, 0.0)) || separated(&sq(0.0, 0.0), &r));
        assert!(!separated(&r, &sq(2.5, 2.5)) && !separated(&sq(2.5, 2.5), &r));
    }
}
