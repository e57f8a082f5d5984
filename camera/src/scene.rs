//! The analytic scene both renderers draw: finite capped cylinders in the
//! camera frame, Lambertian shading under one directional light plus ambient,
//! a plain background.

use kinematics::Intrinsics;
use nalgebra::{Vector2, Vector3};

/// Most cylinders in one scene (the robots here draw 6 and 12).
pub const MAX_CYLINDERS: usize = 16;

/// Quantise an intensity in `[0, 1]` to 8 bits.
pub fn quantise(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// A capped cylinder from `p0` to `p1` (camera frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    pub p0: Vector3<f64>,
    pub p1: Vector3<f64>,
    pub radius_m: f64,
    /// Diffuse reflectance in `[0, 1]`.
    pub albedo: f64,
}

/// Shading: `I = albedo (ambient + diffuse · max(0, n·L))` on a cylinder,
/// `background` elsewhere; intensities in `[0, 1]` before 8-bit quantisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shading {
    pub background: f64,
    pub ambient: f64,
    pub diffuse: f64,
    /// Unit direction towards the light, camera frame.
    pub light_dir_c: Vector3<f64>,
}

impl Default for Shading {
    /// A dark plain background and a light from the side of the image plane
    /// (perpendicular to the optical axis): near both limbs of a leg whose
    /// axis is roughly parallel to the image, the shading varies smoothly,
    /// one limb lit, the other at the ambient level, and both contrast with
    /// the background by well over 60 grey levels.
    fn default() -> Self {
        Self { background: 0.08, ambient: 0.70, diffuse: 0.20, light_dir_c: Vector3::new(0.6, -0.8, 0.0) }
    }
}

impl Shading {
    /// The background's 8-bit grey level: every pixel no cylinder covers.
    pub fn background_grey(&self) -> u8 {
        quantise(self.background)
    }
}

/// What to draw: up to [`MAX_CYLINDERS`] cylinders, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    cylinders: [Cylinder; MAX_CYLINDERS],
    count: usize,
    pub shading: Shading,
}

impl Scene {
    pub fn new(shading: Shading) -> Self {
        let empty = Cylinder { p0: Vector3::zeros(), p1: Vector3::zeros(), radius_m: 0.0, albedo: 0.0 };
        Self { cylinders: [empty; MAX_CYLINDERS], count: 0, shading }
    }

    /// Add a cylinder; `false` (and nothing added) when the scene is full.
    pub fn push(&mut self, c: Cylinder) -> bool {
        if self.count == MAX_CYLINDERS {
            return false;
        }
        self.cylinders[self.count] = c;
        self.count += 1;
        true
    }

    pub fn cylinders(&self) -> &[Cylinder] {
        &self.cylinders[..self.count]
    }

    pub fn clear(&mut self) {
        self.count = 0;
    }
}

/// The supersample pattern of a pixel: `m = N²` points on a rank-1 lattice
/// `((k + ½)/m, ((k·g mod m) + ½)/m)`, `g` coprime to `m` chosen to spread
/// the points (largest smallest toroidal distance). Unlike the regular N×N
/// grid, it resolves `m` coverage levels for edges of any orientation (a grid
/// gives only N for a horizontal or vertical edge). Returns `(m, g)`.
/// The search is `O(m³)` (12 µs for `m = 16`), so the renderers' per-frame
/// calls find it in a table, filled on first use, for `N ≤ 16`.
pub fn sample_lattice(samples_per_axis: u32) -> (u32, u32) {
    static KNOWN: [std::sync::OnceLock<(u32, u32)>; 33] = [const { std::sync::OnceLock::new() }; 33];
    match KNOWN.get(samples_per_axis as usize) {
        Some(known) => *known.get_or_init(|| search_lattice(samples_per_axis)),
        None => search_lattice(samples_per_axis),
    }
}

