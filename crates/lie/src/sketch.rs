//! [`QuantileSketch`]: the quantiles of many non-negative numbers (the audit's margins) in
//! memory that does not grow with their count, mergeable exactly.
//!
//! A logarithmic histogram in the manner of DDSketch (Masson, Rim & Lee, "DDSketch: a
//! fast and fully-mergeable quantile sketch with relative-error guarantees", VLDB 2019),
//! with DDSketch's cubically interpolated mapping in place of the logarithm: a positive
//! `v = 2^e (1 + s)` (`e` its binary exponent, `0 <= s < 1`, read from its bits) has the
//! approximate base-2 logarithm `f(v) = e + P(s)`, `P(s) = ((A s + B) s + C) s` with
//! `A = 6/35`, `B = -3/5`, `C = 10/7` (`P(0) = 0`, `P(1) = 1`: `f` is continuous and
//! increasing), and falls in bucket `k = ceil(m f(v))`. Within a bucket `ln v` grows by at
//! most `(1/m) max_s 1 / ((1 + s) P'(s)) = 0.7 / m` (the minimum of `(1 + s) P'(s)` on
//! `[0, 1]` is `10/7`, at `s = 0` and `s = 2/3`), so with `m = 0.7 / ln gamma` (times
//! `1 + 1e-6`, room for rounding), `gamma = (1 + a) / (1 - a)`, every bucket `(lo, hi]`
//! has `hi / lo <= gamma`, and its representative `2 lo hi / (lo + hi)` is within relative
//! error `a` of every value in it. The index costs a few multiply-adds (no `ln`); the
//! buckets are about 1% narrower than the logarithmic mapping's (`ceil(ln v / ln gamma)`),
//! 70 an octave, 232.5 a decade. Zeros are counted apart, and the count, the minimum and
//! the maximum are exact.
//!
//! The stated error: [`QuantileSketch::quantile`] returns, for the lower nearest rank
//! `r = floor(q (n - 1))`, a value within relative error `a` ([`RELATIVE_ERROR`]) of the
//! exact `r`-th smallest value (rank error 0: the bucket holding rank `r` is found from
//! exact counts; for a subnormal value, plus the rounding of the result to the subnormal
//! grid, at most `2^-1075`), and the exact value at `r = 0` (the minimum), at `r = n - 1`
//! (the maximum) and for zeros. Memory is one count per bucket from the smallest positive
//! value's to the largest's, held in one flat array (adding a value is an index, not a
//! search): `0.7 log2(max / min) / ln gamma + 1` counts whatever the number of values
//! (146 860 for the whole `f64` range). [`QuantileSketch::merge`] adds the counts, so the
//! sketch of several shards merged is equal, bucket for bucket, to the sketch of all their
//! values. The stored form names its mapping (`"mapping": "cubic-log2"`); a sketch of
//! another mapping, or one stored without the field (the logarithmic mapping of earlier
//! builds, whose buckets differ), is refused when read, so no two mappings are merged.
//!
//! ```
//! use chaplygin_lie::sketch::{QuantileSketch, RELATIVE_ERROR};
//! let mut a = QuantileSketch::new();
//! let mut b = QuantileSketch::new();
//! for i in 1..=1000 {
//!     let v = f64::from(i) / 1000.0;
//!     if i % 2 == 0 { a.add(v)? } else { b.add(v)? }
//! }
//! a.merge(&b);
//! assert_eq!(a.count(), 1000);
//! assert_eq!((a.min(), a.max()), (Some(0.001), Some(1.0)));
//! // Rank floor(0.5 * 999) = 499: the 500th smallest, 0.5.
//! let median = a.quantile(0.5).unwrap_or(f64::NAN);
//! approx::assert_relative_eq!(median, 0.5, max_relative = RELATIVE_ERROR);
//! # Ok::<(), chaplygin_lie::sketch::SketchError>(())
//! ```

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The relative error `a` of every quantile but the exact ones: 0.5%.
pub const RELATIVE_ERROR: f64 = 0.005;

/// A value the sketch does not hold.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum SketchError {
    /// Negative, NaN or infinite.
    #[error("{0} is not a finite number >= 0")]
    NotNonNegative(f64),
}

