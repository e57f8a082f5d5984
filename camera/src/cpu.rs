//! The CPU reference renderer: the same analytic model and shading as the GPU
//! shader, in f64, used as the test oracle for the GPU output (and as a
//! fallback where no adapter exists).
//!
//! Each pixel integrates over its area with `N²` supersamples on the rank-1
//! lattice of [`sample_lattice`], then is quantised to 8 bits (`round(255 v)`);
//! pixels wholly inside one cylinder's smooth side ([`Interior`](crate::scene::Interior)) or inside
//! an end disc that faces the camera ([`CapInterior`](crate::scene::CapInterior)) are shaded once at
//! their centre.
//! `N = 1` is plain point sampling. Pixels outside every cylinder's proxy quad are
//! background, exactly as on the GPU. Which cylinders are a pixel's
//! candidates and how many samples it takes is [`PixelRule`], shared with
//! the GPU renderer.

use kinematics::{Intrinsics, RowSpans};
use nalgebra::{Vector2, Vector3};

use crate::coverage::exact_limb_value;
use crate::error::RenderError;
use crate::rule::{exact_limb, Coverage, PixelRule};

/// The most supersamples per axis the reference takes (32 × 32: the
/// accuracy reference of the others).
pub const MAX_SAMPLES_PER_AXIS: u32 = 32;
pub use crate::scene::quantise;
use crate::scene::{proxy_quad, sample_lattice, sample_offset, shade_candidates, Scene};

/// Render `scene` into `out` (`W × H` bytes, row-major, row `j` at `j·W`).
pub fn render(scene: &Scene, k: &Intrinsics, samples_per_axis: u32, out: &mut [u8]) -> Result<(), RenderError> {
    render_windows(scene, k, samples_per_axis, Coverage::Supersampled, out, &RowSpans::full(k.width_px, k.height_px))
}

/// [`render`] with `coverage` for the mixed pixels.
pub fn render_with(
    scene: &Scene,
    k: &Intrinsics,
    samples_per_axis: u32,
    coverage: Coverage,
    out: &mut [u8],
) -> Result<(), RenderError> {
    render_windows(scene, k, samples_per_axis, coverage, out, &RowSpans::full(k.width_px, k.height_px))
}

/// [`render`] of the pixels `windows` holds only (each with the value
/// it has in the whole frame); every other pixel of `out` is left as it was.
pub fn render_windows(
    scene: &Scene,
    k: &Intrinsics,
    samples_per_axis: u32,
    coverage: Coverage,
    out: &mut [u8],
    windows: &RowSpans,
) -> Result<(), RenderError> {
    let (w, h) = (k.width_px as usize, k.height_px as usize);
    if out.len() != w * h || windows.size() != (k.width_px, k.height_px) {
        return Err(RenderError::BufferSize { expected: w * h, actual: out.len() });
    }
    if samples_per_axis == 0 || samples_per_axis > MAX_SAMPLES_PER_AXIS {
        return Err(RenderError::Samples(samples_per_axis));
    }
    crate::gpu::fill_windows(out, windows, quantise(scene.shading.background));
    let k_inv = k.k_inv();
    let (m, g) = sample_lattice(samples_per_axis);
    let inv_m = 1.0 / f64::from(m);
    let rule = PixelRule::with_coverage(scene, k, samples_per_axis, coverage);
    let (prepared, count) = (&rule.prepared, rule.count);
    // the pixels covered by some proxy: row spans per quad
    for cyl in scene.cylinders() {
        let Some(quad) = proxy_quad(cyl, k) else { continue };
        let (y_lo, y_hi) = span(quad.iter().map(|p| p.y), h);
        for j in y_lo..=y_hi {
            let Some((x_lo, x_hi)) = row_span(&quad, j as f64, w) else { continue };
            let mut held = Vec::new();
            windows.each_in(j as u32, x_lo as u32, x_hi as u32, |a, b| held.push((a, b)));
            for i in held.into_iter().flat_map(|(a, b)| a as usize..=b as usize) {
                let centre: Vector3<f64> = k_inv * Vector3::new(i as f64, j as f64, 1.0);
                let pixel = Vector2::new(i as f64, j as f64);
                let (mask, samples) = rule.classify(&pixel, &centre, u32::MAX);
                out[j * w + i] = match samples {
                    0 => continue,
                    1 => quantise(shade_candidates(&centre, prepared, count, &scene.shading, mask)),
                    s if exact_limb(s).is_some() => {
                        let only = mask.trailing_zeros() as usize;
                        let (Some(int), Some(c), Some(limb)) = (rule.interiors[only], prepared[only], exact_limb(s))
                        else {
                            continue;
                        };
                        quantise(exact_limb_value(&pixel, &int.lines[limb], &k_inv, &c, &scene.shading))
                    }
                    _ => {
                        let mut acc = 0.0;
                        for s in 0..m {
                            let (du, dv) = sample_offset(s, m, g);
                            let d: Vector3<f64> = k_inv * Vector3::new(i as f64 + du, j as f64 + dv, 1.0);
                            acc += shade_candidates(&d, prepared, count, &scene.shading, mask);
                        }
                        quantise(acc * inv_m)
                    }
                };
            }
        }
    }
    Ok(())
}

/// Pixel index range `[lo, hi]` covered by the values, clamped to `[0, n)`.
fn span(values: impl Iterator<Item = f64>, n: usize) -> (usize, usize) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let lo = (lo.floor().max(0.0) as usize).min(n - 1);
    let hi = (hi.ceil().max(0.0) as usize).min(n - 1);
    (lo, hi)
}