/// [`sample_lattice`]'s search.
fn search_lattice(samples_per_axis: u32) -> (u32, u32) {
    let m = samples_per_axis * samples_per_axis;
    if m <= 2 {
        return (m, 1);
    }
    let gcd = |mut a: u32, mut b: u32| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut best = (1, 0.0);
    for g in 1..m {
        if gcd(g, m) != 1 {
            continue;
        }
        let dmin = lattice_spread(m, g);
        if dmin > best.1 + 1e-12 {
            best = (g, dmin);
        }
    }
    (m, best.0)
}

/// The smallest toroidal distance between two samples of the lattice `(m, g)`.
fn lattice_spread(m: u32, g: u32) -> f64 {
    let mut dmin = f64::INFINITY;
    for i in 0..m {
        for j in i + 1..m {
            let (a, b) = (sample_offset(i, m, g), sample_offset(j, m, g));
            let dx = (a.0 - b.0).abs().min(1.0 - (a.0 - b.0).abs());
            let dy = (a.1 - b.1).abs().min(1.0 - (a.1 - b.1).abs());
            dmin = dmin.min(dx.hypot(dy));
        }
    }
    dmin
}

/// Offset of supersample `k` of the lattice `(m, g)` from the pixel centre,
/// in pixels, within `(-½, ½)²`.
#[inline]
pub fn sample_offset(k: u32, m: u32, g: u32) -> (f64, f64) {
    let x = (f64::from(k) + 0.5) / f64::from(m);
    let y = (f64::from((k * g) % m) + 0.5) / f64::from(m);
    (x - 0.5, y - 0.5)
}

/// Per-cylinder constants shared by both renderers (the GPU gets them in its
/// uniform buffer): unit axis `a`, length, `g = a × p0`, `p0·a`, `|p0|²`,
/// `|p0|² − (p0·a)² − r²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepared {
    pub p0: Vector3<f64>,
    pub radius_m: f64,
    pub a: Vector3<f64>,
    pub len: f64,
    pub g: Vector3<f64>,
    pub albedo: f64,
    pub pa: f64,
    pub p0sq: f64,
    pub qc: f64,
}

impl Prepared {
    /// `None` for a degenerate (zero-length) cylinder.
    pub fn new(cyl: &Cylinder) -> Option<Self> {
        let axis = cyl.p1 - cyl.p0;
        let len = axis.norm();
        if !(len > 0.0) || !(cyl.radius_m > 0.0) {
            return None;
        }
        let a = axis / len;
        let pa = cyl.p0.dot(&a);
        let p0sq = cyl.p0.norm_squared();
        Some(Self {
            p0: cyl.p0,
            radius_m: cyl.radius_m,
            a,
            len,
            g: a.cross(&cyl.p0),
            albedo: cyl.albedo,
            pa,
            p0sq,
            qc: p0sq - pa * pa - cyl.radius_m * cyl.radius_m,
        })
    }
}

/// The nearest intersection of the ray `t d` (from the camera centre) with a
/// capped cylinder: `(t, unit normal)`. The silhouette test uses the distance
/// between the ray and the axis, `|d · (a × p0)| / |d × a|`, which stays
/// accurate for thin cylinders far away (the quadratic's discriminant does
/// not). The same arithmetic as `intersect` in `shaders/cylinders.wgsl`.
pub fn intersect(d: &Vector3<f64>, cyl: &Cylinder) -> Option<(f64, Vector3<f64>)> {
    intersect_prepared(d, &Prepared::new(cyl)?)
}