/// Quantiles of non-negative numbers with relative error [`RELATIVE_ERROR`], exact count,
/// minimum, maximum and zeros, mergeable exactly (see the module documentation).
///
/// Two sketches are equal when they hold the same count, zeros, minimum, maximum and
/// occupied buckets.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "StoredSketch", into = "StoredSketch")]
pub struct QuantileSketch {
    count: u64,
    zeros: u64,
    min: f64,
    max: f64,
    /// The bucket of `counts[0]`.
    low: i32,
    /// The counts of the buckets `low, low + 1, ...` (zeros included).
    counts: Vec<u64>,
}

impl PartialEq for QuantileSketch {
    fn eq(&self, other: &Self) -> bool {
        (self.count, self.zeros) == (other.count, other.zeros)
            && self.min() == other.min()
            && self.max() == other.max()
            && self.occupied().eq(other.occupied())
    }
}

/// The stored form of a [`QuantileSketch`] (its serialised fields: the mapping, the
/// relative error, the count, zeros, minimum and maximum, the occupied buckets as
/// `[k, count]` in increasing `k`), read without the checks of
/// [`QuantileSketch`]'s `TryFrom<StoredSketch>` (which its `Deserialize` runs): for a
/// reader that wants the typed [`StoredSketchError`] rather than a deserialiser's
/// message.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredSketch {
    /// [`MAPPING`]; absent in sketches of the logarithmic mapping (refused).
    #[serde(default)]
    mapping: Option<String>,
    relative_error: f64,
    count: u64,
    zeros: u64,
    min: Option<f64>,
    max: Option<f64>,
    buckets: Vec<(i32, u64)>,
}

impl From<QuantileSketch> for StoredSketch {
    fn from(s: QuantileSketch) -> Self {
        Self {
            mapping: Some(MAPPING.to_owned()),
            relative_error: RELATIVE_ERROR,
            count: s.count,
            zeros: s.zeros,
            min: s.min(),
            max: s.max(),
            buckets: s.occupied().collect(),
        }
    }
}

/// Why a stored sketch is refused when read (by `Deserialize`, or from a [`StoredSketch`]
/// by `TryFrom`); each names the stored field, and the stored value with the one this
/// build reads where there is one.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum StoredSketchError {
    /// The field `mapping` names another bucket mapping than this build's [`MAPPING`], or
    /// is absent (`found: None`: a sketch of the logarithmic mapping of earlier builds):
    /// the buckets differ, so the sketch is not read (nor merged).
    #[error("{}", mapping_message(found.as_deref(), expected))]
    Mapping {
        /// The stored mapping, `None` where the field is absent.
        found: Option<String>,
        /// This build's, [`MAPPING`].
        expected: &'static str,
    },
    /// The field `relative_error` is not this build's [`RELATIVE_ERROR`].
    #[error("relative_error {found} is not this build's {expected}")]
    RelativeError {
        /// The stored value.
        found: f64,
        /// This build's.
        expected: f64,
    },
    /// The field `count` is not `zeros` plus the buckets' counts.
    #[error("count {count} is not zeros {zeros} + the bucket counts {in_buckets}")]
    Count {
        /// The stored count.
        count: u64,
        /// The stored zeros.
        zeros: u64,
        /// The sum of the stored buckets' counts.
        in_buckets: u64,
    },
    /// The fields `min` and `max` do not fit `count` (absent for a count above 0, given
    /// for none, negative, or `min > max`).
    #[error("min / max do not fit the count")]
    MinMax,
    /// A bucket of `buckets` is empty, given twice or out of increasing order, or outside
    /// the buckets of finite positive values.
    #[error("bucket {bucket}: {}", match .empty_or_out_of_order {
        true => "empty, given twice or out of increasing order",
        false => "no finite positive value falls in it",
    })]
    Bucket {
        /// The bucket's index.
        bucket: i32,
        /// `true`: empty, repeated or out of order; `false`: out of range.
        empty_or_out_of_order: bool,
    },
}

