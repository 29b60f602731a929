//! [`QuantileSketch`]: the quantiles of many non-negative numbers (the audit's margins) in
//! memory that does not grow with their count, mergeable exactly.
//!
//! A logarithmic histogram in the manner of DDSketch (Masson, Rim & Lee, "DDSketch: a
//! fast and fully-mergeable quantile sketch with relative-error guarantees", VLDB 2019):
//! a positive value `v` falls in bucket `k = ceil(ln v / ln gamma)` with
//! `gamma = (1 + a) / (1 - a)`, the bucket `(gamma^(k-1), gamma^k]`, whose representative
//! `2 gamma^k / (gamma + 1)` is within relative error `a` of every value in it. Zeros are
//! counted apart, and the count, the minimum and the maximum are exact.
//!
//! The stated error: [`QuantileSketch::quantile`] returns, for the lower nearest rank
//! `r = floor(q (n - 1))`, a value within relative error `a` ([`RELATIVE_ERROR`]) of the
//! exact `r`-th smallest value (rank error 0: the bucket holding rank `r` is found from
//! exact counts), and the exact value at `r = 0` (the minimum), at `r = n - 1` (the
//! maximum) and for zeros. Memory is one count per bucket from the smallest positive
//! value's to the largest's, held in one flat array (adding a value is an index, not a
//! search): `ln(max / min) / ln gamma + 1` counts whatever the number of values (about
//! 230 per decade; 2 * 709 / ln gamma in all for the whole `f64` range).
//! [`QuantileSketch::merge`] adds the counts, so the sketch of several shards merged is
//! equal, bucket for bucket, to the sketch of all their values.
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
#[serde(deny_unknown_fields, try_from = "Stored", into = "Stored")]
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

/// The serialised form: the occupied buckets as `[k, count]` in increasing `k`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Stored {
    relative_error: f64,
    count: u64,
    zeros: u64,
    min: Option<f64>,
    max: Option<f64>,
    buckets: Vec<(i32, u64)>,
}

impl From<QuantileSketch> for Stored {
    fn from(s: QuantileSketch) -> Self {
        Self {
            relative_error: RELATIVE_ERROR,
            count: s.count,
            zeros: s.zeros,
            min: s.min(),
            max: s.max(),
            buckets: s.occupied().collect(),
        }
    }
}

impl TryFrom<Stored> for QuantileSketch {
    type Error = String;
    fn try_from(s: Stored) -> Result<Self, String> {
        if s.relative_error.to_bits() != RELATIVE_ERROR.to_bits() {
            return Err(format!(
                "relative_error {} is not this build's {RELATIVE_ERROR}",
                s.relative_error
            ));
        }
        let in_buckets: u64 = s.buckets.iter().map(|(_, c)| c).sum();
        if in_buckets.checked_add(s.zeros) != Some(s.count) {
            return Err(format!(
                "count {} is not zeros {} + the bucket counts {in_buckets}",
                s.count, s.zeros
            ));
        }
        let (min, max) = match (s.count, s.min, s.max) {
            (0, None, None) => (f64::INFINITY, f64::NEG_INFINITY),
            (n, Some(lo), Some(hi)) if n > 0 && 0.0 <= lo && lo <= hi && hi.is_finite() => (lo, hi),
            _ => return Err("min / max do not fit the count".to_owned()),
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
                return Err(format!(
                    "bucket {k}: empty, given twice or out of increasing order"
                ));
            }
            if !(BUCKET_MIN..=BUCKET_MAX).contains(&k) {
                return Err(format!("bucket {k}: no finite positive value falls in it"));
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

/// `ln gamma` for `gamma = (1 + a) / (1 - a)`.
fn ln_gamma() -> f64 {
    ((1.0 + RELATIVE_ERROR) / (1.0 - RELATIVE_ERROR)).ln()
}

/// Below the bucket of the smallest positive `f64` (`ln(5e-324) / ln gamma = -74 468`)
/// and above that of the largest (`709.8 / ln gamma = 70 979`).
const BUCKET_MIN: i32 = -75_000;
const BUCKET_MAX: i32 = 72_000;

/// `ceil(ln v / ln gamma)` for a finite `v > 0`: the quotient `t` is finite with
/// `|t| < 75 000`, where truncation toward zero, plus one for a positive remainder, is
/// `ceil` exactly (and no call to libm's `ceil` on targets without SSE 4.1).
fn bucket_of(v: f64) -> i32 {
    let t = v.ln() / ln_gamma();
    #[allow(
        clippy::cast_possible_truncation,
        reason = "`|t| < 75 000` for every finite positive `v`"
    )]
    let k = t as i32;
    if f64::from(k) < t { k + 1 } else { k }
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
    pub fn add(&mut self, v: f64) -> Result<(), SketchError> {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SketchError::NotNonNegative(v));
        }
        self.count += 1;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        if v > 0.0 {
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
        } else {
            self.zeros += 1;
        }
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
                let gamma = ln_gamma().exp();
                let value = 2.0 * (f64::from(k) * ln_gamma()).exp() / (gamma + 1.0);
                return Some(value.clamp(self.min, self.max));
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
        // 17 decades at about 230 buckets a decade.
        assert!(sketch.buckets() <= 17 * 231 + 1, "{}", sketch.buckets());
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
        for text in [
            r#"{"relative_error": 0.01, "count": 0, "zeros": 0, "min": null, "max": null, "buckets": []}"#,
            r#"{"relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]]}"#,
            r#"{"relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1]], "x": 1}"#,
            r#"{"relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 1, "buckets": [[0, 1], [0, 1]]}"#,
            r#"{"relative_error": 0.005, "count": 2, "zeros": 0, "min": 1, "max": 2, "buckets": [[1, 1], [0, 1]]}"#,
            r#"{"relative_error": 0.005, "count": 1, "zeros": 0, "min": 1, "max": 1, "buckets": [[100000, 1]]}"#,
        ] {
            assert!(
                serde_json::from_str::<QuantileSketch>(text).is_err(),
                "{text}"
            );
        }
    }
}
