//! The per-pixel rule both renderers follow: which cylinders are candidates
//! for a pixel, and how many supersamples it takes.
//!
//! A cylinder is a candidate when the pixel's centre lies near its projected
//! axis ([`ImageCapsule::contains`]) and its centre ray passes near the axis
//! ([`may_hit`]). A pixel with no candidate is background; one wholly inside
//! the smooth side of its only candidate ([`Interior`]), inside an end disc
//! facing the camera ([`CapInterior`]), or where such a disc hides every
//! other candidate, is shaded once at its centre; with exact coverage
//! ([`Coverage::Exact`]) one crossed by a single limb line of its only
//! candidate takes [`crate::coverage`]'s exact value; every other pixel takes all `m = N²` supersamples. Last, a candidate none of whose samples lies
//! between its limb lines ([`limb_lines`]) is dropped from the pixel's set
//! (none can hit it; for a pixel of exact coverage, none of its square's
//! points), after the sample count is set: the pixel's value is
//! the same, its work smaller, and a pixel left with no candidate is
//! background (every sample missed). The CPU reference renderer (camera/src/cpu.rs)
//! applies it to every pixel of the proxies; the GPU renderer
//! (camera/src/gpu.rs) to the pixels of the proxies' rims, and to the cores
//! through pieces.rs, whose core pieces hold only pixels the rule shades once
//! (atlas.rs lists both).

use kinematics::Intrinsics;
use nalgebra::{Vector2, Vector3};

use crate::pieces::ImageCapsule;
use crate::scene::{
    cull_reach, limb_lines, may_hit, sample_lattice, sample_offset, CapInterior, Interior, Prepared, Scene,
    MAX_CYLINDERS, PIXEL_REACH,
};

/// How far (px) beyond a limb line every sample must lie for the cylinder
/// to be dropped (against f32 rounding in the GPU's intersection).
const STRIP_MARGIN_PX: f64 = 0.01;

/// A cylinder's limb lines and, per line, how far beyond it a pixel centre
/// may lie while a sample of the pixel is still on the cylinder's side.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Strip {
    lines: [Vector3<f64>; 2],
    reach: [f64; 2],
    /// The same for any point of the pixel's square (an exact-coverage
    /// pixel integrates the whole square, not the samples).
    square: [f64; 2],
}

impl Strip {
    fn of(cyl: &crate::scene::Cylinder, k: &Intrinsics, (m, g): (u32, u32)) -> Option<Self> {
        let lines = limb_lines(cyl, k)?;
        // the largest step of a sample towards the cylinder, per line
        let reach = lines.map(|l| {
            (0..m).map(|s| sample_offset(s, m, g)).map(|(du, dv)| -(l.x * du + l.y * dv)).fold(0.0, f64::max)
                + STRIP_MARGIN_PX
        });
        let square = lines.map(|l| 0.5 * (l.x.abs() + l.y.abs()) + STRIP_MARGIN_PX);
        Some(Self { lines, reach, square })
    }

    /// Whether every sample of the pixel centred at `p` lies beyond a line
    /// (with `whole`, every point of its square).
    #[inline]
    fn misses(&self, p: &Vector2<f64>, whole: bool) -> bool {
        let reach = if whole { &self.square } else { &self.reach };
        let f = |i: usize| self.lines[i].x * p.x + self.lines[i].y * p.y + self.lines[i].z;
        f(0) > reach[0] || f(1) > reach[1]
    }
}

/// The sample count of a pixel whose value is the exact coverage of limb
/// line `k` of its only candidate ([`crate::coverage`]): `EXACT + k`.
pub const EXACT: u32 = 1 << 24;

/// The limb line (0 or 1) of an exact-coverage sample count, or `None`.
#[inline]
pub fn exact_limb(samples: u32) -> Option<usize> {
    (samples == EXACT || samples == EXACT + 1).then(|| (samples - EXACT) as usize)
}

/// How a mixed pixel's value is integrated over its square.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Coverage {
    /// All N² supersamples for every mixed pixel.
    #[default]
    Supersampled,
    /// A pixel crossed by one limb line of its only candidate, away from
    /// the cylinder's ends, takes the exact coverage of [`crate::coverage`];
    /// every other mixed pixel its N² supersamples.
    Exact,
}

/// The limb line (0 or 1) that alone crosses the pixel centred at `p`,
/// away from the cylinder's ends (`int`'s slab): the other line lies
/// beyond the whole pixel, this one within [`PIXEL_REACH`] of its centre.
fn single_limb(int: &Interior, p: &Vector2<f64>) -> Option<usize> {
    let s = (p - int.origin).dot(&int.dir);
    if !(s >= int.s_min && s <= int.s_max) {
        return None;
    }
    let v = int.lines.map(|l| l.x * p.x + l.y * p.y + l.z);
    let near = |x: f64| x > -PIXEL_REACH && x < PIXEL_REACH;
    match (near(v[0]), near(v[1])) {
        (true, false) if v[1] <= -PIXEL_REACH => Some(0),
        (false, true) if v[0] <= -PIXEL_REACH => Some(1),
        _ => None,
    }
}