pub fn intersect_prepared(d: &Vector3<f64>, c: &Prepared) -> Option<(f64, Vector3<f64>)> {
    let r = c.radius_m;
    let da = d.dot(&c.a);
    let dd = d.norm_squared();
    let dp = d.dot(&c.p0);
    let n2 = dd - da * da;
    let mut best: Option<(f64, Vector3<f64>)> = None;
    if n2 > 1e-20 {
        let num = d.dot(&c.g);
        if num * num <= r * r * n2 {
            let qb = 2.0 * (c.pa * da - dp);
            let disc = (qb * qb - 4.0 * n2 * c.qc).max(0.0);
            let t = (-qb - disc.sqrt()) / (2.0 * n2);
            let s = t * da - c.pa;
            if t > 0.0 && s >= 0.0 && s <= c.len {
                best = Some((t, (d * t - c.p0 - c.a * s) / r));
            }
        }
    }
    if da.abs() > 1e-12 {
        let t0 = c.pa / da;
        let q0 = t0 * t0 * dd - 2.0 * t0 * dp + c.p0sq;
        if t0 > 0.0 && best.is_none_or(|(bt, _)| t0 < bt) && q0 <= r * r {
            best = Some((t0, -c.a));
        }
        let t1 = (c.pa + c.len) / da;
        let dp1 = dp + c.len * da;
        let p1sq = c.p0sq + 2.0 * c.len * c.pa + c.len * c.len;
        let q1 = t1 * t1 * dd - 2.0 * t1 * dp1 + p1sq;
        if t1 > 0.0 && best.is_none_or(|(bt, _)| t1 < bt) && q1 <= r * r {
            best = Some((t1, c.a));
        }
    }
    best
}

/// Shaded intensity of the ray `d` (camera frame): nearest cylinder or background.
pub fn shade(d: &Vector3<f64>, scene: &Scene) -> f64 {
    let mut prepared = [None; MAX_CYLINDERS];
    for (p, c) in prepared.iter_mut().zip(scene.cylinders()) {
        *p = Prepared::new(c);
    }
    shade_candidates(d, &prepared, scene.cylinders().len(), &scene.shading, u32::MAX)
}

/// Shaded intensity among the prepared cylinders whose bit is set in `mask`.
pub fn shade_candidates(d: &Vector3<f64>, prepared: &[Option<Prepared>], count: usize, s: &Shading, mask: u32) -> f64 {
    let mut nearest: Option<(f64, Vector3<f64>, f64)> = None;
    for (i, c) in prepared.iter().take(count).enumerate() {
        let Some(c) = c else { continue };
        if mask & (1 << i) == 0 {
            continue;
        }
        if let Some((t, n)) = intersect_prepared(d, c) {
            if nearest.is_none_or(|(bt, _, _)| t < bt) {
                nearest = Some((t, n, c.albedo));
            }
        }
    }
    match nearest {
        None => s.background,
        Some((_, n, albedo)) => albedo * (s.ambient + s.diffuse * n.dot(&s.light_dir_c).max(0.0)),
    }
}

/// How far (m) from a cylinder's axis a pixel's centre ray may pass while
/// one of the pixel's supersamples still hits the cylinder. A sample ray
/// `d_s = d_c + e` differs from the centre ray `d_c = K⁻¹ (u, v, 1)` by
/// `e = K⁻¹ (δu, δv, 0)`, `|δ| ≤ 1/√2` px, so `|e| ≤ ε = (1/√2) / f_min ·
/// (1 + |skew| / f_min)`. If it hits the cylinder at `H = t d_s`, then
/// `|H| ≤ far` (the farthest point of the cylinder) and `t ≤ far` (`|d_s| ≥ 1`,
/// its z component being 1), and the centre ray's point `t d_c` lies within
/// `t ε ≤ far ε` of `H`, which lies within `r` of the axis: the two lines pass
/// within `r + far ε` of each other. 1 % of margin against rounding; both
/// renderers cull with it, so it never changes a pixel.
pub fn cull_reach(cyl: &Cylinder, k: &Intrinsics) -> f64 {
    let f_min = k.fx.min(k.fy);
    let far = cyl.p0.norm().max(cyl.p1.norm()) + cyl.radius_m;
    1.01 * std::f64::consts::FRAC_1_SQRT_2 * far / f_min * (1.0 + k.skew.abs() / f_min)
}

/// Whether a pixel whose centre ray is `d` can see the cylinder at all: the
/// centre ray passes within `r + reach` of the axis ([`cull_reach`]), the
/// conservative culling test both renderers use.
pub fn may_hit(d_centre: &Vector3<f64>, c: &Prepared, reach: f64) -> bool {
    let da = d_centre.dot(&c.a);
    let n2 = d_centre.norm_squared() - da * da;
    if !(n2 > 1e-20) {
        return true;
    }
    // ρ = |d·g| / √n² ≤ r + reach, squared: no root, no division
    let num = d_centre.dot(&c.g);
    let bound = c.radius_m + reach;
    num * num <= bound * bound * n2
}