impl StoredSketchError {
    /// The stored field refused (`mapping`, `relative_error`, `count`, `min`, `buckets`).
    pub fn field(&self) -> &'static str {
        match self {
            Self::Mapping { .. } => "mapping",
            Self::RelativeError { .. } => "relative_error",
            Self::Count { .. } => "count",
            Self::MinMax => "min",
            Self::Bucket { .. } => "buckets",
        }
    }
}

/// The message of [`StoredSketchError::Mapping`].
fn mapping_message(found: Option<&str>, expected: &str) -> String {
    match found {
        Some(other) => {
            format!("mapping {other:?} is not this build's {expected:?}: its buckets differ")
        }
        None => format!(
            "no mapping: a sketch of the logarithmic mapping (bucket ceil(ln v / ln gamma)) of \
             earlier builds, whose buckets differ from this build's mapping {expected:?}; audit \
             again to merge"
        ),
    }
}

impl TryFrom<StoredSketch> for QuantileSketch {
    type Error = StoredSketchError;
    fn try_from(s: StoredSketch) -> Result<Self, StoredSketchError> {
        if s.mapping.as_deref() != Some(MAPPING) {
            return Err(StoredSketchError::Mapping {
                found: s.mapping,
                expected: MAPPING,
            });
        }
        if s.relative_error.to_bits() != RELATIVE_ERROR.to_bits() {
            return Err(StoredSketchError::RelativeError {
                found: s.relative_error,
                expected: RELATIVE_ERROR,
            });
        }
        let in_buckets: u64 = s.buckets.iter().map(|(_, c)| c).sum();
        if in_buckets.checked_add(s.zeros) != Some(s.count) {
            return Err(StoredSketchError::Count {
                count: s.count,
                zeros: s.zeros,
                in_buckets,
            });
        }
        let (min, max) = match (s.count, s.min, s.max) {
            (0, None, None) => (f64::INFINITY, f64::NEG_INFINITY),
            (n, Some(lo), Some(hi)) if n > 0 && 0.0 <= lo && lo <= hi && hi.is_finite() => (lo, hi),
            _ => return Err(StoredSketchError::MinMax),
        };
        let mut sketch = Self {
            count: s.count,
            zeros: s.zeros,
            min,
            max,
            low: 0,
            counts: Vec::new(),
        };
        let mut last = None;
        for (k, c) in s.buckets {
            if c == 0 || last.is_some_and(|l| k <= l) {
                return Err(StoredSketchError::Bucket {
                    bucket: k,
                    empty_or_out_of_order: true,
                });
            }
            if !(BUCKET_MIN..=BUCKET_MAX).contains(&k) {
                return Err(StoredSketchError::Bucket {
                    bucket: k,
                    empty_or_out_of_order: false,
                });
            }
            last = Some(k);
            *sketch.slot(k) += c;
        }
        Ok(sketch)
    }
}

impl Default for QuantileSketch {
    fn default() -> Self {
        Self::new()
    }
}

/// The name of the bucket mapping, stored with the sketch.
pub const MAPPING: &str = "cubic-log2";

/// `ln gamma` for `gamma = (1 + a) / (1 - a)`.
fn ln_gamma() -> f64 {
    ((1.0 + RELATIVE_ERROR) / (1.0 - RELATIVE_ERROR)).ln()
}

/// The interpolating cubic's coefficients (`P(1) = A + B + C = 1`).
const A: f64 = 6.0 / 35.0;
const B: f64 = -3.0 / 5.0;
const C: f64 = 10.0 / 7.0;

/// `P(s) = ((A s + B) s + C) s`, increasing on `[0, 1]` from 0 to 1.
fn cubic(s: f64) -> f64 {
    ((A * s + B) * s + C) * s
}

/// Buckets per unit of `f` (per octave): `0.7 / ln gamma`, widened by `1e-6` so that a
/// bucket's `hi / lo` stays below `gamma` with `f` rounded. `ln gamma` is `ln(201 / 199)`
/// = `0.010 000 083 33`, so `m = 69.999 487`.
fn multiplier() -> f64 {
    0.7 / ln_gamma() * (1.0 + 1e-6)
}

