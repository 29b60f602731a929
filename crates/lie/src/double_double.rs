//! A double-double scalar: an unevaluated sum `hi + lo` of two `f64` with
//! `|lo| <= ulp(hi) / 2`, about 106 bits (`~1e-32` relative), for re-deciding rank
//! verdicts that `f64` leaves ambiguous through the same [`Real`]-generic definitions
//! (the compiled brackets run on any `Real`).
//!
//! Arithmetic after Dekker (1971) and Hida, Li & Bailey, "Library for double-double and
//! quad-double arithmetic" (2000), §2-3: `two_sum` (Knuth), `two_prod` with Dekker's
//! split (no fused multiply-add: the build targets baseline x86-64, where `mul_add` is a
//! library call), the accurate ("IEEE") addition, division by three quotient digits,
//! square root by one Newton step from the `f64` root. Elementary functions: `sin`/`cos`
//! by reduction modulo `pi/2` with a two-part `pi/2` and Taylor series on
//! `[-pi/4, pi/4]`; `exp` by reduction modulo `ln 2` and Taylor series; `ln` and `atan2`
//! by Newton steps on `exp` and on `sin`/`cos` from the `f64` values (each step doubles
//! the number of correct digits).
//!
//! Written for finite arguments of moderate size (angles of at most ~`1e6`): the
//! reduction constants carry ~107 bits.
//!
//! ```
//! use chaplygin_lie::double_double::DoubleDouble;
//! use chaplygin_expr::Real;
//! let third = DoubleDouble::from_f64(1.0) / DoubleDouble::from_f64(3.0);
//! let back = third * DoubleDouble::from_f64(3.0) - DoubleDouble::from_f64(1.0);
//! assert!(back.hi().abs() < 1e-31);
//! let s = DoubleDouble::from_f64(0.5).sin();
//! approx::assert_relative_eq!(s.hi(), 0.5f64.sin(), max_relative = 1e-16);
//! ```

use crate::rank::KernelScalar;
use chaplygin_expr::Real;
use num_traits::{One, Zero};
use std::cmp::Ordering;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// `hi + lo`, normalised (`hi = fl(hi + lo)`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DoubleDouble {
    hi: f64,
    lo: f64,
}

/// `pi / 2` to ~160 bits in three parts.
const HALF_PI: [f64; 3] = [
    std::f64::consts::FRAC_PI_2,
    6.123_233_995_736_766e-17,
    -1.497_384_904_859_169_6e-33,
];
/// `ln 2` in three parts.
const LN2: [f64; 3] = [
    std::f64::consts::LN_2,
    2.319_046_813_846_299_6e-17,
    5.707_708_438_416_212e-34,
];
/// Taylor terms are summed until they fall below this fraction of the first: `2^-108`.
const SERIES_EPS: f64 = 3.081_487_911_019_577e-33;

/// `1 / ((k + 1) (k + 2))` for the terms of [`DoubleDouble::trig_series`], `k <= 80`:
/// one multiplication per term instead of a division.
static TRIG_RECIPROCALS: std::sync::LazyLock<[DoubleDouble; 81]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|k| {
        let k = k as f64;
        DoubleDouble::from(1.0) / DoubleDouble::from((k + 1.0) * (k + 2.0))
    })
});

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// Dekker's split: `a = hi + lo` with 26-bit halves.
fn split(a: f64) -> (f64, f64) {
    const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
    let t = SPLITTER * a;
    let hi = t - (t - a);
    (hi, a - hi)
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

impl DoubleDouble {
    /// The value `hi + lo` (normalised).
    pub fn new(hi: f64, lo: f64) -> Self {
        let (hi, lo) = two_sum(hi, lo);
        Self { hi, lo }
    }

    /// The leading part: the value rounded to `f64`.
    pub fn hi(self) -> f64 {
        self.hi
    }

    /// The trailing part.
    pub fn lo(self) -> f64 {
        self.lo
    }

    /// `|self|`.
    pub fn abs(self) -> Self {
        if self.hi < 0.0 || (self.hi == 0.0 && self.lo < 0.0) {
            -self
        } else {
            self
        }
    }

    /// Whether the value is NaN.
    pub fn is_nan(self) -> bool {
        self.hi.is_nan() || self.lo.is_nan()
    }

    fn mul_f64(self, b: f64) -> Self {
        let (p, e) = two_prod(self.hi, b);
        let (hi, lo) = quick_two_sum(p, e + self.lo * b);
        Self { hi, lo }
    }

    /// `self - k c` for an integer `k` and a three-part constant `c`, so that the
    /// reduction loses no digits to cancellation.
    fn reduce(self, k: f64, c: [f64; 3]) -> Self {
        let [c0, c1, c2] = c;
        self - Self::from(c0).mul_f64(k) - Self::from(c1).mul_f64(k) - Self::from(c2 * k)
    }

    /// `sum_j sign^j x^(2j + start) / (2j + start)!`: the sine (`start = 1`) or cosine
    /// (`start = 0`) series with `sign = -1`.
    fn trig_series(x: Self, start: u32) -> Self {
        let x2 = x * x;
        let mut term = if start == 0 { Self::one() } else { x };
        let mut sum = term;
        let mut k = start;
        while term.hi.abs() > SERIES_EPS * sum.hi.abs().max(f64::MIN_POSITIVE) {
            let divisor = f64::from((k + 1) * (k + 2));
            term = match TRIG_RECIPROCALS.get(k as usize) {
                Some(r) => -(term * x2) * *r,
                None => -(term * x2) / Self::from(divisor),
            };
            sum += term;
            k += 2;
            if k > 80 {
                break;
            }
        }
        sum
    }

    /// `(sin x, cos x)`.
    pub fn sin_cos(self) -> (Self, Self) {
        if !self.hi.is_finite() {
            return (Self::from(f64::NAN), Self::from(f64::NAN));
        }
        let k = (self.hi / HALF_PI[0]).round();
        let t = self.reduce(k, HALF_PI);
        let (s, c) = (Self::trig_series(t, 1), Self::trig_series(t, 0));
        // `k mod 4` of a finite float: sin(t + k pi/2).
        match (k.rem_euclid(4.0)) as u8 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }
}

impl From<f64> for DoubleDouble {
    fn from(hi: f64) -> Self {
        Self { hi, lo: 0.0 }
    }
}

impl PartialOrd for DoubleDouble {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        match self.hi.partial_cmp(&other.hi)? {
            Ordering::Equal => self.lo.partial_cmp(&other.lo),
            o => Some(o),
        }
    }
}