/// The pixel columns of row `y` whose pixel squares touch the convex quad.
fn row_span(quad: &[Vector2<f64>; 4], y: f64, w: usize) -> Option<(usize, usize)> {
    let (y0, y1) = (y - 0.5, y + 0.5);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for e in 0..4 {
        let (p, q) = (quad[e], quad[(e + 1) % 4]);
        // clip the edge to the row band and take its x extent
        let (a, b) = if p.y <= q.y { (p, q) } else { (q, p) };
        if b.y < y0 || a.y > y1 {
            continue;
        }
        let x_at = |yy: f64| if (b.y - a.y).abs() < 1e-12 { a.x } else { a.x + (b.x - a.x) * (yy - a.y) / (b.y - a.y) };
        for yy in [y0.max(a.y), y1.min(b.y)] {
            let x = x_at(yy);
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    // corners inside the band
    for p in quad {
        if p.y >= y0 && p.y <= y1 {
            lo = lo.min(p.x);
            hi = hi.max(p.x);
        }
    }
    if !(lo <= hi) {
        return None;
    }
    let lo = (lo - 0.5).floor().max(0.0);
    let hi = (hi + 0.5).ceil().min(w as f64 - 1.0);
    (lo <= hi).then_some((lo as usize, hi as usize))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{cull_reach, may_hit, sample_lattice, sample_offset, CapInterior, Interior, Prepared};
    use crate::scene::{shade, Cylinder, Shading};

    #[test]
    fn proxies_cover_every_pixel_a_full_raycast_would_draw() {
        let k = Intrinsics::centred(160, 120, 150.0, 150.0);
        let mut scene = Scene::new(Shading::default());
        scene.push(Cylinder {
            p0: Vector3::new(-0.3, -0.1, 1.0),
            p1: Vector3::new(0.25, 0.2, 1.1),
            radius_m: 0.02,
            albedo: 0.9,
        });
        scene.push(Cylinder {
            p0: Vector3::new(0.1, -0.3, 0.9),
            p1: Vector3::new(0.0, 0.3, 1.0),
            radius_m: 0.015,
            albedo: 0.7,
        });
        // a joint seen from above: its top disc faces the camera, and hides
        // part of a link that passes under it
        scene.push(Cylinder {
            p0: Vector3::new(-0.2, 0.15, 1.0),
            p1: Vector3::new(-0.2, 0.15, 0.97),
            radius_m: 0.06,
            albedo: 0.6,
        });
        scene.push(Cylinder {
            p0: Vector3::new(-0.35, 0.25, 1.0),
            p1: Vector3::new(-0.2, 0.15, 1.0),
            radius_m: 0.015,
            albedo: 0.9,
        });
        let mut img = vec![0u8; 160 * 120];
        render(&scene, &k, 2, &mut img).unwrap();
        // brute force: every pixel, all samples, no culling; pixels wholly
        // inside one cylinder's side are shaded once at the centre by the
        // renderer, which differs from the sample mean by at most a grey level
        let k_inv = k.k_inv();
        let (m, g) = sample_lattice(2);
        let interiors: Vec<Option<Interior>> = scene.cylinders().iter().map(|c| Interior::of(c, &k)).collect();
        let caps: Vec<Option<CapInterior>> = scene.cylinders().iter().map(|c| CapInterior::of(c, &k)).collect();
        assert!(caps[0].is_none() && caps[1].is_none() && caps[2].is_some() && caps[3].is_none());
        let prepared: Vec<Prepared> = scene.cylinders().iter().map(|c| Prepared::new(c).unwrap()).collect();
        let (mut interior_pixels, mut cap_pixels, mut hidden_pixels) = (0, 0, 0);
        for j in 0..120 {
            for i in 0..160 {
                let mut acc = 0.0;
                for s in 0..m {
                    let (du, dv) = sample_offset(s, m, g);
                    acc += shade(&(k_inv * Vector3::new(f64::from(i) + du, f64::from(j) + dv, 1.0)), &scene);
                }
                let (got, want) = (img[(j * 160 + i) as usize], quantise(acc / f64::from(m)));
                let p = Vector2::new(f64::from(i), f64::from(j));
                let centre = k_inv * Vector3::new(f64::from(i), f64::from(j), 1.0);
                if interiors.iter().flatten().any(|int| int.contains_pixel(&p)) {
                    interior_pixels += 1;
                    assert!(got.abs_diff(want) <= 1, "interior pixel ({i}, {j}): {got} vs {want}");
                } else if caps.iter().flatten().any(|cap| cap.contains_ray(&centre)) {
                    // constant shading on the disc: exact
                    cap_pixels += 1;
                    if caps[2].unwrap().in_front_of(&centre, &prepared[3])
                        && may_hit(&centre, &prepared[3], cull_reach(&scene.cylinders()[3], &k))
                    {
                        hidden_pixels += 1;
                    }
                    assert_eq!(got, want, "disc pixel ({i}, {j})");
                } else {
                    assert_eq!(got, want, "pixel ({i}, {j})");
                }
            }
        }
        assert!(interior_pixels > 50);
        assert!(cap_pixels > 100, "{cap_pixels} disc pixels");
        assert!(hidden_pixels > 20, "{hidden_pixels} disc pixels over the link");
    }

    #[test]
    fn wrong_buffer_size_is_an_error() {
        let k = Intrinsics::centred(16, 16, 20.0, 20.0);
        let scene = Scene::new(Shading::default());
        assert!(matches!(
            render(&scene, &k, 4, &mut [0u8; 10]),
            Err(RenderError::BufferSize { expected: 256, actual: 10 })
        ));
        assert!(matches!(render(&scene, &k, 0, &mut [0u8; 256]), Err(RenderError::Samples(0))));
    }
}
