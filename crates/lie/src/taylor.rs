//! Truncated univariate Taylor series as a [`Real`] scalar: `a(t) = sum_{k < len} a_k t^k`
//! with coefficients in any [`Coefficient`] scalar (`f64`, double-double, or another
//! series), so that code written over `Real` (a compiled [`Tape`](crate::tape::Tape) of a
//! system's fields) evaluates on series and returns the Taylor coefficients of its value
//! along a curve.
//!
//! A series stores `N` coefficients and knows the first `len <= N` of them (the others are
//! zero and mean "not computed"); a constant knows all `N`. An operation's result knows as
//! many coefficients as its least known operand, so truncating the inputs at `len`
//! truncates the whole evaluation there (what a Picard iteration needs, one more
//! coefficient per pass). The elementary functions are the standard recurrences of
//! automatic differentiation (Griewank & Walther, *Evaluating Derivatives*, 2nd ed.,
//! Table 13.2), each coefficient of degree `k` in `O(k)` operations:
//!
//! ```text
//! c = a b:      c_k = sum_{i<=k} a_i b_{k-i}
//! c = a / b:    c_k = (a_k - sum_{1<=i<=k} b_i c_{k-i}) / b_0
//! s = sqrt(a):  s_k = (a_k - sum_{1<=i<k} s_i s_{k-i}) / (2 s_0)
//! e = exp(a):   e_k = (1/k) sum_{1<=j<=k} j a_j e_{k-j}
//! l = ln(a):    l_k = (a_k - (1/k) sum_{1<=j<k} j l_j a_{k-j}) / a_0
//! s, c = sin, cos(a): s_k = (1/k) sum j a_j c_{k-j},  c_k = -(1/k) sum j a_j s_{k-j}
//! z = atan2(y, x):    z' = (x y' - y x') / (x^2 + y^2)
//! ```
//!
//! `Taylor<T, 2>` is the dual number `v + d eps` (the first derivative in one direction).
//!
//! ```
//! use approx::assert_relative_eq;
//! use chaplygin_expr::Real;
//! use chaplygin_lie::taylor::Taylor;
//! // sin(1 + t) = sin 1 + cos 1 t - sin 1 t^2 / 2 + ...
//! let t = Taylor::<f64, 4>::variable(1.0, 1.0);
//! let s = t.sin();
//! assert_relative_eq!(s.coefficient(0), 1f64.sin(), epsilon = 1e-15);
//! assert_relative_eq!(s.coefficient(1), 1f64.cos(), epsilon = 1e-15);
//! assert_relative_eq!(s.coefficient(2), -1f64.sin() / 2.0, epsilon = 1e-15);
//! ```

use crate::double_double::DoubleDouble;
use chaplygin_expr::Real;
use num_traits::{One, Zero};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A scalar the coefficients of a [`Taylor`] series may take: a `Real` with its sine and
/// cosine together (one reduction for both; each series sine needs both).
pub trait Coefficient: Real + Copy {
    /// `(sin self, cos self)`.
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
}

impl Coefficient for f64 {
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
}

impl Coefficient for DoubleDouble {
    fn sin_cos(self) -> (Self, Self) {
        DoubleDouble::sin_cos(self)
    }
}

impl<T: Coefficient, const N: usize> Coefficient for Taylor<T, N> {
    fn sin_cos(self) -> (Self, Self) {
        Taylor::sin_cos(self)
    }
}

/// A Taylor series truncated after its first `len` coefficients (at most `N`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taylor<T, const N: usize> {
    c: [T; N],
    len: usize,
}

impl<T: Coefficient, const N: usize> Taylor<T, N> {
    /// The constant `v` (every coefficient known).
    pub fn constant(v: T) -> Self {
        let mut c = [T::zero(); N];
        if let Some(c0) = c.first_mut() {
            *c0 = v;
        }
        Self { c, len: N }
    }

    /// `v + d t`, known to all `N` coefficients.
    pub fn variable(v: T, d: T) -> Self {
        let mut s = Self::constant(v);
        if let Some(c1) = s.c.get_mut(1) {
            *c1 = d;
        }
        s
    }

    /// The series with coefficients `c`, of which the first `len` are known (the rest
    /// are set to zero).
    pub fn from_coefficients(mut c: [T; N], len: usize) -> Self {
        let len = len.min(N);
        for x in c.iter_mut().skip(len) {
            *x = T::zero();
        }
        Self { c, len }
    }

    /// Coefficient `k` (zero beyond the known ones).
    pub fn coefficient(&self, k: usize) -> T {
        match k < self.len {
            true => self.c.get(k).copied().unwrap_or_else(T::zero),
            false => T::zero(),
        }
    }