/// The bits of the exponent field and of the significand of an `f64`.
const EXPONENT_MASK: u64 = 0x7ff0_0000_0000_0000;
const SIGNIFICAND_MASK: u64 = 0x000f_ffff_ffff_ffff;

/// `2^e` for `-1022 <= e <= 1023`.
fn pow2(e: i32) -> f64 {
    #[allow(clippy::cast_sign_loss, reason = "`e + 1023` is in `1..=2046`")]
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// Below the bucket of the smallest positive `f64` (`m f(2^-1074) = -75 179.4`) and above
/// that of the largest (`m f(f64::MAX) < 1024 m = 71 679.5`).
const BUCKET_MIN: i32 = -76_000;
const BUCKET_MAX: i32 = 72_000;

/// `ceil(t)` for a finite `|t| < 2^31`: `t + 1.5 * 2^52` is rounded to an integer (its
/// last bit is `1`), whose low 32 bits are `r`, the integer nearest `t` (so no saturating
/// conversion and no call to libm's `ceil` on targets without SSE 4.1), and `ceil(t)` is
/// `r`, or `r + 1` where `r < t`.
#[inline(always)]
fn ceil_small(t: f64) -> i32 {
    const ROUND: f64 = 6_755_399_441_055_744.0;
    #[allow(
        clippy::cast_possible_truncation,
        reason = "the low 32 bits of `t + ROUND` are the integer nearest `t` for `|t| < 2^31`"
    )]
    let r = (t + ROUND).to_bits() as u32 as i32;
    r + i32::from(f64::from(r) < t)
}

/// `ceil(m f(v))` for a finite `v > 0`: the product `t` is finite with `|t| < 76 000`
/// ([`ceil_small`]).
#[inline(always)]
fn bucket_of(v: f64) -> i32 {
    let bits = v.to_bits();
    if bits & EXPONENT_MASK == 0 {
        return bucket_of_subnormal(v);
    }
    bucket_of_bits(bits, -1023)
}

/// [`bucket_of`] a subnormal `v`: scaled by `2^64` (exactly) into the normal range, out
/// of the line of the normal values' index.
#[cold]
#[inline(never)]
fn bucket_of_subnormal(v: f64) -> i32 {
    bucket_of_bits((v * pow2(64)).to_bits(), -1023 - 64)
}

/// The bucket of the normal `f64` of bits `bits`, `offset` its exponent's bias (plus the
/// scaling's exponent).
#[inline(always)]
fn bucket_of_bits(bits: u64, offset: i32) -> i32 {
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_possible_wrap,
        reason = "the exponent field has 11 bits"
    )]
    let e = (bits >> 52) as i32 + offset;
    let s = f64::from_bits((bits & SIGNIFICAND_MASK) | pow2(0).to_bits()) - 1.0;
    let t = (f64::from(e) + cubic(s)) * multiplier();
    ceil_small(t)
}

/// `2^(-scale) f^-1(t)` for the approximate logarithm `f` (`f(v) = e + P(s)`), `P`
/// inverted by bisection to the last bit; `scale` keeps the result normal and finite
/// (`-1022 <= floor(t) - scale <= 1023`).
fn inverse_scaled(t: f64, scale: i32) -> f64 {
    let e = t.floor();
    let frac = t - e;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if cubic(mid) < frac {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    #[allow(
        clippy::cast_possible_truncation,
        reason = "`floor(t)` is in `-1075..=1024` for a bucket of a finite positive value"
    )]
    let e = e as i32;
    (1.0 + 0.5 * (lo + hi)) * pow2(e - scale)
}

/// The representative `2 lo hi / (lo + hi)` of bucket `k`, `(lo, hi]` the values with
/// `ceil(m f(v)) = k`: computed scaled by a power of two, so that subnormal and
/// near-overflow buckets round once, at the end.
fn representative(k: i32) -> f64 {
    let m = multiplier();
    let t_hi = f64::from(k) / m;
    let t_lo = f64::from(k - 1) / m;
    let scale = if t_lo < -1000.0 {
        -128
    } else if t_hi > 1000.0 {
        128
    } else {
        0
    };
    let lo = inverse_scaled(t_lo, scale);
    let hi = inverse_scaled(t_hi, scale);
    // `lo hi` alone could leave the range.
    let r = 2.0 * lo * (hi / (lo + hi));
    // Two factors of `2^(scale / 2)`: neither leaves the normal range.
    let half = pow2(scale / 2);
    r * half * half
}

