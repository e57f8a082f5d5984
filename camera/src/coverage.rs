//! Exact coverage of a pixel crossed by one limb line of its only
//! candidate cylinder, away from the cylinder's ends ([`PixelRule`]'s
//! `exact` verdict): the pixel's value is the mean of the intensity over
//! its square, the part of the square beyond the limb line being the
//! background, the rest the cylinder's side.
//!
//! With `t` the distance (px) into the cylinder from the limb line, the
//! integral over the square is `∫ L(t) Ī(t) dt`: `L(t)` the length of the
//! square's chord along `{t = const}` (piecewise linear, its kinks at the
//! corners' `t`), `Ī(t)` the intensity's mean along it. Along a chord the
//! intensity is nearly constant (a generator of the cylinder keeps its
//! normal, and its image runs nearly parallel to the limb over a pixel),
//! so it is read at the chord's midpoint. Across, the side's normal turns
//! as `√t` from the limb: in `τ = √t` the integrand is smooth, so each
//! stretch between two kinks takes [`POINTS`]-point Gauss–Legendre in `τ`.
//! The covered area (`∫ L dt`, a cubic in `τ` on each stretch) comes out
//! exactly; what is left is the shading's curvature, bounded by the tests
//! against dense supersampling. Both renderers use this formula: the CPU
//! reference here in f64, the GPU in `shaders/cylinders.wgsl` (`fs_list_exact`).
//!
//! [`PixelRule`]: crate::rule::PixelRule

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::scene::{Prepared, Shading};

/// Gauss–Legendre points per stretch between two kinks of the chord length.
pub const POINTS: usize = 3;

/// The Gauss–Legendre nodes on `[−1, 1]` and their weights.
const NODES: [f64; POINTS] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
const WEIGHTS: [f64; POINTS] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];

/// The chord of the pixel square centred at `p` along the line through
/// `foot` in direction `d` (unit): its length and its midpoint.
fn chord(p: &Vector2<f64>, foot: &Vector2<f64>, d: &Vector2<f64>) -> (f64, Vector2<f64>) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for axis in 0..2 {
        let (o, v) = (foot[axis] - p[axis], d[axis]);
        if v.abs() < 1e-12 {
            if o.abs() > 0.5 {
                return (0.0, *foot);
            }
            continue;
        }
        let (a, b) = ((-0.5 - o) / v, (0.5 - o) / v);
        lo = lo.max(a.min(b));
        hi = hi.min(a.max(b));
    }
    if !(hi > lo) {
        return (0.0, *foot);
    }
    (hi - lo, foot + d * (0.5 * (lo + hi)))
}

/// The side's intensity where the ray `d` meets it (the tangent point when
/// it passes just outside, by rounding: the caller knows it is on the side).
fn side_intensity(d: &Vector3<f64>, c: &Prepared, s: &Shading) -> f64 {
    let da = d.dot(&c.a);
    let n2 = d.norm_squared() - da * da;
    let qb = 2.0 * (c.pa * da - d.dot(&c.p0));
    let disc = (qb * qb - 4.0 * n2 * c.qc).max(0.0);
    let t = (-qb - disc.sqrt()) / (2.0 * n2);
    let along = t * da - c.pa;
    let n = (d * t - c.p0 - c.a * along) / c.radius_m;
    c.albedo * (s.ambient + s.diffuse * n.dot(&s.light_dir_c).max(0.0))
}

