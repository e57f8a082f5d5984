//! Seeded Gaussian pixel noise (optional, for robustness measurements).

/// A small, fast, seeded generator (SplitMix64): reproducible across
/// platforms, no dependency.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `(0, 1]`.
    pub fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
}

/// Add `N(0, sigma²)` grey levels to every pixel, rounding and clamping to
/// 8 bits. Deterministic for a given `rng` state.
///
/// A pixel's level `v` is an integer, so `round(v + σz) = v + round(σz)`:
/// the offset `k = round(σz)` does not depend on the pixel and is drawn from
/// its exact distribution `P(k) = Φ((k + ½)/σ) − Φ((k − ½)/σ)` through a
/// table of 2¹⁶ equally likely entries (each `u64` of the generator gives
/// four pixels). The probabilities are thereby rounded to multiples of
/// 2⁻¹⁶, and offsets rarer than that (beyond about 4.3 σ) do not occur;
/// it costs a table look-up per pixel where sampling `z` costs a logarithm,
/// a square root and a cosine.
pub fn add_gaussian_noise(image: &mut [u8], sigma_grey: f64, rng: &mut SplitMix64) {
    if !(sigma_grey > 0.0) || !sigma_grey.is_finite() {
        return;
    }
    apply_offsets(image, &offset_table(sigma_grey), rng);
}

/// A camera's seeded pixel noise: its σ, its offset table (built once) and
/// its generator; [`PixelNoise::apply`] is [`add_gaussian_noise`] without
/// rebuilding the table for every frame.
///
/// Frame `f`'s pixel `i` takes 16 bits of the generator's call
/// `f·⌈n/4⌉ + ⌊i/4⌋` (`n` pixels a frame), and SplitMix64's call `m` is a
/// function of `seed + (m + 1)·γ` alone, so [`PixelNoise::apply_windows`]
/// gives each pixel it touches the very offset the whole frame's
/// [`PixelNoise::apply`] would.
#[derive(Debug, Clone)]
pub struct PixelNoise {
    table: Option<Vec<i32>>,
    seed: u64,
    /// Frames noised so far.
    frames: u64,
}

impl PixelNoise {
    /// No noise where `sigma_grey` is not positive and finite.
    pub fn new(sigma_grey: f64, seed: u64) -> Self {
        let on = sigma_grey > 0.0 && sigma_grey.is_finite();
        Self { table: on.then(|| offset_table(sigma_grey)), seed, frames: 0 }
    }

    /// The generator at the start of the next frame of `len` pixels.
    fn frame_start(&self, len: usize) -> SplitMix64 {
        let calls = self.frames.wrapping_mul(len.div_ceil(4) as u64);
        SplitMix64::new(self.seed.wrapping_add(calls.wrapping_mul(GAMMA)))
    }

    /// Adds the next frame's noise to `image`.
    pub fn apply(&mut self, image: &mut [u8]) {
        if let Some(table) = &self.table {
            apply_offsets(image, table, &mut self.frame_start(image.len()));
        }
        self.frames += 1;
    }

    /// Adds the next frame's noise to the pixels of `image` that `windows`
    /// holds, each the offset [`PixelNoise::apply`] would give it.
    pub fn apply_windows(&mut self, image: &mut [u8], windows: &kinematics::RowSpans) {
        if windows.is_full() {
            return self.apply(image);
        }
        if let Some(table) = &self.table {
            let start = self.frame_start(image.len()).0;
            let (w, h) = windows.size();
            for y in 0..h {
                let base = y as usize * w as usize;
                windows.each_in(y, 0, w.saturating_sub(1), |a, b| {
                    let (first, last) = (base + a as usize, base + b as usize);
                    let mut chunk = usize::MAX;
                    let mut bits = 0;
                    for (i, p) in image[first..=last].iter_mut().enumerate() {
                        let i = first + i;
                        if i / 4 != chunk {
                            chunk = i / 4;
                            bits = SplitMix64::new(start.wrapping_add((chunk as u64).wrapping_mul(GAMMA))).next_u64();
                        }
                        let k = table[((bits >> (16 * (i % 4))) & 0xFFFF) as usize];
                        *p = (i32::from(*p) + k).clamp(0, 255) as u8;
                    }
                });
            }
        }
        self.frames += 1;
    }
}

/// SplitMix64's increment.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Adds a table offset, chosen by 16 bits of `rng`, to every pixel.
fn apply_offsets(image: &mut [u8], table: &[i32], rng: &mut SplitMix64) {
    let apply = |p: &mut u8, bits: u64| {
        let k = table[(bits & 0xFFFF) as usize];
        *p = (i32::from(*p) + k).clamp(0, 255) as u8;
    };
    let mut chunks = image.chunks_exact_mut(4);
    for quad in &mut chunks {
        let r = rng.next_u64();
        for (i, p) in quad.iter_mut().enumerate() {
            apply(p, r >> (16 * i));
        }
    }
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        let r = rng.next_u64();
        for (i, p) in rest.iter_mut().enumerate() {
            apply(p, r >> (16 * i));
        }
    }
}