    /// The coefficients, the unknown ones zero.
    pub fn coefficients(&self) -> &[T; N] {
        &self.c
    }

    /// How many coefficients are known.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no coefficient is known.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sets coefficient `k` (`k < N`; the known length grows to `k + 1` if shorter).
    pub fn set(&mut self, k: usize, v: T) {
        if let Some(x) = self.c.get_mut(k) {
            *x = v;
            self.len = self.len.max(k + 1);
        }
    }

    /// The same series known only to its first `len` coefficients.
    pub fn truncated(self, len: usize) -> Self {
        Self::from_coefficients(self.c, len.min(self.len))
    }

    /// The derivative `d/dt`: coefficients `(k + 1) a_{k+1}`, one fewer known.
    pub fn derivative(&self) -> Self {
        let mut c = [T::zero(); N];
        for (k, (d, a)) in c.iter_mut().zip(self.c.iter().skip(1)).enumerate() {
            *d = *a * T::from_f64((k + 1) as f64);
        }
        Self::from_coefficients(c, self.len.saturating_sub(1))
    }

    /// The antiderivative with constant term `c0`: coefficients `a_{k-1} / k`, one more
    /// known (at most `N`).
    pub fn integral(&self, c0: T) -> Self {
        let mut c = [T::zero(); N];
        if let Some(x) = c.first_mut() {
            *x = c0;
        }
        for (k, (d, a)) in c.iter_mut().skip(1).zip(self.c.iter()).enumerate() {
            *d = *a / T::from_f64((k + 1) as f64);
        }
        Self::from_coefficients(c, self.len + 1)
    }

    fn known(a: &Self, b: &Self) -> usize {
        a.len.min(b.len)
    }

    fn first(&self) -> T {
        self.c.first().copied().unwrap_or_else(T::zero)
    }

    /// `sum_{1 <= j <= k} j a_j b_{k-j}` for the coefficients known.
    #[allow(
        clippy::indexing_slicing,
        reason = "`1 <= j <= k < N` and `k - j < N`: in range of both arrays"
    )]
    fn weighted(a: &[T; N], b: &[T; N], k: usize, from: usize, to: usize) -> T {
        let mut s = T::zero();
        for j in from..=to {
            s += T::from_f64(j as f64) * a[j] * b[k - j];
        }
        s
    }

    /// `sin` and `cos` of the series together (one recurrence couples them).
    #[allow(
        clippy::indexing_slicing,
        reason = "`k < len <= N` for every coefficient written and read"
    )]
    pub fn sin_cos(self) -> (Self, Self) {
        let mut s = [T::zero(); N];
        let mut c = [T::zero(); N];
        let len = self.len;
        if len > 0 {
            (s[0], c[0]) = Coefficient::sin_cos(self.first());
        }
        for k in 1..len {
            let inv = T::from_f64(1.0 / k as f64);
            s[k] = Self::weighted(&self.c, &c, k, 1, k) * inv;
            c[k] = -(Self::weighted(&self.c, &s, k, 1, k) * inv);
        }
        (Self { c: s, len }, Self { c, len })
    }
}

impl<T: Coefficient, const N: usize> Default for Taylor<T, N> {
    fn default() -> Self {
        Self::constant(T::zero())
    }
}

impl<T: Coefficient, const N: usize> Add for Taylor<T, N> {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        let len = Self::known(&self, &b);
        let mut c = self.c;
        for (x, y) in c.iter_mut().zip(b.c.iter()).take(len) {
            *x += *y;
        }
        Self::from_coefficients(c, len)
    }
}

impl<T: Coefficient, const N: usize> Sub for Taylor<T, N> {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        let len = Self::known(&self, &b);
        let mut c = self.c;
        for (x, y) in c.iter_mut().zip(b.c.iter()).take(len) {
            *x -= *y;
        }
        Self::from_coefficients(c, len)
    }
}

impl<T: Coefficient, const N: usize> Neg for Taylor<T, N> {
    type Output = Self;
    fn neg(self) -> Self {
        let mut c = self.c;
        for x in c.iter_mut().take(self.len) {
            *x = -*x;
        }
        Self { c, len: self.len }
    }
}