/// The interior of a cylinder's image: pixels that lie, whole, between the
/// two limb lines and away from both end discs see nothing but the side of
/// this cylinder (when no other cylinder is a candidate), and its shading is
/// smooth there, so both renderers shade them once at the centre instead of
/// N² times. Edge pixels are never in it: they keep their supersamples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interior {
    /// The limb lines (pixel lines, unit normals, the cylinder on the negative side).
    pub lines: [Vector3<f64>; 2],
    /// Projected start of the axis (px) and the unit image direction of the axis.
    pub origin: Vector2<f64>,
    pub dir: Vector2<f64>,
    /// The slab `(p − origin)·dir ∈ [s_min, s_max]` away from the end discs.
    pub s_min: f64,
    pub s_max: f64,
}

/// Half-diagonal of a pixel plus a margin (px).
pub const PIXEL_REACH: f64 = 0.75;

/// The two limb lines of a cylinder's image (pixel lines `l·(u, v, 1)`,
/// unit normals, the cylinder on the negative side of both): the images of
/// the side's two contour generators. The image of the capped cylinder is
/// convex and lies between them. `None` for a cylinder close to the camera
/// or seen end-on.
pub fn limb_lines(cyl: &Cylinder, k: &Intrinsics) -> Option<[Vector3<f64>; 2]> {
    let r = cyl.radius_m;
    if cyl.p0.z < 10.0 * r || cyl.p1.z < 10.0 * r {
        return None;
    }
    let axis = kinematics::Line::through_points(&cyl.p0, &cyl.p1).ok()?;
    let normals = kinematics::edges_of_cylinder(&axis, r).ok()?;
    Some([k.image_line_from_normal(&normals[0]).ok()?, k.image_line_from_normal(&normals[1]).ok()?])
}

impl Interior {
    /// `None` for a cylinder seen end-on, short in the image, or close to the camera.
    pub fn of(cyl: &Cylinder, k: &Intrinsics) -> Option<Self> {
        let r = cyl.radius_m;
        let lines = limb_lines(cyl, k)?;
        let (a, b) = (k.project(&cyl.p0).ok()?, k.project(&cyl.p1).ok()?);
        let dir = (b - a).try_normalize(1e-9)?;
        // an end disc of radius r at depth z projects within f r / (z − r) of its centre
        let f = k.fx.max(k.fy) + k.skew.abs();
        let reach = |z: f64| f * r / (z - r) + PIXEL_REACH + 0.5;
        let (s_min, s_max) = (reach(cyl.p0.z), (b - a).norm() - reach(cyl.p1.z));
        (s_max > s_min).then_some(Self { lines, origin: a, dir, s_min, s_max })
    }

    /// Whether the whole pixel centred at `p` is inside.
    pub fn contains_pixel(&self, p: &Vector2<f64>) -> bool {
        let s = (p - self.origin).dot(&self.dir);
        let [l1, l2] = self.lines;
        s >= self.s_min
            && s <= self.s_max
            && l1.x * p.x + l1.y * p.y + l1.z <= -PIXEL_REACH
            && l2.x * p.x + l2.y * p.y + l2.z <= -PIXEL_REACH
    }
}

/// The near end disc of a cylinder that faces the camera (a base joint seen
/// from above, say): a pixel whose every supersample ray meets that disc
/// sees its outer face first (the solid is convex and lies behind the disc's
/// plane), and the disc's shading is constant, so both renderers shade such
/// pixels once at the centre when no other cylinder is a candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapInterior {
    /// Centre of the disc and its outward unit normal (camera frame).
    pub centre: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub radius_m: f64,
    /// Metres in the disc's plane per unit of `t|d| / cos θ` that a
    /// supersample may lie from the centre sample, with a margin.
    pub reach: f64,
}