/// The value (0–1, before quantisation) of the pixel centred at `p`
/// crossed by the limb line `line` (unit normal, the cylinder on its
/// negative side) of the cylinder `c`, away from its ends.
pub fn exact_limb_value(p: &Vector2<f64>, line: &Vector3<f64>, k_inv: &Matrix3<f64>, c: &Prepared, s: &Shading) -> f64 {
    let n = Vector2::new(line.x, line.y);
    let d = Vector2::new(-n.y, n.x);
    // depth into the cylinder at the centre, and at the corners
    let t_p = -(line.x * p.x + line.y * p.y + line.z);
    let mut kinks = [0.0; 4];
    for (k, (dx, dy)) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)].into_iter().enumerate() {
        kinks[k] = (t_p - n.x * dx - n.y * dy).max(0.0);
    }
    kinks.sort_by(f64::total_cmp);
    let mut acc = 0.0;
    for w in kinks.windows(2) {
        let (a, b) = (w[0].sqrt(), w[1].sqrt());
        if !(b > a) {
            continue;
        }
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for (x, wt) in NODES.iter().zip(WEIGHTS) {
            let tau = mid + half * x;
            let t = tau * tau;
            let foot = p + n * (t_p - t);
            let (len, at) = chord(p, &foot, &d);
            if len > 0.0 {
                let ray = k_inv * Vector3::new(at.x, at.y, 1.0);
                acc += half * wt * 2.0 * tau * len * (side_intensity(&ray, c, s) - s.background);
            }
        }
    }
    s.background + acc
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chord's length integrates to the covered area exactly: with a
    /// constant intensity the value is the area-weighted mix.
    #[test]
    fn the_covered_area_is_exact() {
        // a line at 30° through the pixel: area on the negative side by
        // polygon clipping against the quadrature with unit intensity
        for (angle, offset) in [(0.5f64, 0.13), (0.0, -0.2), (1.2, 0.6), (std::f64::consts::FRAC_PI_4, 0.0)] {
            let n = Vector2::new(angle.cos(), angle.sin());
            let p = Vector2::new(10.0, 20.0);
            let line = Vector3::new(n.x, n.y, -(n.dot(&p)) - offset);
            // exact area by clipping the square
            let mut poly: Vec<Vector2<f64>> = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
                .iter()
                .map(|&(x, y)| p + Vector2::new(x, y))
                .collect();
            let f = |q: &Vector2<f64>| line.x * q.x + line.y * q.y + line.z;
            let mut clipped = Vec::new();
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if f(&a) <= 0.0 {
                    clipped.push(a);
                }
                if (f(&a) <= 0.0) != (f(&b) <= 0.0) {
                    clipped.push(a + (b - a) * (f(&a) / (f(&a) - f(&b))));
                }
            }
            poly = clipped;
            let area = 0.5 * (0..poly.len()).map(|i| poly[i].perp(&poly[(i + 1) % poly.len()])).sum::<f64>().abs();
            // ∫ L dt by the same stretches and nodes
            let t_p = -f(&p);
            let mut kinks: Vec<f64> = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
                .iter()
                .map(|&(dx, dy)| (t_p - n.x * dx - n.y * dy).max(0.0))
                .collect();
            kinks.sort_by(f64::total_cmp);
            let d = Vector2::new(-n.y, n.x);
            let mut got = 0.0;
            for w in kinks.windows(2) {
                let (a, b) = (w[0].sqrt(), w[1].sqrt());
                let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
                for (x, wt) in NODES.iter().zip(WEIGHTS) {
                    let tau = mid + half * x;
                    let (len, _) = chord(&p, &(p + n * (t_p - tau * tau)), &d);
                    got += half * wt * 2.0 * tau * len;
                }
            }
            assert!((got - area).abs() < 1e-12, "angle {angle}, offset {offset}: {got} vs {area}");
        }
    }
}

#[cfg(test)]
mod accuracy {
    use super::*;
    use crate::rule::{exact_limb, Coverage, PixelRule};
    use crate::scene::{sample_lattice, sample_offset, shade_candidates, Cylinder, Scene};
    use kinematics::Intrinsics;

    /// A pixel's mean intensity by the `n × n` rank-1 lattice.
    fn supersampled(p: &Vector2<f64>, rule: &PixelRule, k_inv: &Matrix3<f64>, s: &Shading, mask: u32, n: u32) -> f64 {
        let (m, g) = sample_lattice(n);
        (0..m)
            .map(|i| {
                let (du, dv) = sample_offset(i, m, g);
                let d = k_inv * Vector3::new(p.x + du, p.y + dv, 1.0);
                shade_candidates(&d, &rule.prepared, rule.count, s, mask)
            })
            .sum::<f64>()
            / f64::from(m)
    }

    /// The pixel's integral by brute force: the square cut into 400 × 400
    /// cells, each read at its centre (the true silhouette, no assumption
    /// on the shading; its own error below 0.01 grey levels here).
    fn dense(p: &Vector2<f64>, rule: &PixelRule, k_inv: &Matrix3<f64>, s: &Shading, mask: u32) -> f64 {
        const N: u32 = 400;
        let mut acc = 0.0;
        for i in 0..N {
            for j in 0..N {
                let (du, dv) = ((f64::from(i) + 0.5) / f64::from(N) - 0.5, (f64::from(j) + 0.5) / f64::from(N) - 0.5);
                let d = k_inv * Vector3::new(p.x + du, p.y + dv, 1.0);
                acc += shade_candidates(&d, &rule.prepared, rule.count, s, mask);
            }
        }
        acc / f64::from(N * N)
    }

    fn slim_cylinders() -> Scene {
        let mut scene = Scene::new(Shading::default());
        let c =
            |p0: [f64; 3], p1: [f64; 3], r: f64| Cylinder { p0: p0.into(), p1: p1.into(), radius_m: r, albedo: 0.8 };
        scene.push(c([-0.2, -0.15, 1.0], [0.15, 0.05, 1.1], 0.008));
        scene.push(c([0.1, -0.18, 0.9], [0.12, 0.16, 1.3], 0.012));
        scene.push(c([-0.25, 0.12, 1.2], [0.2, 0.14, 1.25], 0.006));
        scene
    }