impl Neg for DoubleDouble {
    type Output = Self;
    fn neg(self) -> Self {
        Self {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Add for DoubleDouble {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = quick_two_sum(s, e + t);
        let (hi, lo) = quick_two_sum(s, e + f);
        Self { hi, lo }
    }
}

impl Sub for DoubleDouble {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        self + -b
    }
}

impl Mul for DoubleDouble {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        let (p, e) = two_prod(self.hi, b.hi);
        let (hi, lo) = quick_two_sum(p, e + (self.hi * b.lo + self.lo * b.hi));
        Self { hi, lo }
    }
}

impl Div for DoubleDouble {
    type Output = Self;
    fn div(self, b: Self) -> Self {
        let q1 = self.hi / b.hi;
        let r = self - b.mul_f64(q1);
        let q2 = r.hi / b.hi;
        let r = r - b.mul_f64(q2);
        let q3 = r.hi / b.hi;
        let (hi, lo) = quick_two_sum(q1, q2);
        Self { hi, lo } + Self::from(q3)
    }
}

macro_rules! assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for DoubleDouble {
            fn $f(&mut self, b: Self) {
                *self = *self $op b;
            }
        }
    };
}
assign!(AddAssign, add_assign, +);
assign!(SubAssign, sub_assign, -);
assign!(MulAssign, mul_assign, *);
assign!(DivAssign, div_assign, /);

impl Zero for DoubleDouble {
    fn zero() -> Self {
        Self::default()
    }
    fn is_zero(&self) -> bool {
        self.hi == 0.0 && self.lo == 0.0
    }
}

impl One for DoubleDouble {
    fn one() -> Self {
        Self::from(1.0)
    }
}

impl Real for DoubleDouble {
    fn from_f64(v: f64) -> Self {
        Self::from(v)
    }

    fn sqrt(self) -> Self {
        if self.hi <= 0.0 || !self.hi.is_finite() {
            return Self::from(self.hi.sqrt());
        }
        let x = self.hi.sqrt();
        let (p, e) = two_prod(x, x);
        let r = (self - Self::new(p, e)).hi / (2.0 * x);
        Self::new(x, r)
    }

    fn sin(self) -> Self {
        self.sin_cos().0
    }

    fn cos(self) -> Self {
        self.sin_cos().1
    }

    fn exp(self) -> Self {
        if !self.hi.is_finite() || self.hi.abs() > 700.0 {
            return Self::from(self.hi.exp());
        }
        let k = (self.hi / LN2[0]).round();
        let r = self.reduce(k, LN2);
        let mut term = Self::one();
        let mut sum = Self::one();
        for j in 1..60u32 {
            term = term * r / Self::from(f64::from(j));
            sum += term;
            if term.hi.abs() <= SERIES_EPS * sum.hi.abs() {
                break;
            }
        }
        // k is an integer with |k| <= 1010: an exact power of two.
        sum.mul_f64(2f64.powi(k as i32))
    }

    fn ln(self) -> Self {
        if self.hi <= 0.0 || !self.hi.is_finite() {
            return Self::from(self.hi.ln());
        }
        // Newton on exp(y) = x: y <- y + x exp(-y) - 1, twice from the f64 logarithm.
        let mut y = Self::from(self.hi.ln());
        for _ in 0..2 {
            y = y + self * (-y).exp() - Self::one();
        }
        y
    }

