//! A latency histogram of fixed memory: record nanoseconds without
//! allocating, read percentiles (nearest rank) in microseconds.
//!
//! Buckets are log-linear (the HDR histogram's layout): values below 256 ns
//! are exact; above, each power of two is split into 128 buckets, so a
//! reported percentile is at most 1/128 (0.8 %) above the true sample, never
//! below it. The maximum and minimum are kept exactly.

use std::fmt;

const SUB_BITS: u32 = 7;
const SUB: u64 = 1 << SUB_BITS; // 128 buckets per power of two
const EXACT: u64 = 2 * SUB; // values below this have a bucket each
const BUCKETS: usize = (EXACT + (63 - SUB_BITS as u64) * SUB) as usize;

/// Counts of nanosecond values in log-linear buckets.
#[derive(Clone, PartialEq, Eq)]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
    min_ns: u64,
    max_ns: u64,
}

impl fmt::Debug for Histogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Histogram")
            .field("count", &self.total)
            .field("min_ns", &self.min_ns)
            .field("max_ns", &self.max_ns)
            .finish()
    }
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

/// The usual latency percentiles of a histogram (µs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

impl fmt::Display for Percentiles {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "n={} p50={:.1} p90={:.1} p99={:.1} p99.9={:.1} max={:.1} µs",
            self.count, self.p50_us, self.p90_us, self.p99_us, self.p999_us, self.max_us
        )
    }
}

impl Histogram {
    /// An empty histogram (allocates its ~59 KB of buckets once).
    pub fn new() -> Self {
        Self { counts: vec![0; BUCKETS], total: 0, min_ns: u64::MAX, max_ns: 0 }
    }

    pub fn record_ns(&mut self, value_ns: u64) {
        self.counts[bucket_of(value_ns)] += 1;
        self.total += 1;
        self.min_ns = self.min_ns.min(value_ns);
        self.max_ns = self.max_ns.max(value_ns);
    }

    /// Records a duration, saturating at `u64::MAX` ns (585 years).
    pub fn record(&mut self, value: std::time::Duration) {
        self.record_ns(u64::try_from(value.as_nanos()).unwrap_or(u64::MAX));
    }

    pub fn count(&self) -> u64 {
        self.total
    }

    pub fn min_ns(&self) -> Option<u64> {
        (self.total > 0).then_some(self.min_ns)
    }

    pub fn max_ns(&self) -> Option<u64> {
        (self.total > 0).then_some(self.max_ns)
    }

    /// The nearest-rank `quantile` (0 < quantile ≤ 1): the smallest bucket
    /// bound with at least `⌈quantile · n⌉` samples at or below it, clamped
    /// to the exact maximum. `None` for an empty histogram or a quantile out
    /// of range (NaN included).
    pub fn quantile_ns(&self, quantile: f64) -> Option<u64> {
        if self.total == 0 || !(quantile > 0.0 && quantile <= 1.0) {
            return None;
        }
        let rank = ((quantile * self.total as f64).ceil() as u64).clamp(1, self.total);
        let mut seen = 0;
        for (index, &count) in self.counts.iter().enumerate() {
            seen += count;
            if seen >= rank {
                return Some(upper_bound(index).min(self.max_ns).max(self.min_ns));
            }
        }
        Some(self.max_ns)
    }

    /// p50, p90, p99, p99.9 and max in µs; `None` when empty.
    pub fn percentiles(&self) -> Option<Percentiles> {
        let us = |q: f64| self.quantile_ns(q).map(|ns| ns as f64 / 1e3);
        Some(Percentiles {
            count: self.total,
            p50_us: us(0.5)?,
            p90_us: us(0.9)?,
            p99_us: us(0.99)?,
            p999_us: us(0.999)?,
            max_us: self.max_ns()? as f64 / 1e3,
        })
    }

    /// Adds `other`'s samples to this histogram.
    pub fn merge(&mut self, other: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.total += other.total;
        self.min_ns = self.min_ns.min(other.min_ns);
        self.max_ns = self.max_ns.max(other.max_ns);
    }
}

fn bucket_of(v: u64) -> usize {
    if v < EXACT {
        return v as usize;
    }
    let exponent = 63 - u64::from(v.leading_zeros()); // ≥ SUB_BITS + 1
    let shift = exponent - u64::from(SUB_BITS);
    let sub = v >> shift; // in SUB..2·SUB
    (EXACT + (exponent - u64::from(SUB_BITS) - 1) * SUB + (sub - SUB)) as usize
}

/// Largest value that falls into bucket `index`.
fn upper_bound(index: usize) -> u64 {
    let index = index as u64;
    if index < EXACT {
        return index;
    }
    let above = index - EXACT;
    let shift = above / SUB + 1;
    let sub = above % SUB + SUB;
    ((sub + 1) << shift).wrapping_sub(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_values_are_exact() {
        let mut h = Histogram::new();
        for v in 1..=100 {
            h.record_ns(v);
        }
        assert_eq!(h.quantile_ns(0.5), Some(50));
        assert_eq!(h.quantile_ns(0.9), Some(90));
        assert_eq!(h.quantile_ns(0.99), Some(99));
        assert_eq!(h.quantile_ns(1.0), Some(100));
        assert_eq!(h.min_ns(), Some(1));
    }

    #[test]
    fn large_values_are_reported_within_one_bucket_above() {
        let mut h = Histogram::new();
        let values: Vec<u64> = (0..10_000u64).map(|i| 1_000 + i * 997).collect();
        for &v in &values {
            h.record_ns(v);
        }
        for q in [0.5, 0.9, 0.99, 0.999] {
            let exact = values[(q * values.len() as f64).ceil() as usize - 1];
            let got = h.quantile_ns(q).unwrap();
            assert!(got >= exact && (got - exact) as f64 <= exact as f64 / 128.0, "q {q}: {got} vs {exact}");
        }
        assert_eq!(h.quantile_ns(1.0), Some(*values.last().unwrap()));
    }

    #[test]
    fn every_value_lands_in_a_bucket_that_contains_it() {
        for v in [0, 1, 255, 256, 257, 511, 512, 1_000_003, u64::MAX / 3, u64::MAX] {
            let b = bucket_of(v);
            assert!(b < BUCKETS, "{v}");
            assert!(upper_bound(b) >= v, "{v}");
            assert!(b == 0 || upper_bound(b - 1) < v, "{v}");
        }
    }

    #[test]
    fn percentiles_report_max_exactly_and_none_when_empty() {
        let mut h = Histogram::new();
        assert_eq!(h.percentiles(), None);
        assert_eq!(h.quantile_ns(f64::NAN), None);
        for v in [10_000, 20_000, 30_000, 1_234_567] {
            h.record_ns(v);
        }
        let p = h.percentiles().unwrap();
        assert_eq!((p.count, p.max_us), (4, 1234.567));
        assert!(p.p50_us >= 20.0 && p.p50_us <= 20.0 * (1.0 + 1.0 / 128.0));
    }

    #[test]
    fn merge_equals_recording_both() {
        let (mut a, mut b, mut both) = (Histogram::new(), Histogram::new(), Histogram::new());
        for v in 0..500u64 {
            let x = v * v * 31;
            if v % 2 == 0 {
                a.record_ns(x)
            } else {
                b.record_ns(x)
            }
            both.record_ns(x);
        }
        a.merge(&b);
        assert_eq!(a, both);
    }
}
