//! Axis scales, auto ranges, tick selection and tick label formatting.

/// Largest magnitude treated as drawable; beyond it values are skipped so
/// that spans and pixel mappings stay finite.
pub(crate) const MAX_ABS: f64 = 1e300;

/// How data values map onto an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    /// Pixel position proportional to the value.
    #[default]
    Linear,
    /// Pixel position proportional to `log10(value)`; values `<= 0` are skipped.
    Log10,
}

impl Scale {
    /// Value in the axis' working space (`log10(v)` for a log axis), or
    /// `None` when `v` cannot be drawn on this scale.
    pub fn transform(self, v: f64) -> Option<f64> {
        if !v.is_finite() || v.abs() > MAX_ABS {
            return None;
        }
        match self {
            Scale::Linear => Some(v),
            Scale::Log10 if v > 0.0 => Some(v.log10()),
            Scale::Log10 => None,
        }
    }

    /// Inverse of [`Scale::transform`].
    pub fn inverse(self, t: f64) -> f64 {
        match self {
            Scale::Linear => t,
            Scale::Log10 => 10f64.powf(t),
        }
    }
}

/// Major tick values (in data units), their labels and unlabelled minor ticks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ticks {
    pub major: Vec<f64>,
    pub labels: Vec<String>,
    pub minor: Vec<f64>,
}

/// One computed axis: scale, visible range in working space, and ticks.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub scale: Scale,
    /// Lower end of the visible range in working space (log10 for log axes).
    pub lo: f64,
    /// Upper end of the visible range in working space.
    pub hi: f64,
    pub ticks: Ticks,
}

impl Axis {
    /// Visible range in data units.
    pub fn data_range(&self) -> (f64, f64) {
        (self.scale.inverse(self.lo), self.scale.inverse(self.hi))
    }

    /// Fraction `0..=1` along the axis for a data value (outside for values
    /// outside the range), or `None` when the value is not drawable.
    pub fn fraction(&self, v: f64) -> Option<f64> {
        let t = self.scale.transform(v)?;
        Some((t - self.lo) / (self.hi - self.lo))
    }
}

/// Widens a working-space extent `(lo, hi)` by a 5 % margin on each side and
/// makes a degenerate (zero-width) extent usable.
pub(crate) fn auto_range(lo: f64, hi: f64, scale: Scale) -> (f64, f64) {
    let span = hi - lo;
    let tiny = lo.abs().max(hi.abs()) * 1e-12;
    if span <= tiny || !span.is_finite() {
        let mid = lo * 0.5 + hi * 0.5;
        let half = match scale {
            Scale::Log10 => 0.5,
            Scale::Linear if mid == 0.0 => 1.0,
            Scale::Linear => mid.abs() * 0.1,
        };
        return (mid - half, mid + half);
    }
    let margin = span * 0.05;
    (lo - margin, hi + margin)
}

/// Number of multiples of `step` inside `[lo, hi]` (as f64, may be huge).
fn tick_count(lo: f64, hi: f64, step: f64) -> f64 {
    let eps = 1e-9;
    let first = (lo / step - eps).ceil();
    let last = (hi / step + eps).floor();
    last - first + 1.0
}

/// Chooses a "nice" step (1, 2 or 5 × 10^k) for `[lo, hi]` giving about six
/// and at most `max_count` ticks. Returns `None` for an unusable range.
fn nice_step(lo: f64, hi: f64, max_count: usize) -> Option<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return None;
    }
    let max_count = max_count.clamp(2, 50) as f64;
    let target = max_count.min(6.0);
    let k0 = (span / target).log10().floor() as i32;
    let mut best: Option<(f64, f64)> = None; // (score, step)
    let mut fallback = None;
    for k in (k0 - 1)..=(k0 + 2) {
        for m in [1.0, 2.0, 5.0] {
            let step = m * 10f64.powi(k);
            if !(step.is_finite() && step > 0.0) {
                continue;
            }
            let n = tick_count(lo, hi, step);
            if n >= 1.0 && n <= max_count && fallback.is_none() {
                fallback = Some(step);
            }
            if n < 2.0 || n > max_count {
                continue;
            }
            let score = (n / target).ln().abs();
            let better = match best {
                None => true,
                Some((s, _)) => score < s - 1e-12,
            };
            if better {
                best = Some((score, step));
            }
        }
    }
    best.map(|(_, s)| s).or(fallback)
}