impl<T: Coefficient, const N: usize> Mul for Taylor<T, N> {
    type Output = Self;
    #[allow(
        clippy::indexing_slicing,
        reason = "`i <= k < len <= N`: in range of both arrays"
    )]
    fn mul(self, b: Self) -> Self {
        let len = Self::known(&self, &b);
        let mut c = [T::zero(); N];
        // A constant factor (the parameters, numeric literals) scales.
        if self.len == N && self.c.iter().skip(1).all(Zero::is_zero) {
            let a0 = self.first();
            for (x, y) in c.iter_mut().zip(b.c.iter()).take(len) {
                *x = a0 * *y;
            }
            return Self { c, len };
        }
        if b.len == N && b.c.iter().skip(1).all(Zero::is_zero) {
            let b0 = b.first();
            for (x, y) in c.iter_mut().zip(self.c.iter()).take(len) {
                *x = *y * b0;
            }
            return Self { c, len };
        }
        for (k, ck) in c.iter_mut().enumerate().take(len) {
            let mut s = T::zero();
            for i in 0..=k {
                s += self.c[i] * b.c[k - i];
            }
            *ck = s;
        }
        Self { c, len }
    }
}

impl<T: Coefficient, const N: usize> Div for Taylor<T, N> {
    type Output = Self;
    #[allow(
        clippy::indexing_slicing,
        reason = "`i <= k < len <= N`: in range of both arrays"
    )]
    fn div(self, b: Self) -> Self {
        let len = Self::known(&self, &b);
        let mut c = [T::zero(); N];
        let b0 = b.first();
        for k in 0..len {
            let mut s = self.c[k];
            for i in 1..=k {
                s -= b.c[i] * c[k - i];
            }
            c[k] = s / b0;
        }
        Self { c, len }
    }
}