impl QuantileSketch {
    /// An empty sketch.
    pub fn new() -> Self {
        Self {
            count: 0,
            zeros: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            low: 0,
            counts: Vec::new(),
        }
    }

    /// The occupied buckets `(k, count)`, in increasing `k`.
    fn occupied(&self) -> impl Iterator<Item = (i32, u64)> + '_ {
        (self.low..)
            .zip(self.counts.iter().copied())
            .filter(|(_, c)| *c > 0)
    }

    /// The count of bucket `k` (`BUCKET_MIN <= k <= BUCKET_MAX`), the array grown to
    /// hold it.
    #[allow(
        clippy::indexing_slicing,
        reason = "`k - low` is in `0..counts.len()` once the array is grown to hold `k`"
    )]
    fn slot(&mut self, k: i32) -> &mut u64 {
        if self.counts.is_empty() {
            self.low = k;
        }
        if k < self.low {
            let grow = (self.low - k).unsigned_abs() as usize;
            self.counts.splice(0..0, std::iter::repeat_n(0, grow));
            self.low = k;
        }
        let i = (k - self.low).unsigned_abs() as usize;
        if i >= self.counts.len() {
            self.counts.resize(i + 1, 0);
        }
        &mut self.counts[i]
    }

    /// Adds `v`.
    ///
    /// # Errors
    /// [`SketchError::NotNonNegative`] for a negative, NaN or infinite `v` (not added).
    #[inline]
    pub fn add(&mut self, v: f64) -> Result<(), SketchError> {
        // Positive and finite: the bits `1..=f64::MAX.to_bits()`.
        if v.to_bits().wrapping_sub(1) < f64::MAX.to_bits() {
            self.count += 1;
            if v < self.min {
                self.min = v;
            }
            if v > self.max {
                self.max = v;
            }
            let k = bucket_of(v);
            // An occupied range's bucket without a call (k - low cannot overflow: both
            // lie in BUCKET_MIN..=BUCKET_MAX).
            match usize::try_from(k - self.low)
                .ok()
                .and_then(|i| self.counts.get_mut(i))
            {
                Some(c) => *c += 1,
                None => *self.slot(k) += 1,
            }
            Ok(())
        } else {
            self.add_zero(v)
        }
    }

    /// Adds a zero; refuses anything else that is not positive and finite.
    #[cold]
    fn add_zero(&mut self, v: f64) -> Result<(), SketchError> {
        if v != 0.0 {
            return Err(SketchError::NotNonNegative(v));
        }
        self.count += 1;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.zeros += 1;
        Ok(())
    }

    /// Adds every value of `other`: the result equals the sketch of both sets of values.
    pub fn merge(&mut self, other: &Self) {
        self.count += other.count;
        self.zeros += other.zeros;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
        // Both ends first: the array grows at most twice.
        if let (Some((lo, _)), Some((hi, _))) = (other.occupied().next(), other.occupied().last()) {
            self.slot(lo);
            self.slot(hi);
        }
        for (k, c) in other.occupied() {
            *self.slot(k) += c;
        }
    }

    /// The number of values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The smallest value (exact); `None` when empty.
    pub fn min(&self) -> Option<f64> {
        (self.count > 0).then_some(self.min)
    }

    /// The largest value (exact); `None` when empty.
    pub fn max(&self) -> Option<f64> {
        (self.count > 0).then_some(self.max)
    }

    /// The occupied buckets (the sketch's size).
    pub fn buckets(&self) -> usize {
        self.occupied().count()
    }

    /// The value at the lower nearest rank `floor(q (n - 1))` of `q` in `[0, 1]` (clamped),
    /// within relative error [`RELATIVE_ERROR`] (exact for the minimum, the maximum and
    /// zeros); `None` when empty.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let q = if q.is_nan() { 0.0 } else { q.clamp(0.0, 1.0) };
        let rank = (q * (self.count - 1) as f64).floor() as u64;
        if rank == 0 {
            return Some(self.min);
        }
        if rank == self.count - 1 {
            return Some(self.max);
        }
        if rank < self.zeros {
            return Some(0.0);
        }
        let mut seen = self.zeros;
        for (k, c) in self.occupied() {
            seen += c;
            if rank < seen {
                return Some(representative(k).clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Values over 17 decades (margins of rank-deficient systems are ~1e-16), with zeros
    /// and repeats: every quantile within the stated error of the exact one.
    #[test]
    fn quantiles_are_within_the_stated_error_of_the_exact_ones() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut values: Vec<f64> = (0..20_000)
            .map(|i| match i % 10 {
                0 => 0.0,
                1 => 0.25,
                _ => 10f64.powf(-17.0 * rng.random::<f64>()),
            })
            .collect();
        let mut sketch = QuantileSketch::new();
        for v in &values {
            sketch.add(*v).unwrap();
        }
        values.sort_by(f64::total_cmp);
        assert_eq!(sketch.count(), 20_000);
        assert_eq!(sketch.min(), values.first().copied());
        assert_eq!(sketch.max(), values.last().copied());
        // 17 decades at 0.7 log2(10) / ln gamma = 232.5 buckets a decade.
        assert!(sketch.buckets() <= 17 * 233 + 1, "{}", sketch.buckets());
        for i in 0..=1000 {
            let q = f64::from(i) / 1000.0;
            let exact = values[(q * (values.len() - 1) as f64).floor() as usize];
            let got = sketch.quantile(q).unwrap();
            // The bound, plus a few ulps for ln / powi.
            let bound = RELATIVE_ERROR * (1.0 + 1e-12) * exact;
            assert!((got - exact).abs() <= bound, "q {q}: {got} vs {exact}");
        }
    }

    /// The merge of shards is the sketch of all the values, and it survives JSON.
    #[test]
    fn merged_shards_equal_one_sketch_and_round_trip() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let values: Vec<f64> = (0..5000).map(|_| rng.random::<f64>().powi(3)).collect();
        let mut whole = QuantileSketch::new();
        values.iter().for_each(|v| whole.add(*v).unwrap());
        let mut merged = QuantileSketch::new();
        for chunk in values.chunks(777) {
            let mut part = QuantileSketch::new();
            chunk.iter().for_each(|v| part.add(*v).unwrap());
            merged.merge(&part);
        }
        assert_eq!(merged, whole);
        // In any order, the flat array grown at either end.
        let mut reversed = QuantileSketch::new();
        for chunk in values.chunks(777).rev() {
            let mut part = QuantileSketch::new();
            chunk.iter().rev().for_each(|v| part.add(*v).unwrap());
            reversed.merge(&part);
        }
        assert_eq!(reversed, whole);
        assert_eq!(reversed.quantile(0.01), whole.quantile(0.01));
        let text = serde_json::to_string(&merged).unwrap();
        let back: QuantileSketch = serde_json::from_str(&text).unwrap();
        assert_eq!(back, whole);
        let empty: QuantileSketch =
            serde_json::from_str(&serde_json::to_string(&QuantileSketch::new()).unwrap()).unwrap();
        assert_eq!(empty.quantile(0.5), None);
    }

    #[test]
    fn bad_values_and_bad_files_are_refused() {
        let mut s = QuantileSketch::new();
        for v in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(s.add(v).is_err());
        }
        assert_eq!(s.count(), 0);
        let ok = r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]]}"#;
        let one: QuantileSketch = serde_json::from_str(ok).unwrap();
        assert_eq!(one.quantile(0.5), Some(1.0));
        for (text, why) in [
            (
                r#"{"relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]]}"#,
                "no mapping",
            ),
            (
                r#"{"mapping": "log", "relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]]}"#,
                r#"mapping "log" is not this build's "cubic-log2""#,
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.01, "count": 0, "zeros": 0, "min": null, "max": null, "buckets": []}"#,
                "relative_error 0.01",
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]]}"#,
                "count 2",
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]], "x": 1}"#,
                "unknown field",
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1], [0, 1]]}"#,
                "given twice",
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 2, "buckets": [[1, 1], [0, 1]]}"#,
                "out of increasing order",
            ),
            (
                r#"{"mapping": "cubic-log2", "relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[100000, 1]]}"#,
                "no finite positive value",
            ),
        ] {
            let e = serde_json::from_str::<QuantileSketch>(text).unwrap_err();
            assert!(e.to_string().contains(why), "{text}: {e}");
        }
    }

    /// Every refusal of a stored sketch is its typed variant, naming the field and the
    /// stored value with this build's; the same definition refuses through `Deserialize`.
    #[test]
    fn refusals_are_typed_by_field() {
        let read = |text: &str| {
            let stored: StoredSketch = serde_json::from_str(text).unwrap();
            QuantileSketch::try_from(stored)
        };
        let with = |mapping: &str, rest: &str| {
            format!(r#"{{{mapping}"relative_error": 0.005, "count": 1, "zeros": 0, {rest}}}"#)
        };
        let one = r#""min": 1, "max": 1, "buckets": [[0, 1]]"#;
        let cases = [
            (
                with(r#""mapping": "log", "#, one),
                StoredSketchError::Mapping {
                    found: Some("log".into()),
                    expected: MAPPING,
                },
                "mapping",
            ),
            (
                with("", one),
                StoredSketchError::Mapping {
                    found: None,
                    expected: "cubic-log2",
                },
                "mapping",
            ),
            (
                with(r#""mapping": "cubic-log2", "#, one).replace("0.005", "0.01"),
                StoredSketchError::RelativeError {
                    found: 0.01,
                    expected: RELATIVE_ERROR,
                },
                "relative_error",
            ),
            (
                with(r#""mapping": "cubic-log2", "#, one).replace(r#""count": 1"#, r#""count": 2"#),
                StoredSketchError::Count {
                    count: 2,
                    zeros: 0,
                    in_buckets: 1,
                },
                "count",
            ),
            (
                with(
                    r#""mapping": "cubic-log2", "#,
                    r#""min": 2, "max": 1, "buckets": [[0, 1]]"#,
                ),
                StoredSketchError::MinMax,
                "min",
            ),
            (
                with(
                    r#""mapping": "cubic-log2", "#,
                    r#""min": 1, "max": 1, "buckets": [[100000, 1]]"#,
                ),
                StoredSketchError::Bucket {
                    bucket: 100_000,
                    empty_or_out_of_order: false,
                },
                "buckets",
            ),
        ];
        for (text, want, field) in cases {
            let got = read(&text).unwrap_err();
            assert_eq!(got, want, "{text}");
            assert_eq!(got.field(), field, "{text}");
            let through_serde = serde_json::from_str::<QuantileSketch>(&text).unwrap_err();
            assert!(
                through_serde.to_string().contains(&want.to_string()),
                "{text}: {through_serde}"
            );
        }
        let good = with(r#""mapping": "cubic-log2", "#, one);
        assert_eq!(read(&good).unwrap().quantile(0.5), Some(1.0));
    }

    /// The values the law is checked on: positive finite `f64`s uniform in their bits
    /// (every exponent, subnormals included), powers of gamma and their neighbours, powers
    /// of two, bucket boundaries and their neighbours, 1, the extremes.
    fn law_values() -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        let mut values = vec![
            1.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE.next_down(),
            f64::from_bits(1),
            f64::from_bits(2),
            f64::from_bits(3),
            f64::from_bits(1000),
            f64::EPSILON,
            1e-16,
            0.25,
        ];
        while values.len() < 200_000 {
            let v = f64::from_bits(rng.random::<u64>() >> 1);
            if v.is_finite() && v > 0.0 {
                values.push(v);
            }
        }
        let gamma = (1.0 + RELATIVE_ERROR) / (1.0 - RELATIVE_ERROR);
        for j in -74_000..=70_000 {
            let g = (f64::from(j) * gamma.ln()).exp();
            if g.is_finite() && g > 0.0 {
                values.extend([g, g.next_up(), g.next_down()]);
            }
        }
        for e in -1074..=1023 {
            let p = 2f64.powi(e.max(-1022)) * 2f64.powi((e + 1022).min(0));
            values.extend([p, p.next_up(), p.next_down()]);
        }
        let m = multiplier();
        for k in (BUCKET_MIN..=BUCKET_MAX).step_by(7) {
            let t = f64::from(k) / m;
            let scale = if t < -1000.0 {
                -128
            } else if t > 1000.0 {
                128
            } else {
                0
            };
            let half = pow2(scale / 2);
            let b = inverse_scaled(t, scale) * half * half;
            values.extend([b, b.next_up(), b.next_down()]);
        }
        values.retain(|v| v.is_finite() && *v > 0.0);
        values
    }

    /// The law the quantiles rest on: every positive finite value is within relative
    /// error `a` of its bucket's representative (plus the rounding to the subnormal grid,
    /// `2^-1075`, below `f64::MIN_POSITIVE`), its bucket is in `BUCKET_MIN..=BUCKET_MAX`,
    /// and the buckets increase with the value.
    #[test]
    fn every_value_is_within_the_stated_error_of_its_bucket() {
        let mut values = law_values();
        values.sort_by(f64::total_cmp);
        let subnormal_rounding = f64::from_bits(1) / 2.0;
        let mut worst = 0.0_f64;
        let mut last = BUCKET_MIN;
        for &v in &values {
            let k = bucket_of(v);
            assert!((BUCKET_MIN..=BUCKET_MAX).contains(&k), "{v:e}: bucket {k}");
            assert!(k >= last, "{v:e}: bucket {k} below {last}");
            last = k;
            let r = representative(k).min(f64::MAX);
            let error = (r - v).abs();
            let slack = if v < f64::MIN_POSITIVE {
                subnormal_rounding
            } else {
                0.0
            };
            assert!(
                error <= RELATIVE_ERROR * v + slack,
                "{v:e}: bucket {k}, {r:e}"
            );
            if v >= f64::MIN_POSITIVE {
                worst = worst.max(error / v);
            }
        }
        // The bound is nearly reached (the mapping wastes little of it).
        assert!(worst > 0.99 * RELATIVE_ERROR, "{worst}");
        // 1.0 is the top of bucket 0, the extremes in the range.
        assert_eq!(bucket_of(1.0), 0);
        assert!(bucket_of(f64::from_bits(1)) > BUCKET_MIN);
        assert!(bucket_of(f64::MAX) < BUCKET_MAX);
    }

    /// `ceil_small` is `ceil` on the products the buckets are taken of: integers, their
    /// neighbours, halves (ties of the rounding), random values, and the range's ends.
    #[test]
    fn ceil_small_is_ceil() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
        let mut ts = vec![0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 1e-300, -1e-300];
        for k in -80_000..=80_000 {
            let t = f64::from(k);
            ts.extend([t, t.next_up(), t.next_down(), t + 0.5, t - 0.5]);
            ts.extend([(t + 0.5).next_up(), (t + 0.5).next_down()]);
        }
        ts.extend((0..200_000).map(|_| rng.random_range(-80_000.0..80_000.0)));
        for t in ts {
            #[allow(clippy::cast_possible_truncation, reason = "|t| <= 80 001")]
            let ceil = t.ceil() as i32;
            assert_eq!(ceil_small(t), ceil, "{t:e}");
        }
    }

    /// The bound's derivation: `(1 + s) P'(s) >= 10/7` on `[0, 1]`, so that `ln v` grows
    /// by at most `0.7` per unit of `f`.
    #[test]
    fn the_cubic_is_increasing_with_the_derivative_bound() {
        let mut previous = cubic(0.0);
        assert_eq!(previous, 0.0);
        assert!((cubic(1.0) - 1.0).abs() < 1e-15);
        for i in 1..=100_000 {
            let s = f64::from(i) / 100_000.0;
            let derivative = (3.0 * A * s + 2.0 * B) * s + C;
            assert!((1.0 + s) * derivative >= C * (1.0 - 1e-12), "{s}");
            let p = cubic(s);
            assert!(p > previous, "{s}");
            previous = p;
        }
    }
}