/// Nice ticks for a linear axis showing `[lo, hi]`, at most `max_count`.
pub fn linear_ticks(lo: f64, hi: f64, max_count: usize) -> Ticks {
    let Some(step) = nice_step(lo, hi, max_count) else {
        return Ticks::default();
    };
    let first = (lo / step - 1e-9).ceil();
    let n = tick_count(lo, hi, step).clamp(0.0, 50.0) as usize;
    let major: Vec<f64> = (0..n)
        .map(|i| {
            let v = (first + i as f64) * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    let labels = format_linear(&major, step);
    Ticks { major, labels, minor: Vec::new() }
}

/// Ticks for a log10 axis whose working range is `[lo_exp, hi_exp]`
/// (exponents): one per decade labelled `1e-6` style (every n-th decade when
/// there are more than `max_count`), with minor ticks at 2..9 × 10^k.
/// Ranges shorter than a decade fall back to 1/2/5 or linear ticks.
pub fn log_ticks(lo_exp: f64, hi_exp: f64, max_count: usize) -> Ticks {
    if !(lo_exp.is_finite() && hi_exp.is_finite() && hi_exp > lo_exp) {
        return Ticks::default();
    }
    let max_count = max_count.clamp(2, 50);
    let first = (lo_exp - 1e-9).ceil();
    let last = (hi_exp + 1e-9).floor();
    let decades = last - first + 1.0;
    if decades >= 2.0 {
        let stride = (decades / max_count as f64).ceil().max(1.0);
        let mut t = Ticks::default();
        let mut e = first;
        while e <= last && t.major.len() < 200 {
            t.major.push(10f64.powf(e));
            t.labels.push(format!("1e{}", e as i64));
            e += stride;
        }
        if stride == 1.0 && decades <= 30.0 {
            let mut d = first - 1.0;
            while d <= last {
                for m in 2..10 {
                    let v = f64::from(m) * 10f64.powf(d);
                    let tv = v.log10();
                    if tv >= lo_exp && tv <= hi_exp {
                        t.minor.push(v);
                    }
                }
                d += 1.0;
            }
        }
        return t;
    }
    // Less than two decades visible: try 1, 2, 5 × 10^k.
    let mut t = Ticks::default();
    let mut d = lo_exp.floor();
    while d <= hi_exp.ceil() {
        for m in [1.0, 2.0, 5.0] {
            let tv = (m * 10f64.powf(d)).log10();
            if tv >= lo_exp - 1e-9 && tv <= hi_exp + 1e-9 {
                t.major.push(m * 10f64.powf(d));
                t.labels.push(format!("{}e{}", m as i64, d as i64));
            }
        }
        d += 1.0;
    }
    if t.major.len() >= 3 && t.major.len() <= max_count {
        return t;
    }
    // Narrow range: linear ticks in data space.
    let lin = linear_ticks(10f64.powf(lo_exp), 10f64.powf(hi_exp), max_count);
    let keep: Vec<usize> = (0..lin.major.len()).filter(|&i| lin.major[i] > 0.0).collect();
    Ticks {
        major: keep.iter().map(|&i| lin.major[i]).collect(),
        labels: keep.iter().map(|&i| lin.labels[i].clone()).collect(),
        minor: Vec::new(),
    }
}

/// Removes trailing zeros (and a trailing dot) from a fixed-point number.
fn trim_zeros(s: String) -> String {
    if !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Formats tick values that are multiples of `step` compactly: fixed point
/// with just enough decimals, or `1.5e-4` style for very large/small values.
pub(crate) fn format_linear(values: &[f64], step: f64) -> Vec<String> {
    let k = (step.log10() + 1e-9).floor() as i32;
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = max_abs >= 1e6 || (max_abs > 0.0 && max_abs < 1e-3);
    values
        .iter()
        .map(|&v| {
            if v == 0.0 {
                "0".to_string()
            } else if sci {
                format_sci(v, k)
            } else {
                let decimals = (-k).max(0) as usize;
                let s = trim_zeros(format!("{v:.decimals$}"));
                if s == "-0" {
                    "0".to_string()
                } else {
                    s
                }
            }
        })
        .collect()
}

/// `v` as mantissa `e` exponent, with mantissa digits down to 10^k.
fn format_sci(v: f64, k: i32) -> String {
    let mut e = (v.abs().log10() + 1e-9).floor() as i32;
    for _ in 0..2 {
        let mant = v / 10f64.powi(e);
        let decimals = (e - k).clamp(0, 15) as usize;
        let s = trim_zeros(format!("{mant:.decimals$}"));
        let mag: f64 = s.trim_start_matches('-').parse().unwrap_or(1.0);
        if mag >= 10.0 {
            e += 1;
            continue;
        }
        return format!("{s}e{e}");
    }
    format!("{v:e}")
}