macro_rules! assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<T: Coefficient, const N: usize> $tr for Taylor<T, N> {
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

impl<T: Coefficient, const N: usize> Zero for Taylor<T, N> {
    fn zero() -> Self {
        Self::constant(T::zero())
    }
    fn is_zero(&self) -> bool {
        self.c.iter().all(Zero::is_zero)
    }
}

impl<T: Coefficient, const N: usize> One for Taylor<T, N> {
    fn one() -> Self {
        Self::constant(T::one())
    }
}

impl<T: Coefficient, const N: usize> Real for Taylor<T, N> {
    fn from_f64(v: f64) -> Self {
        Self::constant(T::from_f64(v))
    }

    #[allow(
        clippy::indexing_slicing,
        reason = "`i < k < len <= N`: in range of the array"
    )]
    fn sqrt(self) -> Self {
        let len = self.len;
        let mut s = [T::zero(); N];
        if len == 0 {
            return Self { c: s, len };
        }
        s[0] = self.first().sqrt();
        let two_s0 = s[0] + s[0];
        for k in 1..len {
            let mut acc = self.c[k];
            for i in 1..k {
                acc -= s[i] * s[k - i];
            }
            s[k] = acc / two_s0;
        }
        Self { c: s, len }
    }

    fn sin(self) -> Self {
        self.sin_cos().0
    }

    fn cos(self) -> Self {
        self.sin_cos().1
    }

    #[allow(
        clippy::indexing_slicing,
        reason = "`k < len <= N` for every coefficient written"
    )]
    fn exp(self) -> Self {
        let len = self.len;
        let mut e = [T::zero(); N];
        if len == 0 {
            return Self { c: e, len };
        }
        e[0] = self.first().exp();
        for k in 1..len {
            e[k] = Self::weighted(&self.c, &e, k, 1, k) * T::from_f64(1.0 / k as f64);
        }
        Self { c: e, len }
    }

    #[allow(
        clippy::indexing_slicing,
        reason = "`k < len <= N` for every coefficient written and read"
    )]
    fn ln(self) -> Self {
        let len = self.len;
        let mut l = [T::zero(); N];
        if len == 0 {
            return Self { c: l, len };
        }
        let a0 = self.first();
        l[0] = a0.ln();
        for k in 1..len {
            // sum_{1<=j<k} j l_j a_{k-j}
            let s = Self::weighted(&l, &self.c, k, 1, k - 1);
            l[k] = (self.c[k] - s * T::from_f64(1.0 / k as f64)) / a0;
        }
        Self { c: l, len }
    }

    fn atan2(self, x: Self) -> Self {
        let len = Self::known(&self, &x);
        if len == 0 {
            return Self {
                c: [T::zero(); N],
                len,
            };
        }
        let z0 = self.first().atan2(x.first());
        let y = self.truncated(len);
        let x = x.truncated(len);
        let r = x * x + y * y;
        let dz = (x * y.derivative() - y * x.derivative()) / r;
        dz.integral(z0).truncated(len)
    }

    fn powi(self, n: i32) -> Self {
        // By squaring (num_traits::pow); a negative power is the reciprocal.
        let acc = num_traits::pow(self, n.unsigned_abs() as usize);
        if n < 0 { Self::one() / acc } else { acc }
    }

    fn square(self) -> Self {
        self * self
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::indexing_slicing, clippy::unwrap_used)]
    use super::*;
    use crate::double_double::DoubleDouble;
    use approx::assert_relative_eq;

    type S = Taylor<f64, 8>;

    /// The Taylor coefficients of `f(x0 + t)` by central differences of order high
    /// enough is not a good reference; the closed forms below are.
    fn t(x0: f64) -> S {
        S::variable(x0, 1.0)
    }

    fn factorial(k: usize) -> f64 {
        (1..=k).map(|i| i as f64).product()
    }

    #[test]
    fn elementary_functions_have_their_taylor_coefficients() {
        // exp(x0 + t): exp(x0) / k!; sin(x0 + t): sin(x0 + k pi/2) / k!.
        let x0 = 0.7;
        let e = t(x0).exp();
        let (s, c) = t(x0).sin_cos();
        for k in 0..8 {
            let f = factorial(k);
            let phase = x0 + k as f64 * std::f64::consts::FRAC_PI_2;
            assert_relative_eq!(e.coefficient(k), x0.exp() / f, max_relative = 1e-14);
            assert_relative_eq!(s.coefficient(k), phase.sin() / f, epsilon = 1e-15);
            assert_relative_eq!(c.coefficient(k), phase.cos() / f, epsilon = 1e-15);
        }
        // ln(x0 + t): ln x0, then (-1)^(k+1) / (k x0^k); sqrt and 1/x by the binomial series.
        let l = t(x0).ln();
        let r = t(x0).sqrt();
        let q = S::one() / t(x0);
        let mut binom = 1.0;
        for k in 0..8 {
            let expected = match k {
                0 => x0.ln(),
                _ => (-1f64).powi(k as i32 + 1) / (k as f64 * x0.powi(k as i32)),
            };
            assert_relative_eq!(l.coefficient(k), expected, max_relative = 1e-13);
            assert_relative_eq!(
                r.coefficient(k),
                binom * x0.powf(0.5 - k as f64),
                max_relative = 1e-13
            );
            assert_relative_eq!(
                q.coefficient(k),
                (-1f64).powi(k as i32) / x0.powi(k as i32 + 1),
                max_relative = 1e-13
            );
            binom *= (0.5 - k as f64) / (k as f64 + 1.0);
        }
        // atan2(sin(u), cos(u)) = u for u = x0 + t, |u| < pi.
        let (s, c) = t(x0).sin_cos();
        let a = s.atan2(c);
        assert_relative_eq!(a.coefficient(0), x0, epsilon = 1e-15);
        assert_relative_eq!(a.coefficient(1), 1.0, epsilon = 1e-14);
        for k in 2..8 {
            assert_relative_eq!(a.coefficient(k), 0.0, epsilon = 1e-13);
        }
        // powi against products; square and division round trip.
        let u = t(x0).sin() + S::from_f64(2.0);
        let p = u.powi(3);
        let m = u * u * u;
        let inv = u.powi(-2) * u * u;
        for k in 0..8 {
            assert_relative_eq!(p.coefficient(k), m.coefficient(k), epsilon = 1e-13);
            assert_relative_eq!(
                inv.coefficient(k),
                f64::from(u8::from(k == 0)),
                epsilon = 1e-13
            );
        }
    }

    #[test]
    fn truncation_follows_the_least_known_operand() {
        let a = t(0.3).truncated(3);
        let b = t(0.5);
        assert_eq!((a * b).len(), 3);
        assert_eq!((a + S::from_f64(1.0)).len(), 3);
        assert_eq!(b.sin().len(), 8);
        assert_eq!(a.derivative().len(), 2);
        assert_eq!(a.integral(0.0).len(), 4);
        assert_eq!((a * b).coefficient(3), 0.0);
    }

    #[test]
    fn series_nest_and_run_on_double_double() {
        // d/ds of the t-coefficients of sin((x0 + s) + t): the dual number inside a series.
        type D = Taylor<f64, 2>;
        let x = Taylor::<D, 6>::variable(D::variable(0.4, 1.0), D::one());
        let s = x.sin();
        for k in 0..6 {
            let phase = 0.4 + k as f64 * std::f64::consts::FRAC_PI_2;
            let f = factorial(k);
            assert_relative_eq!(
                s.coefficient(k).coefficient(0),
                phase.sin() / f,
                epsilon = 1e-15
            );
            assert_relative_eq!(
                s.coefficient(k).coefficient(1),
                phase.cos() / f,
                epsilon = 1e-15
            );
        }
        let x = Taylor::<DoubleDouble, 6>::variable(DoubleDouble::from(0.4), DoubleDouble::one());
        let e = x.exp();
        assert_relative_eq!(
            e.coefficient(5).hi(),
            0.4f64.exp() / 120.0,
            max_relative = 1e-15
        );
    }
}