/// A frame's per-cylinder data for the rule.
#[derive(Debug, Clone)]
pub struct PixelRule {
    pub prepared: [Option<Prepared>; MAX_CYLINDERS],
    reach: [f64; MAX_CYLINDERS],
    capsules: [ImageCapsule; MAX_CYLINDERS],
    pub interiors: [Option<Interior>; MAX_CYLINDERS],
    caps: [Option<CapInterior>; MAX_CYLINDERS],
    strips: [Option<Strip>; MAX_CYLINDERS],
    pub count: usize,
    /// Supersamples per pixel, `N²`.
    pub m: u32,
    /// Whether single-limb pixels take the exact coverage (`N > 1` only).
    pub exact: bool,
}

impl PixelRule {
    /// The rule with every mixed pixel supersampled.
    pub fn new(scene: &Scene, k: &Intrinsics, samples_per_axis: u32) -> Self {
        Self::with_coverage(scene, k, samples_per_axis, Coverage::Supersampled)
    }

    /// The rule with `coverage` for the mixed pixels.
    pub fn with_coverage(scene: &Scene, k: &Intrinsics, samples_per_axis: u32, coverage: Coverage) -> Self {
        let everywhere = ImageCapsule::everywhere();
        let mut rule = Self {
            prepared: [None; MAX_CYLINDERS],
            reach: [0.0; MAX_CYLINDERS],
            capsules: [everywhere; MAX_CYLINDERS],
            interiors: [None; MAX_CYLINDERS],
            caps: [None; MAX_CYLINDERS],
            strips: [None; MAX_CYLINDERS],
            count: scene.cylinders().len().min(MAX_CYLINDERS),
            m: sample_lattice(samples_per_axis).0,
            exact: false,
        };
        rule.exact = coverage == Coverage::Exact && rule.m > 1;
        for (i, c) in scene.cylinders().iter().take(MAX_CYLINDERS).enumerate() {
            rule.prepared[i] = Prepared::new(c);
            rule.reach[i] = cull_reach(c, k);
            rule.capsules[i] = ImageCapsule::of(c, k);
            rule.strips[i] = Strip::of(c, k, sample_lattice(samples_per_axis));
            if rule.m > 1 {
                rule.interiors[i] = Interior::of(c, k);
                rule.caps[i] = CapInterior::of(c, k);
            }
        }
        rule
    }

    /// The candidates among `set` (bit `i` = cylinder `i`) of the pixel
    /// centred at `pixel`, whose centre ray is `centre`, and the samples it
    /// takes: 0 (no candidate), 1, `m` or an exact-coverage code
    /// ([`EXACT`]).
    #[inline]
    pub fn classify(&self, pixel: &Vector2<f64>, centre: &Vector3<f64>, set: u32) -> (u32, u32) {
        let (mask, samples) = self.candidates(pixel, centre, set);
        // drop the candidates that no sample can see (no point of the
        // square, for an exact-coverage pixel)
        let seen = self.seen(pixel, mask, exact_limb(samples).is_some());
        if seen == 0 {
            (0, 0)
        } else {
            (seen, samples)
        }
    }

    /// The candidates in `mask` of which a sample (with `whole`, a point of
    /// the square) of the pixel centred at `pixel` lies between the limb lines.
    #[inline]
    fn seen(&self, pixel: &Vector2<f64>, mask: u32, whole: bool) -> u32 {
        let (mut seen, mut bits) = (mask, mask);
        while bits != 0 {
            let ci = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if self.strips[ci].is_some_and(|s| s.misses(pixel, whole)) {
                seen &= !(1 << ci);
            }
        }
        seen
    }

    /// The samples of a pixel whose only candidate is cylinder `only`.
    #[inline]
    fn alone(&self, only: usize, pixel: &Vector2<f64>, centre: &Vector3<f64>) -> u32 {
        let single = self.interiors[only].is_some_and(|int| int.contains_pixel(pixel))
            || self.caps[only].is_some_and(|cap| cap.contains_ray(centre));
        if single {
            return 1;
        }
        if self.exact {
            if let Some(k) = self.interiors[only].and_then(|int| single_limb(&int, pixel)) {
                return EXACT + k as u32;
            }
        }
        self.m
    }

    /// [`PixelRule::classify`] before the limb-line test.
    #[inline]
    fn candidates(&self, pixel: &Vector2<f64>, centre: &Vector3<f64>, set: u32) -> (u32, u32) {
        let mut mask = 0u32;
        let mut bits = set & ((1u64 << self.count) - 1) as u32;
        while bits != 0 {
            let ci = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let near = self.capsules[ci].contains(pixel);
            if near && self.prepared[ci].is_some_and(|c| may_hit(centre, &c, self.reach[ci])) {
                mask |= 1 << ci;
            }
        }
        if mask == 0 {
            return (0, 0);
        }
        if self.m == 1 {
            return (mask, 1);
        }
        if mask.count_ones() == 1 {
            return (mask, self.alone(mask.trailing_zeros() as usize, pixel, centre));
        }
        // a facing disc that hides every other candidate
        let members = |skip: usize| (0..self.count).filter(move |&y| y != skip && mask & (1 << y) != 0);
        let front = members(usize::MAX).any(|x| {
            self.caps[x].is_some_and(|cap| {
                cap.contains_ray(centre)
                    && members(x).all(|y| self.prepared[y].is_some_and(|other| cap.in_front_of(centre, &other)))
            })
        });
        (mask, if front { 1 } else { self.m })
    }
}
