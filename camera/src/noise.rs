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
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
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

/// Add `N(0, sigma²)` grey levels to every pixel (Box–Muller), rounding and
/// clamping to 8 bits. Deterministic for a given `rng` state.
pub fn add_gaussian_noise(image: &mut [u8], sigma_grey: f64, rng: &mut SplitMix64) {
    if !(sigma_grey > 0.0) {
        return;
    }
    let mut chunks = image.chunks_exact_mut(2);
    for pair in &mut chunks {
        let (r, theta) = ((-2.0 * rng.next_unit().ln()).sqrt(), std::f64::consts::TAU * rng.next_unit());
        pair[0] = (f64::from(pair[0]) + sigma_grey * r * theta.cos()).round().clamp(0.0, 255.0) as u8;
        pair[1] = (f64::from(pair[1]) + sigma_grey * r * theta.sin()).round().clamp(0.0, 255.0) as u8;
    }
    for p in chunks.into_remainder() {
        let (r, theta) = ((-2.0 * rng.next_unit().ln()).sqrt(), std::f64::consts::TAU * rng.next_unit());
        *p = (f64::from(*p) + sigma_grey * r * theta.cos()).round().clamp(0.0, 255.0) as u8;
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
}