    /// With exact coverage no pixel whose square the side of a cylinder
    /// covers loses that cylinder, not even one none of whose supersamples
    /// hit it (a slanted limb line cuts the corner of a pixel whose centre
    /// lies up to 0.71 px beyond it).
    #[test]
    fn no_covered_pixel_loses_its_cylinder() {
        let k = Intrinsics::centred(400, 300, 700.0, 700.0);
        let k_inv = k.k_inv();
        let scene = slim_cylinders();
        let exact = PixelRule::with_coverage(&scene, &k, 4, Coverage::Exact);
        let corners = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)];
        let (mut corner_cut, mut checked) = (0, 0);
        for y in 0..k.height_px {
            for x in 0..k.width_px {
                let p = Vector2::new(f64::from(x), f64::from(y));
                let (mask, samples) = exact.classify(&p, &(k_inv * Vector3::new(p.x, p.y, 1.0)), u32::MAX);
                // a supersampled pixel drops a cylinder no sample hits: its value is the same
                if samples == exact.m {
                    continue;
                }
                for (i, int) in exact.interiors.iter().enumerate().take(exact.count) {
                    let Some(int) = int else { continue };
                    let s = (p - int.origin).dot(&int.dir);
                    // away from the ends the side's image is the strip between the limb lines
                    let depth = |l: &Vector3<f64>| {
                        corners
                            .iter()
                            .map(|(dx, dy)| -(l.x * (p.x + dx) + l.y * (p.y + dy) + l.z))
                            .fold(f64::MIN, f64::max)
                    };
                    let (d0, d1) = (depth(&int.lines[0]), depth(&int.lines[1]));
                    if !(s >= int.s_min && s <= int.s_max && d0 > 1e-3 && d1 > 1e-3) {
                        continue;
                    }
                    checked += 1;
                    let centre_beyond = int.lines.iter().any(|l| l.x * p.x + l.y * p.y + l.z > 0.5);
                    corner_cut += usize::from(centre_beyond);
                    assert!(mask & (1 << i) != 0, "pixel ({x}, {y}) is covered by cylinder {i} but lost it");
                }
            }
        }
        assert!(checked > 1000 && corner_cut > 20, "{checked} covered pixels, {corner_cut} cut at a corner only");
    }

    /// On single-limb pixels of slim cylinders at several slants and depths,
    /// the exact coverage lies within 0.02 grey levels of the brute-force
    /// integral (measured: 0.0064), where 4 × 4 supersamples are off by up
    /// to 13 grey levels.
    #[test]
    fn single_limb_pixels_match_the_brute_force_integral() {
        let k = Intrinsics::centred(400, 300, 700.0, 700.0);
        let k_inv = k.k_inv();
        let scene = slim_cylinders();
        let s = scene.shading;
        let exact = PixelRule::with_coverage(&scene, &k, 4, Coverage::Exact);
        let (mut worst_exact, mut worst_4, mut count, mut seen) = (0.0f64, 0.0f64, 0, 0);
        for y in 0..k.height_px {
            for x in 0..k.width_px {
                let p = Vector2::new(f64::from(x), f64::from(y));
                let centre = k_inv * Vector3::new(p.x, p.y, 1.0);
                let (mask, samples) = exact.classify(&p, &centre, u32::MAX);
                let Some(limb) = exact_limb(samples) else { continue };
                seen += 1;
                // every 7th: the brute force costs 160 000 rays a pixel
                if seen % 7 != 0 {
                    continue;
                }
                let only = mask.trailing_zeros() as usize;
                let line = exact.interiors[only].unwrap().lines[limb];
                let v = exact_limb_value(&p, &line, &k_inv, &exact.prepared[only].unwrap(), &s);
                let reference = dense(&p, &exact, &k_inv, &s, mask);
                let four = supersampled(&p, &exact, &k_inv, &s, mask, 4);
                worst_exact = worst_exact.max((v - reference).abs() * 255.0);
                worst_4 = worst_4.max((four - reference).abs() * 255.0);
                count += 1;
            }
        }
        println!("{count} of {seen} pixels: exact within {worst_exact:.4} grey levels, 4 × 4 within {worst_4:.3}");
        assert!(count > 100, "{count} single-limb pixels checked");
        assert!(worst_exact < 0.02, "exact coverage off by {worst_exact} grey levels");
        assert!(worst_4 > 100.0 * worst_exact, "4 × 4 off by {worst_4}, exact by {worst_exact}");
    }
}