    fn atan2(self, x: Self) -> Self {
        let t0 = self.hi.atan2(x.hi);
        if !t0.is_finite() || (self.hi == 0.0 && x.hi == 0.0) {
            return Self::from(t0);
        }
        // Newton on the angle: t <- t + (y cos t - x sin t) / (x cos t + y sin t).
        let mut t = Self::from(t0);
        for _ in 0..2 {
            let (s, c) = t.sin_cos();
            t += (self * c - x * s) / (x * c + self * s);
        }
        t
    }

    fn powi(self, n: i32) -> Self {
        // By squaring (num_traits::pow); a negative power is the reciprocal.
        let acc = num_traits::pow(self, n.unsigned_abs() as usize);
        if n < 0 { Self::one() / acc } else { acc }
    }
}

impl KernelScalar for DoubleDouble {
    const ZERO: Self = Self { hi: 0.0, lo: 0.0 };
    const ONE: Self = Self { hi: 1.0, lo: 0.0 };
    /// `2^-104`.
    const EPSILON: f64 = 4.930_380_657_631_324e-32;
    fn from_f64(v: f64) -> Self {
        Self::from(v)
    }
    fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
    fn sqrt(self) -> Self {
        Real::sqrt(self)
    }
    fn abs(self) -> Self {
        DoubleDouble::abs(self)
    }
    fn is_nan(self) -> bool {
        DoubleDouble::is_nan(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dd(x: f64) -> DoubleDouble {
        DoubleDouble::from(x)
    }

    /// The error `|a - b|` in double-double, as an `f64`.
    fn err(a: DoubleDouble, b: DoubleDouble) -> f64 {
        (a - b).abs().hi()
    }

    #[test]
    fn arithmetic_is_exact_to_106_bits() {
        // 1/3 * 3 - 1 and (1 + 2^-60)^2 = 1 + 2^-59 + 2^-120: beyond f64, within dd.
        let third = dd(1.0) / dd(3.0);
        assert!(err(third * dd(3.0), dd(1.0)) < 1e-32);
        let a = DoubleDouble::new(1.0, 2f64.powi(-60));
        let sq = a * a;
        assert_eq!(sq.hi(), 1.0);
        assert!((sq.lo() - 2f64.powi(-59)).abs() < 1e-35);
        let s = Real::sqrt(dd(2.0));
        assert!(err(s * s, dd(2.0)) < 1e-31);
        assert!(dd(2.0).powi(-3) == dd(0.125));
        assert!(dd(1.0) < DoubleDouble::new(1.0, 1e-20));
    }

    #[test]
    fn elementary_functions_satisfy_their_identities_to_1e_30() {
        // Over a grid of arguments: sin^2 + cos^2 = 1, sin(2x) = 2 sin x cos x,
        // ln(exp x) = x, atan2(sin x, cos x) = x on (-pi, pi), exp(a + b) = exp a exp b;
        // and agreement with f64 to rounding.
        for i in -40..=40 {
            let x = dd(f64::from(i) * 0.078) + DoubleDouble::new(0.0, 1e-18);
            let (s, c) = x.sin_cos();
            assert!(err(s * s + c * c, dd(1.0)) < 1e-30, "{i}");
            let (s2, _) = (x * dd(2.0)).sin_cos();
            assert!(err(s2, dd(2.0) * s * c) < 1e-30, "{i}");
            assert!((s.hi() - x.hi().sin()).abs() < 2e-16);
            assert!(err(x.exp().ln(), x) < 1e-30, "{i}");
            assert!(err(s.atan2(c), x) < 1e-30, "{i}");
            let y = dd(0.3);
            assert!(err((x + y).exp(), x.exp() * y.exp()) < 1e-30 * (x + y).exp().hi());
        }
        // Known values: sin(pi/6) = 1/2, cos(pi/3) = 1/2 and exp(1) to 32 digits.
        let pi = DoubleDouble::new(HALF_PI[0], HALF_PI[1]) * dd(2.0);
        assert!(err((pi / dd(6.0)).sin(), dd(0.5)) < 1e-31);
        assert!(err((pi / dd(3.0)).cos(), dd(0.5)) < 1e-31);
        let e = DoubleDouble::new(std::f64::consts::E, 1.445_646_891_729_250_2e-16);
        assert!(err(dd(1.0).exp(), e) < 1e-31);
        // Large-ish angles reduce without losing digits: sin(x + 2 pi k) = sin x.
        let x = dd(0.7);
        let far = x + pi * dd(2.0e4);
        assert!(err(far.sin(), x.sin()) < 1e-27);
        assert!(dd(f64::NAN).sin().is_nan() && dd(-1.0).ln().is_nan());
    }
}