impl CapInterior {
    /// `None` when neither end disc faces the camera at less than 60° or the
    /// cylinder is close to the camera.
    pub fn of(cyl: &Cylinder, k: &Intrinsics) -> Option<Self> {
        let r = cyl.radius_m;
        if !(r > 0.0) || cyl.p0.z < 10.0 * r || cyl.p1.z < 10.0 * r {
            return None;
        }
        let a = (cyl.p1 - cyl.p0).try_normalize(1e-12)?;
        // the disc at p1 has outward normal +a, the one at p0 −a; it faces the
        // camera (at the origin) when the normal points towards it
        let (centre, normal) = if a.dot(&cyl.p1) < 0.0 {
            (cyl.p1, a)
        } else if a.dot(&cyl.p0) > 0.0 {
            (cyl.p0, -a)
        } else {
            return None;
        };
        if -normal.dot(&centre.normalize()) < 0.5 {
            return None;
        }
        // samples lie within 1/√2 px of the centre: 0.71/f in normalised
        // coordinates (plus skew), here with a third of margin
        let f_min = k.fx.min(k.fy);
        let reach = PIXEL_REACH * 1.25 / f_min * (1.0 + k.skew.abs() / f_min);
        Some(Self { centre, normal, radius_m: r, reach })
    }

    /// Whether every supersample of the pixel whose centre ray is `d` meets the disc.
    pub fn contains_ray(&self, d: &Vector3<f64>) -> bool {
        let nd = self.normal.dot(d);
        let norm = d.norm();
        if !(nd < 0.0) || norm == 0.0 {
            return false;
        }
        let cos = -nd / norm;
        if cos < 0.5 {
            return false;
        }
        let t = self.normal.dot(&self.centre) / nd;
        let margin = self.reach * t * norm / cos;
        t > 0.0 && (d * t - self.centre).norm() <= self.radius_m - margin
    }

    /// Whether cylinder `other` lies, for every supersample of the pixel whose
    /// centre ray is `d`, behind this disc. A sample ray meets `other` only
    /// where the centre ray (unit `u`) passes within `r' = r + 0.002 t` of
    /// its axis (samples spread by under a milliradian): at axis points
    /// `P(s) = p0 + s a` with `|P − (P·u) u| ≤ r'`, an interval of `s`; the
    /// nearest such point along the ray, less `r'`, bounds its hits from
    /// below. The disc is at `t = (n·c)/(n·u)`; the margin is 2 mm + 0.2 %.
    pub fn in_front_of(&self, d: &Vector3<f64>, other: &Prepared) -> bool {
        let Some(u) = d.try_normalize(1e-300) else { return false };
        let nd = self.normal.dot(&u);
        if !(nd < 0.0) {
            return false;
        }
        let t_disc = self.normal.dot(&self.centre) / nd;
        let r = other.radius_m + 0.002 * t_disc;
        let (pu, au) = (other.p0.dot(&u), other.a.dot(&u));
        let qa = 1.0 - au * au;
        let qb = 2.0 * (other.pa - pu * au);
        let qc = other.p0sq - pu * pu - r * r;
        let (mut s1, mut s2) = (0.0_f64, other.len);
        if qa > 1e-9 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                return true;
            }
            let sq = disc.sqrt();
            s1 = s1.max((-qb - sq) / (2.0 * qa));
            s2 = s2.min((-qb + sq) / (2.0 * qa));
            if s1 > s2 {
                return true;
            }
        }
        let nearest = (pu + s1 * au).min(pu + s2 * au) - r;
        t_disc + 0.002 + 0.002 * t_disc < nearest
    }
}