/// The 2¹⁶ equally likely offsets `round(σz)`, in increasing order: entry
/// `u` is the offset whose cumulative probability interval holds
/// `(u + ½)/2¹⁶`.
fn offset_table(sigma: f64) -> Vec<i32> {
    const N: usize = 1 << 16;
    let reach = (8.0 * sigma).ceil() as i32 + 1;
    let mut table = Vec::with_capacity(N);
    let mut k = -reach;
    for u in 0..N {
        let target = (u as f64 + 0.5) / N as f64;
        while k < reach && normal_cdf((f64::from(k) + 0.5) / sigma) < target {
            k += 1;
        }
        table.push(k);
    }
    table
}

/// `Φ(x)`, the standard normal distribution function, from `erfc` as
/// `t exp(−z² + P(t))`, `t = 1/(1 + z/2)` with a Chebyshev-fitted `P`
/// (Numerical Recipes' `erfcc`: fractional error below 1.2e-7, far below
/// the table's 2⁻¹⁶).
fn normal_cdf(x: f64) -> f64 {
    let z = (x / std::f64::consts::SQRT_2).abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded_and_has_the_requested_spread() {
        let mut a = vec![128u8; 100_000];
        let mut b = a.clone();
        add_gaussian_noise(&mut a, 3.0, &mut SplitMix64::new(7));
        add_gaussian_noise(&mut b, 3.0, &mut SplitMix64::new(7));
        assert_eq!(a, b);
        let mean = a.iter().map(|&v| f64::from(v)).sum::<f64>() / a.len() as f64;
        let var = a.iter().map(|&v| (f64::from(v) - mean).powi(2)).sum::<f64>() / a.len() as f64;
        assert!((mean - 128.0).abs() < 0.05, "mean {mean}");
        // rounding adds 1/12 to the variance
        assert!((var - (9.0 + 1.0 / 12.0)).abs() < 0.2, "variance {var}");
    }

    #[test]
    fn offsets_follow_the_rounded_normal_and_levels_stay_in_8_bits() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7);
        assert!((normal_cdf(-2.0) - 0.022_750_132).abs() < 1e-7);
        for sigma in [0.5, 1.0, 4.0] {
            let table = offset_table(sigma);
            assert!(table.windows(2).all(|w| w[0] <= w[1]));
            // P(k = 0) = Φ(½σ⁻¹) − Φ(−½σ⁻¹), to the table's 2⁻¹⁶
            let zero = table.iter().filter(|&&k| k == 0).count() as f64 / table.len() as f64;
            let p0 = normal_cdf(0.5 / sigma) - normal_cdf(-0.5 / sigma);
            assert!((zero - p0).abs() < 2.0 / 65536.0, "σ = {sigma}: {zero} vs {p0}");
            let mean = table.iter().map(|&k| f64::from(k)).sum::<f64>() / table.len() as f64;
            assert!(mean.abs() < 1e-3, "σ = {sigma}: mean {mean}");
        }
        let mut dark = vec![0u8, 1, 254, 255, 128];
        add_gaussian_noise(&mut dark, 50.0, &mut SplitMix64::new(3));
        let mut same = vec![0u8, 1, 254, 255, 128];
        add_gaussian_noise(&mut same, 0.0, &mut SplitMix64::new(3));
        assert_eq!(same, [0, 1, 254, 255, 128], "σ = 0 changes nothing");
        assert_ne!(dark, [0, 1, 254, 255, 128]);
        // a camera's noise gives the same frames as the function
        let mut noise = PixelNoise::new(3.0, 7);
        let (mut a, mut b) = (vec![100u8; 1001], vec![100u8; 1001]);
        let mut rng = SplitMix64::new(7);
        for _ in 0..2 {
            noise.apply(&mut a);
            add_gaussian_noise(&mut b, 3.0, &mut rng);
            assert_eq!(a, b);
        }
    }

    /// Windows take, pixel for pixel, the noise of the whole frame, in
    /// every frame; the pixels outside them are untouched.
    #[test]
    fn windows_take_the_whole_frames_noise() {
        use kinematics::nalgebra::Vector2;
        use kinematics::windows::{band, RowSpans, Windows};
        let (w, h) = (61u32, 37u32);
        let mut windows = Windows::default();
        windows.push(band(&Vector2::new(3.2, 4.0), &Vector2::new(50.0, 30.0), &Vector2::new(-0.5, 0.866), 2.5, 1.0));
        windows.push(band(&Vector2::new(1.0, 35.0), &Vector2::new(60.0, 35.5), &Vector2::new(0.0, 1.0), 1.2, 0.0));
        let mut spans = RowSpans::default();
        spans.build(&windows, w, h);
        let (mut whole, mut windowed) = (PixelNoise::new(2.0, 11), PixelNoise::new(2.0, 11));
        for frame in 0..3 {
            let mut a = vec![120u8; (w * h) as usize];
            let mut b = a.clone();
            whole.apply(&mut a);
            windowed.apply_windows(&mut b, &spans);
            let mut held = 0;
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    if spans.covers(i64::from(y), i64::from(x), i64::from(x)) {
                        assert_eq!(a[i], b[i], "frame {frame}, ({x}, {y})");
                        held += 1;
                    } else {
                        assert_eq!(b[i], 120, "frame {frame}, ({x}, {y}) outside");
                    }
                }
            }
            assert!(held > 100 && a.iter().filter(|&&v| v != 120).count() > 1000);
        }
    }
}