/// A screen-space proxy quad (pixel coordinates, 4 corners in order) that
/// contains the cylinder's whole image with a margin, or `None` when the
/// cylinder is behind the camera or entirely outside the image. A cylinder
/// crossing the plane `z = near` gets the whole image.
pub fn proxy_quad(cyl: &Cylinder, k: &Intrinsics) -> Option<[Vector2<f64>; 4]> {
    let near = cyl.radius_m.max(1e-4);
    let (w, h) = (f64::from(k.width_px), f64::from(k.height_px));
    let full = [
        Vector2::new(-0.5, -0.5),
        Vector2::new(w - 0.5, -0.5),
        Vector2::new(w - 0.5, h - 0.5),
        Vector2::new(-0.5, h - 0.5),
    ];
    let (z0, z1) = (cyl.p0.z, cyl.p1.z);
    if z0.max(z1) <= 0.0 {
        return None;
    }
    if z0.min(z1) - cyl.radius_m <= near {
        return Some(full);
    }
    let p0 = k.project(&cyl.p0).ok()?;
    let p1 = k.project(&cyl.p1).ok()?;
    // a disc of radius r at depth ≥ z − r projects inside a circle of this radius
    let f = k.fx.max(k.fy) + k.skew.abs();
    let half = f * cyl.radius_m / (z0.min(z1) - cyl.radius_m) + 2.0;
    let along = p1 - p0;
    let dir = if along.norm() > 1e-9 { along.normalize() } else { Vector2::x() };
    let perp = Vector2::new(-dir.y, dir.x);
    let (a, b) = (p0 - dir * half, p1 + dir * half);
    let quad = [a - perp * half, b - perp * half, b + perp * half, a + perp * half];
    let (min_x, max_x) = quad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
    let (min_y, max_y) = quad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
    if max_x < -0.5 || max_y < -0.5 || min_x > w - 0.5 || min_y > h - 0.5 {
        return None;
    }
    Some(quad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyl() -> Cylinder {
        Cylinder { p0: Vector3::new(-0.2, 0.05, 1.0), p1: Vector3::new(0.2, 0.05, 1.0), radius_m: 0.01, albedo: 1.0 }
    }

    /// The table gives the search's lattice: one sample per column and per
    /// row of the m × m grid (g coprime to m), spread at least as far apart
    /// (toroidal distance) as with any other generator; N = 4, the default,
    /// is pinned (a change of lattice changes every rendered image).
    #[test]
    fn sample_lattice_is_the_searched_one_and_spreads_its_samples() {
        let spread = lattice_spread;
        for n in 2..=6 {
            let (m, g) = sample_lattice(n);
            assert_eq!((m, g), search_lattice(n));
            assert_eq!(sample_lattice(n), (m, g), "second lookup");
            let mut rows: Vec<u32> = (0..m).map(|k| (k * g) % m).collect();
            rows.sort_unstable();
            assert_eq!(rows, (0..m).collect::<Vec<_>>(), "N = {n}: one sample per row");
            let best = spread(m, g);
            for other in (1..m).filter(|&o| (1..=o).filter(|d| o % d == 0 && m % d == 0).count() == 1) {
                assert!(spread(m, other) <= best + 1e-12, "N = {n}: g = {other} spreads further than {g}");
            }
        }
        assert_eq!(sample_lattice(1), (1, 1));
        assert_eq!(sample_lattice(4), (16, 3));
        assert_eq!(sample_lattice(17), search_lattice(17), "beyond the table");
    }

    /// `may_hit`'s squared, division-free form against the ray–axis
    /// distance it bounds, `ρ = |d·g| / |d × a|` (away from the boundary).
    /// (`cull_reach` itself is checked by the oracle's brute-force test in
    /// cpu.rs: every sample of every pixel, no culling.)
    #[test]
    fn may_hit_bounds_the_ray_axis_distance() {
        let c = Prepared::new(&cyl()).unwrap();
        let (mut inside, mut outside) = (0, 0);
        for i in 0..2000 {
            let (u, v) = ((i % 50) as f64 * 0.004 - 0.1, (i / 50) as f64 * 0.005 - 0.1);
            let d = Vector3::new(u, v, 1.0);
            let reach = 0.002;
            let rho = d.dot(&c.g).abs() / d.cross(&c.a).norm();
            let bound = c.radius_m + reach;
            if (rho - bound).abs() < 1e-9 {
                continue;
            }
            assert_eq!(may_hit(&d, &c, reach), rho <= bound, "ray ({u}, {v})");
            if rho <= bound {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        assert!(inside > 20 && outside > 20, "{inside} inside, {outside} outside");
    }

    #[test]
    fn ray_hits_the_side_at_the_expected_depth_and_normal() {
        let d: Vector3<f64> = Vector3::new(0.0, 0.05, 1.0);
        let (t, n) = intersect(&d, &cyl()).unwrap();
        // the ray meets the axis at t = 1; the surface is r closer along the ray
        assert!((t - (1.0 - 0.01 / d.norm())).abs() < 1e-12);
        assert!((n + d.normalize()).norm() < 1e-12);
        assert!(intersect(&Vector3::new(0.0, 0.0612, 1.0), &cyl()).is_none());
        assert!(intersect(&Vector3::new(0.3, 0.05, 1.0), &cyl()).is_none());
    }

    #[test]
    fn silhouette_is_where_the_ray_passes_at_distance_r_from_the_axis() {
        // ray in the plane x = 0 tangent to the cylinder
        let c = cyl();
        let axis_pt: Vector3<f64> = Vector3::new(0.0, 0.05, 1.0);
        let dist = axis_pt.norm();
        let tangent_angle = (c.radius_m / dist).asin();
        let base_angle = axis_pt.y.atan2(axis_pt.z);
        let inside = base_angle + tangent_angle * (1.0 - 1e-9);
        let outside = base_angle + tangent_angle * (1.0 + 1e-9);
        assert!(intersect(&Vector3::new(0.0, inside.sin(), inside.cos()), &c).is_some());
        assert!(intersect(&Vector3::new(0.0, outside.sin(), outside.cos()), &c).is_none());
    }

    #[test]
    fn caps_are_hit_when_seen_end_on() {
        let c =
            Cylinder { p0: Vector3::new(0.0, 0.0, 1.0), p1: Vector3::new(0.0, 0.0, 1.2), radius_m: 0.02, albedo: 1.0 };
        let (t, n) = intersect(&Vector3::new(0.01, 0.0, 1.0), &c).unwrap();
        assert!((t - 1.0).abs() < 1e-12 && (n - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn both_limbs_contrast_with_the_background() {
        let mut scene = Scene::new(Shading::default());
        scene.push(cyl());
        let s = scene.shading;
        // just inside each limb
        let axis_pt: Vector3<f64> = Vector3::new(0.0, 0.05, 1.0);
        let dist = axis_pt.norm();
        let ta = (0.01 / dist).asin() * 0.98;
        let base = axis_pt.y.atan2(axis_pt.z);
        for sign in [-1.0, 1.0] {
            let a = base + sign * ta;
            let v = shade(&Vector3::new(0.0, a.sin(), a.cos()), &scene);
            assert!(v - s.background > 60.0 / 255.0, "limb {sign}: {v}");
        }
        assert_eq!(shade(&Vector3::new(0.0, 0.5, 1.0), &scene), s.background);
    }

    #[test]
    fn proxy_contains_the_projected_cylinder() {
        let k = Intrinsics::centred(1280, 1024, 1000.0, 1000.0);
        let c = cyl();
        let quad = proxy_quad(&c, &k).unwrap();
        // every hit pixel lies inside the quad
        let inside = |p: Vector2<f64>| {
            (0..4).all(|i| {
                let (a, b) = (quad[i], quad[(i + 1) % 4]);
                let e = b - a;
                let w = p - a;
                e.x * w.y - e.y * w.x >= 0.0
            })
        };
        let mut hits = 0;
        for v in (400..600).step_by(2) {
            for u in (300..1000).step_by(3) {
                let p = Vector2::new(f64::from(u), f64::from(v));
                if intersect(&k.ray(&p), &c).is_some() {
                    hits += 1;
                    assert!(inside(p), "hit pixel {p} outside the proxy");
                }
            }
        }
        assert!(hits > 100);
        let behind = Cylinder {
            p0: Vector3::new(0.0, 0.0, -1.0),
            p1: Vector3::new(0.1, 0.0, -1.0),
            radius_m: 0.01,
            albedo: 1.0,
        };
        assert!(proxy_quad(&behind, &k).is_none());
    }
}
